"""Every core module of every package imports with no ROS module available (GUIDE section 3)."""
from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src'
# The ROS side of each package: nodes, the parameter helper they share, the service client.
ROS_MODULES = {'ros_support', 'plan_client'}
BLOCKED = ['rclpy', 'rclpy.node', 'rcl_interfaces', 'ament_index_python', 'quad_msgs', 'geometry_msgs',
           'nav_msgs', 'std_msgs', 'rosgraph_msgs', 'visualization_msgs', 'std_srvs', 'builtin_interfaces']


def core_modules(package: str) -> list[str]:
    root = SRC / package / package
    names = []
    for info in pkgutil.walk_packages([str(root)], prefix=f'{package}.'):
        leaf = info.name.rsplit('.', 1)[-1]
        if not leaf.endswith('_node') and leaf not in ROS_MODULES:
            names.append(info.name)
    return names


@pytest.mark.parametrize('package', ['quad_sim', 'quad_control', 'quad_planner', 'quad_campaign'])
def test_core_imports_without_ros(package):
    modules = core_modules(package)
    assert len(modules) >= 4
    paths = [str(SRC / p) for p in ('quad_sim', 'quad_control', 'quad_planner', 'quad_campaign')]
    code = ('import sys, importlib\n'
            f'sys.path[:0] = {paths!r}\n'
            + ''.join(f'sys.modules[{name!r}] = None\n' for name in BLOCKED)
            + ''.join(f'importlib.import_module({m!r})\n' for m in modules)
            + 'print("ok")\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
