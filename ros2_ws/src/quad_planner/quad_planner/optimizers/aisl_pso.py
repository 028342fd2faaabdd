"""AISL-PSO: adaptive intelligent strategy learning PSO (the paper's second ablation).

The multi-strategy half of HAMT-AISL-PSO without subswarms, topologies or RL:
one swarm whose social leader is gbest, in which every particle uses one of
five update strategies (``strategies``, default all of
:data:`.swarm_common.STRATEGIES`):

* ``standard``: eq. 21, ``v' = w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)``;
* ``quantum``: QPSO (Sun et al. 2004), sampled around
  ``phi pbest + (1 - phi) gbest`` with width ``contraction * |mbest - x|``,
  mbest the mean of all pbests, contraction going linearly from
  ``quantum_contraction[0]`` to ``[1]``;
* ``levy``: a random pull toward gbest plus a Lévy flight of
  ``levy_flight_scale`` (decaying to 10 % of it) times the box span;
* ``comprehensive``: CLPSO (Liang et al. 2006),
  ``v' = w v + c r (exemplar - x)``, where the exemplar takes each coordinate
  from the pbest of a tournament winner with the particle's learning
  probability, refreshed after ``exemplar_refresh`` failed iterations;
* ``hybrid``: each coordinate taken at random from the standard and the
  quantum proposal.

**Credit assignment**: strategies start round-robin; each iteration the
success rate of every strategy (particles that improved their pbest / uses)
over the last ``strategy_window`` iterations gives its selection probability
(:class:`.swarm_common.StrategyLearner`, floored at
``strategy_min_probability``), and every particle that failed to improve
re-draws its strategy with ``strategy_reselect_probability``.

Budget as in :mod:`.base`: ``population_size * max_iterations`` evaluations
(iteration 0 is the initial population), one batched call per iteration.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .base import Objective, OptimizerResult
from .swarm_common import (
    initial_swarm,
    swarm_result,
    STRATEGIES,
    StrategyLearner,
    apply_bounds,
    check_name,
    clamp_velocity,
    clpso_learning_probabilities,
    comprehensive_exemplars,
    evaluate_population,
    levy_positions,
    objective_box,
    quantum_positions,
    velocity_update,
)

__all__ = ["Config", "minimize"]


@dataclass(frozen=True)
class Config:
    """AISL-PSO settings.  Budget defaults from the paper (Table 3)."""

    max_iterations: int = 50            # MaxIt; iteration 0 evaluates the initial population
    population_size: int = 150          # nPop
    w_start: float = 0.9                # inertia at the first update (linear decrease)
    w_end: float = 0.4                  # inertia at the last update
    c1: float = 1.5                     # cognitive coefficient (standard strategy)
    c2: float = 1.5                     # social coefficient (standard strategy)
    comprehensive_c: float = 1.5        # CLPSO acceleration coefficient
    velocity_clamp: float = 0.2         # |v| <= velocity_clamp * span per coordinate
    quantum_contraction: Tuple[float, float] = (1.0, 0.5)  # QPSO coefficient at t = 0 and t = 1
    levy_exponent: float = 1.5          # Lévy stability index
    levy_flight_scale: float = 0.05     # Lévy kick, fraction of span per unit step
    exemplar_refresh: int = 5           # CLPSO refresh gap (failed iterations)
    strategy_window: int = 5            # credit-assignment window (iterations)
    strategy_min_probability: float = 0.05
    strategy_reselect_probability: float = 0.5
    strategies: Tuple[str, ...] = STRATEGIES  # the strategy pool

    def __post_init__(self):
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        if self.population_size < 2:
            raise ValueError("population_size must be >= 2")
        if self.velocity_clamp <= 0.0:
            raise ValueError("velocity_clamp must be > 0")
        if not self.strategies:
            raise ValueError("strategies must not be empty")
        names = [check_name(s, STRATEGIES, "strategy") for s in self.strategies]
        if len(set(names)) != len(names):
            raise ValueError("strategies must not repeat")
        if self.strategy_min_probability * len(names) > 1.0:
            raise ValueError("strategy_min_probability * len(strategies) must be <= 1")


def minimize(objective: Objective, config: Config | None = None,
             rng: np.random.Generator | int | None = None) -> OptimizerResult:
    """Minimise ``objective`` over its box with AISL-PSO.

    Returns an :class:`OptimizerResult` whose ``history`` holds per iteration
    (row 0 = initial population) ``strategy_counts`` (nit, k; strategies used
    in that iteration's moves, row 0 the initial assignment) and
    ``strategy_probabilities`` (nit, k; after that iteration's credit update) in
    the order of ``strategy_names``,
    and ``mean_cost`` (nit,).
    """
    cfg = Config() if config is None else config
    rng = np.random.default_rng(rng)
    lower, upper, span = objective_box(objective)
    dim = lower.shape[0]
    n, max_it = cfg.population_size, cfg.max_iterations
    vmax = cfg.velocity_clamp * span
    names = tuple(check_name(s, STRATEGIES, "strategy") for s in cfg.strategies)
    # Map pool positions to fixed codes so that the move code does not depend
    # on which subset of strategies is enabled.
    code_of = np.array([STRATEGIES.index(s) for s in names])
    standard, quantum, levy, comprehensive, hybrid = range(5)

    X, V, cost, pbest_x, pbest_c, gbest_x, gbest_c = initial_swarm(objective, n, vmax, rng)
    nfev = n

    choice = np.arange(n) % len(names)          # index into ``names``
    learner = StrategyLearner(len(names), cfg.strategy_window, cfg.strategy_min_probability)
    learn_prob = clpso_learning_probabilities(n)
    exemplar = comprehensive_exemplars(pbest_c, learn_prob, dim, rng)
    particle_stall = np.zeros(n, dtype=int)

    hist_counts = np.zeros((max_it, len(names)), dtype=int)
    hist_probs = np.zeros((max_it, len(names)))
    mean_cost = np.zeros(max_it)
    convergence = np.zeros(max_it)
    hist_counts[0] = np.bincount(choice, minlength=len(names))
    hist_probs[0] = learner.probabilities
    mean_cost[0] = float(cost.mean())
    convergence[0] = gbest_c
    denom = max(max_it - 1, 1)

    for k in range(1, max_it):
        t = k / denom
        w = cfg.w_start + (cfg.w_end - cfg.w_start) * (k - 1) / max(denom - 1, 1)
        code = code_of[choice]

        V_std = clamp_velocity(velocity_update(X, V, w, [(cfg.c1, pbest_x), (cfg.c2, gbest_x)], rng), vmax)
        exemplar_x = pbest_x[exemplar, np.arange(dim)]
        V_cl = clamp_velocity(velocity_update(X, V, w, [(cfg.comprehensive_c, exemplar_x)], rng), vmax)
        contraction = cfg.quantum_contraction[0] + (cfg.quantum_contraction[1] - cfg.quantum_contraction[0]) * t
        X_q = quantum_positions(X, pbest_x, gbest_x, pbest_x.mean(axis=0), contraction, rng)
        X_l = levy_positions(X, gbest_x, cfg.levy_flight_scale * (1.0 - 0.9 * t), span, rng, cfg.levy_exponent)
        X_s = X + V_std
        X_h = np.where(rng.random((n, dim)) < 0.5, X_s, X_q)
        proposals = np.stack([X_s, X_q, X_l, X + V_cl, X_h])
        X_new = proposals[code, np.arange(n)]
        V_new = np.where((code == standard)[:, None], V_std,
                         np.where((code == comprehensive)[:, None], V_cl, clamp_velocity(X_new - X, vmax)))
        X, V = apply_bounds(X + V_new, V_new, lower, upper)

        cost = evaluate_population(objective, X)
        nfev += n
        improved = cost < pbest_c
        pbest_x[improved] = X[improved]
        pbest_c[improved] = cost[improved]
        particle_stall = np.where(improved, 0, particle_stall + 1)
        best_i = int(np.argmin(pbest_c))
        if pbest_c[best_i] < gbest_c:
            gbest_x, gbest_c = pbest_x[best_i].copy(), float(pbest_c[best_i])

        hist_counts[k] = np.bincount(choice, minlength=len(names))
        learner.record(choice, improved)
        choice = learner.reselect(choice, improved, rng, cfg.strategy_reselect_probability)
        refresh = particle_stall >= cfg.exemplar_refresh
        if refresh.any():
            exemplar[refresh] = comprehensive_exemplars(pbest_c, learn_prob, dim, rng, rows=np.flatnonzero(refresh))
            particle_stall[refresh] = 0

        hist_probs[k] = learner.probabilities
        mean_cost[k] = float(cost.mean())
        convergence[k] = gbest_c

    return swarm_result(gbest_x, gbest_c, convergence, nfev, max_it, {
        "strategy_counts": hist_counts,
        "strategy_probabilities": hist_probs,
        "strategy_names": names,
        "mean_cost": mean_cost,
    })
