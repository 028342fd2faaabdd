"""quad_util.cdr rejects every byte string that is no message of the type, by kind, and accepts
everything rclpy serialises (the structural check CdrLayout, and the lockstep readers)."""
import numpy as np
import pytest

rclpy_serialization = pytest.importorskip('rclpy.serialization')

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue  # noqa: E402
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from quad_msgs.msg import SimStatus, ThrustTorque  # noqa: E402
from quad_msgs.srv import PlanPath  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Image, JointState  # noqa: E402
from std_msgs.msg import Bool, Float64MultiArray, String  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from quad_util.cdr import (REJECT_KINDS, CdrLayout, MalformedMessage, read_odometry,  # noqa: E402
                           read_raw, read_thrust_torque)

serialize = rclpy_serialization.serialize_message


def _messages(rng):
    """One of each shape the graph carries, strings and sequences of random lengths."""
    def text():
        return 'x' * int(rng.integers(0, 12))

    def count(n):
        return int(rng.integers(0, n))

    path = Path()
    path.header.frame_id = text()
    path.poses = [PoseStamped() for _ in range(count(5))]
    for pose in path.poses:
        pose.header.frame_id = text()
    messages = [
        Odometry(child_frame_id=text()), ThrustTorque(), path, PoseStamped(), WrenchStamped(), Clock(),
        SimStatus(crash_reason=text()), String(data=text()), Bool(data=True),
        MarkerArray(markers=[Marker(ns=text(), text=text(), points=[Point()] * count(3))
                             for _ in range(count(4))]),
        DiagnosticStatus(name=text(), values=[KeyValue(key=text(), value=text()) for _ in range(count(3))]),
        JointState(name=[text() for _ in range(count(3))], position=[1.0] * count(3), velocity=[2.0] * count(2)),
        Float64MultiArray(data=[1.0] * count(3)), Image(encoding=text(), data=bytes(count(9))),
        PlanPath.Response(message=text(), waypoints=[Point()] * count(3), convergence=[1.0] * count(3)),
    ]
    for msg in messages:
        if hasattr(msg, 'header'):
            msg.header.frame_id = text()
    return messages


@pytest.mark.parametrize('seed', range(20))
def test_everything_rclpy_serialises_passes(seed):
    for msg in _messages(np.random.default_rng(seed)):
        CdrLayout.of(type(msg)).check(serialize(msg))


@pytest.mark.parametrize('seed', range(5))
def test_every_truncation_and_extension_is_rejected(seed):
    for msg in _messages(np.random.default_rng(100 + seed)):
        data = serialize(msg)
        layout = CdrLayout.of(type(msg))
        exact = _exact_length(layout, data)
        for cut in range(exact):
            with pytest.raises(MalformedMessage) as info:
                layout.check(data[:cut])
            assert info.value.kind in ('empty', 'short', 'truncated'), (type(msg), cut)
        with pytest.raises(MalformedMessage) as info:
            layout.check(data + bytes(13))
        assert info.value.kind == 'oversized'


def _exact_length(layout, data):
    """The shortest prefix the check accepts (rclpy may append estimate padding)."""
    for n in range(len(data) + 1):
        try:
            layout.check(data[:n])
            return n
        except MalformedMessage:
            continue
    raise AssertionError('the full message is not accepted')


def test_each_kind_has_its_cause():
    layout = CdrLayout.of(Odometry)
    good = serialize(Odometry())
    cases = {
        'empty': b'',
        'short': b'\x00\x01\x00',
        'encapsulation': b'\x13\x37' + good[2:],
        'truncated': good[:100],
        'oversized': good + bytes(64),
    }
    for kind, data in cases.items():
        for check in (layout.check, read_odometry):
            with pytest.raises(MalformedMessage) as info:
                check(data)
            assert info.value.kind == kind, (kind, check)
    assert set(cases) | {'garbage'} == set(REJECT_KINDS)


def test_a_forged_sequence_count_is_rejected_at_once():
    msg = Path()
    data = bytearray(serialize(msg))
    data[-4:] = (2**32 - 1).to_bytes(4, 'little')     # poses count
    with pytest.raises(MalformedMessage) as info:
        CdrLayout.of(Path).check(bytes(data))
    assert info.value.kind == 'truncated'


def test_the_lockstep_readers_refuse_what_the_check_refuses():
    command = serialize(ThrustTorque())
    for data in (b'', command[:4], command[:30], command + bytes(40)):
        with pytest.raises(MalformedMessage):
            read_thrust_torque(data)


def test_other_encapsulations_go_to_rclpy_and_its_errors_become_malformed():
    little_endian = serialize(ThrustTorque(step=7))
    big_endian_claim = b'\x00\x00' + little_endian[2:]   # header says big-endian, bytes are not
    fields = (lambda m: m.step)
    assert read_thrust_torque(big_endian_claim) is None
    assert read_raw(little_endian, read_thrust_torque, ThrustTorque, fields)[2] == 7
    for data in (big_endian_claim, b'\x00\x02\x00\x00\xff'):
        with pytest.raises(MalformedMessage) as info:
            read_raw(data, read_thrust_torque, ThrustTorque, fields)
        assert info.value.kind == 'garbage'
