"""quad_util.cdr reads the lockstep messages exactly as rclpy serialises them."""
import numpy as np
import pytest

rclpy_serialization = pytest.importorskip('rclpy.serialization')

from nav_msgs.msg import Odometry  # noqa: E402
from quad_msgs.msg import ThrustTorque  # noqa: E402
from quad_util.cdr import read_odometry, read_thrust_torque  # noqa: E402

serialize = rclpy_serialization.serialize_message


@pytest.mark.parametrize('frame_length', range(0, 18))
def test_odometry_fields_for_every_string_alignment(frame_length):
    rng = np.random.default_rng(frame_length)
    msg = Odometry()
    msg.header.frame_id = 'w' * frame_length
    msg.child_frame_id = 'b' * ((3 * frame_length + 1) % 11)
    msg.header.stamp.sec = int(rng.integers(-2**31, 2**31))
    msg.header.stamp.nanosec = int(rng.integers(0, 10**9))
    values = rng.normal(size=13)
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z = values
    msg.pose.covariance = rng.normal(size=36)
    msg.twist.covariance = rng.normal(size=36)
    sec, nanosec, read = read_odometry(serialize(msg))
    assert (sec, nanosec) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
    assert read == tuple(values)


@pytest.mark.parametrize('frame_length', range(0, 10))
def test_thrust_torque_fields_for_every_string_alignment(frame_length):
    msg = ThrustTorque()
    msg.header.frame_id = 'x' * frame_length
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.step, msg.thrust = 2**40 + 7, 14.7
    msg.torque.x, msg.torque.y, msg.torque.z = 0.1, -0.2, float('nan')
    sec, nanosec, step, thrust, tx, ty, tz = read_thrust_torque(serialize(msg))
    assert (sec, nanosec, step, thrust, tx, ty) == (12, 345, 2**40 + 7, 14.7, 0.1, -0.2)
    assert tz != tz   # NaN passes through: the plant rejects it, not the reader


def test_other_encapsulations_are_left_to_rclpy_and_truncation_raises():
    from quad_util.cdr import MalformedMessage

    data = serialize(Odometry())
    assert read_odometry(b'\x00\x00' + data[2:]) is None        # big-endian CDR
    assert read_thrust_torque(b'\x00\x00' + serialize(ThrustTorque())[2:]) is None
    with pytest.raises(MalformedMessage):
        read_odometry(data[:60])
    with pytest.raises(MalformedMessage):
        read_thrust_torque(serialize(ThrustTorque())[:20])
