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
    return package_config_path(_PKG_DIR, name)


def package_config_path(package_dir: str, name: str) -> str:
    """``config/<name>`` of the ament_python package whose module folder is ``package_dir``
    (``os.path.dirname(__file__)`` of its ``__init__``), the way :func:`config_path` finds
    quad_sim's: beside the package, then ``<prefix>/share/<package>/config``."""
    package = os.path.basename(package_dir)
    candidates = [os.path.join(os.path.dirname(package_dir), "config", name)]
    prefix = package_dir
    for _ in range(5):
        prefix = os.path.dirname(prefix)
        candidates.append(os.path.join(prefix, "share", package, "config", name))
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise FileNotFoundError(f"{package} config file {name!r} not found; searched {candidates}")
