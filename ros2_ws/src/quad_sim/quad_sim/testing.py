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


def odom_row(msg) -> tuple:
    """A nav_msgs/Odometry as one row: (stamp ns, position m, quaternion [x, y, z, w], body
    velocity m/s, body rates rad/s), every float as published, for bit-for-bit comparisons."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    return (stamp, p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z)
