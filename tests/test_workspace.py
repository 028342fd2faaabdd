"""The workspace is laid out like a normal ROS 2 workspace: shared kit, bringup, thin scripts."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'


def exec_depends(package: str) -> set[str]:
    tree = ET.parse(SRC / package / 'package.xml')
    return {e.text for e in tree.getroot().iter('exec_depend')}


def test_nodes_share_one_definition_of_each_qos_profile():
    from quad_control import controller_node
    from quad_planner import planner_node
    from quad_sim import plant_node
    from quad_util import qos

    assert plant_node.STREAM_QOS is controller_node.STREAM_QOS is qos.STREAM_QOS
    assert plant_node.LOCKSTEP_QOS is controller_node.LOCKSTEP_QOS is qos.LOCKSTEP_QOS
    assert planner_node.LATCHED_QOS is controller_node.LATCHED_QOS is qos.LATCHED_QOS
    assert plant_node.TF_QOS is qos.TF_QOS and plant_node.TF_STATIC_QOS is qos.TF_STATIC_QOS
    # No node builds a profile of its own.
    for module in (plant_node, controller_node, planner_node):
        assert 'QoSProfile(' not in Path(module.__file__).read_text(), module.__name__


def test_ros_helpers_come_from_quad_util():
    assert not (SRC / 'quad_sim' / 'quad_sim' / 'ros_support.py').exists()
    assert not (SRC / 'quad_sim' / 'quad_sim' / 'cdr.py').exists()
    for package in ('quad_sim', 'quad_control', 'quad_planner'):
        assert 'quad_util' in exec_depends(package), package
    # The planner needs nothing of the simulator; the controller only its core (vehicle, state).
    assert 'quad_sim' not in exec_depends('quad_planner')


def test_no_sys_path_insertions():
    """After `source scripts/env.sh` everything imports from the overlay; no file edits the import path."""
    pattern = 'sys.' + 'path'      # spelled apart so this file does not match itself
    offenders = []
    for folder in ('scripts', 'bench', 'tests', 'ros2_ws/src'):
        for path in sorted((ROOT / folder).rglob('*')):
            if path.is_file() and (path.suffix == '.py' or path.parent.name == 'ros2cli'):
                text = path.read_text(errors='replace')
                offenders += [f'{path.relative_to(ROOT)}:{i}' for i, line in enumerate(text.splitlines(), 1)
                              if pattern in line]
    assert offenders == []


def test_scripts_keeps_only_entry_points_and_environment():
    assert sorted(p.name for p in (ROOT / 'scripts').iterdir() if p.name != '__pycache__') == [
        'env.sh', 'env_common.sh', 'fix_wheel_cmake.py', 'lock_requirements.sh', 'ros2cli',
        'run_campaign.sh', 'run_mission.sh', 'setup.sh', 'test.sh']


def test_bringup_installs_its_executables_and_share_files():
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    lib = Path(get_package_prefix('quad_bringup')) / 'lib' / 'quad_bringup'
    assert sorted(p.name for p in lib.iterdir()) == ['mission', 'recorder', 'replay']
    share = Path(get_package_share_directory('quad_bringup'))
    for name in ('scenarios/smoke.yaml', 'scenarios/planned_mission.yaml', 'scenarios/paper_spiral.yaml',
                 'scenarios/tracking/paper_spiral.yaml', 'rerun/quadstack.rbl'):
        assert (share / name).is_file(), name
