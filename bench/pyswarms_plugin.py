"""pyswarms' GlobalBestPSO as a quad_planner optimiser plug-in (the benchmarks' outside baseline).

Importing this module registers ``pyswarms_gbest`` (c1 = c2 = 1.5, w = 0.7, 120 particles x 50
iterations: the standard PSO budget) and ``pyswarms_gbest_eq`` (180 particles: HAMT-AISL-PSO's
budget, "equal budget") in ``quad_planner.optimizers.OPTIMIZERS`` of the importing process, so a
campaign's plan trial names them ``pyswarms_plugin:pyswarms_gbest`` and the worker that runs the
trial imports and registers them (this folder on its PYTHONPATH: ``planner_trials``).
pyswarms itself is optional (requirements-bench.txt) and imported at the first plan.
"""
from __future__ import annotations

import atexit
import dataclasses
import os
import tempfile

import numpy as np

from quad_planner.optimizers import OPTIMIZERS
from quad_planner.optimizers.base import OptimizerResult


@dataclasses.dataclass(frozen=True)
class PyswarmsConfig:
    """pyswarms GlobalBestPSO settings; defaults = the brief's "default-ish" options."""

    max_iterations: int = 50
    population_size: int = 120
    c1: float = 1.5
    c2: float = 1.5
    w: float = 0.7


@dataclasses.dataclass(frozen=True)
class PyswarmsEqualBudgetConfig(PyswarmsConfig):
    """The same, with HAMT-AISL-PSO's population (equal evaluation budget)."""

    population_size: int = 180


_PYSWARMS_LOG_CFG = None


def _quiet_pyswarms():
    """Point pyswarms' reporter at a null logging config.

    By default pyswarms (already at import) writes ``report.log`` into the current
    directory and installs root handlers; its documented ``LOG_CFG`` variable overrides
    that, so this must run before the first ``import pyswarms``.
    """
    global _PYSWARMS_LOG_CFG
    if _PYSWARMS_LOG_CFG is None:
        fd, path = tempfile.mkstemp(prefix="pyswarms_log_", suffix=".yaml")
        atexit.register(lambda: os.path.exists(path) and os.remove(path))
        with os.fdopen(fd, "w") as fh:
            fh.write("version: 1\ndisable_existing_loggers: false\n"
                     "handlers: {silent: {class: logging.NullHandler}}\n"
                     "loggers: {pyswarms: {handlers: [silent], level: WARNING, propagate: false}}\n")
        _PYSWARMS_LOG_CFG = path
    os.environ["LOG_CFG"] = _PYSWARMS_LOG_CFG


def pyswarms_minimize(objective, config: PyswarmsConfig, rng: np.random.Generator) -> OptimizerResult:
    """Run pyswarms' GlobalBestPSO on ``objective`` with the registry's contract."""
    _quiet_pyswarms()
    import pyswarms

    # pyswarms draws from numpy's global generator; seed it from our stream so
    # the run is reproducible from the plan seed.
    np.random.seed(int(rng.integers(0, 2**31 - 1)))
    lower = np.asarray(objective.lower, float)
    upper = np.asarray(objective.upper, float)
    opt = pyswarms.single.GlobalBestPSO(
        n_particles=config.population_size, dimensions=objective.dim,
        options={"c1": config.c1, "c2": config.c2, "w": config.w}, bounds=(lower, upper))
    cost, pos = opt.optimize(objective.evaluate, iters=config.max_iterations, verbose=False)
    conv = np.minimum.accumulate(np.asarray(opt.cost_history, dtype=float))
    return OptimizerResult(x=np.asarray(pos, float), cost=float(cost), convergence=conv,
                           nfev=config.population_size * config.max_iterations, nit=config.max_iterations,
                           success=bool(np.isfinite(cost)), message="pyswarms GlobalBestPSO finished")


OPTIMIZERS.setdefault("pyswarms_gbest", (pyswarms_minimize, PyswarmsConfig))
OPTIMIZERS.setdefault("pyswarms_gbest_eq", (pyswarms_minimize, PyswarmsEqualBudgetConfig))
