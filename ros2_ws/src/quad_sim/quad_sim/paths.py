"""Locate the package's config/ files from a source checkout or a colcon/ament install.

Kept free of ament_index_python so the core imports without any ROS module.
"""
from __future__ import annotations

import os

_PKG_DIR = os.path.dirname(os.path.abspath(__file__))


def config_path(name: str) -> str:
    """Absolute path of ``config/<name>`` of quad_sim.

    Looks beside the package (source tree: quad_sim/config) and then in the install prefix
    (``<prefix>/share/quad_sim/config``, reached from ``<prefix>/lib/pythonX.Y/site-packages``).
    Raises FileNotFoundError listing the places searched.
    """
    candidates = [os.path.join(os.path.dirname(_PKG_DIR), "config", name)]
    prefix = _PKG_DIR
    for _ in range(5):
        prefix = os.path.dirname(prefix)
        candidates.append(os.path.join(prefix, "share", "quad_sim", "config", name))
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise FileNotFoundError(f"quad_sim config file {name!r} not found; searched {candidates}")
