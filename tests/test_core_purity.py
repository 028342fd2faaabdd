"""Every core module of every package imports with no ROS module available (GUIDE section 3).

The packages come from the workspace overlay (a symlink install: the source files), so the
subprocess needs no path of its own.
"""
from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src'
# The ROS side of each package besides its nodes (``*_node``): quad_util's kit itself (its CDR
# readers are pure) and the planner's service client. quad_bringup has none at import time:
# the recorder node and the orchestrator's probe import rclpy only when they run.
ROS_MODULES = {'quad_util': {'params', 'qos', 'executor', 'node'}, 'quad_planner': {'plan_client'}}
# Modules that must be among the pure ones (so a rename cannot silently shrink the check).
EXPECTED = {
    'quad_util': {'quad_util.cdr', 'quad_util.cli', 'quad_util.config'},
    'quad_sim': {'quad_sim.state', 'quad_sim.vehicle', 'quad_sim.dynamics', 'quad_sim.disturbance',
                 'quad_sim.lockstep', 'quad_sim.odometry'},
    'quad_control': {'quad_control.pid', 'quad_control.lqr', 'quad_control.ladrc', 'quad_control.scenario'},
    'quad_planner': {'quad_planner.planning', 'quad_planner.cost', 'quad_planner.optimizers.hamt_aisl_pso'},
    'quad_bringup': {'quad_bringup.scenario', 'quad_bringup.paths', 'quad_bringup.mcap_schema',
                     'quad_bringup.recorder.mcap_writer', 'quad_bringup.recorder.status',
                     'quad_bringup.recorder.sample', 'quad_bringup.recorder.node', 'quad_bringup.recorder.bag',
                     'quad_bringup.figures',
                     'quad_bringup.rerun.decoder', 'quad_bringup.rerun.run_data',
                     'quad_bringup.rerun.convert', 'quad_bringup.rerun.blueprint', 'quad_bringup.mission'},
    'quad_campaign': {'quad_campaign.spec', 'quad_campaign.trials', 'quad_campaign.engine',
                      'quad_campaign.results', 'quad_campaign.figures', 'quad_campaign.cli'},
}
BLOCKED = ['rclpy', 'rclpy.node', 'rcl_interfaces', 'ament_index_python', 'quad_msgs', 'geometry_msgs',
           'nav_msgs', 'std_msgs', 'rosgraph_msgs', 'visualization_msgs', 'std_srvs', 'builtin_interfaces',
           'diagnostic_msgs']


def core_modules(package: str) -> list[str]:
    root = SRC / package / package
    ros = ROS_MODULES.get(package, set())
    names = [package]
    for info in pkgutil.walk_packages([str(root)], prefix=f'{package}.'):
        relative = info.name[len(package) + 1:]
        if not relative.rsplit('.', 1)[-1].endswith('_node') and relative not in ros:
            names.append(info.name)
    return names


@pytest.mark.parametrize('package', sorted(EXPECTED))
def test_core_imports_without_ros(package):
    modules = core_modules(package)
    assert EXPECTED[package] <= set(modules)
    code = ('import sys, importlib\n'
            + ''.join(f'sys.modules[{name!r}] = None\n' for name in BLOCKED)
            + ''.join(f'importlib.import_module({m!r})\n' for m in modules)
            + 'loaded = sorted(m for m in sys.modules if m.split(".")[0] in {"rclpy", "rcl_interfaces"}'
              ' and sys.modules[m] is not None)\n'
            + 'assert not loaded, loaded\n'
            + 'print("ok")\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'ok'


def test_the_ros_side_really_needs_ros():
    # Guards the test above: the modules it leaves out fail under the same blocking.
    code = ('import sys\n' + ''.join(f'sys.modules[{name!r}] = None\n' for name in BLOCKED)
            + 'import quad_util.params\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and 'rcl_interfaces' in out.stderr
