"""Building blocks shared by the multi-topology / multi-strategy PSO variants.

Used by :mod:`.damt_pso`, :mod:`.aisl_pso` and :mod:`.hamt_aisl_pso` (paper
Sections 3.1-3.2, Algorithm 1).  Everything here is plain numpy, vectorised over
a whole (sub)swarm, and draws randomness only from the ``numpy.random.Generator``
passed in.

Conventions
-----------
* Arrays of particles are ``(n, dim)``; costs are ``(n,)``; lower cost is better.
* "Normalised" quantities divide each coordinate by the box span
  ``upper - lower`` so that thresholds do not depend on the problem's units.
* Neighbourhood functions return *indices* into the group they were given, so a
  caller that works on a subswarm slice adds its own offset.
"""
from __future__ import annotations

from functools import lru_cache
from math import gamma, pi, sin
from typing import Sequence, Tuple

import numpy as np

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
    "swarm_diversity",
    "group_diversity",
    "levy_steps",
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
    """:func:`swarm_diversity` of contiguous groups starting at ``offsets``, vectorised.

    ``offsets`` are the first row of each group (increasing, starting at 0).
    Returns one value per group.
    """
    X = np.asarray(X, dtype=float)
    offsets = np.asarray(offsets, dtype=int)
    sizes = np.diff(np.append(offsets, X.shape[0]))
    Z = (X - lower) / (upper - lower)
    centroid = np.add.reduceat(Z, offsets, axis=0) / sizes[:, None]
    group = np.repeat(np.arange(offsets.shape[0]), sizes)
    d = np.sqrt(np.sum((Z - centroid[group]) ** 2, axis=1))
    out = np.add.reduceat(d, offsets) / sizes / np.sqrt(X.shape[1])
    return np.where(sizes > 1, out, 0.0)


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
    b = float(exponent)
    u = rng.normal(0.0, _mantegna_sigma(b), size=shape)
    v = np.abs(rng.normal(0.0, 1.0, size=shape))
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
    # Shifting draws >= i by one samples uniformly among the other particles.
    a += a >= own
    b += b >= own
    winner = np.where(pbest_cost[a] <= pbest_cost[b], a, b)
    learn = rng.random((m, dim)) < np.asarray(learn_prob)[rows][:, None]
    forced = rng.integers(0, dim, size=m)
    nobody = ~learn.any(axis=1)
    learn[nobody, forced[nobody]] = True
    return np.where(learn, winner, own)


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

    def record(self, strategy: np.ndarray, improved: np.ndarray) -> None:
        """Account one iteration: ``strategy[i]`` used by particle i, ``improved[i]`` its outcome."""
        strategy = np.asarray(strategy, dtype=int)
        improved = np.asarray(improved, dtype=bool)
        self._uses.append(np.bincount(strategy, minlength=self.n_strategies))
        self._successes.append(np.bincount(strategy[improved], minlength=self.n_strategies))
        if len(self._uses) > self.window:
            self._uses.pop(0)
            self._successes.pop(0)

    @property
    def probabilities(self) -> np.ndarray:
        """Current selection probabilities, shape ``(n_strategies,)``, summing to 1."""
        uses = np.sum(self._uses, axis=0) if self._uses else np.zeros(self.n_strategies)
        succ = np.sum(self._successes, axis=0) if self._successes else np.zeros(self.n_strategies)
        rate = (succ + 1.0) / (uses + 2.0)
        p = rate / rate.sum()
        # Flooring then renormalising keeps every probability >= min_probability.
        free = 1.0 - self.min_probability * self.n_strategies
        return self.min_probability + free * p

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
        redraw = (~np.asarray(improved, dtype=bool)) & (rng.random(current.shape[0]) < reselect_probability)
        if eligible is not None:
            redraw &= np.asarray(eligible, dtype=bool)
        draws = rng.choice(self.n_strategies, size=current.shape[0], p=self.probabilities)
        return np.where(redraw, draws, current)


# --------------------------------------------------------------------------
# Memory banks (Algorithm 1 line 5)
# --------------------------------------------------------------------------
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
        X = np.asarray(X, dtype=float)
        cost = np.asarray(cost, dtype=float)
        # Only the best few candidates can enter a bank of ``size`` entries.
        k = min(X.shape[0], 2 * self.size)
        top = np.argpartition(cost, k - 1)[:k] if k < X.shape[0] else np.arange(X.shape[0])
        cand_x = np.concatenate([self.elite_x, X[top]])
        cand_c = np.concatenate([self.elite_cost, cost[top]])
        order = np.argsort(cand_c, kind="stable")
        # Exact duplicates (a particle that did not move, a migrant, an entry
        # seen again) would crowd the bank with copies of one point.
        _, first = np.unique(cand_x[order], axis=0, return_index=True)
        keep = order[np.sort(first)[: self.size]]
        self.elite_x = cand_x[keep]
        self.elite_cost = cand_c[keep]

        # Diverse bank: greedy farthest-point selection over good candidates.
        pool_x = np.concatenate([self.diverse_x, self.elite_x, X[top]])
        pool_c = np.concatenate([self.diverse_cost, self.elite_cost, cost[top]])
        good = pool_c <= np.median(pool_c)
        pool_x, pool_c = pool_x[good], pool_c[good]
        Zp = pool_x / self.span
        dist = np.sqrt(np.sum((Zp[:, None, :] - Zp[None, :, :]) ** 2, axis=2))
        chosen = [int(np.argmin(pool_c))]
        dmin = dist[chosen[0]].copy()
        while len(chosen) < min(self.size, pool_x.shape[0]):
            j = int(np.argmax(dmin))
            if dmin[j] <= 1e-12:
                break
            chosen.append(j)
            np.minimum(dmin, dist[j], out=dmin)
        self.diverse_x = pool_x[chosen]
        self.diverse_cost = pool_c[chosen]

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
def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))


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
        return _sigmoid(self._features(states) @ self.W)

    def to_parameters(self, unit_actions: np.ndarray) -> np.ndarray:
        """Map unit-cube actions to parameter values in ``[low, high]``."""
        return self.low + (self.high - self.low) * np.clip(unit_actions, 0.0, 1.0)

    def act(self, states: np.ndarray, rng: np.random.Generator):
        """Sample actions for ``m`` states.

        Returns ``(raw, params)``: ``raw`` (m, n_action) are the unclipped
        Gaussian samples needed by :meth:`learn`; ``params`` are the parameter
        values to use.
        """
        mu = self.mean_action(states)
        raw = mu + self.sigma * rng.standard_normal(mu.shape)
        return raw, self.to_parameters(raw)

    def value(self, states: np.ndarray) -> np.ndarray:
        """Critic's state values, shape ``(m,)``."""
        return self._features(states) @ self.theta

    def learn(self, states, raw_actions, rewards, next_states, terminal: bool = False) -> np.ndarray:
        """One actor-critic step from ``m`` transitions; returns the TD errors ``(m,)``."""
        phi = self._features(states)
        phi_next = self._features(next_states)
        rewards = np.asarray(rewards, dtype=float).reshape(-1)
        v_next = 0.0 if terminal else phi_next @ self.theta
        delta = rewards + self.discount * v_next - phi @ self.theta
        mu = _sigmoid(phi @ self.W)
        score = (np.asarray(raw_actions) - mu) / self.sigma ** 2 * mu * (1.0 - mu)
        m = phi.shape[0]
        self.theta += self.critic_lr * (phi.T @ delta) / m
        self.W += self.actor_lr * (phi.T @ (delta[:, None] * score)) / m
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
        states = np.asarray(states, dtype=int)
        q = self.Q[states]
        noise = rng.random(q.shape) * 1e-9
        greedy = np.argmax(q + noise * (q == q.max(axis=1, keepdims=True)), axis=1)
        explore = rng.random(states.shape[0]) < self.epsilon
        random_actions = rng.integers(0, self.Q.shape[1], size=states.shape[0])
        return np.where(explore, random_actions, greedy)

    def update(self, states, actions, rewards, next_states) -> None:
        for s, a, r, s2 in zip(np.asarray(states, int), np.asarray(actions, int),
                               np.asarray(rewards, float), np.asarray(next_states, int)):
            target = r + self.discount * self.Q[s2].max()
            self.Q[s, a] += self.learning_rate * (target - self.Q[s, a])


#: Number of discrete states produced by :func:`topology_state_index`.
N_TOPOLOGY_STATES = 36


def topology_state_index(t, diversity, stall, theta: float) -> np.ndarray:
    """Discrete subswarm state for :class:`TopologyQLearner`, in ``[0, 36)``.

    ``index = phase * 12 + diversity_bin * 3 + stagnation_bin`` with phase in
    {0, 1, 2} (thirds of the run, from ``t`` in [0, 1]), diversity_bin in
    {0..3} (below theta/4, theta/2, theta, above theta) and stagnation_bin in
    {0, 1, 2} (improved last iteration, stalled 1-2 iterations, stalled longer).
    """
    t = np.asarray(t, dtype=float)
    phase = np.minimum((t * 3).astype(int), 2)
    dbin = np.digitize(np.asarray(diversity, dtype=float), [theta / 4, theta / 2, theta])
    stall = np.asarray(stall)
    sbin = np.where(stall <= 0, 0, np.where(stall <= 2, 1, 2))
    return phase * 12 + dbin * 3 + sbin
