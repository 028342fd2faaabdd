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
