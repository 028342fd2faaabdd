"""Real-coded genetic algorithm (baseline of paper Section 5.2).

Generational GA on the box: tournament selection, simulated binary crossover
(SBX, Deb & Agrawal) and polynomial mutation, both kept inside the bounds, and
elitism (the best ``n_elite`` individuals survive unchanged, replacing the worst
children). Like every optimiser here, the initial population is iteration 0 and each
later generation evaluates ``population_size`` children, so a run costs exactly
population_size * max_iterations evaluations.
Paper budget (Table 3): MaxGen = 50, PopSize = 120.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Objective, OptimizerResult, uniform_population

__all__ = ["Config", "minimize"]


@dataclass(frozen=True)
class Config:
    """GA settings.

    max_iterations: generations (MaxGen).
    population_size: individuals (PopSize).
    tournament_size: contestants per selection.
    crossover_rate: probability that a parent pair is recombined.
    sbx_eta: SBX distribution index (larger = children closer to parents).
    mutation_rate: per-gene mutation probability; ``None`` means 1 / dim.
    mutation_eta: polynomial mutation distribution index.
    n_elite: best individuals copied to the next generation.
    """

    max_iterations: int = 50
    population_size: int = 120
    tournament_size: int = 3
    crossover_rate: float = 0.9
    sbx_eta: float = 15.0
    mutation_rate: float | None = None
    mutation_eta: float = 20.0
    n_elite: int = 2


def _tournament(cost: np.ndarray, n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    contestants = rng.integers(0, len(cost), size=(n, size))
    winner = np.argmin(cost[contestants], axis=1)
    return contestants[np.arange(n), winner]


def _sbx(p1, p2, lower, upper, eta, rate, rng):
    """Bounded SBX: children of parent rows ``p1``, ``p2`` (same shape)."""
    n, dim = p1.shape
    lo_par = np.minimum(p1, p2)
    hi_par = np.maximum(p1, p2)
    span = hi_par - lo_par
    u = rng.random((n, dim))
    swap = rng.random((n, dim)) < 0.5
    cross_pair = rng.random((n, 1)) < rate
    gene_ok = rng.random((n, dim)) < 0.5  # each gene recombined with probability 1/2
    valid = span > 1e-14
    safe_span = np.where(valid, span, 1.0)

    def spread(bound_gap):
        beta = 1.0 + 2.0 * bound_gap / safe_span
        alpha = 2.0 - beta ** (-(eta + 1.0))
        low = u <= 1.0 / alpha
        return np.where(low, (u * alpha) ** (1.0 / (eta + 1.0)),
                        (1.0 / np.maximum(2.0 - u * alpha, 1e-300)) ** (1.0 / (eta + 1.0)))

    beta_lo = spread(lo_par - lower)
    beta_hi = spread(upper - hi_par)
    c1 = 0.5 * ((lo_par + hi_par) - beta_lo * span)
    c2 = 0.5 * ((lo_par + hi_par) + beta_hi * span)
    c1 = np.clip(c1, lower, upper)
    c2 = np.clip(c2, lower, upper)
    a, b = np.where(swap, c2, c1), np.where(swap, c1, c2)
    use = cross_pair & gene_ok & valid
    return np.where(use, a, p1), np.where(use, b, p2)


def _polynomial_mutation(x, lower, upper, eta, rate, rng):
    """Bounded polynomial mutation (Deb), each gene with probability ``rate``."""
    width = upper - lower
    delta1 = (x - lower) / width
    delta2 = (upper - x) / width
    u = rng.random(x.shape)
    power = 1.0 / (eta + 1.0)
    low = u < 0.5
    xy_low = 1.0 - delta1
    xy_high = 1.0 - delta2
    val_low = 2.0 * u + (1.0 - 2.0 * u) * xy_low ** (eta + 1.0)
    val_high = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * xy_high ** (eta + 1.0)
    deltaq = np.where(low, val_low**power - 1.0, 1.0 - val_high**power)
    mutate = rng.random(x.shape) < rate
    return np.clip(np.where(mutate, x + deltaq * width, x), lower, upper)


def minimize(objective: Objective, config: Config, rng: np.random.Generator) -> OptimizerResult:
    """Minimise ``objective`` with the real-coded GA; see :mod:`.base` for the contract."""
    lower = np.asarray(objective.lower, dtype=float)
    upper = np.asarray(objective.upper, dtype=float)
    n = int(config.population_size)
    dim = int(objective.dim)
    n_elite = int(min(max(config.n_elite, 0), n - 1))
    mut_rate = (1.0 / dim) if config.mutation_rate is None else float(config.mutation_rate)

    pop = uniform_population(objective, n, rng)
    cost = objective.evaluate(pop)
    nfev = n
    n_pairs = (n + 1) // 2

    generations = int(config.max_iterations)
    convergence = np.empty(generations)
    mean_cost = np.empty(generations)
    best_idx = int(np.argmin(cost))
    best_x, best_cost = pop[best_idx].copy(), float(cost[best_idx])
    convergence[0], mean_cost[0] = best_cost, float(np.mean(cost))
    for gen in range(1, generations):
        parents = _tournament(cost, 2 * n_pairs, config.tournament_size, rng)
        p1, p2 = pop[parents[:n_pairs]], pop[parents[n_pairs:]]
        c1, c2 = _sbx(p1, p2, lower, upper, config.sbx_eta, config.crossover_rate, rng)
        children = np.concatenate([c1, c2])[:n]
        children = _polynomial_mutation(children, lower, upper, config.mutation_eta, mut_rate, rng)
        child_cost = objective.evaluate(children)
        nfev += n

        # Elites plus the best children: the n_elite worst children make room for the elites.
        elite = np.argsort(cost, kind="stable")[:n_elite]
        pool = np.concatenate([pop[elite], children])
        pool_cost = np.concatenate([cost[elite], child_cost])
        keep = np.argsort(pool_cost, kind="stable")[:n]
        pop, cost = pool[keep], pool_cost[keep]
        best_idx = int(np.argmin(cost))
        if cost[best_idx] < best_cost:
            best_x, best_cost = pop[best_idx].copy(), float(cost[best_idx])
        convergence[gen] = best_cost
        mean_cost[gen] = float(np.mean(cost))

    return OptimizerResult(
        x=best_x, cost=best_cost, convergence=convergence, nfev=nfev, nit=generations,
        success=bool(np.isfinite(best_cost)), message=f"completed {generations} generations",
        history={"mean_cost": mean_cost},
    )
