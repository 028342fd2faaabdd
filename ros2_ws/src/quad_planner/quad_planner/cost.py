"""Vectorised path cost (paper eqs. 18-20): the optimisers' :class:`Objective`.

For a polyline ``P_0 .. P_{n-1}`` (decoded by :mod:`quad_planner.encoding`)

    f = a * L / D  +  b * C                                   (eq. 18)

* ``L`` is the polyline length (eq. 19) and ``D = |goal - start|``, so the
  length term is 1 for the straight line and dimensionless, which is how the
  two objectives are "balanced by normalisation".
* ``C`` is the obstacle threat.  Eq. 20 as printed sums the distances ``L_k``
  from each obstacle to the path when the path is outside every obstacle, and
  is infinite otherwise; taken literally, a larger sum is a *worse* cost, which
  would reward flying close to obstacles.  We keep its structure -- per
  obstacle ``k`` the smallest distance ``L_k`` over *all* segments, exact
  point-segment / segment-segment distances rather than waypoints only, 3D to
  the centre of a hemisphere, horizontal to the axis of a cylinder below its
  top plus the dome above -- but use it as a threat that grows as the path
  enters the safety margin ``m``:  with clearance ``c_k = L_k - r_k``,

      threat_k = ((m - c_k) / m)^2   for 0 <= c_k < m,   0 for c_k >= m,

  and replace the infinity by a *finite dominating penalty* so that swarm
  comparisons and arithmetic stay defined.  The terrain, if any, is one more
  obstacle with vertical clearance ``z - h(x, y)`` sampled along the segments.

Infeasible paths -- any segment inside an obstacle or the terrain, a waypoint
outside the map box or the altitude limits, or a closing segment (the last one,
into the goal) whose turn or climb angle exceeds the limits -- cost

    f_feasible + P * (1 + V)

where ``V > 0`` sums the normalised violations (penetration depth over radius
for every segment and obstacle, excess angle in rad, excess distance over
``D``), so the optimiser still has a gradient towards feasibility, and ``P`` is
ten times an upper bound of every feasible cost, so every infeasible path costs
more than every feasible one.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .encoding import SphericalEncoding, wrap_angle
from .problem import ObstacleCores, PlanningProblem

__all__ = ["PathCost", "CostTerms", "evaluate_polylines"]


@dataclass
class CostTerms:
    """Cost components of a batch of polylines (each an array ``(N,)``).

    length: m; length_ratio: L / D; threat: C (dimensionless); violation: V
    (dimensionless, 0 when feasible); min_clearance: m, smallest clearance to
    any obstacle or the terrain (inf on an empty map); feasible: bool;
    cost: the total f.
    """

    length: np.ndarray
    length_ratio: np.ndarray
    threat: np.ndarray
    violation: np.ndarray
    min_clearance: np.ndarray
    feasible: np.ndarray
    cost: np.ndarray


# Angles recomputed from decoded coordinates differ from the encoded bounds by
# rounding; without a tolerance a path on a limit would be called infeasible.
_ANGLE_TOL = 1e-9  # rad


def _threat(clearance: np.ndarray, margin: float) -> np.ndarray:
    if margin <= 0.0:
        return np.zeros_like(clearance)
    inside = np.clip((margin - clearance) / margin, 0.0, 1.0)
    return inside**2


class PathCost:
    """The planning :class:`~quad_planner.optimizers.base.Objective`.

    Parameters
    ----------
    problem : PlanningProblem
    encoding : SphericalEncoding, optional
        Defaults to ``SphericalEncoding(problem)``.
    terrain_samples : int
        Points per segment (endpoints included) at which the terrain clearance
        is sampled; obstacle distances are exact and need no samples.

    Attributes
    ----------
    dim, lower, upper : the box of the decision vector (see the encoding).
    nfev : int, single-path evaluations so far (``evaluate`` on ``(N, dim)``
        adds ``N``).
    penalty : float, the dominating penalty ``P``.
    """

    def __init__(self, problem: PlanningProblem, encoding: SphericalEncoding | None = None,
                 terrain_samples: int = 32):
        self.problem = problem
        self.encoding = encoding if encoding is not None else SphericalEncoding(problem)
        self.dim = self.encoding.dim
        self.lower = self.encoding.lower.copy()
        self.upper = self.encoding.upper.copy()
        self.nfev = 0
        self.terrain_samples = int(max(terrain_samples, 2))
        self.distance = self.encoding.distance
        self._cores = ObstacleCores(problem)
        self._radius = self._cores.radius
        # Clearances at or beyond the margin add neither threat nor penalty, so
        # the swarm evaluation skips pairs a bounding-box test puts that far.
        self._threat_reach = max(problem.safety_margin, 0.0)
        diag = float(np.linalg.norm(problem.bounds_max - problem.bounds_min))
        longest = self.encoding.n_free * self.encoding.rho_max + diag
        n_threats = len(problem.obstacles) + (problem.terrain is not None)
        feasible_bound = problem.weight_length * longest / self.distance + problem.weight_threat * n_threats
        self.penalty = 10.0 * feasible_bound

    # ------------------------------------------------------------------
    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Costs ``(N,)`` of decision vectors ``X`` ``(N, dim)``; finite; counts ``nfev``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.dim:
            raise ValueError(f"X must have {self.dim} columns, got {X.shape[1]}")
        self.nfev += X.shape[0]
        return self._terms(self.encoding.decode(X), exact_min_clearance=False).cost

    __call__ = evaluate

    def decode(self, x: np.ndarray) -> np.ndarray:
        """Waypoints of a decision vector (see :meth:`SphericalEncoding.decode`)."""
        return self.encoding.decode(x)

    def terms(self, waypoints: np.ndarray) -> CostTerms:
        """All cost components of polylines ``(N, n, 3)`` (or one ``(n, 3)``).

        Works for any number of points per polyline, so it also scores
        polylines that did not come from the encoding.  Does not count nfev.
        """
        return self._terms(waypoints, exact_min_clearance=True)

    def _terms(self, waypoints: np.ndarray, exact_min_clearance: bool) -> CostTerms:
        # One code path for evaluate() and terms(), so they cannot disagree.
        # Obstacle clearances come from ObstacleCores.near_pairs, exact below
        # the safety margin -- all that threat and violation need.  Without
        # exact_min_clearance, min_clearance is only exact where it is below
        # the margin (+inf or some value >= the margin elsewhere).
        W = np.asarray(waypoints, dtype=float)
        if W.ndim == 2:
            W = W[None]
        p = self.problem
        a, b = W[:, :-1], W[:, 1:]
        seg = b - a
        seg_len = np.linalg.norm(seg, axis=-1)
        length = seg_len.sum(axis=1)
        ratio = length / self.distance
        n = W.shape[0]
        threat = np.zeros(n)
        violation = np.zeros(n)
        min_clear = np.full(n, np.inf)

        if p.obstacles:
            # Sparse clearances, exact for every (segment, obstacle) pair closer
            # than the margin; the others add neither threat nor penalty.
            g = self._cores.count
            n_seg = a.shape[1]
            pair_seg, pair_ob, clear = self._cores.near_pairs(a.reshape(-1, 3), b.reshape(-1, 3), self._threat_reach)
            per_obstacle = np.full((n, g), np.inf)  # eq. 20's L_k - r_k (inf: beyond the margin)
            np.minimum.at(per_obstacle.reshape(-1), (pair_seg // n_seg) * g + pair_ob, clear)
            threat += _threat(per_obstacle, p.safety_margin).sum(axis=1)
            inside = clear < 0.0
            if np.any(inside):
                # Same dense (N, S, g) array and reduction as a dense
                # computation would sum, so the result is bit-for-bit equal.
                depth = np.zeros((n, n_seg, g))
                ob_in = pair_ob[inside]
                depth.reshape(-1)[pair_seg[inside] * g + ob_in] = -clear[inside] / self._radius[ob_in]
                violation += depth.sum(axis=(1, 2))
            nearest = per_obstacle.min(axis=1)
            if exact_min_clearance:
                far = ~(nearest < self._threat_reach)
                if np.any(far):
                    nearest[far] = self._cores.clearance(a[far], b[far]).min(axis=(1, 2))
            min_clear = np.minimum(min_clear, nearest)

        if p.terrain is not None:
            s = np.linspace(0.0, 1.0, self.terrain_samples)
            # (N, S, samples) per coordinate; only z - h(x, y) is needed.
            px, py, pz = (a[:, :, None, j] + s * seg[:, :, None, j] for j in range(3))
            gap = pz - p.terrain.height(px, py)
            gap_min = gap.min(axis=(1, 2))
            threat += _threat(gap_min, p.safety_margin)
            violation += np.maximum(-gap_min, 0.0) / max(p.safety_margin, 1.0)
            min_clear = np.minimum(min_clear, gap_min)

        # Straight segments between in-box waypoints stay in the box, so the
        # waypoints alone decide the box and altitude limits exactly.
        lo = np.array([p.bounds_min[0], p.bounds_min[1], p.z_min])
        hi = np.array([p.bounds_max[0], p.bounds_max[1], p.z_max])
        out = np.any(W < lo, axis=(1, 2)) | np.any(W > hi, axis=(1, 2))
        if np.any(out):
            # Rows inside the box add exactly 0; the others get the full sum.
            Wo = W[out]
            excess = np.maximum(lo - Wo, 0.0) + np.maximum(Wo - hi, 0.0)
            violation[out] += excess.sum(axis=(1, 2)) / self.distance

        # Flyability of every junction.  Free segments respect the limits by
        # construction; checking all of them also covers arbitrary polylines.
        horiz = np.hypot(seg[..., 0], seg[..., 1])
        climb = np.arctan2(seg[..., 2], horiz)
        violation += np.maximum(np.abs(climb) - p.max_climb_angle - _ANGLE_TOL, 0.0).sum(axis=1)
        if W.shape[1] > 2:
            heading = np.arctan2(seg[..., 1], seg[..., 0])
            turn = np.abs(wrap_angle(np.diff(heading, axis=1)))
            # A junction where either segment is (nearly) vertical has no
            # defined heading change; the climb limit already rules it out.
            defined = (horiz[:, 1:] > 1e-9) & (horiz[:, :-1] > 1e-9)
            violation += np.where(defined, np.maximum(turn - p.max_turn_angle - _ANGLE_TOL, 0.0), 0.0).sum(axis=1)

        feasible = violation <= 0.0
        cost = p.weight_length * ratio + p.weight_threat * threat
        cost = np.where(feasible, cost, cost + self.penalty * (1.0 + violation))
        return CostTerms(length=length, length_ratio=ratio, threat=threat, violation=violation,
                         min_clearance=min_clear, feasible=feasible, cost=cost)


def evaluate_polylines(problem: PlanningProblem, waypoints: np.ndarray) -> CostTerms:
    """Convenience: :meth:`PathCost.terms` for a problem and polylines ``(N, n, 3)``."""
    return PathCost(problem).terms(waypoints)
