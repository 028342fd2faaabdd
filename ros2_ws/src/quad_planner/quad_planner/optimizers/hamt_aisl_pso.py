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
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .base import Objective, OptimizerResult
from .swarm_common import (
    initial_swarm,
    swarm_result,
    N_TOPOLOGY_STATES,
    STRATEGIES,
    TOPOLOGIES,
    ActorCritic,
    MemoryBanks,
    StrategyLearner,
    TopologyQLearner,
    apply_bounds,
    check_name,
    clamp_velocity,
    clpso_learning_probabilities,
    comprehensive_exemplars,
    evaluate_population,
    informant_best,
    levy_positions,
    levy_steps,
    objective_box,
    quantum_positions,
    group_diversity,
    topology_state_index,
    velocity_update,
)

__all__ = ["Config", "minimize", "PARAMETER_NAMES"]

#: Order of the parameters produced by F_RL (eq. 24), as stored in history.
PARAMETER_NAMES: Tuple[str, ...] = ("w", "c1", "c2", "c3", "alpha", "beta")

_STANDARD, _QUANTUM, _LEVY, _COMPREHENSIVE, _HYBRID = range(5)
_RING, _FULL = TOPOLOGIES.index("ring"), TOPOLOGIES.index("full")
# Which proposal each strategy code needs (indexed by code).
_USES_FUSION = np.array([True, False, False, True, True])      # eq. 23 velocity
_USES_EXEMPLAR = np.array([False, False, False, True, True])   # CLPSO exemplar instead of pbest
_USES_QUANTUM = np.array([False, True, False, False, True])    # QPSO sample
_VELOCITY_BASED = np.array([True, False, False, True, False])  # keeps the eq. 23 velocity


@dataclass(frozen=True)
class Config:
    """HAMT-AISL-PSO settings.  Defaults: paper (Table 3, Alg. 1, sensitivity study).

    Distances and scales marked "fraction of span" are relative to the box
    ``upper - lower`` of the objective (dimensionless); diversity is the
    box-normalised mean distance to the centroid (about 0.29 for a uniform
    swarm, see :func:`.swarm_common.swarm_diversity`).
    """

    max_iterations: int = 50            # MaxIt; iteration 0 evaluates the initial population
    population_size: int = 180          # nPop (5 subswarms x 36)
    n_subswarms: int = 5                # paper's sensitivity optimum
    w_min: float = 0.20                 # inertia range [w_min, w_max] (paper's default)
    w_max: float = 0.80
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
    parameter_prior_start: Tuple[float, ...] = (0.75, 2.0, 1.0, 0.05, 0.1, 0.02)
    parameter_prior_end: Tuple[float, ...] = (0.30, 1.0, 2.0, 0.6, 0.1, 0.002)
    velocity_clamp: float = 0.15        # |v| <= velocity_clamp * span per coordinate
    diversity_threshold: float = 0.12   # theta of Alg. 1 line 18 (normalised diversity)
    subswarm_stagnation: int = 3        # iterations without subswarm-best improvement = "stagnant"
    migration_interval: int = 3         # Alg. 1 line 33
    restart_stagnation: int = 8         # restart when gbest stalled for more than this (line 35)
    restart_fraction: float = 0.3       # worst share of the swarm restarted (line 36)
    restart_noise: float = 0.02         # minimum restart noise std, fraction of span
    memory_size: int = 10               # entries per memory bank
    diverse_memory_probability: float = 0.2  # chance m_i comes from the diverse bank
    primary_strategy_fraction: float = 0.5   # share of a subswarm fixed to its primary strategy
    strategy_window: int = 5            # credit-assignment window (iterations)
    strategy_min_probability: float = 0.05
    strategy_reselect_probability: float = 0.3
    exemplar_refresh: int = 5           # CLPSO refresh gap (failed iterations)
    quantum_contraction: Tuple[float, float] = (1.0, 0.5)  # QPSO coefficient at t = 0 and t = 1
    levy_exponent: float = 1.5          # Lévy stability index
    levy_flight_scale: float = 0.03     # LEVY strategy kick, fraction of span per unit step
    dynamic_informants: int = 3         # random informants of the DYNAMIC topology
    adapt_parameters: bool = True       # False: actor fixed at its prior (ablation)
    learn_topology: bool = True         # False: only Alg. 1's two rules change topologies
    actor_lr: float = 0.05
    critic_lr: float = 0.1
    rl_discount: float = 0.9
    exploration_std: float = 0.1        # actor's Gaussian exploration, unit-cube coordinates
    q_learning_rate: float = 0.2
    q_discount: float = 0.8
    q_epsilon: float = 0.1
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

    def rl_state(t_now):
        return np.column_stack([
            np.full(n_sub, t_now),
            np.minimum(diversity / theta, 2.0) / 2.0,
            sub_success,
            np.minimum(sub_stall / cfg.restart_stagnation, 1.0),
        ])

    # --- history ---------------------------------------------------------
    hist_topology = np.empty((max_it, n_sub), dtype="<U7")
    hist_reason = np.empty((max_it, n_sub), dtype="<U10")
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

    hist_topology[0] = [TOPOLOGIES[k] for k in topo]
    hist_reason[0] = "initial"
    hist_div[0] = diversity
    hist_counts[0] = np.bincount(strategy, minlength=len(STRATEGIES))
    hist_probs[0] = learner.probabilities
    mean_cost[0] = float(np.mean(cost))
    convergence[0] = gbest_c

    denom = max(max_it - 1, 1)
    state = rl_state(0.0)
    q_state = topology_state_index(np.zeros(n_sub), diversity, sub_stall, theta)

    for k in range(1, max_it):
        t = k / denom

        # F_RL (eq. 24): one parameter set per subswarm.
        if cfg.adapt_parameters:
            raw, params = actor.act(state, rng)
        else:
            raw = actor.mean_action(state)
            params = actor.to_parameters(raw)
        P = params[group]
        w, c1, c2, c3, alpha, beta = (P[:, j:j + 1] for j in range(len(PARAMETER_NAMES)))

        # Topology (Alg. 1 lines 18-19, eq. 25).
        if k == 1 or not cfg.learn_topology:
            chosen = topo.copy()
            base_reason = "initial" if k == 1 else "kept"
        else:
            chosen = qlearner.select(q_state, rng)
            base_reason = "q_learning"
        stagnant = sub_stall >= cfg.subswarm_stagnation
        topo = np.where(diversity > theta, _RING, np.where(stagnant, _FULL, chosen))
        reason = np.where(diversity > theta, "diversity", np.where(stagnant, "stagnation", base_reason))

        # Attractors.
        nb = np.empty(n, dtype=int)
        for s, idx in enumerate(slices):
            nb[idx] = informant_best(TOPOLOGIES[topo[s]], pbest_c[idx], rng, cfg.dynamic_informants) + offsets[s]
        nbest = pbest_x[nb]

        # Each proposal is computed only for the particles whose strategy uses it.
        X_new, V_new = X.copy(), V.copy()
        rows = np.flatnonzero(_USES_FUSION[strategy])
        if rows.size:
            m = rows.size
            exemplar_x = pbest_x[exemplar[rows], np.arange(dim)]
            personal = np.where(_USES_EXEMPLAR[strategy[rows]][:, None], exemplar_x, pbest_x[rows])
            use_diverse = rng.random(m) < cfg.diverse_memory_probability
            mem = np.where(use_diverse[:, None], memory.sample_diverse(m, rng), memory.sample_elite(m, rng))
            g_quantum = memory.elite_x.mean(axis=0)
            Xr = X[rows]
            Vr = velocity_update(Xr, V[rows], w[rows],
                                 [(c1[rows], personal), (c2[rows], nbest[rows]), (c3[rows], g_quantum),
                                  (alpha[rows], mem)], rng,
                                 perturbation=beta[rows] * levy_steps(rng, (m, dim), cfg.levy_exponent) * span)
            Vr = clamp_velocity(Vr, vmax)
            X_new[rows], V_new[rows] = Xr + Vr, Vr
        rows = np.flatnonzero(_USES_QUANTUM[strategy])
        if rows.size:
            mbest = (np.add.reduceat(pbest_x, offsets, axis=0) / sizes[:, None])[group[rows]]
            contraction = cfg.quantum_contraction[0] + (cfg.quantum_contraction[1] - cfg.quantum_contraction[0]) * t
            Xq = quantum_positions(X[rows], pbest_x[rows], nbest[rows], mbest, contraction, rng)
            # HYBRID takes each coordinate from its fusion or its quantum proposal.
            keep_fusion = (strategy[rows] == _HYBRID)[:, None] & (rng.random(Xq.shape) < 0.5)
            X_new[rows] = np.where(keep_fusion, X_new[rows], Xq)
        rows = np.flatnonzero(strategy == _LEVY)
        if rows.size:
            X_new[rows] = levy_positions(X[rows], nbest[rows], cfg.levy_flight_scale * (1.0 - 0.9 * t), span,
                                         rng, cfg.levy_exponent)
        # Position-based moves get the clamped displacement as their velocity.
        rows = np.flatnonzero(~_VELOCITY_BASED[strategy])
        if rows.size:
            V_new[rows] = clamp_velocity(X_new[rows] - X[rows], vmax)
            X_new[rows] = X[rows] + V_new[rows]
        # Restarted particles were placed at the end of the last iteration.
        X_new[restart_pending] = X[restart_pending]
        V_new[restart_pending] = V[restart_pending]
        X, V = apply_bounds(X_new, V_new, lower, upper)

        cost = evaluate_population(objective, X)
        nfev += n

        improved = cost < pbest_c
        improved[restart_pending] = False
        replace = improved | restart_pending
        pbest_x[replace] = X[replace]
        pbest_c[replace] = cost[replace]
        particle_stall = np.where(improved, 0, particle_stall + 1)
        particle_stall[restart_pending] = 0
        restart_pending[:] = False

        best_i = int(np.argmin(pbest_c))
        new_global = None
        if pbest_c[best_i] < gbest_c:
            gbest_c = float(pbest_c[best_i])
            gbest_x = pbest_x[best_i].copy()
            new_global = gbest_x
            global_stall = 0
        else:
            global_stall += 1

        new_sub_best = np.minimum.reduceat(pbest_c, offsets)
        sub_improved = new_sub_best < sub_best
        sub_stall = np.where(sub_improved, 0, sub_stall + 1)
        sub_best = np.minimum(sub_best, new_sub_best)
        sub_success = np.add.reduceat(improved.astype(float), offsets) / sizes
        diversity = group_diversity(X, lower, upper, offsets)
        reward = sub_success + sub_improved.astype(float)

        t_next = min((k + 1) / denom, 1.0)
        next_state = rl_state(t_next)
        if cfg.adapt_parameters:
            td = actor.learn(state, raw, reward, next_state, terminal=(k == max_it - 1))
            hist_td[k] = float(np.mean(td))
        next_q_state = topology_state_index(np.full(n_sub, t_next), diversity, sub_stall, theta)
        if cfg.learn_topology:
            qlearner.update(q_state, topo, reward, next_q_state)
        state, q_state = next_state, next_q_state

        # Strategy credit assignment (AISL).
        hist_counts[k] = np.bincount(strategy, minlength=len(STRATEGIES))
        learner.record(strategy, improved)
        strategy = learner.reselect(strategy, improved, rng, cfg.strategy_reselect_probability,
                                    eligible=~is_primary)
        refresh = particle_stall >= cfg.exemplar_refresh
        if refresh.any():
            for idx in slices:
                rows = idx[refresh[idx]]
                if rows.size:
                    exemplar[rows] = comprehensive_exemplars(pbest_c[idx], learn_prob[idx], dim, rng,
                                                             rows=rows - idx[0]) + idx[0]
            particle_stall[refresh] = 0

        memory.update(X, cost, improved_global=new_global)

        # Elite migration around the ring of subswarms (Alg. 1 line 33).
        if k % cfg.migration_interval == 0 and n_sub > 1:
            donors = [idx[np.argmin(pbest_c[idx])] for idx in slices]
            moved = 0
            for s, idx in enumerate(slices):
                d = donors[s]
                target = slices[(s + 1) % n_sub]
                worst = target[np.argmax(pbest_c[target])]
                if pbest_c[d] < pbest_c[worst]:
                    X[worst] = pbest_x[d]
                    pbest_x[worst] = pbest_x[d]
                    pbest_c[worst] = pbest_c[d]
                    V[worst] = 0.0
                    moved += 1
            migrations.append(k)
            n_migrated += moved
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

        hist_topology[k] = [TOPOLOGIES[j] for j in topo]
        hist_reason[k] = reason
        hist_div[k] = diversity
        hist_params[k] = params
        hist_reward[k] = reward
        hist_probs[k] = learner.probabilities
        mean_cost[k] = float(np.mean(cost))
        convergence[k] = gbest_c

    history = {
        "topology": hist_topology,
        "topology_reason": hist_reason,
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
