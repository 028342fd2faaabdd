"""Helpers for the packages' tests (no ROS)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np


def compiled_and_interpreted(script: str, out_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """Run ``script`` (Python source saving an array to ``sys.argv[1]``) twice in fresh
    interpreters, with numba compiling and with ``NUMBA_DISABLE_JIT=1``; returns both arrays.

    The compiled kernels must be the same IEEE arithmetic as the Python they are written in.
    """
    runs = []
    for name, disable in (('compiled', '0'), ('interpreted', '1')):
        out = Path(out_dir) / f'{name}.npy'
        subprocess.run([sys.executable, '-c', script, str(out)], check=True, timeout=120,
                       env=dict(os.environ, NUMBA_DISABLE_JIT=disable))
        runs.append(np.load(out))
    return runs[0], runs[1]
