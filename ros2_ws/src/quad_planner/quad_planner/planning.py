"""``plan()``: one call from a :class:`PlanningProblem` to a smoothed, checked path.

Steps: validate the problem, pick the optimiser from the registry, build the
:class:`~quad_planner.cost.PathCost` objective, run the optimiser, decode the
best vector into waypoints, smooth them with the cubic B-spline, and check the
smoothed path densely against the obstacles, the terrain, the map box and the
altitude limits.

A smoothed path that cuts an obstacle is never returned as a success.  The
raw polyline of a feasible optimum keeps its clearance, but the interpolating
spline can bulge past it at sharp corners.  The repair inserts the midpoint of
every segment of the polyline (the optimised waypoints stay in, so the spline
still passes through all of them) and refits; each round halves the segment
lengths and so the bulges, and the spline converges to the feasible polyline.
If ``max_repairs`` rounds do not help, or the optimum itself is infeasible, the
optimiser runs again (continuing the same random stream, so results stay
reproducible) up to ``max_attempts`` times; then the result is
``NO_VALID_PATH``.

Failures are returned as values (``success=False`` with an
:class:`~quad_planner.problem.ErrorCode`), never raised, except programming
errors, which a node should report as ``INTERNAL_ERROR``.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .cost import BACKENDS, DEFAULT_BACKEND, PathCost, nearest_chord_obstacle
from .optimizers import OPTIMIZERS, get_optimizer
from .problem import ErrorCode, ObstacleCores, PlanningError, PlanningProblem, validate
from .smoothing import N_SAMPLES, SmoothPath, smooth_path

__all__ = [
    "PlanResult",
    "PlannerOptions",
    "PathCheck",
    "plan",
    "make_config",
    "check_path",
    "DEFAULT_ALGORITHM",
    "MAX_ITERATIONS_CAP",
    "POPULATION_CAP",
    "warm_up",
]

DEFAULT_ALGORITHM = "hamt_aisl_pso"
#: Budget caps; a request beyond them is BUDGET_EXCEEDED (keeps one request
#: from occupying the planner for minutes).
MAX_ITERATIONS_CAP = 1000
POPULATION_CAP = 2000


@dataclass(frozen=True)
class PlannerOptions:
    """Settings of :func:`plan` around the optimiser.

    n_samples: samples of the published smoothed path (paper: 200).
    check_samples: spline samples for the collision check; consecutive samples
        are joined by chords whose obstacle distance is exact (chords of a
        ~1 km path at 2000 samples are ~0.5 m, their sag is micrometres).
    max_repairs: midpoint-insertion rounds per optimiser run.
    max_attempts: optimiser runs before giving up with NO_VALID_PATH.
    required_clearance: m, smallest accepted clearance of the smoothed path
        (0: it may touch the safety margin but not cut an obstacle).
    require_obstacles: validate with EMPTY_MAP for obstacle-free maps (set it
        for user map overrides; the core plans on empty maps otherwise).
    cost_backend: ``"compiled"`` (default) or ``"numpy"``, the backend of the
        path cost and of the collision check (:mod:`quad_planner.cost`); both
        give the same numbers, numpy is the slower reference.
    """

    n_samples: int = N_SAMPLES
    check_samples: int = 2000
    max_repairs: int = 3
    max_attempts: int = 3
    required_clearance: float = 0.0
    require_obstacles: bool = False
    cost_backend: str = DEFAULT_BACKEND

    def __post_init__(self):
        if self.cost_backend not in BACKENDS:
            raise ValueError(f"unknown cost_backend {self.cost_backend!r}; valid backends: {', '.join(BACKENDS)}")


@dataclass
class PathCheck:
    """Dense check of a smoothed path.

    ok: collision-free, inside the box and the altitude limits.
    min_clearance: m, smallest distance to an obstacle surface or the terrain
        (inf on an empty map).
    length: m, length of the dense samples.
    reason: empty when ok, else what failed.
    """

    ok: bool
    min_clearance: float
    length: float
    reason: str = ""


@dataclass
class PlanResult:
    """Outcome of :func:`plan`; all coordinates in the world frame (ENU), metres.

    waypoints: (n, 3) optimised waypoints, start and goal included (the
        spline interpolates them; a repaired spline also passes through the
        inserted midpoints).
    path: (n_samples, 3) smoothed path samples (uniform spline parameter).
    cost: objective value of the waypoints (eq. 18, normalised).
    length: m, smoothed path length.
    min_clearance: m, smallest distance from the smoothed path to any obstacle
        surface or the terrain (inf without obstacles and terrain).
    max_curvature: 1/m, eq. 28 over the path samples.
    convergence: best cost after each iteration of the optimiser run that
        produced the waypoints.
    nfev: objective evaluations over all attempts.  nit: iterations of all
        attempts.
    success / error_code / message: outcome (ErrorCode.SUCCESS iff success).
    planning_time: s, wall time of the whole call.
    algorithm: registry name used.  seed: the seed, or None if an rng was given.
    attempts: optimiser runs.  repairs: midpoint rounds applied to the result.
    history: the optimiser's extras of the returned run.
    """

    waypoints: np.ndarray
    path: np.ndarray
    cost: float
    length: float
    min_clearance: float
    max_curvature: float
    convergence: np.ndarray
    nfev: int
    nit: int
    success: bool
    error_code: ErrorCode
    message: str
    planning_time: float
    algorithm: str
    seed: int | None
    attempts: int = 0
    repairs: int = 0
    history: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain-Python summary (lists and floats) for logs, JSON and benchmarks."""
        return {
            "success": self.success, "error_code": int(self.error_code), "error_name": self.error_code.name,
            "message": self.message, "algorithm": self.algorithm, "seed": self.seed,
            "cost": self.cost, "length": self.length, "min_clearance": self.min_clearance,
            "max_curvature": self.max_curvature, "nfev": self.nfev, "nit": self.nit,
            "planning_time": self.planning_time, "attempts": self.attempts, "repairs": self.repairs,
            "waypoints": self.waypoints.tolist(), "path": self.path.tolist(),
            "convergence": self.convergence.tolist(),
        }


def _failure(code: ErrorCode, message: str, algorithm: str, seed, t0: float, **extra) -> PlanResult:
    base = dict(
        waypoints=np.zeros((0, 3)), path=np.zeros((0, 3)), cost=math.inf, length=0.0,
        min_clearance=math.nan, max_curvature=math.nan, convergence=np.zeros(0), nfev=0, nit=0,
        success=False, error_code=ErrorCode(code), message=message, planning_time=0.0,
        algorithm=algorithm, seed=seed,
    )
    base.update(extra)
    base["planning_time"] = time.perf_counter() - t0
    return PlanResult(**base)


def _resolve_algorithm(algorithm: str | None) -> str:
    name = DEFAULT_ALGORITHM if algorithm is None or str(algorithm).strip() == "" else str(algorithm).strip().lower()
    try:
        get_optimizer(name)
    except ValueError as exc:
        raise PlanningError(ErrorCode.UNKNOWN_ALGORITHM, str(exc)) from None
    return name


def make_config(algorithm: str | None, config: Any = None, max_iterations: int = 0,
                population_size: int = 0):
    """The optimiser ``Config`` for a request.

    ``config`` may be None (the algorithm's paper defaults), a ``Config``
    instance of that algorithm, or a mapping of field overrides.
    ``max_iterations`` / ``population_size`` > 0 override the budget (0 keeps
    it, as in ``quad_msgs/srv/PlanPath``).  Raises :class:`PlanningError` with
    UNKNOWN_ALGORITHM, INVALID_REQUEST (wrong config type or fields, budget
    < 1) or BUDGET_EXCEEDED (beyond :data:`MAX_ITERATIONS_CAP` /
    :data:`POPULATION_CAP`).
    """
    name = _resolve_algorithm(algorithm)
    _, config_cls = get_optimizer(name)
    if config is None:
        cfg = config_cls()
    elif isinstance(config, config_cls):
        cfg = config
    elif isinstance(config, Mapping):
        valid = {f.name for f in dataclasses.fields(config_cls)}
        unknown = sorted(set(config) - valid)
        if unknown:
            raise PlanningError(ErrorCode.INVALID_REQUEST,
                                f"unknown {name} config field {unknown[0]!r}; valid fields: {', '.join(sorted(valid))}")
        cfg = config_cls(**dict(config))
    else:
        raise PlanningError(ErrorCode.INVALID_REQUEST,
                            f"config for {name} must be None, a mapping or {config_cls.__module__}.Config, "
                            f"got {type(config).__name__}")
    changes = {}
    if max_iterations:
        changes["max_iterations"] = int(max_iterations)
    if population_size:
        changes["population_size"] = int(population_size)
    if changes:
        cfg = dataclasses.replace(cfg, **changes)
    if cfg.max_iterations < 1 or cfg.population_size < 2:
        raise PlanningError(ErrorCode.INVALID_REQUEST,
                            f"budget needs max_iterations >= 1 and population_size >= 2, got "
                            f"{cfg.max_iterations} and {cfg.population_size}")
    if cfg.max_iterations > MAX_ITERATIONS_CAP or cfg.population_size > POPULATION_CAP:
        raise PlanningError(ErrorCode.BUDGET_EXCEEDED,
                            f"budget max_iterations={cfg.max_iterations}, population_size={cfg.population_size} "
                            f"exceeds the cap {MAX_ITERATIONS_CAP} / {POPULATION_CAP}")
    return cfg


def _nearest_chord(problem: PlanningProblem, pts: np.ndarray, required_clearance: float,
                   backend: str = DEFAULT_BACKEND) -> tuple[tuple, float]:
    """``((chord, obstacle), clearance)`` of the closest chord/obstacle pair, exact.

    Same pair and value as the argmin of the dense ``obstacle_clearance`` of
    the chords; pairs that a bounding-box test puts beyond the safety margin
    (or the required clearance) are skipped, and the dense computation is the
    fallback when nothing is that close.
    """
    limit = max(problem.safety_margin, float(required_clearance), 0.0)
    if backend != "numpy":
        return nearest_chord_obstacle(problem, pts, limit)
    cores = ObstacleCores(problem)
    a, b = pts[:-1], pts[1:]
    seg, ob, clear = cores.near_pairs(a, b, limit)
    if clear.size and clear.min() < limit:
        # Every pair left out is >= limit, so the minimum is among these; on a
        # tie take the first in (chord, obstacle) order, as argmin would.
        best = clear.min()
        flat = seg * cores.count + ob
        j = int(flat[clear == best].min())
        return divmod(j, cores.count), float(best)
    dense = cores.clearance(a, b)  # (m-1, g), exact per chord
    k = np.unravel_index(int(np.argmin(dense)), dense.shape)
    return k, float(dense[k])


def check_path(problem: PlanningProblem, smooth: SmoothPath, samples: int = 2000,
               required_clearance: float = 0.0, backend: str = DEFAULT_BACKEND) -> PathCheck:
    """Dense collision, box and altitude check of a smoothed path (see :class:`PathCheck`).

    ``backend`` chooses how the nearest chord/obstacle pair is found (the same pair
    and clearance either way; see :mod:`quad_planner.cost`).
    """
    pts = smooth.resample(max(int(samples), len(smooth.points)))
    length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    min_clear = math.inf
    reasons = []
    if problem.obstacles:
        k, min_clear = _nearest_chord(problem, pts, required_clearance, backend)
        if min_clear < required_clearance:
            reasons.append(f"smoothed path comes within {min_clear:.2f} m of obstacles[{k[1]}] "
                           f"at {np.round(pts[k[0]], 1).tolist()}")
    if problem.terrain is not None:
        gap = pts[:, 2] - problem.terrain.height(pts[:, 0], pts[:, 1])
        j = int(np.argmin(gap))
        min_clear = min(min_clear, float(gap[j]))
        if gap[j] < required_clearance:
            reasons.append(f"smoothed path is {gap[j]:.2f} m above the terrain at {np.round(pts[j], 1).tolist()}")
    lo = np.array([problem.bounds_min[0], problem.bounds_min[1], problem.z_min])
    hi = np.array([problem.bounds_max[0], problem.bounds_max[1], problem.z_max])
    # Rounding in the spline evaluation puts interpolated endpoints a few ulp
    # off; a millimetre is far below anything a vehicle can track.
    tol = 1e-3
    out = np.any((pts < lo - tol) | (pts > hi + tol), axis=1)
    if np.any(out):
        j = int(np.argmax(out))
        reasons.append(f"smoothed path leaves the box or altitude limits at {np.round(pts[j], 2).tolist()}")
    return PathCheck(ok=not reasons, min_clearance=min_clear, length=length, reason="; ".join(reasons))


def _subdivide(points: np.ndarray) -> np.ndarray:
    mid = 0.5 * (points[:-1] + points[1:])
    out = np.empty((2 * len(points) - 1, 3))
    out[0::2] = points
    out[1::2] = mid
    return out


def plan(problem: PlanningProblem, algorithm: str | None = DEFAULT_ALGORITHM, config: Any = None,
         rng: np.random.Generator | None = None, seed: int | None = None,
         options: PlannerOptions | None = None) -> PlanResult:
    """Plan a smoothed, collision-checked path for ``problem``.

    Parameters
    ----------
    problem : PlanningProblem
    algorithm : str
        Registry name (``quad_planner.optimizers.OPTIMIZERS``); None or ""
        means :data:`DEFAULT_ALGORITHM`.
    config : None, the algorithm's ``Config``, or a mapping of its fields
        (see :func:`make_config`; budget caps apply).
    rng, seed : the random source.  Give at most one; with neither, seed 0 is
        used, so every call is reproducible.  The same seed gives the same path.
    options : PlannerOptions

    Returns
    -------
    PlanResult
        ``success`` with ``ErrorCode.SUCCESS``, or ``success=False`` with the
        failure's code: validation codes, UNKNOWN_ALGORITHM, BUDGET_EXCEEDED,
        NO_VALID_PATH.
    """
    t0 = time.perf_counter()
    opts = options if options is not None else PlannerOptions()
    if rng is not None and seed is not None:
        raise ValueError("give either rng or seed, not both")
    if rng is None:
        seed = 0 if seed is None else int(seed)
        rng = np.random.default_rng(seed)
    name = str(algorithm or DEFAULT_ALGORITHM)
    try:
        name = _resolve_algorithm(algorithm)
        cfg = make_config(name, config)
        validate(problem, require_obstacles=opts.require_obstacles)
    except PlanningError as err:
        return _failure(err.code, err.message, name, seed, t0)

    minimize, _ = OPTIMIZERS[name]
    objective = PathCost(problem, backend=opts.cost_backend)
    nfev = nit = 0
    last = None
    reasons = []
    for attempt in range(1, max(int(opts.max_attempts), 1) + 1):
        evals_before = objective.nfev
        res = minimize(objective, cfg, rng)
        # Prefer the objective's own count: it cannot be misreported.
        nfev += objective.nfev - evals_before
        nit += res.nit
        waypoints = objective.decode(res.x)
        terms = objective.terms(waypoints)
        if not bool(terms.feasible[0]):
            reasons.append(f"attempt {attempt}: best polyline infeasible (violation {terms.violation[0]:.3g})")
            last = (res, waypoints, None, None, 0)
            continue
        points = waypoints
        for repair in range(max(int(opts.max_repairs), 0) + 1):
            # Each round halves the spacing, so the cap on inserted points
            # must double too or a capped spacing would stop shrinking.
            smooth = smooth_path(points, opts.n_samples, max_points=400 * 2**repair)
            check = check_path(problem, smooth, opts.check_samples, opts.required_clearance, opts.cost_backend)
            last = (res, waypoints, smooth, check, repair)
            if check.ok:
                return PlanResult(
                    waypoints=waypoints, path=smooth.points, cost=float(res.cost), length=check.length,
                    min_clearance=check.min_clearance, max_curvature=smooth.max_curvature,
                    convergence=np.asarray(res.convergence, dtype=float), nfev=nfev, nit=nit, success=True,
                    error_code=ErrorCode.SUCCESS,
                    message=f"{name}: path found" + (f" after {repair} repair round(s)" if repair else "")
                            + (f" on attempt {attempt}" if attempt > 1 else ""),
                    planning_time=time.perf_counter() - t0, algorithm=name, seed=seed, attempts=attempt,
                    repairs=repair, history=dict(res.history),
                )
            if repair < opts.max_repairs:
                points = _subdivide(points)
        reasons.append(f"attempt {attempt}: {check.reason}")

    res, waypoints, smooth, check, repair = last
    return _failure(
        ErrorCode.NO_VALID_PATH, f"{name}: no collision-free smoothed path; " + " | ".join(reasons), name, seed, t0,
        waypoints=waypoints, path=smooth.points if smooth is not None else np.zeros((0, 3)),
        cost=float(res.cost), length=check.length if check is not None else 0.0,
        min_clearance=check.min_clearance if check is not None else math.nan,
        max_curvature=smooth.max_curvature if smooth is not None else math.nan,
        convergence=np.asarray(res.convergence, dtype=float), nfev=nfev, nit=nit,
        attempts=max(int(opts.max_attempts), 1), repairs=repair, history=dict(res.history),
    )


def warm_up() -> float:
    """Compile (or load from numba's on-disk cache) every compiled kernel plan() uses; returns the seconds.

    The cost, the path check and the optimisers' bookkeeping are numba-compiled on
    first use (cached on disk next to the sources, or in numba's user cache when
    those are read-only).  A node calls this at start-up so that its first request is
    not slowed by compilation: one tiny plan per registered algorithm on a small map.
    """
    from .cost import warm_up as warm_up_cost
    from .problem import Obstacle

    t0 = time.perf_counter()
    warm_up_cost()
    problem = PlanningProblem(start=[10.0, 10.0, 20.0], goal=[190.0, 170.0, 30.0], bounds_max=[200.0, 200.0, 100.0],
                              obstacles=(Obstacle("cylinder", [100.0, 90.0, 0.0], 15.0, 40.0),), n_waypoints=5,
                              name="warm-up")
    for name in OPTIMIZERS:
        plan(problem, name, config={"max_iterations": 3, "population_size": 20}, seed=0,
             options=PlannerOptions(max_attempts=1, max_repairs=0))
    return time.perf_counter() - t0
