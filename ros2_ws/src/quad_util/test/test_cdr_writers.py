"""quad_util.cdr's writers give the bytes rclpy serialises, for every string alignment."""
import math

import numpy as np
import pytest

rclpy_serialization = pytest.importorskip('rclpy.serialization')

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped, TransformStamped, Vector3Stamped, WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from quad_msgs.msg import ThrustTorque  # noqa: E402
from quad_util.cdr import (CdrLayout, OdometryWriter, StampedWriter, TransformWriter, clock_bytes,  # noqa: E402
                           read_odometry, read_thrust_torque)
from rosgraph_msgs.msg import Clock  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

serialize = rclpy_serialization.serialize_message
deserialize = rclpy_serialization.deserialize_message
FRAMES = ['', 'a', 'ab', 'abc', 'world', 'base_link', 'uav1/base_link', 'abcdefgh', 'x' * 13]


def assert_as_rclpy(data: bytes, msg) -> None:
    """Same length as rclpy's bytes, the same message read back, a clean structure, and zero
    padding (rclpy's own padding bytes are uninitialised, so they are not compared)."""
    assert isinstance(data, bytes)
    assert len(data) == len(serialize(msg))
    assert deserialize(data, type(msg)) == msg
    CdrLayout.of(type(msg)).check(data)


def stamp(rng) -> tuple[int, int]:
    return int(rng.integers(-2**31, 2**31)), int(rng.integers(0, 10**9))


@pytest.mark.parametrize('frame_id', FRAMES)
@pytest.mark.parametrize('child_frame_id', FRAMES[::2])
def test_odometry_and_transform(frame_id, child_frame_id):
    rng = np.random.default_rng(len(frame_id) * 31 + len(child_frame_id))
    sec, nanosec = stamp(rng)
    values = rng.normal(size=13).tolist()
    msg = Odometry()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id, msg.child_frame_id = frame_id, child_frame_id
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z = values
    writer = OdometryWriter(frame_id, child_frame_id)
    data = writer(sec, nanosec, values[:7], values[7:])
    assert_as_rclpy(data, msg)
    assert read_odometry(data) == (sec, nanosec, tuple(values))

    t = TransformStamped()
    t.header.stamp = Time(sec=sec, nanosec=nanosec)
    t.header.frame_id, t.child_frame_id = frame_id, child_frame_id
    tr, rot = t.transform.translation, t.transform.rotation
    tr.x, tr.y, tr.z, rot.x, rot.y, rot.z, rot.w = values[:7]
    assert_as_rclpy(TransformWriter(frame_id, child_frame_id)(sec, nanosec, *values[:7]),
                    TFMessage(transforms=[t]))


@pytest.mark.parametrize('frame_id', FRAMES)
def test_stamped_messages(frame_id):
    rng = np.random.default_rng(len(frame_id))
    sec, nanosec = stamp(rng)
    values = rng.normal(size=7).tolist()

    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = values[:3]
    q = pose.pose.orientation
    q.x, q.y, q.z, q.w = values[3:]
    vector = Vector3Stamped()
    vector.vector.x, vector.vector.y, vector.vector.z = values[:3]
    wrench = WrenchStamped()
    f, tq = wrench.wrench.force, wrench.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = values[:6]
    command = ThrustTorque(step=2**40 + 3, thrust=values[0])
    command.torque.x, command.torque.y, command.torque.z = values[1:4]
    for msg, numbers in ((pose, values), (vector, values[:3]), (wrench, values[:6]),
                         (command, [2**40 + 3, *values[:4]])):
        msg.header.stamp = Time(sec=sec, nanosec=nanosec)
        msg.header.frame_id = frame_id
        assert_as_rclpy(StampedWriter(type(msg), frame_id)(sec, nanosec, *numbers), msg)
    data = StampedWriter(ThrustTorque, frame_id)(sec, nanosec, 2**40 + 3, *values[:4])
    assert read_thrust_torque(data) == (sec, nanosec, 2**40 + 3, *values[:4])


def test_clock_non_finite_values_and_determinism():
    assert_as_rclpy(clock_bytes(12, 345), Clock(clock=Time(sec=12, nanosec=345)))
    writer = OdometryWriter('world', 'base_link')
    odd = [math.nan, math.inf, -math.inf, -0.0, 1e308, 5e-324, 0.0]
    data = writer(1, 2, odd, odd[:6])
    read = read_odometry(data)[2]
    assert [repr(v) for v in read] == [repr(v) for v in odd + odd[:6]]
    # The bytes are a function of the numbers alone: padding is zero, not leftover memory.
    assert writer(1, 2, odd, odd[:6]) == data
    assert OdometryWriter('world', 'base_link')(1, 2, odd, odd[:6]) == data


def test_unknown_stamped_type_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match='PoseStamped'):
        StampedWriter(Odometry, 'world')
