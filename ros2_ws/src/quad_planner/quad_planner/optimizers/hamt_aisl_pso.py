"""HAMT-AISL-PSO: hybrid adaptive multi-topology PSO with intelligent strategy learning.

The paper's proposed optimiser (Section 3.2, Algorithm 1), as a generic
box-bounded minimiser following the contract of :mod:`.base`.

Structure (one run)
-------------------
* **Subswarms** (Alg. 1 lines 2-13): ``n_subswarms`` (5) contiguous groups of
  the ``population_size`` (180) particles.  Subswarm s starts with topology
  ``initial_topologies[s mod 5]`` (RING, STAR, FULL, DYNAMIC, MESH) and primary
  strategy ``strategies[s mod 5]`` (STANDARD, QUANTUM, LEVY, COMPREHENSIVE,
  HYBRID).  SelectStrategy(s, i): the first ``primary_strategy_fraction`` of
  each subswarm keep the primary strategy for the whole run; the others start
  round-robin at strategy ``(s + i) mod 5`` and are *learners* whose strategy is
  re-drawn by credit assignment (see below).
* **Moves** (Alg. 1 lines 21-30, eq. 23).  STANDARD is the fusion velocity
  update of eq. 23::

      v' = w v + c1 r1 (pbest_i - x) + c2 r2 (nbest - x) + c3 r3 (g_q - x)
             + alpha r4 (m_i - x) + beta G_i

  with ``nbest`` the best pbest among the particle's informants under the
  subswarm's current topology, ``g_q`` the quantum learning centre (mean of
  the elite memory), ``m_i`` a memory position drawn per particle from the
  elite bank (or, with ``diverse_memory_probability``, the diverse bank) and
  ``G_i = L * span`` a Lévy-stable step scaled by the box span.
  COMPREHENSIVE uses the same equation with pbest_i replaced by its CLPSO
  exemplar (coordinate-wise pbests of tournament winners, refreshed after
  ``exemplar_refresh`` failures).  QUANTUM is the QPSO move around
  ``phi pbest_i + (1 - phi) nbest`` with the subswarm's mean-best and a
  contraction-expansion coefficient going linearly from
  ``quantum_contraction[0]`` to ``[1]``.  LEVY pulls toward nbest and adds a
  Lévy flight of ``levy_flight_scale`` (decaying to 10 % of it) times the box
  span.  HYBRID takes each coordinate at random from the COMPREHENSIVE and the
  QUANTUM proposal.  Velocities are clamped to ``velocity_clamp * span``,
  positions clipped to the box, and velocity components that hit a wall zeroed.
* **Parameter adaptation F_RL** (eq. 24).  Each iteration every subswarm s has
  the state ``S = [t, min(div_s / theta, 2) / 2, success_s, min(stall_s /
  restart_stagnation, 1)]`` (normalised iteration, diversity, improvement
  rate = fraction of its particles that improved their pbest last iteration,
  stagnation).  A linear Gaussian actor shared by all subswarms maps S to the
  six parameters (w, c1, c2, c3, alpha, beta) inside their ranges; a linear
  critic gives the TD error used as advantage; see
  :class:`.swarm_common.ActorCritic`.  Reward = success_s + 1[subswarm best
  improved].  The actor starts from the prior schedules
  ``parameter_prior_start`` -> ``parameter_prior_end`` (time-varying inertia
  and acceleration coefficients), so learning bends a sensible schedule.
* **Topology switching** (eq. 25 and Alg. 1 lines 18-19).  Per subswarm:
  if its diversity > ``diversity_threshold`` -> RING; else if its best has not
  improved for ``subswarm_stagnation`` iterations -> FULL; else the topology
  is ``argmax_k Q(S_t, k)`` (epsilon-greedy) of a tabular Q-learner over the
  discretised state (:func:`.swarm_common.topology_state_index`) with the same
  reward.  Iteration 1 keeps the initial topologies unless a rule fires.
* **Strategy learning** (AISL).  Strategy success rates over a sliding window
  give selection probabilities (:class:`.swarm_common.StrategyLearner`);
  learner particles that failed to improve re-draw their strategy with
  ``strategy_reselect_probability``.
* **Memory banks** (Alg. 1 line 5): elite / diverse / recent, see
  :class:`.swarm_common.MemoryBanks`.
* **Migration** (line 33): every ``migration_interval`` iterations the best
  particle of subswarm s replaces the worst particle of subswarm s+1 (ring of
  subswarms) if it is better.
* **Restart** (lines 35-36): when the global best has not improved for more
  than ``restart_stagnation`` iterations, the worst ``restart_fraction`` of
  all particles restart at elite positions plus Gaussian noise whose std is
  the spread of the recent bank (at least ``restart_noise * span``); their
  pbests are replaced by the new points.

Budget: following :mod:`.base`, iteration 0 evaluates the initial population,
so a run makes exactly ``population_size * max_iterations`` evaluations, one
batched ``objective.evaluate`` call per iteration, including the restarted
particles (they are placed at the end of one iteration and evaluated in the
next one).

Implementation: the steps of an iteration are numba-compiled kernels working on the
whole swarm (``_act``, ``_apply_topology_rules``, neighbourhood bests, ``_move``,
``_after_evaluation``, the learners' updates, exemplars, memory banks, migration).
Randomness comes only from the ``rng`` passed in: per iteration one batch of
standard normals (the actor's exploration noise and the Lévy steps) and one of
uniforms (everything else; a uniform ``u`` picks one of ``k`` items as
``floor(u * k)``), handed out in a fixed order, plus one batch for the exemplars
of stalled particles.  The same seed gives the same run; the draws are not the ones
of the earlier numpy implementation, so a seed gives a different (equally
distributed) run than it did there -- ``bench/bench_planner.py --equivalence``
compares the two over many seeds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np
from numba import njit

from ..reductions import segment_sum
from .base import Objective, OptimizerResult
from .swarm_common import (
    N_TOPOLOGY_STATES,
    STRATEGIES,
    TOPOLOGIES,
    ActorCritic,
    MemoryBanks,
    StrategyLearner,
    TopologyQLearner,
    check_name,
    clpso_learning_probabilities,
    comprehensive_exemplars,
    evaluate_population,
    group_diversity,
    initial_swarm,
    objective_box,
    swarm_result,
    topology_state,
    topology_state_index,
)
from .swarm_common import (_actor_critic_learn, _actor_mean, _group_diversity, _mantegna_sigma,
                           _neighbourhood_bests, _q_select, _q_update)

__all__ = ["Config", "minimize", "PARAMETER_NAMES"]

#: Order of the parameters produced by F_RL (eq. 24), as stored in history.
PARAMETER_NAMES: Tuple[str, ...] = ("w", "c1", "c2", "c3", "alpha", "beta")

_STANDARD, _QUANTUM, _LEVY, _COMPREHENSIVE, _HYBRID = range(5)
_RING, _FULL = TOPOLOGIES.index("ring"), TOPOLOGIES.index("full")
#: Why a subswarm has its topology in an iteration (history["topology_reason"]).
_REASONS = ("initial", "kept", "q_learning", "diversity", "stagnation")
_REASON_DIVERSITY, _REASON_STAGNATION = _REASONS.index("diversity"), _REASONS.index("stagnation")


@dataclass(frozen=True)
class Config:
    """HAMT-AISL-PSO settings.  Budget: the paper's (Table 3).  The schedules below marked
    "tuned" were retuned on the train maps (``bench/tune_planner.py``, one protocol and budget
    for every algorithm, quad_planner/README.md); the rest are the paper's or hand-set.

    Distances and scales marked "fraction of span" are relative to the box
    ``upper - lower`` of the objective (dimensionless); diversity is the
    box-normalised mean distance to the centroid (about 0.29 for a uniform
    swarm, see :func:`.swarm_common.swarm_diversity`).
    """

    max_iterations: int = 50            # MaxIt; iteration 0 evaluates the initial population
    population_size: int = 180          # nPop (6 subswarms x 30)
    n_subswarms: int = 6                # train-split tuning (the paper's sensitivity optimum: 5)
    w_min: float = 0.3599               # inertia range [w_min, w_max] (tuned; the paper's: [0.2, 0.8])
    w_max: float = 0.8591
    c1_range: Tuple[float, float] = (0.5, 2.5)     # cognitive coefficient bounds
    c2_range: Tuple[float, float] = (0.5, 2.5)     # topology (nbest) coefficient bounds
    c3_range: Tuple[float, float] = (0.0, 1.5)     # quantum-centre coefficient bounds
    alpha_range: Tuple[float, float] = (0.0, 1.0)  # memory-attractor coefficient bounds
    beta_range: Tuple[float, float] = (0.0, 0.05)  # Lévy perturbation, fraction of span per unit step
    # Prior schedule of (w, c1, c2, c3, alpha, beta) at t = 0 and t = 1 that the
    # actor starts from: decreasing inertia and cognition, increasing social pull.
    # The swarm-wide pulls (c3 to the elite mean, alpha to elite members) start
    # weak: strong early, they drag every subswarm into the corridor of the
    # first feasible path found (on the default map that made about 5 % of runs
    # end 10-20 % above the best-known cost).
    # Tuned: the inertia entries follow the tuned [w_min, w_max] (same relative place as
    # 0.75 -> 0.30 in the paper's [0.2, 0.8]).
    parameter_prior_start: Tuple[float, ...] = (0.8175, 2.0, 1.0, 0.05, 0.1, 0.02)
    parameter_prior_end: Tuple[float, ...] = (0.4431, 1.0, 2.0, 0.6, 0.1, 0.002)
    velocity_clamp: float = 0.0692       # tuned; |v| <= velocity_clamp * span per coordinate
    diversity_threshold: float = 0.1504  # tuned; theta of Alg. 1 line 18 (normalised diversity)
    subswarm_stagnation: int = 3        # iterations without subswarm-best improvement = "stagnant"
    migration_interval: int = 7         # tuned; Alg. 1 line 33
    restart_stagnation: int = 15        # tuned; restart when gbest stalled for more than this (line 35)
    restart_fraction: float = 0.2082     # tuned; worst share of the swarm restarted (line 36)
    restart_noise: float = 0.02         # minimum restart noise std, fraction of span
    memory_size: int = 10               # entries per memory bank
    diverse_memory_probability: float = 0.2  # chance m_i comes from the diverse bank
    primary_strategy_fraction: float = 0.3854  # tuned; share of a subswarm fixed to its primary strategy
    strategy_window: int = 5            # credit-assignment window (iterations)
    strategy_min_probability: float = 0.05
    strategy_reselect_probability: float = 0.3
    exemplar_refresh: int = 5           # CLPSO refresh gap (failed iterations)
    quantum_contraction: Tuple[float, float] = (1.0, 0.5)  # QPSO coefficient at t = 0 and t = 1
    levy_exponent: float = 1.5          # Lévy stability index
    levy_flight_scale: float = 0.0111    # tuned; LEVY strategy kick, fraction of span per unit step
    dynamic_informants: int = 3         # random informants of the DYNAMIC topology
    adapt_parameters: bool = True       # False: actor fixed at its prior (ablation)
    learn_topology: bool = True         # False: only Alg. 1's two rules change topologies
    actor_lr: float = 0.1132          # tuned
    critic_lr: float = 0.1
    rl_discount: float = 0.9
    exploration_std: float = 0.0485       # tuned; actor's Gaussian exploration, unit-cube coordinates
    q_learning_rate: float = 0.0743          # tuned
    q_discount: float = 0.8
    q_epsilon: float = 0.0583          # tuned
    initial_topologies: Tuple[str, ...] = TOPOLOGIES  # T[s mod len] for subswarm s
    strategies: Tuple[str, ...] = STRATEGIES          # primary strategy S[s mod len]

    def __post_init__(self):
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        if self.n_subswarms < 1:
            raise ValueError("n_subswarms must be >= 1")
        if self.population_size < 2 * self.n_subswarms:
            raise ValueError("population_size must give every subswarm at least 2 particles")
        if not 0.0 <= self.w_min <= self.w_max:
            raise ValueError("need 0 <= w_min <= w_max")
        for name in ("c1_range", "c2_range", "c3_range", "alpha_range", "beta_range", "quantum_contraction"):
            lo, hi = getattr(self, name)
            if name != "quantum_contraction" and not 0.0 <= lo <= hi:
                raise ValueError(f"{name} must satisfy 0 <= low <= high")
        low, high = self.parameter_bounds()
        for name in ("parameter_prior_start", "parameter_prior_end"):
            prior = np.asarray(getattr(self, name), dtype=float)
            if prior.shape != (len(PARAMETER_NAMES),) or np.any(prior < low) or np.any(prior > high):
                raise ValueError(f"{name} must give {PARAMETER_NAMES} inside their ranges")
        if not 0.0 < self.velocity_clamp:
            raise ValueError("velocity_clamp must be > 0")
        if not 0.0 < self.diversity_threshold:
            raise ValueError("diversity_threshold must be > 0")
        if not 0.0 < self.levy_exponent <= 2.0:
            raise ValueError(f"levy_exponent must be in (0, 2], got {self.levy_exponent}")
        if not 0.0 <= self.restart_fraction <= 1.0:
            raise ValueError("restart_fraction must be in [0, 1]")
        if not 0.0 <= self.primary_strategy_fraction <= 1.0:
            raise ValueError("primary_strategy_fraction must be in [0, 1]")
        if self.migration_interval < 1 or self.restart_stagnation < 1 or self.subswarm_stagnation < 1:
            raise ValueError("migration_interval, restart_stagnation, subswarm_stagnation must be >= 1")
        if not self.initial_topologies or not self.strategies:
            raise ValueError("initial_topologies and strategies must not be empty")
        for name in self.initial_topologies:
            check_name(name, TOPOLOGIES, "topology")
        for name in self.strategies:
            check_name(name, STRATEGIES, "strategy")

    def parameter_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of (w, c1, c2, c3, alpha, beta)."""
        pairs = [(self.w_min, self.w_max), self.c1_range, self.c2_range, self.c3_range,
                 self.alpha_range, self.beta_range]
        return np.array([p[0] for p in pairs], float), np.array([p[1] for p in pairs], float)


def _assign_strategies(cfg: Config, sizes) -> Tuple[np.ndarray, np.ndarray]:
    """Algorithm 1 lines 7-10: per-particle strategy codes and the fixed-primary mask."""
    codes, primary = [], []
    for s, size in enumerate(sizes):
        main = STRATEGIES.index(check_name(cfg.strategies[s % len(cfg.strategies)], STRATEGIES, "strategy"))
        n_primary = int(np.ceil(cfg.primary_strategy_fraction * size))
        i = np.arange(size)
        codes.append(np.where(i < n_primary, main, (s + i) % len(STRATEGIES)))
        primary.append(i < n_primary)
    return np.concatenate(codes).astype(int), np.concatenate(primary)


def minimize(objective: Objective, config: Config | None = None,
             rng: np.random.Generator | int | None = None) -> OptimizerResult:
    """Minimise ``objective`` over its box with HAMT-AISL-PSO.

    Parameters
    ----------
    objective : Objective
        Box-bounded problem with a vectorised ``evaluate((N, dim)) -> (N,)``.
    config : Config, optional
        Defaults to ``Config()`` (paper settings).
    rng : numpy.random.Generator (or a seed)
        Sole source of randomness; the same seed gives the same result.

    Returns
    -------
    OptimizerResult
        ``history`` holds, per iteration (row 0 = initial population):
        ``topology`` and ``topology_reason`` (nit, n_subswarms) str,
        ``diversity`` (nit, n_subswarms), ``parameters`` (nit, n_subswarms, 6)
        with column names ``parameter_names`` (row 0 NaN), ``reward``
        (nit, n_subswarms), ``td_error`` (nit,), ``strategy_counts``
        (nit, 5) (strategies used in that iteration's moves; row 0 = the
        initial assignment) and ``strategy_probabilities`` (nit, 5, after
        that iteration's credit update) with names
        ``strategy_names``, ``mean_cost`` (nit,); event lists ``migrations``
        and ``restarts`` (iteration numbers), ``n_migrated`` and
        ``n_restarted`` (particle counts); and the final ``q_table``.
    """
    cfg = Config() if config is None else config
    rng = np.random.default_rng(rng)
    lower, upper, span = objective_box(objective)
    dim = lower.shape[0]
    n = cfg.population_size
    n_sub = cfg.n_subswarms
    max_it = cfg.max_iterations
    vmax = cfg.velocity_clamp * span
    theta = cfg.diversity_threshold

    slices = [np.asarray(a) for a in np.array_split(np.arange(n), n_sub)]
    group = np.empty(n, dtype=int)
    for s, idx in enumerate(slices):
        group[idx] = s
    offsets = np.array([idx[0] for idx in slices])
    sizes = np.array([len(idx) for idx in slices])

    # --- initialisation (Alg. 1 lines 6-13), iteration 0 of the budget ------
    X, V, cost, pbest_x, pbest_c, gbest_x, gbest_c = initial_swarm(objective, n, vmax, rng)
    nfev = n

    strategy, is_primary = _assign_strategies(cfg, [len(i) for i in slices])
    learner = StrategyLearner(len(STRATEGIES), cfg.strategy_window, cfg.strategy_min_probability)
    memory = MemoryBanks(lower, upper, cfg.memory_size)
    memory.update(X, cost, improved_global=gbest_x)

    topo = np.array([TOPOLOGIES.index(check_name(cfg.initial_topologies[s % len(cfg.initial_topologies)],
                                                 TOPOLOGIES, "topology")) for s in range(n_sub)])
    low, high = cfg.parameter_bounds()
    actor = ActorCritic(4, low, high,
                        prior_start=(np.asarray(cfg.parameter_prior_start) - low) / np.maximum(high - low, 1e-12),
                        prior_end=(np.asarray(cfg.parameter_prior_end) - low) / np.maximum(high - low, 1e-12),
                        actor_lr=cfg.actor_lr, critic_lr=cfg.critic_lr, discount=cfg.rl_discount,
                        exploration_std=cfg.exploration_std)
    qlearner = TopologyQLearner(N_TOPOLOGY_STATES, len(TOPOLOGIES), cfg.q_learning_rate,
                                cfg.q_discount, cfg.q_epsilon)

    learn_prob = np.concatenate([clpso_learning_probabilities(len(idx)) for idx in slices])
    exemplar = np.empty((n, dim), dtype=int)
    for idx in slices:
        exemplar[idx] = comprehensive_exemplars(pbest_c[idx], learn_prob[idx], dim, rng) + idx[0]
    particle_stall = np.zeros(n, dtype=int)

    sub_best = np.minimum.reduceat(pbest_c, offsets)
    sub_stall = np.zeros(n_sub, dtype=int)
    sub_success = np.zeros(n_sub)
    global_stall = 0
    diversity = group_diversity(X, lower, upper, offsets)
    restart_pending = np.zeros(n, dtype=bool)

    # Work arrays of the iterations, filled in place by the compiled steps.
    improved = np.zeros(n, dtype=bool)
    reward = np.zeros(n_sub)
    raw = np.empty((n_sub, len(PARAMETER_NAMES)))
    params = np.empty((n_sub, len(PARAMETER_NAMES)))
    no_noise = np.zeros((n_sub, len(PARAMETER_NAMES)))
    chosen = np.empty(n_sub, dtype=np.int64)
    nb = np.empty(n, dtype=np.int64)
    td = np.empty(n_sub)
    ends = offsets + sizes

    # --- history ---------------------------------------------------------
    hist_topology = np.empty((max_it, n_sub), dtype=np.int64)  # codes, named when the run ends
    hist_reason = np.empty((max_it, n_sub), dtype=np.int64)
    hist_div = np.zeros((max_it, n_sub))
    hist_params = np.full((max_it, n_sub, len(PARAMETER_NAMES)), np.nan)
    hist_reward = np.full((max_it, n_sub), np.nan)
    hist_td = np.full(max_it, np.nan)
    hist_counts = np.zeros((max_it, len(STRATEGIES)), dtype=int)
    hist_probs = np.zeros((max_it, len(STRATEGIES)))
    mean_cost = np.zeros(max_it)
    convergence = np.zeros(max_it)
    migrations, restarts = [], []
    n_migrated = n_restarted = 0

    hist_topology[0] = topo
    hist_reason[0] = _REASONS.index("initial")
    hist_div[0] = diversity
    hist_counts[0] = np.bincount(strategy, minlength=len(STRATEGIES))
    hist_probs[0] = learner.probabilities
    mean_cost[0] = float(np.mean(cost))
    convergence[0] = gbest_c

    denom = max(max_it - 1, 1)
    n_informants = max(1, int(cfg.dynamic_informants))
    levy_sigma = _mantegna_sigma(float(cfg.levy_exponent))
    state = np.empty((n_sub, 4))
    _rl_state(0.0, diversity, sub_success, sub_stall, theta, cfg.restart_stagnation, state)
    q_state = topology_state_index(np.zeros(n_sub), diversity, sub_stall, theta)

    for k in range(1, max_it):
        t = k / denom

        # All of the iteration's randomness up to the strategy re-draw, in two calls (see
        # _Draws): standard normals for the actor's exploration and the Lévy kicks, uniforms
        # for everything else, handed out in the order the steps below use them.
        counts = np.bincount(strategy, minlength=len(STRATEGIES))
        m = counts[_STANDARD] + counts[_COMPREHENSIVE] + counts[_HYBRID]  # fusion (eq. 23) moves
        mq = counts[_QUANTUM] + counts[_HYBRID]
        ml = counts[_LEVY]
        q_active = k > 1 and cfg.learn_topology
        draws = _Draws(rng, normals=n_sub * len(PARAMETER_NAMES) * cfg.adapt_parameters + 2 * (m + ml) * dim,
                       uniforms=n_sub * qlearner.draws_per_state * q_active + n * n_informants + 3 * m
                       + (4 * m + 4 * mq + ml) * dim + 2 * n)

        # F_RL (eq. 24): one parameter set per subswarm (the prior mean when not adapting).
        _act(actor.W, state, draws.normals(n_sub, len(PARAMETER_NAMES)) if cfg.adapt_parameters else no_noise,
             actor.sigma, actor.low, actor.high, raw, params)

        # Topology (Alg. 1 lines 18-19, eq. 25): the diversity rule, then the stagnation
        # rule, else the Q-learner's choice (iteration 1 keeps the initial topologies).
        if q_active:
            _q_select(qlearner.Q, q_state, draws.uniforms(n_sub * qlearner.draws_per_state), qlearner.epsilon,
                      chosen)
            base_reason = _REASONS.index("q_learning")
        else:
            chosen[:] = topo
            base_reason = _REASONS.index("initial" if k == 1 else "kept")
        _apply_topology_rules(chosen, diversity, theta, sub_stall, cfg.subswarm_stagnation, base_reason, topo,
                              hist_reason[k])

        # Attractors: the best informant of every particle under its subswarm's topology.
        _neighbourhood_bests(topo, pbest_c, offsets, ends, draws.uniforms(n, n_informants), nb)

        # Each proposal is drawn only for the particles whose strategy uses it; one compiled
        # call (_move) turns the draws into the moves.  Mantegna's Lévy steps u / |v|^(1/beta)
        # of the fusion rows' G_i and the LEVY rows' kicks: the power in numpy (vectorised).
        kick_u = draws.normals(m + ml, dim)
        kick_v = np.maximum(np.abs(draws.normals(m + ml, dim)), 1e-12) ** (1.0 / cfg.levy_exponent)
        contraction = cfg.quantum_contraction[0] + (cfg.quantum_contraction[1] - cfg.quantum_contraction[0]) * t
        X, V = _move(X, V, pbest_x, exemplar, strategy, nb, params, group, restart_pending,
                     offsets, sizes, memory.elite_x, memory.diverse_x, span, vmax, lower, upper,
                     draws.uniforms(3, m), draws.uniforms(4, m, dim), cfg.diverse_memory_probability,
                     draws.uniforms(4, mq, dim), contraction, draws.uniforms(ml, dim),
                     cfg.levy_flight_scale * (1.0 - 0.9 * t), levy_sigma * kick_u, kick_v)

        cost = evaluate_population(objective, X)
        nfev += n

        # Personal, subswarm and global bests, stagnation counters, success rates,
        # diversity, rewards and the next states of both learners, in one compiled call.
        t_next = min((k + 1) / denom, 1.0)
        next_state = np.empty((n_sub, 4))
        next_q_state = np.empty(n_sub, dtype=np.int64)
        _after_evaluation(X, cost, pbest_x, pbest_c, particle_stall, restart_pending, sub_best, sub_stall,
                          sub_success, offsets, sizes, lower, span, theta, cfg.restart_stagnation, t_next, improved,
                          diversity, reward, next_state, next_q_state)
        best_i = int(np.argmin(pbest_c))
        new_global = None
        if pbest_c[best_i] < gbest_c:
            gbest_c = float(pbest_c[best_i])
            gbest_x = pbest_x[best_i].copy()
            new_global = gbest_x
            global_stall = 0
        else:
            global_stall += 1
        if cfg.adapt_parameters:
            _actor_critic_learn(actor.W, actor.theta, state, raw, reward, next_state, k == max_it - 1, actor.sigma,
                                actor.discount, actor.critic_lr, actor.actor_lr, td)
            hist_td[k] = float(np.mean(td))
        if cfg.learn_topology:
            _q_update(qlearner.Q, q_state, topo, reward, next_q_state, qlearner.learning_rate, qlearner.discount)
        state, q_state = next_state, next_q_state

        # Strategy credit assignment (AISL).
        hist_counts[k] = counts
        learner.record(strategy, improved)
        strategy = learner.reselect_from_uniforms(strategy, improved, draws.uniforms(2 * n),
                                                  cfg.strategy_reselect_probability, eligible=~is_primary)
        draws.check_used()
        # CLPSO exemplars of the particles that stalled, all subswarms in one draw.
        refresh = np.flatnonzero(particle_stall >= cfg.exemplar_refresh)
        if refresh.size:
            _refresh_exemplars(pbest_c, learn_prob, offsets, sizes, group[refresh], refresh,
                               rng.random((refresh.size, 3 * dim + 1)), exemplar)
            particle_stall[refresh] = 0

        memory.update(X, cost, improved_global=new_global)

        # Elite migration around the ring of subswarms (Alg. 1 line 33).
        if k % cfg.migration_interval == 0 and n_sub > 1:
            migrations.append(k)
            n_migrated += _migrate(X, V, pbest_x, pbest_c, offsets, sizes)
            sub_best = np.minimum(sub_best, np.minimum.reduceat(pbest_c, offsets))

        # Restart of the worst particles from the elite memory (lines 35-36).
        if global_stall > cfg.restart_stagnation and k < max_it - 1:
            n_restart = int(round(cfg.restart_fraction * n))
            if n_restart > 0:
                worst = np.argsort(pbest_c, kind="stable")[n - n_restart:]
                sigma = memory.recent_spread(cfg.restart_noise)
                seeds = memory.sample_elite(n_restart, rng)
                X[worst] = np.clip(seeds + sigma * rng.standard_normal((n_restart, dim)), lower, upper)
                V[worst] = 0.0
                restart_pending[worst] = True
                restarts.append(k)
                n_restarted += n_restart
            global_stall = 0

        hist_topology[k] = topo
        hist_div[k] = diversity
        hist_params[k] = params
        hist_reward[k] = reward
        hist_probs[k] = learner.probabilities
        mean_cost[k] = float(np.mean(cost))
        convergence[k] = gbest_c

    history = {
        "topology": np.asarray(TOPOLOGIES, dtype="<U7")[hist_topology],
        "topology_reason": np.asarray(_REASONS, dtype="<U10")[hist_reason],
        "topology_names": TOPOLOGIES,
        "diversity": hist_div,
        "parameters": hist_params,
        "parameter_names": PARAMETER_NAMES,
        "reward": hist_reward,
        "td_error": hist_td,
        "strategy_counts": hist_counts,
        "strategy_probabilities": hist_probs,
        "strategy_names": STRATEGIES,
        "mean_cost": mean_cost,
        "migrations": migrations,
        "restarts": restarts,
        "n_migrated": n_migrated,
        "n_restarted": n_restarted,
        "q_table": qlearner.Q.copy(),
        "elite_cost": memory.elite_cost.copy(),
    }
    return swarm_result(gbest_x, gbest_c, convergence, nfev, max_it, history)


# --------------------------------------------------------------------------
# One iteration's moves and bookkeeping.  The draws stay in numpy, in the order
# the moves use them; the arithmetic combining them is compiled and repeats the
# numpy expressions of eq. 23, QPSO and the Lévy move operation by operation.
# --------------------------------------------------------------------------
class _Draws:
    """One iteration's random numbers: ``normals`` standard normal and ``uniforms`` U[0, 1)
    draws made in one call each, handed out in order by :meth:`normals` and
    :meth:`uniforms` (views of the requested shape)."""

    def __init__(self, rng: np.random.Generator, normals: int, uniforms: int):
        self._normals = rng.standard_normal(int(normals))
        self._uniforms = rng.random(int(uniforms))
        self._next_normal = self._next_uniform = 0

    @staticmethod
    def _take(pool, start, shape):
        count = math.prod(shape)
        if start + count > pool.size:
            raise RuntimeError("HAMT-AISL-PSO drew fewer random numbers than its steps use")
        return pool[start:start + count].reshape(shape), start + count

    def normals(self, *shape):
        out, self._next_normal = self._take(self._normals, self._next_normal, shape)
        return out

    def uniforms(self, *shape):
        out, self._next_uniform = self._take(self._uniforms, self._next_uniform, shape)
        return out

    def check_used(self):
        if self._next_normal != self._normals.size or self._next_uniform != self._uniforms.size:
            raise RuntimeError("HAMT-AISL-PSO drew more random numbers than its steps use")


@njit(cache=True)
def _refresh_exemplars(pbest_cost, learn_prob, offsets, sizes, groups, rows, draws, exemplar):
    """New CLPSO exemplars (see :func:`.swarm_common.comprehensive_exemplars`) for the particles
    ``rows`` of subswarms ``groups``; per particle ``draws`` holds 3 dim + 1 uniforms: the two
    tournament entrants of every dimension, the learn draws, and the forced dimension."""
    dim = exemplar.shape[1]
    for r in range(rows.shape[0]):
        lo, n = offsets[groups[r]], sizes[groups[r]]
        own = rows[r] - lo
        if n < 3:
            exemplar[rows[r]] = rows[r]
            continue
        learns_somewhere = False
        for d in range(dim):
            learns_somewhere |= draws[r, 2 * dim + d] < learn_prob[rows[r]]
        forced = int(draws[r, 3 * dim] * dim)
        for d in range(dim):
            # An entrant uniform among the n - 1 other particles of the subswarm.
            x = int(draws[r, d] * (n - 1))
            y = int(draws[r, dim + d] * (n - 1))
            x += x >= own
            y += y >= own
            winner = x if pbest_cost[lo + x] <= pbest_cost[lo + y] else y
            learn = draws[r, 2 * dim + d] < learn_prob[rows[r]] or (not learns_somewhere and d == forced)
            exemplar[rows[r], d] = lo + (winner if learn else own)


@njit(cache=True)
def _clip(x, lo, hi):
    """np.clip of a number (NaN passes through)."""
    if x != x:
        return x
    x = x if x > lo else lo
    return x if x < hi else hi


@njit(cache=True)
def _act(W, states, normals, sigma, low, high, raw, params):
    """F_RL's action per subswarm: raw = actor mean + sigma * normals (unit cube), and the
    parameters low + (high - low) * clip(raw, 0, 1)."""
    _actor_mean(W, states, raw)
    for g in range(raw.shape[0]):
        for j in range(raw.shape[1]):
            raw[g, j] += sigma * normals[g, j]
            params[g, j] = low[j] + (high[j] - low[j]) * min(max(raw[g, j], 0.0), 1.0)


@njit(cache=True)
def _apply_topology_rules(chosen, diversity, theta, sub_stall, stagnation, base_reason, topo, reason):
    """Alg. 1 lines 18-19: RING above the diversity threshold, else FULL after ``stagnation``
    stalled iterations, else ``chosen``; ``reason`` gets the _REASONS code of each."""
    for g in range(topo.shape[0]):
        if diversity[g] > theta:
            topo[g], reason[g] = _RING, _REASON_DIVERSITY
        elif sub_stall[g] >= stagnation:
            topo[g], reason[g] = _FULL, _REASON_STAGNATION
        else:
            topo[g], reason[g] = chosen[g], base_reason


@njit(cache=True)
def _move(X, V, pbest_x, exemplar, strategy, nb, params, group, restart_pending, offsets, sizes, elite_x, diverse_x,
          span, vmax, lower, upper,
          fusion_picks, fusion_draws, diverse_probability,
          quantum_draws, contraction,
          levy_pull, levy_scale, kick_u, kick_v):
    """New positions and velocities ``(X, V)`` of one HAMT-AISL-PSO iteration (Alg. 1 lines 21-30).

    ``params[group[i]]`` = (w, c1, c2, c3, alpha, beta) of particle i's subswarm; ``nb[i]``
    its neighbourhood best.  The fusion rows (STANDARD, COMPREHENSIVE, HYBRID particles, in
    index order, as every per-row draw below) take the eq. 23 velocity (``fusion_picks``:
    per particle the draws choosing the diverse or the elite bank and the entry in each;
    ``fusion_draws``: r1..r4); the quantum rows (QUANTUM, HYBRID) the QPSO sample (draws
    phi, u, the sign and HYBRID's choice of the fusion or the quantum coordinate); the LEVY
    rows the Lévy move (the pull toward nbest, then the kick).  ``kick_u / kick_v`` are the
    Lévy steps (Mantegna's sigma * z_u / |z_v|^(1/beta), clipped to +-20 here) of the
    fusion rows' G_i, then of the LEVY rows.  Position-based moves get the clamped
    displacement as velocity; restarted particles stay where the restart put them; then
    the box is applied (walls zero the velocity).
    """
    n, dim = X.shape
    X_new, V_new = X.copy(), V.copy()
    g_quantum = np.zeros(dim)  # the quantum learning centre: mean of the elite bank
    for e in range(elite_x.shape[0]):
        for d in range(dim):
            g_quantum[d] += elite_x[e, d]
    g_quantum /= max(elite_x.shape[0], 1)
    fusion = np.flatnonzero((strategy == _STANDARD) | (strategy == _COMPREHENSIVE) | (strategy == _HYBRID))
    quantum = np.flatnonzero((strategy == _QUANTUM) | (strategy == _HYBRID))
    levy = np.flatnonzero(strategy == _LEVY)
    for r in range(fusion.shape[0]):
        i = fusion[r]
        learns_from_exemplar = strategy[i] == _COMPREHENSIVE or strategy[i] == _HYBRID
        P = params[group[i]]
        w, c1, c2, c3, alpha, beta = P[0], P[1], P[2], P[3], P[4], P[5]
        if fusion_picks[0, r] < diverse_probability:
            bank, entry = diverse_x, int(fusion_picks[1, r] * diverse_x.shape[0])
        else:
            bank, entry = elite_x, int(fusion_picks[2, r] * elite_x.shape[0])
        for d in range(dim):
            x = X[i, d]
            personal = pbest_x[exemplar[i, d], d] if learns_from_exemplar else pbest_x[i, d]
            kick = min(max(kick_u[r, d] / kick_v[r, d], -20.0), 20.0)
            v = w * V[i, d]
            v = v + c1 * fusion_draws[0, r, d] * (personal - x)
            v = v + c2 * fusion_draws[1, r, d] * (pbest_x[nb[i], d] - x)
            v = v + c3 * fusion_draws[2, r, d] * (g_quantum[d] - x)
            v = v + alpha * fusion_draws[3, r, d] * (bank[entry, d] - x)
            v = v + beta * kick * span[d]
            v = _clip(v, -vmax[d], vmax[d])
            X_new[i, d] = x + v
            V_new[i, d] = v
    if quantum.shape[0]:
        # mbest: the mean pbest of each subswarm.
        mbest = np.empty((offsets.shape[0], dim))
        column = np.empty(n)
        for g in range(offsets.shape[0]):
            for d in range(dim):
                for i in range(offsets[g], offsets[g] + sizes[g]):
                    column[i - offsets[g]] = pbest_x[i, d]
                mbest[g, d] = segment_sum(column, 0, sizes[g]) / sizes[g]
    for r in range(quantum.shape[0]):
        i = quantum[r]
        g = group[i]
        for d in range(dim):
            x = X[i, d]
            phi = quantum_draws[0, r, d]
            p = phi * pbest_x[i, d] + (1.0 - phi) * pbest_x[nb[i], d]
            sign = -1.0 if quantum_draws[2, r, d] < 0.5 else 1.0
            spread = math.log(1.0 / max(quantum_draws[1, r, d], 1e-300))
            sample = p + sign * contraction * abs(mbest[g, d] - x) * spread
            if not (strategy[i] == _HYBRID and quantum_draws[3, r, d] < 0.5):
                X_new[i, d] = sample
    for r in range(levy.shape[0]):
        i = levy[r]
        for d in range(dim):
            x = X[i, d]
            kick = min(max(kick_u[fusion.shape[0] + r, d] / kick_v[fusion.shape[0] + r, d], -20.0), 20.0)
            X_new[i, d] = x + levy_pull[r, d] * (pbest_x[nb[i], d] - x) + levy_scale * kick * span[d]
    for i in range(n):
        position_based = strategy[i] == _QUANTUM or strategy[i] == _LEVY or strategy[i] == _HYBRID
        for d in range(dim):
            if restart_pending[i]:
                X_new[i, d], V_new[i, d] = X[i, d], V[i, d]
            elif position_based:
                V_new[i, d] = _clip(X_new[i, d] - X[i, d], -vmax[d], vmax[d])
                X_new[i, d] = X[i, d] + V_new[i, d]
            # apply_bounds: clip to the box, zero the velocity components that hit a wall
            bounded = _clip(X_new[i, d], lower[d], upper[d])
            if bounded != X_new[i, d]:
                V_new[i, d] = 0.0
            X_new[i, d] = bounded
    return X_new, V_new


@njit(cache=True)
def _rl_state(t, diversity, sub_success, sub_stall, theta, restart_stagnation, out):
    """F_RL's state per subswarm (eq. 24): [t, min(div / theta, 2) / 2, success, min(stall / R, 1)]."""
    for g in range(out.shape[0]):
        out[g, 0] = t
        out[g, 1] = min(diversity[g] / theta, 2.0) / 2.0
        out[g, 2] = sub_success[g]
        out[g, 3] = min(sub_stall[g] / restart_stagnation, 1.0)


@njit(cache=True)
def _after_evaluation(X, cost, pbest_x, pbest_c, particle_stall, restart_pending, sub_best, sub_stall, sub_success,
                      offsets, sizes, lower, span, theta, restart_stagnation, t_next, improved, diversity, reward,
                      next_state, next_q_state):
    """Bookkeeping after an evaluation, in place.

    Personal bests (a restarted particle takes its new position whatever its cost and
    does not count as improved), stagnation counters, subswarm bests, the share of
    each subswarm that improved, diversity, the learners' reward (success + 1 if the
    subswarm best improved) and their next states at ``t_next``.
    """
    n, dim = X.shape
    for i in range(n):
        improved[i] = cost[i] < pbest_c[i] and not restart_pending[i]
        if improved[i] or restart_pending[i]:
            for d in range(dim):
                pbest_x[i, d] = X[i, d]
            pbest_c[i] = cost[i]
        particle_stall[i] = 0 if improved[i] or restart_pending[i] else particle_stall[i] + 1
        restart_pending[i] = False
    _group_diversity(X, lower, span, offsets, diversity)
    for g in range(offsets.shape[0]):
        lo, hi = offsets[g], offsets[g] + sizes[g]
        best = pbest_c[lo:hi].min()
        successes = 0
        for i in range(lo, hi):
            successes += improved[i]
        sub_improved = best < sub_best[g]
        sub_stall[g] = 0 if sub_improved else sub_stall[g] + 1
        sub_best[g] = min(sub_best[g], best)
        sub_success[g] = float(successes) / sizes[g]
        reward[g] = sub_success[g] + (1.0 if sub_improved else 0.0)
        next_q_state[g] = topology_state(t_next, diversity[g], sub_stall[g], theta)
    _rl_state(t_next, diversity, sub_success, sub_stall, theta, restart_stagnation, next_state)


@njit(cache=True)
def _migrate(X, V, pbest_x, pbest_c, offsets, sizes):
    """Alg. 1 line 33: the best particle of subswarm s replaces the worst of subswarm s + 1
    (a ring) when it is better; the donors are the bests before any replacement.  Returns
    how many particles moved."""
    n_sub = offsets.shape[0]
    donors = np.empty(n_sub, dtype=np.int64)
    for s in range(n_sub):
        donors[s] = offsets[s] + np.argmin(pbest_c[offsets[s]:offsets[s] + sizes[s]])
    moved = 0
    for s in range(n_sub):
        d = donors[s]
        t = (s + 1) % n_sub
        worst = offsets[t] + np.argmax(pbest_c[offsets[t]:offsets[t] + sizes[t]])
        if pbest_c[d] < pbest_c[worst]:
            X[worst] = pbest_x[d]
            pbest_x[worst] = pbest_x[d]
            pbest_c[worst] = pbest_c[d]
            V[worst] = 0.0
            moved += 1
    return moved
