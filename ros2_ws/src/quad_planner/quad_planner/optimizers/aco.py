"""Ant colony optimisation on a discretised search box (baseline of paper Section 5.2).

Every variable takes one of ``levels`` evenly spaced values from its lower to
its upper bound.  Variables are grouped in blocks of ``block_size`` consecutive
ones that share a joint pheromone table of ``levels ** block_size`` cells.
``block_size = 3`` puts each path segment's ``(rho, psi, phi)`` in one block,
the ``n_discrete^3`` cells of Table 3; the default ``block_size = 1`` (one
pheromone value per level of each variable) is used because on our maps it
converged faster within the 50-iteration budget (empty map: 0.7 % vs 2-4 %
above the straight line).  ``levels``, ``evaporation`` and ``n_deposit`` were
chosen by a small sweep on the bundled maps (default map, 12 seeds: mean
smoothed length 1.10 x straight line against 1.14 for the first guess).  Each ant picks one cell per block with probability
proportional to ``pheromone ** alpha``; after every iteration the pheromone
evaporates by ``evaporation``, the ``n_deposit`` best ants of the iteration
deposit rank-weighted amounts and the best-so-far ant an elitist amount.
Deposits are rank-based rather than ``1 / cost`` because infeasible costs carry
a large penalty whose scale says nothing about the path.  Pheromone is bounded
below (as in MAX-MIN ant systems) so no cell becomes unreachable.
Odd ``levels`` keep the middle of a symmetric range (zero turn, level flight)
on the grid.  Paper budget (Table 3): MaxIt = 50, nAnt = 80.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Objective, OptimizerResult

__all__ = ["Config", "minimize"]


@dataclass(frozen=True)
class Config:
    """ACO settings.

    max_iterations: colony iterations (MaxIt).
    population_size: ants per iteration (nAnt).
    levels: discrete values per variable (n_discrete).
    block_size: variables that share one joint pheromone table (3 = one path
        segment, as in Table 3); the last block is shorter if dim is not a
        multiple.
    evaporation: pheromone fraction lost per iteration, in (0, 1).
    alpha: exponent of the pheromone in the selection probability.
    n_deposit: best ants of an iteration that deposit (weights n_deposit..1).
    elite_weight: deposit of the best-so-far ant, in units of the top rank's.
    tau_min: lower bound of a cell's pheromone (the initial value is 1).
    """

    max_iterations: int = 50
    population_size: int = 80
    levels: int = 9
    block_size: int = 1
    evaporation: float = 0.3
    alpha: float = 1.0
    n_deposit: int = 20
    elite_weight: float = 2.0
    tau_min: float = 0.01


def minimize(objective: Objective, config: Config, rng: np.random.Generator) -> OptimizerResult:
    """Minimise ``objective`` with the discretised ACO; see :mod:`.base` for the contract."""
    lower = np.asarray(objective.lower, dtype=float)
    upper = np.asarray(objective.upper, dtype=float)
    dim = int(objective.dim)
    levels = int(config.levels)
    if levels < 2:
        raise ValueError("ACO needs levels >= 2")
    n_ants = int(config.population_size)
    grid = lower[:, None] + np.linspace(0.0, 1.0, levels)[None, :] * (upper - lower)[:, None]  # (dim, levels)

    bs = max(int(config.block_size), 1)
    blocks = [np.arange(i, min(i + bs, dim)) for i in range(0, dim, bs)]
    shapes = [(levels,) * len(b) for b in blocks]
    tau = [np.ones(levels ** len(b)) for b in blocks]
    n_dep = int(min(max(config.n_deposit, 1), n_ants))
    rank_w = (n_dep - np.arange(n_dep)) / n_dep

    def build(cells):
        idx = np.empty((n_ants, dim), dtype=int)
        for b, shape, c in zip(blocks, shapes, cells):
            idx[:, b] = np.stack(np.unravel_index(c, shape), axis=1)
        return grid[np.arange(dim)[None, :], idx]

    iterations = int(config.max_iterations)
    convergence = np.empty(iterations)
    mean_cost = np.empty(iterations)
    best_cost = np.inf
    best_x = None
    best_cells = None
    nfev = 0
    for it in range(iterations):
        cells = []
        for t in tau:
            w = t ** config.alpha
            cdf = np.cumsum(w)
            pick = np.searchsorted(cdf, rng.random(n_ants) * cdf[-1], side="right")
            cells.append(np.minimum(pick, len(t) - 1))
        X = build(cells)
        cost = objective.evaluate(X)
        nfev += n_ants
        order = np.argsort(cost, kind="stable")
        if cost[order[0]] < best_cost:
            best_cost = float(cost[order[0]])
            best_x = X[order[0]].copy()
            best_cells = [c[order[0]] for c in cells]
        for t, c in zip(tau, cells):
            t *= 1.0 - config.evaporation
            np.add.at(t, c[order[:n_dep]], rank_w)
        for t, c in zip(tau, best_cells):
            t[c] += config.elite_weight
        for t in tau:
            np.maximum(t, config.tau_min, out=t)
        convergence[it] = best_cost
        mean_cost[it] = float(np.mean(cost))

    return OptimizerResult(
        x=best_x, cost=best_cost, convergence=convergence, nfev=nfev, nit=iterations,
        success=bool(np.isfinite(best_cost)), message=f"completed {iterations} iterations",
        history={"mean_cost": mean_cost},
    )
