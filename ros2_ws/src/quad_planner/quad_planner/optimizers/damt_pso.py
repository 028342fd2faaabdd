"""DAMT-PSO: dynamic adaptive multi-topology PSO (the paper's first ablation).

The multi-topology half of HAMT-AISL-PSO without strategy learning or RL:

* the swarm is split into ``n_subswarms`` subswarms, each searching with the
  canonical lbest velocity update (eq. 21 with the neighbourhood best in place
  of gbest) under its own topology, initially ``initial_topologies[s mod 5]``
  (ring, star, full, dynamic, mesh; see :func:`.swarm_common.informant_best`);
* **adaptive topology re-assignment**: every topology carries a credit, an
  exponential average (``credit_decay``) of the improvement rate (fraction of
  particles improving their pbest) of the subswarms that used it.  A subswarm
  whose diversity fell below ``diversity_floor`` switches to RING, whose
  information flow is the slowest, to stop it collapsing; a subswarm whose
  best has not improved for ``stagnation_limit`` iterations (and that has kept
  its topology that long) draws a different topology with probability
  proportional to the credits;
* **periodic regrouping** (DMS-PSO, Liang & Suganthan 2005): every
  ``regroup_period`` iterations the particles are randomly re-partitioned
  among the subswarms, so information found in one subswarm spreads without a
  global topology.  The paper's complexity note (an extra
  ``O(MaxIt/5 * n_subswarms * subswarm_size)`` term) matches a period of 5.

Inertia decreases linearly from ``w_start`` to ``w_end``.  Budget as in
:mod:`.base`: ``population_size * max_iterations`` evaluations (iteration 0 is
the initial population), one batched call per iteration.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .base import Objective, OptimizerResult
from .swarm_common import (
    initial_swarm,
    swarm_result,
    TOPOLOGIES,
    apply_bounds,
    check_name,
    clamp_velocity,
    evaluate_population,
    informant_best,
    objective_box,
    swarm_diversity,
    velocity_update,
)

__all__ = ["Config", "minimize"]

_RING = TOPOLOGIES.index("ring")


@dataclass(frozen=True)
class Config:
    """DAMT-PSO settings.  Budget defaults from the paper (Table 3); the others retuned on the
    train maps (``bench/tune_planner.py``, quad_planner/README.md).

    Diversity is the box-normalised mean distance to the centroid (about 0.29
    for a uniform swarm); velocities are fractions of the box span.
    """

    max_iterations: int = 50            # MaxIt; iteration 0 evaluates the initial population
    population_size: int = 120          # nPop
    n_subswarms: int = 3                # 3 x 40 particles
    regroup_period: int = 3             # iterations between random re-partitions
    w_start: float = 0.9635              # inertia at the first update
    w_end: float = 0.4489                # inertia at the last update
    c1: float = 1.0696                   # cognitive coefficient (eq. 21)
    c2: float = 1.4931                   # neighbourhood coefficient (eq. 21, lbest)
    velocity_clamp: float = 0.0915       # |v| <= velocity_clamp * span per coordinate
    stagnation_limit: int = 7           # stalled iterations before a topology switch
    diversity_floor: float = 0.02       # below it a subswarm is forced to RING
    credit_decay: float = 0.7           # weight of the old credit in the running average
    min_credit: float = 0.05            # keeps every topology selectable
    dynamic_informants: int = 3         # random informants of the DYNAMIC topology
    initial_topologies: Tuple[str, ...] = TOPOLOGIES

    def __post_init__(self):
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        if self.n_subswarms < 1 or self.population_size < 2 * self.n_subswarms:
            raise ValueError("need n_subswarms >= 1 and at least 2 particles per subswarm")
        if self.regroup_period < 1 or self.stagnation_limit < 1:
            raise ValueError("regroup_period and stagnation_limit must be >= 1")
        if not 0.0 <= self.credit_decay < 1.0:
            raise ValueError("credit_decay must be in [0, 1)")
        if self.velocity_clamp <= 0.0:
            raise ValueError("velocity_clamp must be > 0")
        if not self.initial_topologies:
            raise ValueError("initial_topologies must not be empty")
        for name in self.initial_topologies:
            check_name(name, TOPOLOGIES, "topology")


def minimize(objective: Objective, config: Config | None = None,
             rng: np.random.Generator | int | None = None) -> OptimizerResult:
    """Minimise ``objective`` over its box with DAMT-PSO.

    Returns an :class:`OptimizerResult` whose ``history`` holds per iteration
    (row 0 = initial population) ``topology`` and ``topology_reason``
    (nit, n_subswarms) str, ``diversity`` (nit, n_subswarms),
    ``topology_credit`` (nit, 5) in the order of ``topology_names``,
    ``mean_cost`` (nit,), and the list ``regroups`` of iterations at which the
    swarm was re-partitioned.
    """
    cfg = Config() if config is None else config
    rng = np.random.default_rng(rng)
    lower, upper, span = objective_box(objective)
    n, n_sub, max_it = cfg.population_size, cfg.n_subswarms, cfg.max_iterations
    vmax = cfg.velocity_clamp * span

    X, V, cost, pbest_x, pbest_c, gbest_x, gbest_c = initial_swarm(objective, n, vmax, rng)
    nfev = n

    members = [np.asarray(a) for a in np.array_split(np.arange(n), n_sub)]
    topo = np.array([TOPOLOGIES.index(check_name(cfg.initial_topologies[s % len(cfg.initial_topologies)],
                                                 TOPOLOGIES, "topology")) for s in range(n_sub)])
    credit = np.full(len(TOPOLOGIES), 0.5)
    sub_best = np.array([pbest_c[m].min() for m in members])
    sub_stall = np.zeros(n_sub, dtype=int)
    since_switch = np.zeros(n_sub, dtype=int)

    hist_topology = np.empty((max_it, n_sub), dtype="<U7")
    hist_reason = np.empty((max_it, n_sub), dtype="<U10")
    hist_div = np.zeros((max_it, n_sub))
    hist_credit = np.zeros((max_it, len(TOPOLOGIES)))
    mean_cost = np.zeros(max_it)
    convergence = np.zeros(max_it)
    regroups = []

    diversity = np.array([swarm_diversity(X[m], lower, upper) for m in members])
    hist_topology[0] = [TOPOLOGIES[j] for j in topo]
    hist_reason[0] = "initial"
    hist_div[0] = diversity
    hist_credit[0] = credit
    mean_cost[0] = float(cost.mean())
    convergence[0] = gbest_c
    denom = max(max_it - 1, 1)

    for k in range(1, max_it):
        w = cfg.w_start + (cfg.w_end - cfg.w_start) * (k - 1) / max(denom - 1, 1)

        reason = np.full(n_sub, "kept", dtype="<U10")
        for s in range(n_sub):
            if diversity[s] < cfg.diversity_floor and topo[s] != _RING:
                topo[s], reason[s], since_switch[s] = _RING, "diversity", 0
            elif sub_stall[s] >= cfg.stagnation_limit and since_switch[s] >= cfg.stagnation_limit:
                weights = np.maximum(credit, cfg.min_credit)
                weights[topo[s]] = 0.0
                topo[s] = int(rng.choice(len(TOPOLOGIES), p=weights / weights.sum()))
                reason[s], since_switch[s] = "stagnation", 0

        nb = np.empty(n, dtype=int)
        for s, m in enumerate(members):
            nb[m] = m[informant_best(TOPOLOGIES[topo[s]], pbest_c[m], rng, cfg.dynamic_informants)]
        V = velocity_update(X, V, w, [(cfg.c1, pbest_x), (cfg.c2, pbest_x[nb])], rng)
        V = clamp_velocity(V, vmax)
        X, V = apply_bounds(X + V, V, lower, upper)

        cost = evaluate_population(objective, X)
        nfev += n
        improved = cost < pbest_c
        pbest_x[improved] = X[improved]
        pbest_c[improved] = cost[improved]
        best_i = int(np.argmin(pbest_c))
        if pbest_c[best_i] < gbest_c:
            gbest_x, gbest_c = pbest_x[best_i].copy(), float(pbest_c[best_i])

        new_best = np.array([pbest_c[m].min() for m in members])
        sub_stall = np.where(new_best < sub_best, 0, sub_stall + 1)
        sub_best = np.minimum(sub_best, new_best)
        since_switch += 1
        success = np.array([improved[m].mean() for m in members])
        for j in np.unique(topo):
            credit[j] = cfg.credit_decay * credit[j] + (1 - cfg.credit_decay) * success[topo == j].mean()

        if k % cfg.regroup_period == 0 and n_sub > 1:
            members = [np.asarray(a) for a in np.array_split(rng.permutation(n), n_sub)]
            sub_best = np.array([pbest_c[m].min() for m in members])
            sub_stall[:] = 0
            regroups.append(k)
        diversity = np.array([swarm_diversity(X[m], lower, upper) for m in members])

        hist_topology[k] = [TOPOLOGIES[j] for j in topo]
        hist_reason[k] = reason
        hist_div[k] = diversity
        hist_credit[k] = credit
        mean_cost[k] = float(cost.mean())
        convergence[k] = gbest_c

    return swarm_result(gbest_x, gbest_c, convergence, nfev, max_it, {
        "topology": hist_topology,
        "topology_reason": hist_reason,
        "topology_names": TOPOLOGIES,
        "diversity": hist_div,
        "topology_credit": hist_credit,
        "mean_cost": mean_cost,
        "regroups": regroups,
    })
