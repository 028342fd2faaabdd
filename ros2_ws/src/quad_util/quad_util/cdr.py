"""Direct readers for the two messages of the lockstep loop, from their serialised CDR bytes.

rclpy turns every received message into Python objects field by field: a nav_msgs/Odometry,
with its two 36-element covariances, costs about 40 us here, a quad_msgs/ThrustTorque 13 us,
and both sit on the lockstep's critical path. The plant and the controller subscribe to them
raw and read the handful of numbers they use with one ``struct.unpack_from`` each (~2 us).

Layout: the ROS 2 serialisation (Fast DDS, XCDR1) is a 4-byte encapsulation header, then the
fields in order, each aligned to its own size (at most 8) counted from the end of the header;
a string is a uint32 length (NUL included) and its bytes. Only little-endian plain CDR
(encapsulation 0x0001) is read here; anything else returns None and the caller falls back to
``rclpy.serialization.deserialize_message``. Truncated data raises ``struct.error``.
"""
from __future__ import annotations

import struct

_CDR_LE = b"\x00\x01"
_STAMP_AND_LENGTH = struct.Struct("<iII")      # header.stamp.sec, .nanosec, len(frame_id)
_LENGTH = struct.Struct("<I")
_POSE_TWIST_GAP = 8 * (7 + 36)                 # pose.pose, then pose.covariance before the twist
_POSE = struct.Struct("<7d")
_TWIST = struct.Struct("<6d")
_COMMAND = struct.Struct("<Q4d")               # step, thrust, torque x, y, z


def _after_header(data: bytes) -> tuple[int, int, int]:
    """(sec, nanosec, body offset just past header.frame_id) of a std_msgs/Header first field."""
    sec, nanosec, length = _STAMP_AND_LENGTH.unpack_from(data, 4)
    return sec, nanosec, 12 + length


def _align(offset: int, size: int) -> int:
    return (offset + size - 1) & -size


def read_odometry(data: bytes) -> tuple[int, int, tuple[float, ...]] | None:
    """(stamp sec, stamp nanosec, 13 floats) of a serialised nav_msgs/Odometry, or None.

    The floats are pose.pose position x, y, z and orientation x, y, z, w, then twist.twist
    linear x, y, z and angular x, y, z (the message's frames: world pose, body twist).
    """
    if data[:2] != _CDR_LE:
        return None
    sec, nanosec, offset = _after_header(data)
    offset = _align(offset, 4)
    (length,) = _LENGTH.unpack_from(data, 4 + offset)            # child_frame_id
    offset = _align(offset + 4 + length, 8)
    pose = _POSE.unpack_from(data, 4 + offset)
    twist = _TWIST.unpack_from(data, 4 + offset + _POSE_TWIST_GAP)
    return sec, nanosec, pose + twist


def read_thrust_torque(data: bytes) -> tuple[int, int, int, float, float, float, float] | None:
    """(stamp sec, stamp nanosec, step, thrust, torque x, y, z) of a quad_msgs/ThrustTorque, or None."""
    if data[:2] != _CDR_LE:
        return None
    sec, nanosec, offset = _after_header(data)
    return (sec, nanosec, *_COMMAND.unpack_from(data, 4 + _align(offset, 8)))


def read_raw(data: bytes, reader, msg_type, fields):
    """``reader(data)`` (a reader of this module), or for bytes it does not read (another
    encapsulation) ``fields(msg)`` of the message rclpy deserialises. Malformed data raises."""
    values = reader(data)
    if values is None:
        from rclpy.serialization import deserialize_message

        values = fields(deserialize_message(data, msg_type))
    return values
