"""The shipped scenario files, found in the package's share folder (or the source tree)."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from quad_bringup import paths
from quad_bringup.scenario import ScenarioError, available_scenarios, load
from quad_control.scenario import SCENARIO_KEYS, load_scenario


@pytest.mark.parametrize('name', ['paper_spiral', 'planned_mission', 'smoke', 'three_vehicles'])
def test_bundled_scenarios_load(name):
    assert name in available_scenarios()
    scenario = load(name)
    assert scenario.controller == 'ladrc' and scenario.name == name


def test_unknown_scenario_names_the_bundled_ones():
    with pytest.raises(ScenarioError, match='bundled: paper_spiral, planned_mission, smoke, three_vehicles'):
        load('no_such_scenario')


def test_mission_paper_spiral_flies_the_tracking_scenario_file():
    mission = load('paper_spiral')
    tracking = load_scenario(paths.tracking_scenario('paper_spiral'))
    assert mission.tracking.spiral == tracking.spiral
    assert mission.tracking.pulses == tracking.pulses
    assert mission.tracking.vehicle == tracking.vehicle


def test_paper_scenario_loads():
    sc = load_scenario(paths.tracking_scenario('paper_spiral'))
    assert sc.vehicle.mass_scale > 1.0 and sc.vehicle.inertia_scale > 1.0
    assert sc.control_rate_hz == 250.0
    assert len(sc.pulses) == 4
    # Pulses on roll, pitch and yaw, all inside the flight.
    axes = np.array([np.abs(p.torque) > 0 for p in sc.pulses]).any(axis=0)
    assert axes.all()
    assert all(0.0 < p.start and p.end < sc.spiral.duration for p in sc.pulses)
    ref = sc.reference()
    np.testing.assert_allclose(ref(0.0).position, [5.0, 0.0, 3.0])
    sim = sc.simulator(ref)
    np.testing.assert_allclose(sim.state.position, [5.0, 0.0, 3.0])


def test_keys_are_documented_in_the_tracking_file():
    text = paths.tracking_scenario('paper_spiral').read_text(encoding='utf-8')
    header = ''.join(line for line in text.splitlines(True) if line.startswith('#'))
    for key in SCENARIO_KEYS:
        assert f'{key}:' in header
    assert set(yaml.safe_load(text)) == set(SCENARIO_KEYS)


def test_share_folder_comes_from_the_ament_index():
    from ament_index_python.packages import get_package_share_directory

    share = paths.share_directory()
    assert share == paths.Path(get_package_share_directory('quad_bringup'))
    for path in (paths.tracking_scenario(), paths.rerun_layout(), paths.scenario_directory() / 'smoke.yaml'):
        assert path.is_file() and share in path.parents
    with pytest.raises(FileNotFoundError, match='nothing.yaml'):
        paths.tracking_scenario('nothing')


def test_without_ros_the_source_tree_is_used():
    code = ("import sys\n"
            "sys.modules['ament_index_python'] = None\n"
            "sys.modules['ament_index_python.packages'] = None\n"
            "from quad_bringup import paths\n"
            "from quad_bringup.scenario import load\n"
            "print(paths.share_directory())\n"
            "print(load('paper_spiral').tracking.spiral.radius)\n")
    env = {k: v for k, v in os.environ.items() if k != 'AMENT_PREFIX_PATH'}
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0, out.stderr
    share, radius = out.stdout.split()
    assert share == str(paths.source_directory()) and float(radius) == 5.0


@pytest.mark.parametrize('switch, message', [
    ('[{time: 1.0, to: mpc}]', "must be one of ladrc, lqr, pid"),
    ('[{time: 2.0, to: lqr}, {time: 1.0, to: pid}]', 'times must increase'),
    ('[{time: -1.0, to: lqr}]', 'finite and >= 0'),
    ('[{time: 1.0}]', "missing ['to']"),
    ('[{time: 1.0, to: lqr, at: 3}]', "unknown field(s) ['at']"),
    ('{time: 1.0, to: lqr}', 'expected a list'),
])
def test_switch_schedules_are_validated(tmp_path, switch, message):
    path = tmp_path / 'switching.yaml'
    path.write_text(f'tracking: {{spiral: {{duration: 4.0, ramp_time: 1.0}}}}\nswitch: {switch}\n')
    with pytest.raises(ScenarioError, match=re.escape(message)):
        load(str(path))


def test_a_switch_schedule_becomes_the_controller_parameter(tmp_path):
    path = tmp_path / 'switching.yaml'
    path.write_text('tracking: {spiral: {duration: 4.0, ramp_time: 1.0}}\n'
                    'switch: [{time: 1.5, to: lqr}, {time: 3, to: pid}]\n')
    scenario = load(str(path))
    assert scenario.switch == ((1.5, 'lqr'), (3.0, 'pid'))
    assert scenario.switch_schedule == '1.5:lqr, 3.0:pid'


def test_a_vehicles_list_gives_each_vehicle_its_own_plant_and_plan():
    scenario = load('three_vehicles')
    uav1, uav2, uav3 = scenario.vehicles
    assert [v.name for v in scenario.vehicles] == ['uav1', 'uav2', 'uav3']
    assert [v.controller for v in scenario.vehicles] == ['pid', 'lqr', 'ladrc']
    assert [v.departure for v in scenario.vehicles] == [0.0, 4.0, 8.0]
    assert uav2.start == (20.0, 30.0, 5.0) and uav1.start is None and uav1.seed is None
    assert uav3.vehicle.mass_scale == 1.3 and uav3.vehicle.inertia_scale == 1.15
    assert uav1.vehicle == scenario.tracking.vehicle and uav1.pulses == scenario.tracking.pulses
    assert [p.start for p in uav3.pulses] == [14.0]


def test_numbered_vehicles_for_the_command_line():
    from quad_bringup.scenario import numbered_vehicles
    planned = numbered_vehicles(load('planned_mission'), 3, departure_spacing=2.5)
    assert [(v.name, v.departure) for v in planned.vehicles] == [('uav1', 0.0), ('uav2', 2.5), ('uav3', 5.0)]
    spiral = numbered_vehicles(load('smoke'), 2)
    assert [v.offset for v in spiral.vehicles] == [(0.0, 0.0, 0.0), (0.0, 6.0, 0.0)]
    with pytest.raises(ScenarioError, match='planned missions'):
        numbered_vehicles(load('smoke'), 2, departure_spacing=1.0)
    with pytest.raises(ScenarioError, match='lists its own vehicles'):
        numbered_vehicles(load('three_vehicles'), 2)


@pytest.mark.parametrize('vehicles, message', [
    ([{'name': 'uav1'}, {'name': 'uav1'}], 'used twice'),
    ([{'name': '1uav'}], 'not a ROS namespace'),
    ([{'controller': 'pid'}], 'needs a name'),
    ([{'name': 'uav1', 'offset': [1, 0, 0]}], 'only for a spiral mission'),
    ([{'name': 'uav1', 'departure': -1}], 'departure'),
    ([{'name': 'uav1', 'vehicle': {'mass_scael': 1.2}}], 'mass_scael'),
    ([{'name': 'uav1', 'vehicle': {'mass_scale': -1.0}}], 'mass_scale'),
    ([{'name': 'uav1', 'wings': 2}], 'wings'),
    ([], 'non-empty list'),
])
def test_bad_vehicle_lists_are_refused_naming_the_field(tmp_path, vehicles, message):
    data = yaml.safe_load(open(paths.scenario_directory() / 'three_vehicles.yaml'))
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump({**data, 'vehicles': vehicles}))
    with pytest.raises(ScenarioError, match=message):
        load(str(path))
