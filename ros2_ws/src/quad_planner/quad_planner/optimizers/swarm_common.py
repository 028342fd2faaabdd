"""Building blocks shared by the multi-topology / multi-strategy PSO variants.

Used by :mod:`.damt_pso`, :mod:`.aisl_pso` and :mod:`.hamt_aisl_pso` (paper
Sections 3.1-3.2, Algorithm 1).  Everything here works on a whole (sub)swarm at
once and draws randomness only from the ``numpy.random.Generator`` passed in.
Random draws, ``exp``/``log``/``pow`` and matrix products stay in numpy; the
bookkeeping around them (neighbourhood bests, diversity, exemplars, memory banks)
is compiled with numba as scalar loops that repeat numpy's arithmetic in numpy's
order (its pairwise sums included, :mod:`quad_planner.reductions`), so a seed
gives the same numbers as the plain numpy formulation.

Conventions
-----------
* Arrays of particles are ``(n, dim)``; costs are ``(n,)``; lower cost is better.
* "Normalised" quantities divide each coordinate by the box span
  ``upper - lower`` so that thresholds do not depend on the problem's units.
* Neighbourhood functions return *indices* into the group they were given, so a
  caller that works on a subswarm slice adds its own offset.
"""
from __future__ import annotations

import math
from functools import lru_cache
from math import gamma, pi, sin
from typing import Sequence, Tuple

import numpy as np
from numba import njit

from ..reductions import median, pairwise_sum, segment_sum
from .base import OptimizerResult, uniform_population

__all__ = [
    "initial_swarm",
    "swarm_result",
    "TOPOLOGIES",
    "STRATEGIES",
    "check_name",
    "evaluate_population",
    "objective_box",
    "informant_best",
    "neighbourhood_bests",
    "swarm_diversity",
    "group_diversity",
    "levy_steps",
    "levy_from_normals",
    "comprehensive_exemplars",
    "clpso_learning_probabilities",
    "velocity_update",
    "quantum_positions",
    "levy_positions",
    "clamp_velocity",
    "apply_bounds",
    "StrategyLearner",
    "MemoryBanks",
    "ActorCritic",
    "TopologyQLearner",
    "N_TOPOLOGY_STATES",
    "topology_state_index",
    "topology_state",
]

#: Neighbourhood structures of Algorithm 1 line 3 (paper: ring, star, fully
#: connected, dynamic adaptive, grid).  ``"mesh"`` is the von Neumann grid.
TOPOLOGIES: Tuple[str, ...] = ("ring", "star", "full", "dynamic", "mesh")

#: Per-particle update strategies of Algorithm 1 line 4.
STRATEGIES: Tuple[str, ...] = ("standard", "quantum", "levy", "comprehensive", "hybrid")


def check_name(name: str, valid: Sequence[str], kind: str) -> str:
    """Return ``name`` lower-cased if it is in ``valid``, else raise ``ValueError``.

    The message lists the valid names, so a typo in a config is self-explaining.
    """
    key = str(name).strip().lower()
    if key not in valid:
        raise ValueError(f"unknown {kind} {name!r}; valid names: {', '.join(valid)}")
    return key


def evaluate_population(objective, X: np.ndarray) -> np.ndarray:
    """Costs of the rows of ``X`` as a float array ``(n,)``; NaN becomes +inf.

    The contract asks objectives for finite costs; turning a stray NaN into
    +inf keeps ``<`` comparisons meaningful instead of silently false.
    """
    cost = np.asarray(objective.evaluate(X), dtype=float).reshape(-1)
    if cost.shape[0] != X.shape[0]:
        raise ValueError(f"objective returned {cost.shape[0]} costs for {X.shape[0]} points")
    return np.where(np.isnan(cost), np.inf, cost)



def initial_swarm(objective, n: int, vmax: np.ndarray, rng: np.random.Generator):
    """The swarm at iteration 0 (n evaluations): positions uniform in the box, velocities
    uniform in +-vmax/2, personal bests = the positions, and the global best.

    Returns (X, V, cost, pbest_x, pbest_c, gbest_x, gbest_c).
    """
    X = uniform_population(objective, n, rng)
    V = (rng.random((n, X.shape[1])) - 0.5) * vmax
    cost = evaluate_population(objective, X)
    pbest_x, pbest_c = X.copy(), cost.copy()
    best_i = int(np.argmin(pbest_c))
    return X, V, cost, pbest_x, pbest_c, pbest_x[best_i].copy(), float(pbest_c[best_i])


def swarm_result(gbest_x: np.ndarray, gbest_c: float, convergence: np.ndarray, nfev: int, nit: int,
                 history: dict) -> OptimizerResult:
    """The OptimizerResult of a swarm that ran its whole iteration budget."""
    found = bool(np.isfinite(gbest_c))
    return OptimizerResult(
        x=gbest_x.copy(), cost=gbest_c, convergence=convergence, nfev=nfev, nit=nit, success=found,
        message="maximum number of iterations reached" if found else "no finite cost found",
        history=history)

def objective_box(objective):
    """``(lower, upper, span)`` of an objective as float arrays, validated."""
    lower = np.asarray(objective.lower, dtype=float).reshape(-1)
    upper = np.asarray(objective.upper, dtype=float).reshape(-1)
    if lower.shape != (int(objective.dim),) or upper.shape != lower.shape:
        raise ValueError("objective bounds must have shape (dim,)")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
        raise ValueError("objective bounds must be finite with lower < upper")
    return lower, upper, upper - lower


# --------------------------------------------------------------------------
# Topologies
# --------------------------------------------------------------------------
def _best_of(candidates: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Per row of ``candidates`` (n, k) of indices, the index with lowest cost."""
    rows = np.arange(candidates.shape[0])
    return candidates[rows, np.argmin(cost[candidates], axis=1)]


def informant_best(
    topology: str,
    cost: np.ndarray,
    rng: np.random.Generator,
    n_informants: int = 3,
) -> np.ndarray:
    """Index of the best informant of every particle under ``topology``.

    Parameters
    ----------
    topology : str
        One of :data:`TOPOLOGIES`:

        * ``ring``: particle i sees i-1, i, i+1 (indices modulo n), the
          slowest information flow;
        * ``star``: wheel / hub-and-spoke; particle 0 is the hub and sees
          everyone, every other particle sees itself and the hub, so good news
          travels through one filter;
        * ``full``: everyone sees everyone (gbest PSO);
        * ``dynamic``: every call draws ``n_informants`` random informants per
          particle (plus itself), the random-topology idea of SPSO-2011, so the
          graph changes every iteration;
        * ``mesh``: von Neumann grid on a torus with ``cols = ceil(sqrt(n))``;
          particle i sees i +- 1 and i +- cols (modulo n).
    cost : np.ndarray, shape (n,)
        Personal-best costs of the group.
    rng : np.random.Generator
        Used by ``dynamic`` only (the others are deterministic).
    n_informants : int
        Random informants per particle for ``dynamic``.

    Returns
    -------
    np.ndarray of int, shape (n,)
        Index into ``cost`` of each particle's neighbourhood best (may be itself).
    """
    topology = check_name(topology, TOPOLOGIES, "topology")
    cost = np.asarray(cost, dtype=float)
    n = cost.shape[0]
    idx = np.arange(n)
    if n == 1:
        return idx.copy()
    if topology == "full":
        return np.full(n, int(np.argmin(cost)))
    if topology == "ring":
        return _best_of(np.stack([(idx - 1) % n, idx, (idx + 1) % n], axis=1), cost)
    if topology == "mesh":
        cols = int(np.ceil(np.sqrt(n)))
        cand = np.stack([idx, (idx - 1) % n, (idx + 1) % n, (idx - cols) % n, (idx + cols) % n], axis=1)
        return _best_of(cand, cost)
    if topology == "star":
        hub = 0
        out = _best_of(np.stack([idx, np.full(n, hub)], axis=1), cost)
        out[hub] = int(np.argmin(cost))
        return out
    # dynamic
    informants = rng.integers(0, n, size=(n, max(1, int(n_informants))))
    return _best_of(np.concatenate([idx[:, None], informants], axis=1), cost)


def neighbourhood_bests(topologies: np.ndarray, cost: np.ndarray, offsets: np.ndarray,
                        informant_draws: np.ndarray) -> np.ndarray:
    """:func:`informant_best` of every contiguous subswarm at once, as swarm-wide indices.

    ``topologies[s]`` is the index into :data:`TOPOLOGIES` of subswarm s, which starts at
    row ``offsets[s]``; ``cost`` holds the personal-best costs of the whole swarm.
    ``informant_draws`` ``(n, k)``, uniform in [0, 1), pick the k random informants of
    each particle of a ``dynamic`` subswarm (``floor(u * size)``, uniform over the
    subswarm); other topologies ignore them.
    """
    cost = np.ascontiguousarray(cost, dtype=float)
    offsets = np.asarray(offsets, dtype=np.int64)
    out = np.empty(cost.shape[0], dtype=np.int64)
    _neighbourhood_bests(np.asarray(topologies, dtype=np.int64), cost, offsets, np.append(offsets[1:], cost.shape[0]),
                         np.ascontiguousarray(informant_draws, dtype=float), out)
    return out


_RING_CODE, _STAR, _FULL_CODE, _DYNAMIC, _MESH = (TOPOLOGIES.index(t) for t in ("ring", "star", "full", "dynamic",
                                                                                  "mesh"))


@njit(cache=True)
def _lowest(cost, lo, candidates, count):
    """The candidate (group index) of lowest cost, the first of equals (np.argmin's choice)."""
    best = candidates[0]
    for j in range(1, count):
        if cost[lo + candidates[j]] < cost[lo + best]:
            best = candidates[j]
    return best


@njit(cache=True)
def _neighbourhood_bests(topologies, cost, offsets, ends, informants, out):
    candidates = np.empty(max(5, informants.shape[1] + 1), dtype=np.int64)
    for s in range(offsets.shape[0]):
        lo, n = offsets[s], ends[s] - offsets[s]
        topology = topologies[s]
        if n == 1:
            out[lo] = lo
            continue
        group_best = np.argmin(cost[lo:lo + n])
        cols = int(math.ceil(math.sqrt(n)))
        for i in range(n):
            if topology == _FULL_CODE:
                best = group_best
            elif topology == _RING_CODE:
                candidates[0], candidates[1], candidates[2] = (i - 1) % n, i, (i + 1) % n
                best = _lowest(cost, lo, candidates, 3)
            elif topology == _MESH:
                candidates[0], candidates[1], candidates[2] = i, (i - 1) % n, (i + 1) % n
                candidates[3], candidates[4] = (i - cols) % n, (i + cols) % n
                best = _lowest(cost, lo, candidates, 5)
            elif topology == _STAR:
                if i == 0:
                    best = group_best
                else:
                    candidates[0], candidates[1] = i, 0
                    best = _lowest(cost, lo, candidates, 2)
            else:  # dynamic
                candidates[0] = i
                for j in range(informants.shape[1]):
                    candidates[j + 1] = int(informants[lo + i, j] * n)
                best = _lowest(cost, lo, candidates, informants.shape[1] + 1)
            out[lo + i] = lo + best


def swarm_diversity(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Mean distance of the particles to their centroid, box-normalised.

    Each coordinate is divided by the box span and the distance by
    ``sqrt(dim)``, so the value is dimension-free: about 0.29 for a swarm drawn
    uniformly in the box and 0 for a collapsed swarm.
    """
    X = np.asarray(X, dtype=float)
    if X.shape[0] < 2:
        return 0.0
    Z = (X - lower) / (upper - lower)
    d = np.sqrt(np.sum((Z - Z.mean(axis=0)) ** 2, axis=1))
    return float(d.mean() / np.sqrt(X.shape[1]))


def group_diversity(X: np.ndarray, lower: np.ndarray, upper: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """:func:`swarm_diversity` of contiguous groups starting at ``offsets``.

    ``offsets`` are the first row of each group (increasing, starting at 0).
    Returns one value per group.
    """
    X = np.ascontiguousarray(X, dtype=float)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    out = np.empty(offsets.shape[0])
    _group_diversity(X, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float) - lower, offsets, out)
    return out


@njit(cache=True)
def _group_diversity(X, lower, span, offsets, out):
    # As numpy computes it: Z = (X - lower) / span; centroids by add.reduceat / size;
    # per particle sqrt(pairwise sum of squared deviations); per group
    # add.reduceat / size / sqrt(dim); 0 for single-particle groups.
    n, dim = X.shape
    Z = (X - lower) / span
    column = np.empty(n)
    centroid = np.empty(dim)
    squares = np.empty(dim)
    distance = np.empty(n)
    root_dim = math.sqrt(dim)
    for g in range(offsets.shape[0]):
        lo = offsets[g]
        hi = offsets[g + 1] if g + 1 < offsets.shape[0] else n
        size = hi - lo
        for d in range(dim):
            for i in range(lo, hi):
                column[i - lo] = Z[i, d]
            centroid[d] = segment_sum(column, 0, size) / size
        for i in range(lo, hi):
            for d in range(dim):
                diff = Z[i, d] - centroid[d]
                squares[d] = diff * diff
            distance[i] = math.sqrt(pairwise_sum(squares, dim))
        out[g] = segment_sum(distance, lo, size) / size / root_dim if size > 1 else 0.0


# --------------------------------------------------------------------------
# Random steps and exemplars
# --------------------------------------------------------------------------
@lru_cache(maxsize=8)
def _mantegna_sigma(b: float) -> float:
    return (gamma(1 + b) * sin(pi * b / 2) / (gamma((1 + b) / 2) * b * 2 ** ((b - 1) / 2))) ** (1 / b)


def levy_steps(rng: np.random.Generator, shape, exponent: float = 1.5, max_abs: float = 20.0) -> np.ndarray:
    """Symmetric Lévy-stable steps (Mantegna's algorithm), clipped to ``+-max_abs``.

    ``exponent`` is the stability index beta in (0, 2]; 1.5 is the usual choice
    for Lévy flights (heavy tails: mostly short steps, occasionally long
    jumps).  Clipping keeps a rare enormous step from throwing a particle to the
    box wall every time; ``max_abs`` is in units of the unit-scale step.
    """
    if not 0.0 < exponent <= 2.0:
        raise ValueError(f"Lévy exponent must be in (0, 2], got {exponent}")
    shape = (shape,) if np.ndim(shape) == 0 else tuple(shape)
    return levy_from_normals(rng.standard_normal((2,) + shape), exponent, max_abs)


def levy_from_normals(z: np.ndarray, exponent: float = 1.5, max_abs: float = 20.0) -> np.ndarray:
    """:func:`levy_steps` from standard normal draws ``z`` of shape ``(2, *shape)``.

    ``rng.normal(0, s, size)`` is ``0 + s * rng.standard_normal(size)``, so the steps
    of ``levy_steps(rng, shape)`` are these from ``rng.standard_normal((2, *shape))``,
    bit for bit; a caller drawing several batches of normals in a row can draw them
    in one call.
    """
    b = float(exponent)
    u = 0.0 + _mantegna_sigma(b) * z[0]
    v = np.abs(0.0 + 1.0 * z[1])
    step = u / np.maximum(v, 1e-12) ** (1 / b)
    return np.clip(step, -max_abs, max_abs)


def clpso_learning_probabilities(n: int) -> np.ndarray:
    """CLPSO's per-particle learning probabilities Pc_i, from 0.05 to 0.5.

    Liang et al. (2006) spread Pc over the swarm so that some particles mostly
    follow their own pbest and others mostly learn from peers.
    """
    if n == 1:
        return np.array([0.05])
    i = np.arange(n)
    return 0.05 + 0.45 * (np.exp(10.0 * i / (n - 1)) - 1.0) / (np.exp(10.0) - 1.0)


def comprehensive_exemplars(
    pbest_cost: np.ndarray,
    learn_prob: np.ndarray,
    dim: int,
    rng: np.random.Generator,
    rows: np.ndarray | None = None,
) -> np.ndarray:
    """CLPSO exemplar indices: for each particle and dimension, whose pbest to follow.

    With probability ``learn_prob[i]`` a dimension learns from the winner of a
    binary tournament between two *other* particles' pbests, otherwise from the
    particle's own pbest.  Every particle learns at least one dimension from a
    peer (as in CLPSO), otherwise the exemplar would just be its pbest.

    Parameters
    ----------
    pbest_cost : (n,) personal-best costs of the group.
    learn_prob : (n,) learning probabilities Pc_i.
    rows : optional indices of the particles to draw exemplars for (default all).

    Returns
    -------
    np.ndarray of int, shape (len(rows), dim)
        Row r, column d: index (into the group) of the particle whose pbest
        coordinate d particle ``rows[r]`` is attracted to.
    """
    pbest_cost = np.asarray(pbest_cost, dtype=float)
    n = pbest_cost.shape[0]
    rows = np.arange(n) if rows is None else np.asarray(rows, dtype=int)
    m = rows.shape[0]
    own = np.repeat(rows[:, None], dim, axis=1)
    if n < 3 or m == 0:
        return own
    a = rng.integers(0, n - 1, size=(m, dim))
    b = rng.integers(0, n - 1, size=(m, dim))
    draws = rng.random((m, dim))
    forced = rng.integers(0, dim, size=m)
    out = np.empty((m, dim), dtype=np.int64)
    _exemplars(pbest_cost, np.ascontiguousarray(learn_prob, dtype=float), rows.astype(np.int64), a, b, draws, forced,
               out)
    return out


@njit(cache=True)
def _exemplars(pbest_cost, learn_prob, rows, a, b, draws, forced, out):
    # Draws >= i move up by one (uniform among the other particles); the tournament
    # winner is the lower pbest (a on ties); a dimension learns from it when its draw
    # is below the particle's Pc; a particle learning nowhere learns its forced dimension.
    m, dim = a.shape
    for r in range(m):
        own = rows[r]
        learns_somewhere = False
        for d in range(dim):
            learns_somewhere |= draws[r, d] < learn_prob[own]
        for d in range(dim):
            x = a[r, d] + (a[r, d] >= own)
            y = b[r, d] + (b[r, d] >= own)
            winner = x if pbest_cost[x] <= pbest_cost[y] else y
            learn = draws[r, d] < learn_prob[own] or (not learns_somewhere and d == forced[r])
            out[r, d] = winner if learn else own


# --------------------------------------------------------------------------
# Moves
# --------------------------------------------------------------------------
def velocity_update(
    X: np.ndarray,
    V: np.ndarray,
    inertia: np.ndarray,
    attractors: Sequence[Tuple[np.ndarray, np.ndarray]],
    rng: np.random.Generator,
    perturbation: np.ndarray | None = None,
) -> np.ndarray:
    """Generalised PSO velocity: ``w v + sum_k c_k r_k (target_k - x) + perturbation``.

    Eq. 21 is the case of two attractors (pbest, gbest); eq. 23 adds the
    quantum centre, the memory attractor and the Lévy term.  ``r_k`` are fresh
    U(0, 1) draws per particle and dimension.

    Parameters
    ----------
    X, V : (n, dim)
    inertia : scalar or (n, 1)
    attractors : sequence of ``(coefficient, target)`` with coefficient a scalar
        or ``(n, 1)`` and target ``(n, dim)`` (or broadcastable).
    perturbation : optional (n, dim) added as is.
    """
    V_new = np.asarray(inertia) * V
    for coef, target in attractors:
        V_new = V_new + np.asarray(coef) * rng.random(X.shape) * (target - X)
    if perturbation is not None:
        V_new = V_new + perturbation
    return V_new


def quantum_positions(
    X: np.ndarray,
    pbest: np.ndarray,
    leader: np.ndarray,
    mbest: np.ndarray,
    contraction: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """QPSO move (Sun et al. 2004): sample around a local attractor.

    ``p = phi * pbest + (1 - phi) * leader`` with ``phi ~ U(0,1)`` per
    coordinate; ``x' = p +- contraction * |mbest - x| * ln(1/u)``.  ``mbest`` is
    the mean-best position (mean of the group's pbests), which keeps the
    sampling width tied to how spread the group still is.
    """
    phi = rng.random(X.shape)
    p = phi * pbest + (1.0 - phi) * leader
    u = rng.random(X.shape)
    sign = np.where(rng.random(X.shape) < 0.5, -1.0, 1.0)
    return p + sign * contraction * np.abs(mbest - X) * np.log(1.0 / np.maximum(u, 1e-300))


def levy_positions(
    X: np.ndarray,
    leader: np.ndarray,
    scale: float,
    span: np.ndarray,
    rng: np.random.Generator,
    exponent: float = 1.5,
) -> np.ndarray:
    """Lévy-flight move: a random pull toward ``leader`` plus a heavy-tailed kick.

    ``x' = x + r (leader - x) + scale * L * span``; the kick is proportional to
    the box span so ``scale`` is a fraction of the box.
    """
    r = rng.random(X.shape)
    return X + r * (leader - X) + scale * levy_steps(rng, X.shape, exponent) * span


def clamp_velocity(V: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    """Clip each velocity component to ``[-vmax, vmax]``."""
    return np.clip(V, -vmax, vmax)


def apply_bounds(X: np.ndarray, V: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """Clip positions to the box; zero the velocity components that hit a wall.

    Zeroing (absorbing walls) stops a particle from pushing against the same
    wall for the next several iterations.  Returns new ``(X, V)``.
    """
    Xc = np.clip(X, lower, upper)
    Vc = np.where(Xc != X, 0.0, V)
    return Xc, Vc


# --------------------------------------------------------------------------
# Strategy learning (credit assignment)
# --------------------------------------------------------------------------
class StrategyLearner:
    """Success-rate-based strategy probabilities over a sliding window.

    For each strategy the learner keeps, for the last ``window`` iterations, how
    many particles used it and how many of those improved their personal best
    (SaDE's learning period).  The probability of strategy k is proportional to
    ``(successes_k + 1) / (uses_k + 2)`` (a Laplace prior, so an unused
    strategy keeps a chance), floored at ``min_probability`` and normalised.
    """

    def __init__(self, n_strategies: int, window: int = 5, min_probability: float = 0.05):
        if n_strategies < 1:
            raise ValueError("n_strategies must be >= 1")
        if window < 1:
            raise ValueError("window must be >= 1")
        if not 0.0 <= min_probability * n_strategies <= 1.0:
            raise ValueError("min_probability * n_strategies must be in [0, 1]")
        self.n_strategies = int(n_strategies)
        self.window = int(window)
        self.min_probability = float(min_probability)
        self._uses: list = []
        self._successes: list = []
        # Window totals (integer counts, so keeping them is exact) and the probabilities
        # they give, recomputed only after a record.
        self._uses_total = np.zeros(self.n_strategies, dtype=np.int64)
        self._successes_total = np.zeros(self.n_strategies, dtype=np.int64)
        self._probabilities = None

    def record(self, strategy: np.ndarray, improved: np.ndarray) -> None:
        """Account one iteration: ``strategy[i]`` used by particle i, ``improved[i]`` its outcome."""
        strategy = np.asarray(strategy, dtype=int)
        improved = np.asarray(improved, dtype=bool)
        uses = np.bincount(strategy, minlength=self.n_strategies)
        successes = np.bincount(strategy[improved], minlength=self.n_strategies)
        self._uses.append(uses)
        self._successes.append(successes)
        self._uses_total += uses
        self._successes_total += successes
        if len(self._uses) > self.window:
            self._uses_total -= self._uses.pop(0)
            self._successes_total -= self._successes.pop(0)
        self._probabilities = None

    @property
    def probabilities(self) -> np.ndarray:
        """Current selection probabilities, shape ``(n_strategies,)``, summing to 1."""
        if self._probabilities is None:
            rate = (self._successes_total + 1.0) / (self._uses_total + 2.0)
            p = rate / rate.sum()
            # Flooring then renormalising keeps every probability >= min_probability.
            free = 1.0 - self.min_probability * self.n_strategies
            self._probabilities = self.min_probability + free * p
        return self._probabilities.copy()

    def reselect(
        self,
        current: np.ndarray,
        improved: np.ndarray,
        rng: np.random.Generator,
        reselect_probability: float,
        eligible: np.ndarray | None = None,
    ) -> np.ndarray:
        """New strategy per particle: failures re-draw with ``reselect_probability``.

        A particle that improved keeps its strategy (it is working); one that did
        not re-draws from :attr:`probabilities` with the given probability.
        ``eligible`` (bool mask) restricts who may change at all.
        """
        current = np.asarray(current, dtype=int)
        return self.reselect_from_uniforms(current, improved, rng.random(2 * current.shape[0]),
                                           reselect_probability, eligible)

    def reselect_from_uniforms(self, current: np.ndarray, improved: np.ndarray, uniforms: np.ndarray,
                               reselect_probability: float, eligible: np.ndarray | None = None) -> np.ndarray:
        """:meth:`reselect` with its ``2 n`` uniform draws given: the first n decide who
        re-draws, the other n are the draws themselves, sampled as ``rng.choice(k, size=n,
        p=p)`` samples them (a search in the cumulative probabilities)."""
        current = np.ascontiguousarray(current, dtype=np.int64)
        improved = np.ascontiguousarray(improved, dtype=np.bool_)
        eligible = np.ones(current.shape[0], dtype=np.bool_) if eligible is None else np.ascontiguousarray(
            eligible, dtype=np.bool_)
        out = np.empty_like(current)
        _reselect(current, improved, eligible, np.ascontiguousarray(uniforms, dtype=float), self.probabilities,
                  float(reselect_probability), out)
        return out


@njit(cache=True)
def _reselect(current, improved, eligible, uniforms, probabilities, reselect_probability, out):
    # As numpy's rng.choice(k, p=p) samples: u searched in the normalised cumulative sum.
    n = current.shape[0]
    cdf = np.cumsum(probabilities)
    cdf /= cdf[-1]
    for i in range(n):
        redraw = not improved[i] and uniforms[i] < reselect_probability and eligible[i]
        out[i] = np.searchsorted(cdf, uniforms[n + i], side="right") if redraw else current[i]


# --------------------------------------------------------------------------
# Memory banks (Algorithm 1 line 5)
# --------------------------------------------------------------------------
@njit(cache=True)
def _stable_order(values):
    """``np.argsort(values, kind="stable")`` for a short array (insertion sort)."""
    order = np.arange(values.shape[0])
    for i in range(1, order.shape[0]):
        j, item = i, order[i]
        while j > 0 and values[order[j - 1]] > values[item]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = item
    return order


@njit(cache=True)
def _same_row(a, i, b, j):
    for d in range(a.shape[1]):
        if a[i, d] != b[j, d]:
            return False
    return True


@njit(cache=True)
def _smallest(values, k):
    """Indices of the k smallest values in increasing order, ties by index (a stable argsort's first k)."""
    k = min(k, values.shape[0])
    best = np.empty(k, dtype=np.int64)
    count = 0
    for i in range(values.shape[0]):
        if count == k and not values[i] < values[best[k - 1]]:
            continue
        j = min(count, k - 1)
        while j > 0 and values[best[j - 1]] > values[i]:
            best[j] = best[j - 1]
            j -= 1
        best[j] = i
        count = min(count + 1, k)
    return best


@njit(cache=True)
def _update_banks(elite_x, elite_cost, diverse_x, diverse_cost, X, cost, span, size):
    """Compiled body of :meth:`MemoryBanks.update`; returns the new (elite_x, elite_cost,
    diverse_x, diverse_cost).  The numpy formulation (np.unique of the cost-sorted rows,
    the pairwise distance matrix) as loops; only the 2 * size best candidates of X can
    enter a bank of size entries."""
    top = _smallest(cost, 2 * size)
    top_x, top_cost = X[top], cost[top]
    dim = top_x.shape[1]
    # Elite: the first `size` distinct rows of the candidates in stable cost order
    # (the first occurrence of each distinct row, as np.unique(..., return_index) gives).
    cand_x = np.concatenate((elite_x, top_x))
    cand_c = np.concatenate((elite_cost, top_cost))
    order = _stable_order(cand_c)
    kept = np.empty(min(size, order.shape[0]), dtype=np.int64)
    n_kept = 0
    for pos in range(order.shape[0]):
        if n_kept == kept.shape[0]:
            break
        row = order[pos]
        distinct = True
        for q in range(n_kept):
            if _same_row(cand_x, row, cand_x, kept[q]):
                distinct = False
                break
        if distinct:
            kept[n_kept] = row
            n_kept += 1
    new_elite_x = cand_x[kept[:n_kept]]
    new_elite_c = cand_c[kept[:n_kept]]

    # Diverse: greedy farthest-point selection (max-min distance in span-normalised
    # coordinates) among the candidates no worse than their median.
    pool_x = np.concatenate((diverse_x, new_elite_x, top_x))
    pool_c = np.concatenate((diverse_cost, new_elite_c, top_cost))
    good = np.flatnonzero(pool_c <= median(pool_c))
    pool_x, pool_c = pool_x[good], pool_c[good]
    n_pool = pool_c.shape[0]
    Z = pool_x / span
    squares = np.empty(dim)
    chosen = np.empty(min(size, n_pool), dtype=np.int64)
    chosen[0] = np.argmin(pool_c)
    dmin = np.empty(n_pool)
    n_chosen = 1
    last = chosen[0]
    for i in range(n_pool):
        dmin[i] = math.inf
    while True:
        # Distances from the last chosen point (a row of the numpy distance matrix).
        for i in range(n_pool):
            for d in range(dim):
                diff = Z[i, d] - Z[last, d]
                squares[d] = diff * diff
            dmin[i] = min(dmin[i], math.sqrt(pairwise_sum(squares, dim)))
        if n_chosen >= chosen.shape[0]:
            break
        j = np.argmax(dmin)
        if dmin[j] <= 1e-12:
            break
        chosen[n_chosen] = j
        n_chosen += 1
        last = j
    return new_elite_x, new_elite_c, pool_x[chosen[:n_chosen]], pool_c[chosen[:n_chosen]]


class MemoryBanks:
    """Elite, diverse and recent memories of good positions.

    * ``elite``: the ``size`` best distinct positions ever evaluated; the source
      of the memory attractor m_i of eq. 23, of migrants and of restarts.
    * ``diverse``: ``size`` good positions chosen greedily to be far apart
      (max-min distance in normalised coordinates) among the better half of the
      candidates; an alternative attractor that points away from the crowd.
    * ``recent``: the last ``size`` positions that improved the global best, a
      FIFO; their spread measures the current scale of progress and sets the
      restart noise.
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray, size: int = 10):
        if size < 1:
            raise ValueError("memory size must be >= 1")
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.span = self.upper - self.lower
        self.size = int(size)
        dim = self.lower.shape[0]
        self.elite_x = np.empty((0, dim))
        self.elite_cost = np.empty(0)
        self.diverse_x = np.empty((0, dim))
        self.diverse_cost = np.empty(0)
        self.recent_x = np.empty((0, dim))

    def update(self, X: np.ndarray, cost: np.ndarray, improved_global: np.ndarray | None = None) -> None:
        """Merge one iteration's evaluated positions into the banks.

        ``improved_global``: position that just improved the global best, if any.
        """
        X = np.ascontiguousarray(X, dtype=float)
        cost = np.ascontiguousarray(cost, dtype=float)
        self.elite_x, self.elite_cost, self.diverse_x, self.diverse_cost = _update_banks(
            self.elite_x, self.elite_cost, self.diverse_x, self.diverse_cost, X, cost, self.span, self.size)
        if improved_global is not None:
            self.recent_x = np.concatenate([self.recent_x, np.asarray(improved_global, float)[None, :]])[-self.size:]

    def sample_elite(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` elite positions drawn uniformly with replacement, shape ``(n, dim)``."""
        return self.elite_x[rng.integers(0, self.elite_x.shape[0], size=n)]

    def sample_diverse(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` diverse-bank positions drawn uniformly with replacement."""
        return self.diverse_x[rng.integers(0, self.diverse_x.shape[0], size=n)]

    def recent_spread(self, floor: float) -> np.ndarray:
        """Per-coordinate std of the recent bank, at least ``floor * span``."""
        if self.recent_x.shape[0] < 2:
            return floor * self.span
        return np.maximum(self.recent_x.std(axis=0), floor * self.span)


# --------------------------------------------------------------------------
# Online learners for parameter adaptation (eq. 24) and topology choice (eq. 25)
# --------------------------------------------------------------------------
@njit(cache=True)
def _actor_mean(W, states, out):
    """out[i] = sigmoid([1, states[i]] @ W), the actor's mean in unit coordinates."""
    for i in range(states.shape[0]):
        for a in range(W.shape[1]):
            z = W[0, a]
            for j in range(states.shape[1]):
                z += states[i, j] * W[j + 1, a]
            out[i, a] = 1.0 / (1.0 + math.exp(-z))


@njit(cache=True)
def _actor_critic_learn(W, theta, states, raw, rewards, next_states, terminal, sigma, discount, critic_lr, actor_lr,
                        delta):
    """One batched actor-critic step in place (see :meth:`ActorCritic.learn`); fills the TD errors ``delta``."""
    m, n_state = states.shape
    mu = np.empty((m, W.shape[1]))
    _actor_mean(W, states, mu)
    for i in range(m):
        value = theta[0]
        next_value = theta[0]
        for j in range(n_state):
            value += states[i, j] * theta[j + 1]
            next_value += next_states[i, j] * theta[j + 1]
        delta[i] = rewards[i] + (0.0 if terminal else discount * next_value) - value
    for j in range(n_state + 1):
        step = 0.0
        for i in range(m):
            step += (1.0 if j == 0 else states[i, j - 1]) * delta[i]
        theta[j] += critic_lr * step / m
    for a in range(W.shape[1]):
        for j in range(n_state + 1):
            step = 0.0
            for i in range(m):
                score = (raw[i, a] - mu[i, a]) / (sigma * sigma) * mu[i, a] * (1.0 - mu[i, a])
                step += (1.0 if j == 0 else states[i, j - 1]) * delta[i] * score
            W[j, a] += actor_lr * step / m


def _logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(p, dtype=float), 1e-6, 1 - 1e-6)
    return np.log(p / (1 - p))


class ActorCritic:
    """Tiny linear actor-critic that maps a swarm state to bounded parameters (F_RL of eq. 24).

    * Features ``phi(s) = [1, s]`` (bias plus the raw state, which callers keep
      in about [0, 1]).
    * Actor: Gaussian policy on the unit cube; mean ``mu = sigmoid(phi W)``,
      sample ``a = mu + sigma * eps``, applied action ``clip(a, 0, 1)`` mapped
      linearly to ``[low, high]`` per parameter.
    * Critic: linear state value ``V(s) = phi . theta``.
    * Learning (one step per transition, online): TD error
      ``delta = r + gamma V(s') - V(s)`` is the advantage;
      ``theta += lr_critic * delta * phi``;
      ``W += lr_actor * delta * grad_W log pi(a|s)`` with
      ``grad log pi = phi^T [(a - mu) / sigma^2 * mu (1 - mu)]``.
      Several transitions per call (one per subswarm) are averaged.
    * Prior: the actor's bias and time weight are initialised so that the
      initial mean policy follows a sigmoid schedule from ``prior_start`` (t=0)
      to ``prior_end`` (t=1), given in unit-cube coordinates, with the time
      feature at index 0 of the state.  Learning starts from a sensible
      schedule instead of random parameters, and 50 iterations are enough to
      bend it rather than to discover it.
    """

    def __init__(
        self,
        n_state: int,
        low: np.ndarray,
        high: np.ndarray,
        prior_start: np.ndarray,
        prior_end: np.ndarray,
        actor_lr: float = 0.05,
        critic_lr: float = 0.1,
        discount: float = 0.9,
        exploration_std: float = 0.1,
    ):
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        if self.low.shape != self.high.shape or np.any(self.high < self.low):
            raise ValueError("actor bounds must have equal shapes and low <= high")
        if exploration_std <= 0:
            raise ValueError("exploration_std must be > 0")
        n_action = self.low.shape[0]
        self.n_state = int(n_state)
        self.actor_lr = float(actor_lr)
        self.critic_lr = float(critic_lr)
        self.discount = float(discount)
        self.sigma = float(exploration_std)
        self.W = np.zeros((self.n_state + 1, n_action))
        start = _logit(prior_start)
        self.W[0] = start
        self.W[1] = _logit(prior_end) - start
        self.theta = np.zeros(self.n_state + 1)

    def _features(self, states: np.ndarray) -> np.ndarray:
        states = np.atleast_2d(np.asarray(states, dtype=float))
        return np.concatenate([np.ones((states.shape[0], 1)), states], axis=1)

    def mean_action(self, states: np.ndarray) -> np.ndarray:
        """Deterministic policy mean in unit coordinates, shape ``(m, n_action)``."""
        states = np.ascontiguousarray(np.atleast_2d(np.asarray(states, dtype=float)))
        out = np.empty((states.shape[0], self.W.shape[1]))
        _actor_mean(self.W, states, out)
        return out

    def to_parameters(self, unit_actions: np.ndarray) -> np.ndarray:
        """Map unit-cube actions to parameter values in ``[low, high]``."""
        return self.low + (self.high - self.low) * np.clip(unit_actions, 0.0, 1.0)

    def act(self, states: np.ndarray, rng: np.random.Generator):
        """Sample actions for ``m`` states.

        Returns ``(raw, params)``: ``raw`` (m, n_action) are the unclipped
        Gaussian samples needed by :meth:`learn`; ``params`` are the parameter
        values to use.
        """
        states = np.atleast_2d(np.asarray(states, dtype=float))
        return self.act_from_normals(states, rng.standard_normal((states.shape[0], self.W.shape[1])))

    def act_from_normals(self, states: np.ndarray, normals: np.ndarray):
        """:meth:`act` with the exploration noise given as standard normal draws ``(m, n_action)``."""
        raw = self.mean_action(states) + self.sigma * normals
        return raw, self.to_parameters(raw)

    def value(self, states: np.ndarray) -> np.ndarray:
        """Critic's state values, shape ``(m,)``."""
        return self._features(states) @ self.theta

    def learn(self, states, raw_actions, rewards, next_states, terminal: bool = False) -> np.ndarray:
        """One actor-critic step from ``m`` transitions; returns the TD errors ``(m,)``."""
        states = np.ascontiguousarray(np.atleast_2d(np.asarray(states, dtype=float)))
        next_states = np.ascontiguousarray(np.atleast_2d(np.asarray(next_states, dtype=float)))
        raw = np.ascontiguousarray(np.atleast_2d(np.asarray(raw_actions, dtype=float)))
        rewards = np.ascontiguousarray(rewards, dtype=float).reshape(-1)
        delta = np.empty(states.shape[0])
        _actor_critic_learn(self.W, self.theta, states, raw, rewards, next_states, bool(terminal), self.sigma,
                            self.discount, self.critic_lr, self.actor_lr, delta)
        return delta


class TopologyQLearner:
    """Tabular Q-learning of the topology choice (eq. 25: T = argmax_k Q(S_t, k)).

    Actions are indices into :data:`TOPOLOGIES` (or any ``n_actions`` list).
    ``select`` is epsilon-greedy with random tie-breaking (all-zero initial
    values would otherwise always pick action 0); ``update`` is the one-step
    Q-learning rule ``Q += lr (r + gamma max_a' Q(s', a') - Q)``, applied to a
    batch of transitions (one per subswarm) in order.
    """

    def __init__(self, n_states: int, n_actions: int, learning_rate: float = 0.2,
                 discount: float = 0.8, epsilon: float = 0.1):
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError("epsilon must be in [0, 1]")
        self.Q = np.zeros((int(n_states), int(n_actions)))
        self.learning_rate = float(learning_rate)
        self.discount = float(discount)
        self.epsilon = float(epsilon)

    def select(self, states: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Epsilon-greedy action per state, shape ``(m,)``."""
        states = np.asarray(states, dtype=np.int64).reshape(-1)
        return self.select_from_uniforms(states, rng.random(self.draws_per_state * states.shape[0]))

    @property
    def draws_per_state(self) -> int:
        """Uniform draws :meth:`select_from_uniforms` needs per state."""
        return self.Q.shape[1] + 2

    def select_from_uniforms(self, states: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
        """:meth:`select` with its randomness given: per state, tie-breaking noise for every
        action, the explore draw, and the draw of the random action (uniform in [0, 1))."""
        states = np.asarray(states, dtype=np.int64).reshape(-1)
        out = np.empty(states.shape[0], dtype=np.int64)
        _q_select(self.Q, states, np.ascontiguousarray(uniforms, dtype=float), self.epsilon, out)
        return out

    def update(self, states, actions, rewards, next_states) -> None:
        _q_update(self.Q, np.asarray(states, dtype=np.int64).reshape(-1), np.asarray(actions, dtype=np.int64).reshape(-1),
                  np.asarray(rewards, dtype=float).reshape(-1), np.asarray(next_states, dtype=np.int64).reshape(-1),
                  self.learning_rate, self.discount)


@njit(cache=True)
def _q_select(Q, states, uniforms, epsilon, out):
    # Greedy with random tie-breaking among the maximal values (noise of 1e-9 on the ties
    # only), or with probability epsilon a uniformly random action.
    n_actions = Q.shape[1]
    for i in range(states.shape[0]):
        draws = uniforms[i * (n_actions + 2):(i + 1) * (n_actions + 2)]
        q = Q[states[i]]
        top = q.max()
        best, best_score = 0, -math.inf
        for a in range(n_actions):
            score = q[a] + (draws[a] * 1e-9 if q[a] == top else 0.0)
            if score > best_score:
                best, best_score = a, score
        out[i] = int(draws[n_actions + 1] * n_actions) if draws[n_actions] < epsilon else best


@njit(cache=True)
def _q_update(Q, states, actions, rewards, next_states, learning_rate, discount):
    for j in range(states.shape[0]):
        s, a = states[j], actions[j]
        target = rewards[j] + discount * Q[next_states[j]].max()
        Q[s, a] += learning_rate * (target - Q[s, a])


#: Number of discrete states produced by :func:`topology_state_index`.
N_TOPOLOGY_STATES = 36


def topology_state_index(t, diversity, stall, theta: float) -> np.ndarray:
    """Discrete subswarm state for :class:`TopologyQLearner`, in ``[0, 36)``.

    ``index = phase * 12 + diversity_bin * 3 + stagnation_bin`` with phase in
    {0, 1, 2} (thirds of the run, from ``t`` in [0, 1]), diversity_bin in
    {0..3} (below theta/4, theta/2, theta, above theta) and stagnation_bin in
    {0, 1, 2} (improved last iteration, stalled 1-2 iterations, stalled longer).
    """
    t, diversity, stall = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(diversity, dtype=float),
                                              np.asarray(stall, dtype=float))
    out = np.empty(t.shape, dtype=np.int64)
    flat = out.reshape(-1)
    for i, (ti, di, si) in enumerate(zip(t.reshape(-1), diversity.reshape(-1), stall.reshape(-1))):
        flat[i] = topology_state(ti, di, si, theta)
    return out


@njit(cache=True)
def topology_state(t, diversity, stall, theta):
    """:func:`topology_state_index` of one subswarm (compiled, for the optimisers' kernels)."""
    phase = min(int(t * 3), 2)
    diversity_bin = int(theta / 4 <= diversity) + int(theta / 2 <= diversity) + int(theta <= diversity)
    stall_bin = 0 if stall <= 0 else (1 if stall <= 2 else 2)
    return phase * 12 + diversity_bin * 3 + stall_bin
