"""Make quad_control and quad_sim importable from a source checkout (no install needed)."""
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
_PKG_ROOT = os.path.dirname(_HERE)
_SIM_ROOT = os.path.join(os.path.dirname(_PKG_ROOT), "quad_sim")
for _path in (_SIM_ROOT, _PKG_ROOT):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def package_roots():
    """(quad_sim root, quad_control root) for subprocesses."""
    return _SIM_ROOT, _PKG_ROOT
