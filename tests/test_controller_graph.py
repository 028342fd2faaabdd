"""Controllers as ROS processes: flying the spiral with the plant, and refusing bad configuration."""
from __future__ import annotations

import numpy as np
import pytest
from quad_bringup.waiting import WaitTimeout, spin_until, wait_for

SPIRAL_S = 12.0


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.mark.parametrize('controller_type', ['ladrc', 'pid', 'lqr'])
def test_controller_flies_the_spiral_through_ros(controller_type, launch, rclpy_node, start_when_matched):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    odom, ref = {}, {}
    subs = [rclpy_node.create_subscription(Odometry, 'odom', lambda m: odom.setdefault(stamp_ns(m), m.pose.pose.position), qos),
            rclpy_node.create_subscription(PoseStamped, 'reference', lambda m: ref.setdefault(stamp_ns(m), m.pose.position), qos)]
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[5.0, 0.0, 3.0]',
                   '-p', 'autostart:=false')
    controller = launch('quad_control', 'controller', '--ros-args', '-p', f'controller_type:={controller_type}',
                        '-p', f'spiral.duration:={SPIRAL_S}', '-p', 'spiral.ramp_time:=2.0',
                        '-p', 'spiral.turns:=1.0')
    steps = int(SPIRAL_S * 250)
    start_when_matched(rclpy_node, odom_subscribers=2, subscriptions=subs)

    def done():
        assert plant.alive() and controller.alive(), plant.log_tail() + controller.log_tail()
        return len(ref) >= steps and len(odom) >= steps

    spin_until(rclpy_node.executor, done, 120.0, what=f'{steps} controlled steps')
    common = sorted(set(odom) & set(ref))[:steps]
    assert len(common) >= steps - 1
    p = np.array([[odom[k].x, odom[k].y, odom[k].z] for k in common])
    r = np.array([[ref[k].x, ref[k].y, ref[k].z] for k in common])
    mae = np.mean(np.abs(p - r), axis=0)
    assert np.all(mae < 0.25), f'{controller_type} MAE per axis {mae}'
    # This probe may match the streams a little late under load (the recorder's own counts are
    # checked in test_mission); what it sees must still cover most of the spiral.
    assert common[0] <= 3_000_000_000, 'the data covers most of the spiral'
    assert np.ptp(p[:, 2]) > 2.0, 'the vehicle climbed along the spiral'


def test_unknown_controller_type_fails_listing_the_valid_ones(launch):
    controller = launch('quad_control', 'controller', '--ros-args', '-p', 'controller_type:=mpc')
    wait_for(lambda: controller.poll() is not None, 30.0, what='the controller to refuse mpc')
    assert controller.poll() != 0
    assert "invalid configuration: controller_type = 'mpc' is invalid: allowed values are one of 'ladrc', " \
        "'lqr', 'pid'" in controller.log_tail()


def test_nan_odometry_never_reaches_the_command(launch, rclpy_node):
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import ThrustTorque
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    commands = []
    rclpy_node.create_subscription(ThrustTorque, 'cmd', commands.append, qos)
    odom_pub = rclpy_node.create_publisher(Odometry, 'odom', qos)
    # A long odom_timeout: on a loaded machine this process can pause longer than the default
    # 0.5 s between two odometry messages, and the watchdog's failsafe would add a command.
    controller = launch('quad_control', 'controller', '--ros-args', '-p', 'reference:=hover',
                        '-p', 'odom_timeout:=30.0')
    wait_for(lambda: odom_pub.get_subscription_count() > 0, 30.0, what='the controller subscribing odom')
    def answered(msg, k):
        # The controller's odom reader is best-effort (quad_util.qos): like the plant, re-send
        # until the answer comes (the controller answers a re-sent step again).
        for _ in range(60):
            odom_pub.publish(msg)
            try:
                return spin_until(rclpy_node.executor, lambda: any(c.step == k for c in commands), 0.5)
            except WaitTimeout:
                continue
        raise AssertionError(f'no answer to odometry {k}')

    for k, value in enumerate([float('nan'), 1.0, float('inf')]):
        msg = Odometry()
        msg.header.stamp = Time(nanosec=4_000_000 * k)
        msg.pose.pose.position.z = value
        msg.pose.pose.orientation.w = 1.0
        answered(msg, k)
    # Bytes that are no Odometry (a truncated one) are logged and ignored, not answered.
    from rclpy.serialization import serialize_message
    odom_pub.publish(serialize_message(msg)[:40])
    msg.header.stamp = Time(nanosec=12_000_000)
    msg.pose.pose.position.z = 1.0
    answered(msg, 3)
    assert sorted({c.step for c in commands}) == [0, 1, 2, 3]
    assert all(np.isfinite([c.thrust, c.torque.x, c.torque.y, c.torque.z]).all() for c in commands)
    # The failsafe is level hover thrust: zero torque.
    assert (commands[0].torque.x, commands[0].torque.y, commands[0].torque.z) == (0.0, 0.0, 0.0)
    assert controller.alive()
    assert 'non-finite odometry' in controller.log_tail()
    assert 'unreadable odometry' in controller.log_tail()


def test_ctrl_c_in_the_running_loop_is_a_clean_exit(launch, rclpy_node):
    """Stopping a running lockstep loop the orchestrator's way (SIGINT to each process group)
    ends both nodes with exit code 0 and no traceback."""
    from quad_msgs.msg import SimStatus
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    status = []
    rclpy_node.create_subscription(SimStatus, 'status', status.append,
                                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[5.0, 0.0, 3.0]')
    controller = launch('quad_control', 'controller')
    spin_until(rclpy_node.executor, lambda: status and status[-1].step > 500, 60.0, what='500 lockstep steps')
    for node in (controller, plant):   # the controller first: it is mid-callback when hit
        assert node.stop(timeout=10.0) == 0, node.log_tail()
        assert 'Traceback' not in node.log_tail(200), node.log_tail(200)
