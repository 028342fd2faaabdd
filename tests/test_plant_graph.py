"""The plant node through ROS: lockstep determinism, disturbances on time, bad commands survived."""
from __future__ import annotations

import math

import numpy as np
import pytest
from quad_bringup.waiting import spin_until, wait_for
from quad_sim.testing import odom_row

HOVER = ['--ros-args', '-p', 'initial_position:=[0.0, 0.0, 2.0]']


class Responder:
    """The test process as a minimal lockstep controller: answers each odometry step once."""

    def __init__(self, node, thrust: float, torque=(0.0, 0.0, 0.0), period_ns: int = 4_000_000):
        from nav_msgs.msg import Odometry
        from quad_msgs.msg import ThrustTorque
        from quad_msgs.msg import SimStatus
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.node, self.thrust, self.torque, self.period_ns = node, thrust, torque, period_ns
        self.ThrustTorque = ThrustTorque
        self.odom = {}
        self.status = []
        self.answering = True
        self.pub = node.create_publisher(ThrustTorque, 'cmd', qos)
        node.create_subscription(Odometry, 'odom', self.on_odom, qos)
        node.create_subscription(SimStatus, 'status', self.status.append, qos)

    def command(self, stamp, step, thrust=None, torque=None):
        msg = self.ThrustTorque()
        msg.header.stamp = stamp
        msg.step = step
        msg.thrust = self.thrust if thrust is None else thrust
        msg.torque.x, msg.torque.y, msg.torque.z = self.torque if torque is None else torque
        return msg

    def on_odom(self, msg):
        row = odom_row(msg)
        if row[0] in self.odom:
            # Re-sent odometry: the answer may have been lost (the plant's cmd reader is
            # best-effort), so answer again, as the controller does.
            if self.answering and row[0] == max(self.odom):
                self.pub.publish(self.command(msg.header.stamp, row[0] // self.period_ns))
            return
        self.odom[row[0]] = row
        if self.answering:
            self.pub.publish(self.command(msg.header.stamp, row[0] // self.period_ns))

    def steps(self) -> int:
        return len(self.odom)


def test_lockstep_runs_are_bit_identical(launch, rclpy_node):
    """Two plant+controller runs give the same odometry, bit for bit, whatever the load."""
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    runs = []
    # The controller also switches law at 1 s (step 250) by its schedule: switches by simulated
    # time keep lockstep runs bit-identical.
    for run in range(2):
        rows = {}
        sub = rclpy_node.create_subscription(
            Odometry, 'odom', lambda m: rows.setdefault(odom_row(m)[0], odom_row(m)),
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
        plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[5.0, 0.0, 3.0]', '-p',
                       'disturbance_file:=paper', name=f'plant{run}')
        # The controller starts after the plant has matched our probe, so the plant is waiting.
        wait_for(lambda: rclpy_node.count_publishers('odom') == 1, 30.0, what='the plant')
        controller = launch('quad_control', 'controller', '--ros-args', '-p', 'controller_type:=ladrc',
                            '-p', 'switch_schedule:=1.0:pid', name=f'controller{run}')
        spin_until(rclpy_node.executor, lambda: len(rows) >= 600, 60.0, what='600 lockstep steps')
        controller.stop()
        plant.stop()
        rclpy_node.destroy_subscription(sub)
        runs.append(np.array([rows[k] for k in sorted(rows)[:600]]))
    a, b = runs
    assert a.shape == b.shape == (600, 14)
    assert np.array_equal(np.diff(a[:, 0]), np.full(599, 4_000_000)), 'one odometry per 4 ms step'
    assert np.array_equal(a, b), f'max difference {np.max(np.abs(a - b))}'
    assert np.linalg.norm(a[-1, 1:4] - a[0, 1:4]) > 0.05, 'the vehicle moved along the spiral'
    assert 'switched ladrc -> pid at step 250' in controller.log_tail(50)


def test_disturbance_schedule_is_applied_on_time_and_published(launch, rclpy_node, tmp_path):
    from geometry_msgs.msg import WrenchStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    schedule = tmp_path / 'pulses.yaml'
    schedule.write_text('pulses:\n  - {start: 0.2, duration: 0.1, torque: [0.3, 0.0, 0.0]}\n'
                        '  - {start: 0.5, duration: 0.04, torque: [0.0, 0.0, 0.05], force: [0.0, 0.0, 2.0]}\n')
    wrenches = {}
    rclpy_node.create_subscription(
        WrenchStamped, 'disturbance',
        lambda m: wrenches.__setitem__(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m),
        QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
    responder = Responder(rclpy_node, thrust=1.5 * 9.81)
    launch('quad_sim', 'plant', *HOVER, '-p', f'disturbance_file:={schedule}')
    spin_until(rclpy_node.executor, lambda: len(wrenches) >= 200, 60.0, what='200 disturbance messages')
    responder.answering = False
    stamps = sorted(wrenches)[:200]
    assert stamps == [k * 4_000_000 for k in range(200)], 'one wrench per step, stamped at the step start'
    roll = {s for s in stamps if wrenches[s].wrench.torque.x != 0.0}
    assert roll == {s for s in stamps if 200_000_000 <= s < 300_000_000}
    assert all(wrenches[s].wrench.torque.x == pytest.approx(0.3) for s in roll)
    second = [s for s in stamps if wrenches[s].wrench.torque.z != 0.0]
    assert second == list(range(500_000_000, 540_000_000, 4_000_000))
    # The world-frame force arrives in base_link: rotating it back with the attitude at the
    # step's start gives the scheduled world force.
    from quad_sim.state import quaternion_to_rotation_matrix
    f = wrenches[second[0]].wrench.force
    attitude = quaternion_to_rotation_matrix(responder.odom[second[0]][4:8])
    assert attitude @ np.array([f.x, f.y, f.z]) == pytest.approx([0.0, 0.0, 2.0], abs=1e-9)
    assert wrenches[second[0]].header.frame_id == 'base_link'


def test_bad_commands_are_rejected_counted_and_survived(launch, rclpy_node):
    responder = Responder(rclpy_node, thrust=1.5 * 9.81)
    responder.answering = False
    plant = launch('quad_sim', 'plant', *HOVER)
    spin_until(rclpy_node.executor, lambda: responder.odom, 30.0, what='the first odometry')
    first = min(responder.odom)
    stamp = _stamp(first)
    pub = responder.pub
    pub.publish(responder.command(stamp, 0, thrust=float('nan')))            # non-finite: hold previous
    spin_until(rclpy_node.executor, lambda: len(responder.odom) >= 2, 30.0, what='step after a NaN command')
    pub.publish(responder.command(stamp, 0))                                 # stale step: counted apart
    pub.publish(responder.command(_stamp(first + 40_000_000), 10))          # future step: rejected
    pub.publish(responder.command(_stamp(4_000_000), 1, thrust=1e6, torque=(1e3, -1e3, 1e3)))  # saturated
    spin_until(rclpy_node.executor, lambda: len(responder.odom) >= 3, 30.0, what='step after a huge command')
    from rclpy.serialization import serialize_message
    pub.publish(serialize_message(responder.command(_stamp(8_000_000), 2))[:30])  # truncated bytes
    spin_until(rclpy_node.executor,
               lambda: responder.status and responder.status[-1].rejected_commands >= 3
               and responder.status[-1].stale_commands >= 1
               and responder.status[-1].saturated_commands >= 1, 30.0, what='status counts')
    assert plant.alive(), plant.log_tail()
    assert 'rejected command' in plant.log_tail(50)
    assert 'unreadable command' in plant.log_tail(50)
    # The loop goes on with valid commands.
    responder.answering = True
    pub.publish(responder.command(_stamp(8_000_000), 2))
    spin_until(rclpy_node.executor, lambda: len(responder.odom) >= 20, 30.0, what='lockstep resuming')
    assert plant.alive()


def test_reset_and_inject_services(launch, rclpy_node):
    from quad_msgs.srv import InjectDisturbance, ResetSim

    responder = Responder(rclpy_node, thrust=1.5 * 9.81)
    launch('quad_sim', 'plant', *HOVER)
    spin_until(rclpy_node.executor, lambda: len(responder.odom) >= 50, 30.0, what='50 steps')
    inject = rclpy_node.create_client(InjectDisturbance, 'inject_disturbance')
    reset = rclpy_node.create_client(ResetSim, 'reset')
    assert inject.wait_for_service(timeout_sec=20.0) and reset.wait_for_service(timeout_sec=20.0)

    bad = InjectDisturbance.Request()
    bad.pulse.start, bad.pulse.duration = -1.0, -1.0
    answer = _call(rclpy_node, inject, bad)
    assert not answer.success and 'duration' in answer.message

    request = ResetSim.Request()
    request.position.x, request.position.y, request.position.z = 1.0, 2.0, 3.0
    answer = _call(rclpy_node, reset, request)
    assert answer.success, answer.message
    responder.odom.clear()
    spin_until(rclpy_node.executor, lambda: 0 in responder.odom, 30.0, what='odometry of step 0 after reset')
    assert responder.odom[0][1:4] == (1.0, 2.0, 3.0)

    request.position.z = -1.0
    assert not _call(rclpy_node, reset, request).success


def test_inject_disturbance_refuses_what_it_cannot_mean(launch, rclpy_node):
    """NaN fields and start times in the past are refused, a negative start is "now", sizes are
    bounded by the disturbance_limits parameters, and the answer says what was scheduled."""
    from quad_msgs.srv import InjectDisturbance
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    responder = Responder(rclpy_node, thrust=1.5 * 9.81)
    launch('quad_sim', 'plant', *HOVER)
    spin_until(rclpy_node.executor, lambda: len(responder.odom) >= 100, 30.0, what='100 steps')
    inject = rclpy_node.create_client(InjectDisturbance, 'inject_disturbance')
    assert inject.wait_for_service(timeout_sec=20.0)

    def pulse(start, duration=0.1, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0)):
        request = InjectDisturbance.Request()
        request.pulse.start, request.pulse.duration = start, duration
        request.pulse.force.x, request.pulse.force.y, request.pulse.force.z = force
        request.pulse.torque.x, request.pulse.torque.y, request.pulse.torque.z = torque
        return _call(rclpy_node, inject, request)

    for bad in (pulse(math.nan), pulse(1e3, duration=math.inf), pulse(1e3, torque=(math.nan, 0.0, 0.0))):
        assert not bad.success and 'finite' in bad.message, bad.message
    past = pulse(0.1)
    assert not past.success and 'in the past' in past.message, past.message
    # Sampled once per 1 ms physics step: a shorter pulse could never act.
    brief = pulse(1e3, duration=1e-12)
    assert not brief.success and 'shorter than one physics step (0.001 s at 1000 Hz)' in brief.message, brief.message
    assert pulse(1e3, duration=1e-3).success
    far = pulse(1e300, duration=1e300)     # never acts, but means something: said in a few digits
    assert far.success and '[1e+300, 2e+300)' in far.message and len(far.message) < 300, far.message
    heavy = pulse(-1.0, force=(0.0, 0.0, 3.0 * 1.5 * 9.81))     # 3 x the weight; the limit is 2 x
    assert not heavy.success and '|force| 44.15 exceeds the limit 2 x 14.71 = 29.43' in heavy.message, heavy.message
    spun = pulse(-1.0, torque=(0.0, 0.0, 1.0))                   # beyond 2 x the yaw authority
    assert not spun.success and 'yaw torque' in spun.message, spun.message
    now = pulse(-1.0, force=(0.0, 0.0, 1.5 * 9.81))
    assert now.success and now.message.startswith('pulse scheduled now: [') and '1 x weight' in now.message, \
        now.message
    later = pulse(100.0, torque=(0.5, 0.0, 0.0))
    assert later.success and 'pulse scheduled in ' in later.message and '[100.000, 100.100)' in later.message

    # The limit is a live parameter with a range.
    client = rclpy_node.create_client(SetParameters, 'plant/set_parameters')
    assert client.wait_for_service(timeout_sec=20.0)
    request = SetParameters.Request(parameters=[Parameter('disturbance_limits.force_weights', value=4.0)
                                                .to_parameter_msg()])
    assert _call(rclpy_node, client, request).results[0].successful
    assert pulse(-1.0, force=(0.0, 0.0, 3.0 * 1.5 * 9.81)).success


def test_invalid_parameter_fails_at_start_naming_it(launch):
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'physics_rate_hz:=-5.0')
    wait_for(lambda: plant.poll() is not None, 30.0, what='the plant to refuse its parameter')
    assert plant.poll() != 0
    # rclpy's own reason for a value outside the descriptor's range: what `ros2 param set` answers.
    assert 'invalid configuration: Parameter physics_rate_hz out of range Min: 50.0, Max: 20000.0, value: -5.0' \
        in plant.log_tail()


def test_disturbance_file_with_a_pulse_shorter_than_a_physics_step_is_refused(launch, tmp_path):
    schedule = tmp_path / 'brief.yaml'
    schedule.write_text('pulses:\n  - {start: 1.0, duration: 0.0005, torque: [0.3, 0, 0]}\n')
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', f'disturbance_file:={schedule}')
    wait_for(lambda: plant.poll() is not None, 30.0, what='the plant to refuse its schedule')
    assert plant.poll() != 0
    assert (f"invalid configuration: disturbance_file = '{schedule}': pulse at 1 s: duration: 0.0005 s is "
            'shorter than one physics step (0.001 s at 1000 Hz)') in plant.log_tail(), plant.log_tail()


def _stamp(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _call(node, client, request):
    future = client.call_async(request)
    spin_until(node.executor, future.done, 30.0, what=f'{client.srv_name} answer')
    return future.result()


def test_free_running_advances_at_its_real_time_factor(launch, rclpy_node):
    """Without lockstep the plant steps on a wall timer, holding the last command (hover)."""
    import time

    from quad_msgs.msg import SimStatus
    statuses = []
    rclpy_node.create_subscription(SimStatus, 'status', statuses.append, 100)
    launch('quad_sim', 'plant', *HOVER, '-p', 'lockstep:=false', '-p', 'real_time_factor:=0.5')
    spin_until(rclpy_node.executor, lambda: statuses and statuses[-1].sim_time > 0.2, 30.0, what='free running')
    first, t0 = statuses[-1], time.monotonic()
    spin_until(rclpy_node.executor, lambda: statuses[-1].sim_time >= first.sim_time + 1.0, 30.0,
               what='one more simulated second')
    wall = time.monotonic() - t0
    assert not statuses[-1].lockstep and not statuses[-1].crashed
    # 1 s simulated at x0.5 takes about 2 s of wall time (timer jitter and status decimation aside).
    assert 1.5 < wall < 3.0, wall
