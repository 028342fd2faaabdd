"""Registry of path-planning optimisers.

``OPTIMIZERS[name] = (minimize, Config)`` where ``minimize(objective, config,
rng) -> OptimizerResult`` follows the contract in :mod:`.base`.  Use
:func:`get_optimizer` to look a name up; unknown names raise ``ValueError``
listing the valid ones.
"""
from __future__ import annotations

import importlib
from typing import Callable, Dict, Tuple

from .base import Objective, OptimizerResult

__all__ = ["OPTIMIZERS", "Objective", "OptimizerResult", "get_optimizer", "available"]

# Registry order is the paper's presentation order: the proposed method first,
# then its ablations, then the baselines.
_MODULES = {
    "hamt_aisl_pso": "hamt_aisl_pso",
    "damt_pso": "damt_pso",
    "aisl_pso": "aisl_pso",
    "pso": "pso",
    "ga": "ga",
    "aco": "aco",
}

OPTIMIZERS: Dict[str, Tuple[Callable, type]] = {}
for _name, _module in _MODULES.items():
    try:
        _mod = importlib.import_module(f".{_module}", __name__)
    except ModuleNotFoundError as exc:
        # Modules written by a parallel engineer may not exist yet; any other
        # import error inside an existing module must still surface.
        if exc.name != f"{__name__}.{_module}":
            raise
        continue
    OPTIMIZERS[_name] = (_mod.minimize, _mod.Config)


def available() -> Tuple[str, ...]:
    """Names of the registered optimisers."""
    return tuple(OPTIMIZERS)


def get_optimizer(name: str) -> Tuple[Callable, type]:
    """Return ``(minimize, Config)`` for ``name`` (case-insensitive).

    Raises
    ------
    ValueError
        If ``name`` is not registered; the message lists the valid names.
    """
    key = str(name).strip().lower()
    if key not in OPTIMIZERS:
        raise ValueError(
            f"unknown optimizer {name!r}; valid names: {', '.join(OPTIMIZERS)}"
        )
    return OPTIMIZERS[key]
