"""Shared contract of every optimiser in ``quad_planner.optimizers``.

An optimiser minimises a box-bounded :class:`Objective` that is evaluated for a
whole population at once, and returns an :class:`OptimizerResult`.  Every
optimiser module exposes

* ``Config`` -- a frozen dataclass whose defaults are the paper's budget
  (``max_iterations`` = MaxIt / MaxGen, ``population_size`` = nPop / ants);
* ``minimize(objective, config, rng) -> OptimizerResult``.

Conventions
-----------
* Minimisation.  Costs are finite floats: infeasible points get a large but
  finite penalty that dominates every feasible cost, so that ``<`` comparisons
  and arithmetic (means, selection probabilities) stay well defined.
* ``rng`` is a :class:`numpy.random.Generator`; it is the only source of
  randomness, so the same seed gives the same result.
* ``convergence[k]`` is the best cost found after iteration ``k`` (the initial
  population counts as part of iteration 0); ``len(convergence) == nit``.
* ``nfev`` counts single-point evaluations (one call on an ``(N, dim)`` batch
  adds ``N``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Objective", "OptimizerResult", "clip_to_bounds", "uniform_population"]


@runtime_checkable
class Objective(Protocol):
    """A box-bounded minimisation problem evaluated for a whole swarm at once.

    Attributes
    ----------
    dim : int
        Number of decision variables.
    lower, upper : np.ndarray, shape (dim,)
        Inclusive box bounds, ``lower < upper`` element-wise.
    """

    dim: int
    lower: np.ndarray
    upper: np.ndarray

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Costs of the rows of ``X`` (shape ``(N, dim)``) as an array ``(N,)``.

        Must be vectorised (no Python loop over rows) and return finite values;
        infeasible rows get a finite penalty that dominates feasible costs.
        """
        ...


@dataclass
class OptimizerResult:
    """Outcome of one optimiser run, shaped like ``scipy.optimize.OptimizeResult``.

    Attributes
    ----------
    x : np.ndarray, shape (dim,)
        Best decision vector found.
    cost : float
        Objective value at ``x``.
    convergence : np.ndarray, shape (nit,)
        Best cost after each iteration (non-increasing).
    nfev : int
        Single-point objective evaluations used.
    nit : int
        Iterations (generations) performed.
    success : bool
        True if the run completed and ``cost`` is finite.  Whether the decoded
        path is collision-free is judged by the planner, not here.
    message : str
        Human-readable termination reason.
    history : dict
        Optional algorithm-specific extras (e.g. topology choices per
        iteration, mean cost per iteration).
    """

    x: np.ndarray
    cost: float
    convergence: np.ndarray
    nfev: int
    nit: int
    success: bool
    message: str
    history: dict = field(default_factory=dict)


def clip_to_bounds(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Project rows of ``X`` onto the box ``[lower, upper]`` (returns a new array)."""
    return np.clip(X, lower, upper)


def uniform_population(objective: Objective, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points drawn uniformly in the objective's box, shape ``(n, dim)``."""
    lower = np.asarray(objective.lower, dtype=float)
    upper = np.asarray(objective.upper, dtype=float)
    return lower + rng.random((n, objective.dim)) * (upper - lower)
