"""Where quad_bringup's share files are: mission scenarios, tracking scenarios, Rerun layouts.

``share_directory()`` is ``share/quad_bringup`` of the ament index (ament_index_python's
``get_package_share_directory``, as any ROS 2 package finds its files). Without a usable index
(ament_index_python missing, AMENT_PREFIX_PATH unset or without quad_bringup) it falls back to
the source tree beside this module (``ros2_ws/src/quad_bringup``) and then to the install prefix
this module sits in, so the pure parts work without any ROS package.

Layout of the share folder (the same in the source tree):
  scenarios/*.yaml            mission scenarios (quad_bringup.scenario format)
  scenarios/tracking/*.yaml   tracking scenarios (quad_control.scenario format)
  rerun/quadstack.rbl         Rerun layout for Rerun's own MCAP importer
"""
from __future__ import annotations

from pathlib import Path

PACKAGE = 'quad_bringup'
_MODULE_DIR = Path(__file__).resolve().parent


def _from_ament_index() -> Path | None:
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (LookupError, OSError, ValueError):   # not indexed, or AMENT_PREFIX_PATH unset
        return None


def _candidates() -> list[Path]:
    found = _from_ament_index()
    candidates = [] if found is None else [found]
    candidates.append(_MODULE_DIR.parent)           # source tree: ros2_ws/src/quad_bringup
    prefix = _MODULE_DIR
    for _ in range(5):                              # <prefix>/lib/pythonX.Y/site-packages/quad_bringup
        prefix = prefix.parent
        candidates.append(prefix / 'share' / PACKAGE)
    return candidates


def share_directory() -> Path:
    """The package's share folder (see the module doc); FileNotFoundError naming what was searched."""
    candidates = _candidates()
    for candidate in candidates:
        if (candidate / 'scenarios').is_dir():
            return candidate
    raise FileNotFoundError(f'{PACKAGE} share folder not found; searched '
                            f'{", ".join(str(c) for c in candidates)} (run scripts/setup.sh to build it)')


def share_file(*parts: str) -> Path:
    """``share/quad_bringup/<parts>``; FileNotFoundError if it does not exist."""
    path = share_directory().joinpath(*parts)
    if not path.is_file():
        raise FileNotFoundError(f'{PACKAGE}: {"/".join(parts)} not found in {share_directory()}')
    return path


def scenario_directory() -> Path:
    """Mission scenarios: ``share/quad_bringup/scenarios``."""
    return share_directory() / 'scenarios'


def tracking_scenario(name: str = 'paper_spiral') -> Path:
    """A tracking scenario, ``share/quad_bringup/scenarios/tracking/<name>.yaml`` (the format of
    quad_control.scenario: the paper's Table 4 experiment is ``paper_spiral``)."""
    return share_file('scenarios', 'tracking', f'{name}.yaml')


def rerun_layout(name: str = 'quadstack.rbl') -> Path:
    """A shipped Rerun blueprint, ``share/quad_bringup/rerun/<name>``."""
    return share_file('rerun', name)


def source_directory() -> Path | None:
    """``ros2_ws/src/quad_bringup`` when this module runs from the source tree (a symlink
    install does), else None; where the shipped files are regenerated."""
    root = _MODULE_DIR.parent
    return root if (root / 'package.xml').is_file() and (root / 'scenarios').is_dir() else None
