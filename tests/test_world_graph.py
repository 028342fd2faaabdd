"""The world node through ROS: several vehicles on one /clock, in lockstep, independent plants.

Real processes: one ``world`` (or ``plant``) process and one controller process per vehicle.
"""
from __future__ import annotations

import numpy as np
import pytest
from quad_bringup.waiting import call, set_parameter, spin_until, wait_for
from quad_sim.testing import odom_row

VEHICLES = ('uav1', 'uav2', 'uav3')
CONTROLLERS = {'uav1': 'pid', 'uav2': 'lqr', 'uav3': 'ladrc'}
START = '[5.0, 0.0, 3.0]'   # the default spiral's first point


class Watcher:
    """Odometry (one row per stamp) and the last status of every vehicle namespace."""

    def __init__(self, node, namespaces):
        from nav_msgs.msg import Odometry
        from quad_msgs.msg import SimStatus
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        self.node = node
        self.odom = {ns: {} for ns in namespaces}
        self.status = {ns: None for ns in namespaces}
        self.subscriptions = []
        for ns in namespaces:
            prefix = f'/{ns}' if ns else ''
            self.subscriptions.append(node.create_subscription(
                Odometry, f'{prefix}/odom', lambda m, ns=ns: self.odom[ns].setdefault(odom_row(m)[0], odom_row(m)),
                qos))
            self.subscriptions.append(node.create_subscription(
                SimStatus, f'{prefix}/status', lambda m, ns=ns: self.status.__setitem__(ns, m), qos))

    def rows(self, ns: str, count: int) -> np.ndarray:
        rows = self.odom[ns]
        return np.array([rows[k] for k in sorted(rows)[:count]])

    def finished(self, steps: int) -> bool:
        """Every vehicle's status says finished and its odometry of steps 0..steps came in (the
        status may be taken before the last odometry: two topics, no order between them)."""
        return all(s is not None and s.finished for s in self.status.values()) and all(
            len(rows) >= steps + 1 for rows in self.odom.values())

    def close(self) -> None:
        for sub in self.subscriptions:
            self.node.destroy_subscription(sub)


def _params_file(tmp_path, name: str, per_vehicle: dict) -> str:
    import yaml

    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({f'/{ns}/plant': {'ros__parameters': values}
                                    for ns, values in per_vehicle.items()}))
    return str(path)


def _fly_world(launch, rclpy_node, tmp_path, run: str, steps: int, per_vehicle: dict | None = None):
    """A 3-vehicle world to ``steps`` steps, one controller per vehicle; (watcher, world process)."""
    per_vehicle = per_vehicle or {}
    params = _params_file(tmp_path, run, {ns: {'initial_position': [5.0, 0.0, 3.0], **per_vehicle.get(ns, {})}
                                          for ns in VEHICLES})
    watcher = Watcher(rclpy_node, VEHICLES)
    world = launch('quad_sim', 'world', '--ros-args', '-p', f'vehicles:=[{", ".join(VEHICLES)}]',
                   '-p', f'stop_time:={steps * 0.004}', '--params-file', params, name=f'world_{run}')
    wait_for(lambda: all(rclpy_node.count_publishers(f'/{ns}/odom') == 1 for ns in VEHICLES), 30.0,
             what='the world')
    controllers = [launch('quad_control', 'controller', '--ros-args', '-r', f'__ns:=/{ns}',
                          '-p', f'controller_type:={CONTROLLERS[ns]}', name=f'controller_{ns}_{run}')
                   for ns in VEHICLES]
    spin_until(rclpy_node.executor, lambda: watcher.finished(steps), 90.0, what=f'{steps} steps of every vehicle')
    return watcher, world, controllers


def test_three_vehicles_one_clock_lockstep_and_bit_identical_reruns(launch, rclpy_node, tmp_path):
    """One /clock publisher for three vehicles; every vehicle's odometry has the same stamps;
    two runs give the same odometry bytes per vehicle; per-vehicle parameters take effect."""
    steps = 300
    runs = []
    for run in ('a', 'b'):
        watcher, world, controllers = _fly_world(
            launch, rclpy_node, tmp_path, run, steps,
            {'uav2': {'mass_scale': 1.2, 'disturbance_file': 'paper'}})
        if run == 'a':
            clocks = rclpy_node.get_publishers_info_by_topic('/clock')
            assert [(c.node_namespace, c.node_name) for c in clocks] == [('/', 'world')]
            assert 'mass 1.800 kg' in world.log_tail(40) and '3 vehicle(s)' in world.log_tail(40)
        for process in (*controllers, world):
            process.stop()
        runs.append({ns: watcher.rows(ns, steps + 1) for ns in VEHICLES})
        watcher.close()
        assert all(not watcher.status[ns].crashed for ns in VEHICLES)
    a, b = runs
    stamps = [k * 4_000_000 for k in range(steps + 1)]
    for ns in VEHICLES:
        assert a[ns].shape == (steps + 1, 14), ns
        assert a[ns][:, 0].tolist() == stamps, f'{ns}: one odometry per step, all on the world clock'
        assert np.array_equal(a[ns], b[ns]), f'{ns}: max difference {np.max(np.abs(a[ns] - b[ns]))}'
    # Independent vehicles: different controllers and parameters fly different trajectories.
    assert not np.array_equal(a['uav1'][:, 1:], a['uav3'][:, 1:])
    assert not np.array_equal(a['uav1'][:, 1:], a['uav2'][:, 1:])


def test_one_vehicle_crashing_leaves_the_others_flying(launch, rclpy_node, tmp_path):
    pulses = tmp_path / 'knock.yaml'
    pulses.write_text('pulses:\n  - {start: 0.1, duration: 0.2, torque: [6.0, 0.0, 0.0]}\n')
    steps = 250
    watcher, world, controllers = _fly_world(launch, rclpy_node, tmp_path, 'crash', steps,
                                             {'uav2': {'disturbance_file': str(pulses)}})
    assert watcher.status['uav2'].crashed, 'the knocked vehicle crashed'
    assert not watcher.status['uav1'].crashed and not watcher.status['uav3'].crashed
    for ns in VEHICLES:
        assert sorted(watcher.odom[ns])[-1] == steps * 4_000_000, f'{ns} reached the end on the world clock'
    assert 'the world no longer waits for its commands' in world.log_tail(60)
    assert world.alive()


def test_the_plant_is_a_world_of_one_vehicle(launch, rclpy_node, tmp_path):
    """``plant`` in a namespace and a one-vehicle ``world`` fly the same odometry, bit for bit."""
    steps = 200
    runs = {}
    for executable in ('plant', 'world'):
        watcher = Watcher(rclpy_node, ['uav1'])
        common = ['-p', f'initial_position:={START}', '-p', 'disturbance_file:=paper',
                  '-p', f'stop_time:={steps * 0.004}']
        if executable == 'plant':
            sim = launch('quad_sim', 'plant', '--ros-args', '-r', '__ns:=/uav1', *common)
        else:
            sim = launch('quad_sim', 'world', '--ros-args', '-p', 'vehicles:=[uav1]', *common)
        wait_for(lambda: rclpy_node.count_publishers('/uav1/odom') == 1, 30.0, what=executable)
        controller = launch('quad_control', 'controller', '--ros-args', '-r', '__ns:=/uav1',
                            '-p', 'controller_type:=ladrc')
        spin_until(rclpy_node.executor, lambda: watcher.finished(steps), 60.0, what=f'{executable}: {steps} steps')
        controller.stop()
        sim.stop()
        watcher.close()
        runs[executable] = watcher.rows('uav1', steps + 1)
    assert runs['plant'].shape == (steps + 1, 14)
    assert np.array_equal(runs['plant'], runs['world']), \
        f"max difference {np.max(np.abs(runs['plant'] - runs['world']))}"


@pytest.mark.parametrize('vehicles, error', [
    ('[uav1, uav1]', 'more than once'),
    ('["1uav"]', 'not a ROS namespace'),
])
def test_bad_vehicle_lists_fail_at_start_naming_them(launch, vehicles, error):
    world = launch('quad_sim', 'world', '--ros-args', '-p', f'vehicles:={vehicles}')
    wait_for(lambda: world.poll() is not None, 30.0, what='the world to refuse')
    assert world.poll() != 0
    assert error in world.log_tail(20)


def test_a_world_vehicles_reset_reaches_its_controller_on_the_step_it_lands(launch, rclpy_node, tmp_path):
    """On the running clock the odometry cannot show a reset: the world announces it on the
    vehicle's 'resets', its controller resets on exactly that step, applies the reference it was
    told to take at the next reset, and starts its reference clock there; the other vehicle's
    controller is untouched."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from geometry_msgs.msg import PoseStamped
    from quad_msgs.srv import ResetSim
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header

    pair = ('uav1', 'uav2')
    params = _params_file(tmp_path, 'reset', {ns: {'initial_position': [5.0, 0.0, 3.0]} for ns in pair})
    qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    references, events, status = [], [], {}
    rclpy_node.create_subscription(PoseStamped, '/uav2/reference', references.append, qos)
    rclpy_node.create_subscription(Header, '/uav2/resets', events.append, qos)
    for ns in pair:
        rclpy_node.create_subscription(DiagnosticStatus, f'/{ns}/controller/status',
                                       lambda m, ns=ns: status.__setitem__(ns, {v.key: v.value for v in m.values}),
                                       qos)
    launch('quad_sim', 'world', '--ros-args', '-p', f'vehicles:=[{", ".join(pair)}]', '--params-file', params)
    wait_for(lambda: all(rclpy_node.count_publishers(f'/{ns}/odom') == 1 for ns in pair), 30.0, what='the world')
    controllers = [launch('quad_control', 'controller', '--ros-args', '-r', f'__ns:=/{ns}') for ns in pair]
    spin_until(rclpy_node.executor, lambda: len(references) > 300, 60.0, what='300 steps')

    for name, value in (('reference', 'hover'), ('hover.position', [0.0, 6.0, 2.0])):
        assert set_parameter(rclpy_node, '/uav2/controller', name, value).successful
    request = ResetSim.Request()
    request.position.x, request.position.y, request.position.z = 0.0, 6.0, 2.0
    answer = call(rclpy_node, ResetSim, '/uav2/reset', request)
    assert answer.success and 'the clock runs on' in answer.message, answer.message
    spin_until(rclpy_node.executor, lambda: events, 30.0, what="the world's announcement on /uav2/resets")
    at = events[0].stamp.sec * 10**9 + events[0].stamp.nanosec
    spin_until(rclpy_node.executor, lambda: any(_ns(r) > at + 10**9 for r in references), 60.0,
               what='1 s of flight after the reset')
    spin_until(rclpy_node.executor, lambda: status.get('uav2', {}).get('resets.applied') == '1', 10.0,
               what='the controller to count the reset')
    before = [r for r in references if _ns(r) < at]
    after = [r for r in references if _ns(r) >= at]
    position = lambda r: (r.pose.position.x, r.pose.position.y, r.pose.position.z)  # noqa: E731
    assert before and all(position(r) != (0.0, 6.0, 2.0) for r in before), 'the spiral until the reset'
    assert after and all(position(r) == (0.0, 6.0, 2.0) for r in after), 'the new hover from its very step on'
    assert 'resets.applied' not in status.get('uav1', {'resets.applied': '?'}), 'uav1 was not reset'
    assert 'plant reset announced: the vehicle was re-placed at step' in controllers[1].log_tail(20)
    assert all(process.alive() for process in controllers)


def _ns(stamped) -> int:
    return stamped.header.stamp.sec * 10**9 + stamped.header.stamp.nanosec
