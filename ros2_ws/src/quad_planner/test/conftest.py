"""Make ``import quad_planner`` work from a source checkout without installing.

Inserts the package root (the directory holding ``quad_planner/``) at the
front of ``sys.path``, so the tests exercise this tree even if another copy
is installed.
"""
import sys
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
if str(PACKAGE_ROOT) not in sys.path:
    sys.path.insert(0, str(PACKAGE_ROOT))
