"""Direct readers for the two messages of the lockstep loop, and a structural check for any
message type, from their serialised CDR bytes.

rclpy turns every received message into Python objects field by field: a nav_msgs/Odometry,
with its two 36-element covariances, costs about 40 us here, a quad_msgs/ThrustTorque 13 us,
and both sit on the lockstep's critical path. The plant and the controller subscribe to them
raw and read the handful of numbers they use with one ``struct.unpack_from`` each (~2 us).

Layout: the ROS 2 serialisation (Fast DDS, XCDR1) is a 4-byte encapsulation header, then the
fields in order, each aligned to its own size (at most 8) counted from the end of the header;
a string is a uint32 length (NUL included) and its bytes; a sequence a uint32 count and its
elements. The end may carry up to 3 bytes of padding of any value (and rclpy's
``serialize_message`` up to 4 more per empty sequence of 8-byte numbers, see ``_repeat``).
Only little-endian plain CDR (encapsulation 0x0001) is read directly; the readers return None
for another encapsulation and ``read_raw`` leaves those to rclpy's ``deserialize_message``.

Bytes that are no message of the type raise ``MalformedMessage`` (a ValueError) whose ``kind``
names the class of fault (``REJECT_KINDS``): empty, short (less than the 4-byte header),
encapsulation (an unknown header), truncated (the fields run past the end), oversized (bytes
beyond the last field and its padding) and garbage (an impossible field: a string without its
NUL, a bool other than 0/1, a sequence longer than its bound). Nothing here allocates by a
length read from the data, so no payload can make a reader slow or big.

Writers (``OdometryWriter``, ``StampedWriter``, ``TransformWriter``, ``clock_bytes``) go the
other way for what the loop publishes: the bytes rclpy would serialise, from the numbers, at a
fraction of the cost of a typed publish (their templates are made by rclpy once, when built).

Pure Python (no rclpy at import): ``CdrLayout.of(message_class)`` reads the field types a generated
message class carries (``SLOT_TYPES``); importing the message package is the caller's business.
"""
from __future__ import annotations

import importlib
import struct

_CDR_LE = b"\x00\x01"
_PLAIN_CDR = (b"\x00\x00", b"\x00\x01")        # CDR big-endian, little-endian (XCDR1)
_KNOWN_ENCAPSULATIONS = _PLAIN_CDR + (b"\x00\x02", b"\x00\x03", b"\x00\x06", b"\x00\x07",
                                      b"\x00\x08", b"\x00\x09", b"\x00\x0a", b"\x00\x0b")
_MAX_PADDING = 3
_STAMP_AND_LENGTH = struct.Struct("<iII")      # header.stamp.sec, .nanosec, len(frame_id)
_LENGTH = struct.Struct("<I")
_POSE_TWIST_GAP = 8 * (7 + 36)                 # pose.pose, then pose.covariance before the twist
_ODOMETRY_TAIL = 8 * (7 + 36 + 6 + 36)         # pose.pose, pose.covariance, twist.twist, twist.covariance
_POSE = struct.Struct("<7d")
_TWIST = struct.Struct("<6d")
_COMMAND = struct.Struct("<Q4d")               # step, thrust, torque x, y, z

REJECT_KINDS = ('empty', 'short', 'encapsulation', 'truncated', 'oversized', 'garbage')


class MalformedMessage(ValueError):
    """Bytes that are no message of the expected type; ``kind`` is one of ``REJECT_KINDS``."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f'{kind}: {detail}')
        self.kind = kind
        self.detail = detail


def check_header(data: bytes) -> None:
    """Raise MalformedMessage unless `data` starts with a known 4-byte CDR encapsulation header."""
    if len(data) < 4:
        raise MalformedMessage('empty' if not data else 'short',
                               f'{len(data)} B, less than the 4-byte encapsulation header')
    if data[:2] not in _KNOWN_ENCAPSULATIONS:
        raise MalformedMessage('encapsulation', f'unknown encapsulation 0x{data[:2].hex()}')


def _check_end(data: bytes, end: int, what: str, padding: int = _MAX_PADDING) -> None:
    """`end` = body offset just past the last field; the rest may only be `padding` bytes."""
    extra = len(data) - 4 - end
    if extra < 0:
        raise MalformedMessage('truncated', f'{what} needs {end + 4} B, got {len(data)}')
    if extra > padding:
        raise MalformedMessage('oversized', f'{what} ends at {end + 4} B, got {len(data)} B')


def _after_header(data: bytes) -> tuple[int, int, int]:
    """(sec, nanosec, body offset just past header.frame_id) of a std_msgs/Header first field."""
    sec, nanosec, length = _STAMP_AND_LENGTH.unpack_from(data, 4)
    if length == 0:
        raise MalformedMessage('garbage', 'header.frame_id has length 0 (a CDR string holds its NUL)')
    return sec, nanosec, 12 + length


def _align(offset: int, size: int) -> int:
    return (offset + size - 1) & -size


def read_odometry(data: bytes) -> tuple[int, int, tuple[float, ...]] | None:
    """(stamp sec, stamp nanosec, 13 floats) of a serialised nav_msgs/Odometry, or None for
    another encapsulation than little-endian CDR. Malformed bytes raise MalformedMessage.

    The floats are pose.pose position x, y, z and orientation x, y, z, w, then twist.twist
    linear x, y, z and angular x, y, z (the message's frames: world pose, body twist).
    """
    check_header(data)
    if data[:2] != _CDR_LE:
        return None
    try:
        sec, nanosec, offset = _after_header(data)
        offset = _align(offset, 4)
        (length,) = _LENGTH.unpack_from(data, 4 + offset)            # child_frame_id
        if length == 0:
            raise MalformedMessage('garbage', 'child_frame_id has length 0')
        offset = _align(offset + 4 + length, 8)
        pose = _POSE.unpack_from(data, 4 + offset)
        twist = _TWIST.unpack_from(data, 4 + offset + _POSE_TWIST_GAP)
    except struct.error as exc:
        raise MalformedMessage('truncated', f'nav_msgs/Odometry: {exc}') from None
    _check_end(data, offset + _ODOMETRY_TAIL, 'nav_msgs/Odometry')
    return sec, nanosec, pose + twist


def read_thrust_torque(data: bytes) -> tuple[int, int, int, float, float, float, float] | None:
    """(stamp sec, stamp nanosec, step, thrust, torque x, y, z) of a quad_msgs/ThrustTorque, or
    None for another encapsulation. Malformed bytes raise MalformedMessage."""
    check_header(data)
    if data[:2] != _CDR_LE:
        return None
    try:
        sec, nanosec, offset = _after_header(data)
        offset = _align(offset, 8)
        values = _COMMAND.unpack_from(data, 4 + offset)
    except struct.error as exc:
        raise MalformedMessage('truncated', f'quad_msgs/ThrustTorque: {exc}') from None
    _check_end(data, offset + _COMMAND.size, 'quad_msgs/ThrustTorque')
    return (sec, nanosec, *values)


def read_raw(data: bytes, reader, msg_type, fields):
    """``reader(data)`` (a reader of this module), or for bytes in another known encapsulation
    ``fields(msg)`` of the message rclpy deserialises. Anything unreadable raises
    MalformedMessage, whatever layer noticed it."""
    values = reader(data)
    if values is None:
        values = fields(deserialize_other(data, msg_type))
    return values


def deserialize_other(data: bytes, msg_type):
    """rclpy's deserialisation of `data` (a known encapsulation other than plain CDR), errors as
    MalformedMessage. rclpy's serializer already refuses sequences longer than the data."""
    from rclpy.serialization import deserialize_message

    try:
        return deserialize_message(data, msg_type)
    except Exception as exc:  # noqa: BLE001 - rclpy raises RMWError/RuntimeError/... by layer
        raise MalformedMessage('garbage', f'rclpy cannot deserialise it: {exc}') from None


# --- writers: the loop's messages serialised without building them --------------------------

class _Writer:
    """Serialised bytes of one message type whose strings are fixed: a template made once by
    rclpy's serialiser, into which each call packs the stamp and the numbers.

    rclpy's typed ``publish`` converts the Python message field by field before serialising
    it (an Odometry 33 us here, a ThrustTorque 16 us; publishing bytes costs 5-7 us), and
    filling the message's fields costs as much again: the plant and the controller publish
    what these writers return. The bytes are exactly rclpy's (little-endian CDR; a test
    compares them with ``serialize_message`` of the same message), so every reader, the
    recorder and a bag see no difference.
    """

    def __init__(self, template_message, groups, padding=(), stamp_offset: int = 0):
        from rclpy.serialization import serialize_message

        self._buffer = bytearray(serialize_message(template_message))
        if self._buffer[:2] != _CDR_LE:
            raise ValueError(f'{type(template_message).__name__} did not serialise as little-endian CDR')
        # rclpy leaves alignment padding uninitialised: zeros make the bytes a function of the
        # numbers alone (bit-identical recordings of bit-identical runs).
        for start, end in padding:
            self._buffer[4 + start:4 + end] = bytes(end - start)
        self._groups = [(4 + offset, struct.Struct(fmt)) for offset, fmt in groups]
        self._stamp_at = 4 + stamp_offset

    @property
    def size(self) -> int:
        return len(self._buffer)


def _frame_end(offset: int, frame_id: str) -> int:
    """Body offset just past a CDR string `frame_id` that starts (unaligned) at `offset`."""
    return _align(offset, 4) + 4 + len(frame_id.encode()) + 1


class OdometryWriter(_Writer):
    """nav_msgs/Odometry bytes: ``writer(sec, nanosec, pose7, twist6)`` with pose7 =
    position x, y, z (m, in ``frame_id``) and orientation x, y, z, w, twist6 = linear x, y, z
    (m/s) and angular x, y, z (rad/s) in ``child_frame_id``; covariances zero."""

    def __init__(self, frame_id: str, child_frame_id: str):
        from nav_msgs.msg import Odometry

        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = frame_id, child_frame_id
        frame_end = _frame_end(8, frame_id)
        child_end = _frame_end(frame_end, child_frame_id)
        pose = _align(child_end, 8)
        super().__init__(msg, [(pose, '<7d'), (pose + _POSE_TWIST_GAP, '<6d')],
                         [(frame_end, _align(frame_end, 4)), (child_end, pose)])
        (self._pose_at, self._pose), (self._twist_at, self._twist) = self._groups

    def __call__(self, sec: int, nanosec: int, pose, twist) -> bytes:
        buffer = self._buffer
        _STAMP.pack_into(buffer, 4, sec, nanosec)
        self._pose.pack_into(buffer, self._pose_at, *pose)
        self._twist.pack_into(buffer, self._twist_at, *twist)
        return bytes(buffer)


class _NumbersWriter(_Writer):
    """A writer with one run of numbers: ``writer(sec, nanosec, *numbers)``."""

    def __call__(self, sec: int, nanosec: int, *numbers) -> bytes:
        buffer = self._buffer
        _STAMP.pack_into(buffer, self._stamp_at, sec, nanosec)
        ((at, run),) = self._groups
        run.pack_into(buffer, at, *numbers)
        return bytes(buffer)


class StampedWriter(_NumbersWriter):
    """Bytes of a message that is a std_msgs/Header then only float64 (and, for
    quad_msgs/ThrustTorque, its uint64 step first): ``writer(sec, nanosec, *numbers)`` in the
    order of the message's fields. Types: geometry_msgs PoseStamped (position, orientation
    [x, y, z, w]), Vector3Stamped, WrenchStamped (force, torque), quad_msgs ThrustTorque (step,
    thrust, torque)."""

    _FORMATS = {'PoseStamped': '<7d', 'Vector3Stamped': '<3d', 'WrenchStamped': '<6d',
                'ThrustTorque': '<Q4d'}

    def __init__(self, message_class, frame_id: str):
        fmt = self._FORMATS.get(message_class.__name__)
        if fmt is None:
            raise ValueError(f'no StampedWriter for {message_class.__name__}; '
                             f'known: {", ".join(sorted(self._FORMATS))}')
        msg = message_class()
        msg.header.frame_id = frame_id
        frame_end = _frame_end(8, frame_id)
        super().__init__(msg, [(_align(frame_end, 8), fmt)], [(frame_end, _align(frame_end, 8))])


class TransformWriter(_NumbersWriter):
    """tf2_msgs/TFMessage bytes with one transform ``frame_id`` -> ``child_frame_id``:
    ``writer(sec, nanosec, tx, ty, tz, qx, qy, qz, qw)`` (m, quaternion [x, y, z, w])."""

    def __init__(self, frame_id: str, child_frame_id: str):
        from geometry_msgs.msg import TransformStamped
        from tf2_msgs.msg import TFMessage

        transform = TransformStamped()
        transform.header.frame_id, transform.child_frame_id = frame_id, child_frame_id
        # The sequence count (4 B), then the transform: its header stamp sits at body offset 4.
        frame_end = _frame_end(4 + 8, frame_id)
        child_end = _frame_end(frame_end, child_frame_id)
        numbers = _align(child_end, 8)
        super().__init__(TFMessage(transforms=[transform]), [(numbers, '<7d')],
                         [(frame_end, _align(frame_end, 4)), (child_end, numbers)], stamp_offset=4)


def clock_bytes(sec: int, nanosec: int) -> bytes:
    """rosgraph_msgs/Clock bytes (simulated time): 4 B of header and the stamp."""
    return _CLOCK_HEADER + _STAMP.pack(sec, nanosec)


_STAMP = struct.Struct('<iI')
_CLOCK_HEADER = _CDR_LE + b'\x00\x00'


# --- a structural check for any message type -----------------------------------------------

_PRIMITIVE_SIZES = {
    'boolean': 1, 'octet': 1, 'char': 1, 'uint8': 1, 'int8': 1,
    'int16': 2, 'uint16': 2, 'int32': 4, 'uint32': 4, 'float': 4,
    'int64': 8, 'uint64': 8, 'double': 8, 'long double': 8,
}


class _Unsupported(Exception):
    """A field type this walker does not follow (wide strings): rclpy checks such types."""


class CdrLayout:
    """Where every field of one message type sits in its CDR bytes, to check a payload's
    structure in a few microseconds without building the message.

    ``check(data)`` raises MalformedMessage (see the module docstring for the kinds) or returns
    None; it follows strings, sequences and nested messages with their CDR alignment and reads
    only lengths and bools. Types with wide strings (rare) are checked by rclpy's deserialiser.
    """

    _cache: dict = {}

    def __init__(self, message_class):
        self.type_name = _type_name(message_class)
        self.message_class = message_class
        try:
            self._walk = _as_function(_compile_struct(message_class, {}))
        except _Unsupported:
            self._walk = None

    @classmethod
    def of(cls, message_class) -> 'CdrLayout':
        layout = cls._cache.get(message_class)
        if layout is None:
            layout = cls._cache[message_class] = cls(message_class)
        return layout

    def check(self, data: bytes) -> None:
        check_header(data)
        if self._walk is None or data[:2] not in _PLAIN_CDR:
            deserialize_other(data, self.message_class)
            return
        context = [data[1:2] == b"\x01", _MAX_PADDING]   # little-endian?, padding allowed
        try:
            end = self._walk(data, 0, context)
        except (struct.error, IndexError) as exc:
            raise MalformedMessage('truncated', f'{self.type_name}: {exc}') from None
        _check_end(data, end, self.type_name, context[1])


def _type_name(message_class) -> str:
    module = message_class.__module__.split('.')
    return f'{module[0]}/{module[1].lstrip("_")}/{message_class.__name__}'


_U32 = {True: struct.Struct('<I'), False: struct.Struct('>I')}


# A compiled field is either a fixed table -- `table[offset % 8]` is how far the field moves
# an offset that has that residue (alignment is all that varies) -- or a function
# (data, offset, context) -> offset past the field; context = [little-endian?, padding the
# end may carry]. Runs of fixed fields merge into one table,
# so an Odometry's 85 doubles cost one lookup.

def _fixed_primitive(size: int) -> tuple:
    return tuple(_align(r, size) - r + size for r in range(8))


def _then(first: tuple, second: tuple) -> tuple:
    return tuple(first[r] + second[(r + first[r]) % 8] for r in range(8))


def _as_function(item):
    if callable(item):
        return item
    table = item

    def fixed(data, offset, context):
        return offset + table[offset & 7]
    return fixed


def _compile_struct(message_class, memo):
    """A fixed table or a function for one `message_class` value (see above)."""
    if message_class in memo:
        return memo[message_class]
    items = []
    for slot_type in message_class.SLOT_TYPES:
        item = _compile_field(slot_type, memo)
        if items and not callable(item) and not callable(items[-1]):
            items[-1] = _then(items[-1], item)
        else:
            items.append(item)
    if len(items) == 1:
        memo[message_class] = items[0]
        return items[0]
    steps = [_as_function(item) for item in items]

    def walk(data, offset, context):
        for step in steps:
            offset = step(data, offset, context)
        return offset

    memo[message_class] = walk
    return walk


def _compile_field(slot_type, memo):
    kind = type(slot_type).__name__
    if kind == 'BasicType':
        return _fixed_primitive(_PRIMITIVE_SIZES[slot_type.typename])
    if kind in ('UnboundedString', 'BoundedString'):
        return _string(getattr(slot_type, 'maximum_size', None))
    if kind in ('UnboundedWString', 'BoundedWString'):
        raise _Unsupported(kind)
    if kind == 'NamespacedType':
        module = importlib.import_module('.'.join(slot_type.namespaces))
        return _compile_struct(getattr(module, slot_type.name), memo)
    if kind == 'Array':
        element = _compile_field(slot_type.value_type, memo)
        if not callable(element):
            table = tuple(0 for _ in range(8))
            for _ in range(slot_type.size):
                table = _then(table, element)
            return table
        return _repeat(element, fixed=slot_type.size)
    if kind in ('UnboundedSequence', 'BoundedSequence'):
        value_type = slot_type.value_type
        wide = type(value_type).__name__ == 'BasicType' and _PRIMITIVE_SIZES[value_type.typename] == 8
        return _repeat(_compile_field(value_type, memo), bound=getattr(slot_type, 'maximum_size', None),
                       wide=wide)
    raise _Unsupported(kind)


def _string(bound):
    # As lenient as rclpy's deserialiser (a length of 0 or a missing NUL pass), so nothing
    # rclpy reads is rejected here; the length must fit in the data and in the bound.
    def string(data, offset, context):
        offset = _align(offset, 4)
        (length,) = _U32[context[0]].unpack_from(data, 4 + offset)
        end = offset + 4 + length
        if 4 + end > len(data):
            raise MalformedMessage('truncated', f'string of {length} B at {4 + offset} runs past the end')
        if bound is not None and length > bound + 1:
            raise MalformedMessage('garbage', f'string of {length - 1} chars exceeds its bound {bound}')
        return end
    return string


def _repeat(element, fixed=None, bound=None, wide=False):
    """An array of `fixed` elements or a sequence (count read from the data, at most `bound`).

    rclpy's serialize_message sizes its buffer by an estimate that aligns an empty sequence of
    8-byte numbers as if it had elements, and reports that size: such bytes (`wide` empty
    sequences) may end with up to 4 more bytes each, which the wire format never carries.
    """
    step = _as_function(element)
    table = None if callable(element) else element
    alignment = None if table is None else _alignment(table)

    def repeat(data, offset, context):
        count = fixed
        if count is None:
            offset = _align(offset, 4)
            (count,) = _U32[context[0]].unpack_from(data, 4 + offset)
            offset += 4
            if bound is not None and count > bound:
                raise MalformedMessage('garbage', f'sequence of {count} exceeds its bound {bound}')
            # Every element takes at least one byte: a count beyond the data is a lie, and
            # stopping here keeps a forged count from costing a long loop.
            if count > len(data) - 4 - offset:
                raise MalformedMessage('truncated', f'sequence of {count} elements at {offset} '
                                                    f'runs past the end ({len(data)} B)')
            if wide and not count:
                context[1] += 4
        if count and alignment:
            first = offset + table[offset & 7]
            if first % alignment == 0:   # from here on every element has the same size
                return first + (count - 1) * table[first & 7]
        for _ in range(count):
            offset = step(data, offset, context)
        return offset
    return repeat


def _alignment(table: tuple) -> int | None:
    """An alignment (1, 2, 4 or 8) such that a fixed element starting on it has one size and
    ends on it again, or None: elements of that type are then walked one by one."""
    for alignment in (1, 2, 4, 8):
        sizes = {table[r] for r in range(0, 8, alignment)}
        if len(sizes) == 1 and all((r + table[r]) % alignment == 0 for r in range(0, 8, alignment)):
            return alignment
    return None
