"""Standard particle swarm optimisation (paper Section 3.1, eqs. 21-22).

Global-best PSO with a linearly decreasing inertia weight (0.9 -> 0.4),
acceleration constants ``c1 = c2 = 1.5``, velocity clamping to a fraction of
the box width and position bounding (clip to the box; the velocity component
that pushed a particle out is reversed so it does not stick to the wall).
Paper budget (Table 3): MaxIt = 50, nPop = 120, i.e. 6000 evaluations: as for
every optimiser here (:mod:`.base`), the initial population is iteration 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Objective, OptimizerResult, uniform_population

__all__ = ["Config", "minimize"]


@dataclass(frozen=True)
class Config:
    """Standard PSO settings.

    max_iterations: iterations (MaxIt); the initial population is iteration 0,
        followed by ``max_iterations - 1`` velocity/position updates.
    population_size: particles (nPop).
    c1, c2: cognitive and social acceleration constants (eq. 21).
    w_start, w_end: inertia weight at the first and last update (linear).
    velocity_fraction: |v_j| <= velocity_fraction * (upper_j - lower_j).
    """

    max_iterations: int = 50
    population_size: int = 120
    c1: float = 1.5
    c2: float = 1.5
    w_start: float = 0.9
    w_end: float = 0.4
    velocity_fraction: float = 0.2


def minimize(objective: Objective, config: Config, rng: np.random.Generator) -> OptimizerResult:
    """Minimise ``objective`` with standard PSO; see :mod:`.base` for the contract."""
    lower = np.asarray(objective.lower, dtype=float)
    upper = np.asarray(objective.upper, dtype=float)
    n = int(config.population_size)
    vmax = config.velocity_fraction * (upper - lower)

    x = uniform_population(objective, n, rng)
    v = np.zeros_like(x)
    cost = objective.evaluate(x)
    nfev = n
    pbest_x, pbest_cost = x.copy(), cost.copy()
    g = int(np.argmin(pbest_cost))
    gbest_x, gbest_cost = pbest_x[g].copy(), float(pbest_cost[g])

    # The initial population is iteration 0 (base.py contract), so a budget
    # of max_iterations costs exactly population_size * max_iterations
    # evaluations: the initial one and max_iterations - 1 updates.
    iterations = int(config.max_iterations)
    convergence = np.empty(iterations)
    mean_cost = np.empty(iterations)
    convergence[0] = gbest_cost
    mean_cost[0] = float(np.mean(cost))
    n_updates = iterations - 1
    for it in range(1, iterations):
        # Linear inertia from w_start at the first update to w_end at the last.
        frac = (it - 1) / max(n_updates - 1, 1)
        w = config.w_start + (config.w_end - config.w_start) * frac
        r1 = rng.random(x.shape)
        r2 = rng.random(x.shape)
        v = w * v + config.c1 * r1 * (pbest_x - x) + config.c2 * r2 * (gbest_x - x)
        v = np.clip(v, -vmax, vmax)
        x = x + v
        out = (x < lower) | (x > upper)
        v = np.where(out, -v, v)
        x = np.clip(x, lower, upper)

        cost = objective.evaluate(x)
        nfev += n
        improved = cost < pbest_cost
        pbest_x[improved] = x[improved]
        pbest_cost[improved] = cost[improved]
        g = int(np.argmin(pbest_cost))
        if pbest_cost[g] < gbest_cost:
            gbest_x, gbest_cost = pbest_x[g].copy(), float(pbest_cost[g])
        convergence[it] = gbest_cost
        mean_cost[it] = float(np.mean(cost))

    return OptimizerResult(
        x=gbest_x, cost=gbest_cost, convergence=convergence, nfev=nfev, nit=iterations,
        success=bool(np.isfinite(gbest_cost)),
        message=f"completed {iterations} iterations",
        history={"mean_cost": mean_cost},
    )
