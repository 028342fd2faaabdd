"""Turn a quadstack MCAP recording into arrays (RunData) and into a Rerun recording.

Reading: messages are taken from the MCAP as raw CDR. Types without unbounded sequences (Odometry,
PoseStamped, Vector3Stamped, WrenchStamped, ThrustTorque, SimStatus, Clock …) are decoded
column-wise with numpy: messages of one layout are stacked into a byte matrix and each field is a
strided view at its offset, so decoding cost does not grow with per-message Python work. The
layout is computed from the schema stored in the file (ros2msg), for every group of messages
whose string and sequence lengths agree, and checked against every message. Types with
sequences (Path, MarkerArray, Log) are decoded per message with mcap_ros2.

Times: ``sim_time`` is the messages' header stamp (the plant's simulated time, s), ``log_time``
the MCAP log time (wall clock of reception). The plant re-publishes a pending odometry while it
waits in lockstep; repeated stamps are dropped (the last copy is kept). A stamp going backwards
(plant reset) starts a new run; RunData keeps the last run and says so in `notes`.

Conventions: world ENU "world", body FLU "base_link", quaternions [x, y, z, w], SI units.

Writing: quad_bringup.blueprint lays out the views; log_run sends every series with
``rr.send_columns`` (one call per entity), the map and the planned path as static data.
"""
from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from quad_bringup.mcap_schema import parse_message_definition, split_type_name

APPLICATION_ID = 'quadstack_replay'
SIM_TIME = 'sim_time'
LOG_TIME = 'log_time'

# --- ros2msg schema parsing ------------------------------------------------------------------

PRIMITIVE_DTYPES = {
    'bool': '?', 'byte': 'u1', 'char': 'u1', 'uint8': 'u1', 'int8': 'i1', 'int16': '<i2',
    'uint16': '<u2', 'int32': '<i4', 'uint32': '<u4', 'int64': '<i8', 'uint64': '<u8',
    'float32': '<f4', 'float64': '<f8'}
STRING_TYPES = ('string', 'wstring')
_FIELD = re.compile(r'^\s*([a-zA-Z0-9_/]+)(?:<=\d+)?(\[(<=)?(\d*)\])?\s+([a-zA-Z0-9_]+)\s*(=)?')


@dataclass(frozen=True)
class FieldSpec:
    name: str
    type: str                # primitive name, 'string', or 'pkg/Type'
    length: int | None       # None: scalar; n >= 0: fixed array of n; -1: sequence


def parse_schema(schema_name: str, text: str) -> dict[str, list[FieldSpec]]:
    """{'pkg/Type': fields} for the root type and every type its ros2msg definition embeds."""
    sections = parse_message_definition(text)
    package, _, name = split_type_name(schema_name)
    root = f'{package}/{name}'
    out = {}
    for key, body in sections.items():
        type_name = root if key == '' else key
        pkg = type_name.split('/')[0]
        fields = []
        for line in body.splitlines():
            line = line.split('#', 1)[0]
            match = _FIELD.match(line)
            if not match or match.group(6):      # no field, or a constant
                continue
            ftype, array, bounded, size, fname = match.group(1, 2, 3, 4, 5)
            if ftype not in PRIMITIVE_DTYPES and ftype not in STRING_TYPES:
                ftype = ftype if '/' in ftype else f'{pkg}/{ftype}'
                parts = ftype.split('/')
                if len(parts) == 3:
                    ftype = f'{parts[0]}/{parts[2]}'
            length = None if array is None else (-1 if bounded or not size else int(size))
            fields.append(FieldSpec(fname, ftype, length))
        out[type_name] = fields
    return out


def has_sequences(defs: dict[str, list[FieldSpec]], type_name: str) -> bool:
    """Whether any field, at any depth, is an unbounded or bounded sequence."""
    for f in defs[type_name]:
        if f.length == -1:
            return True
        if f.type in defs and has_sequences(defs, f.type):
            return True
    return False


# --- column-wise CDR decoding ----------------------------------------------------------------

class LayoutError(ValueError):
    """A message does not match the layout its schema implies (truncated, big-endian, …)."""


def _layout(defs, type_name: str, data: bytes):
    """Walk one CDR message: ([(path, offset, dtype, count)], [(path, offset, nbytes)], [prefix offsets])."""
    if len(data) < 4 or data[0] != 0 or data[1] != 0x01:
        raise LayoutError('only little-endian plain CDR is decoded column-wise')
    numeric, strings, prefixes = [], [], []
    end = len(data)

    def align(offset: int, size: int) -> int:
        return offset + (-(offset - 4)) % size

    def walk(tname: str, offset: int, prefix: str) -> int:
        for f in defs[tname]:
            path = f'{prefix}{f.name}'
            count = 1 if f.length is None else f.length
            if f.length == -1:
                raise LayoutError(f'{path} is a sequence')
            if f.type in PRIMITIVE_DTYPES:
                dtype = np.dtype(PRIMITIVE_DTYPES[f.type])
                offset = align(offset, dtype.itemsize)
                numeric.append((path, offset, dtype, None if f.length is None else count))
                offset += dtype.itemsize * count
            elif f.type in STRING_TYPES:
                for i in range(count):
                    offset = align(offset, 4)
                    if offset + 4 > end:
                        raise LayoutError('message ends inside a string length')
                    n = int.from_bytes(data[offset:offset + 4], 'little')
                    prefixes.append(offset)
                    strings.append((path if f.length is None else f'{path}[{i}]', offset + 4, n))
                    offset += 4 + n
            elif f.type in defs:
                for i in range(count):
                    offset = walk(f.type, offset,
                                  f'{path}.' if f.length is None else f'{path}[{i}].')
            else:
                raise LayoutError(f'no definition for {f.type}')
            if offset > end:
                raise LayoutError('message shorter than its layout')
        return offset

    walk(type_name, 4, '')
    return numeric, strings, prefixes


def decode_columns(defs: dict[str, list[FieldSpec]], type_name: str,
                   payloads: Sequence[bytes]) -> dict[str, np.ndarray]:
    """Decode messages of a sequence-free type into {field path: array with one row per message}.

    Fixed arrays give 2-D arrays, strings object arrays. Raises LayoutError if a message cannot
    be decoded this way (the caller then decodes per message).
    """
    n = len(payloads)
    if n == 0:
        return {}
    columns: dict[str, np.ndarray] = {}
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=n)
    pending = [np.flatnonzero(lengths == size) for size in np.unique(lengths)]
    while pending:
        rows = pending.pop()
        first = payloads[rows[0]]
        numeric, strings, prefixes = _layout(defs, type_name, first)
        size = len(first)
        mat = np.frombuffer(b''.join(payloads[i] for i in rows), dtype=np.uint8).reshape(len(rows), size)
        # Strings of different lengths inside equal-size messages move the later fields: keep the
        # rows whose length prefixes all agree with the first row, revisit the rest.
        same = np.ones(len(rows), dtype=bool)
        for off in prefixes:
            same &= (mat[:, off:off + 4] == mat[0, off:off + 4]).all(axis=1)
        if not same.all():
            pending.append(rows[~same])
            rows, mat = rows[same], mat[same]
        if not (mat[:, 1] == mat[0, 1]).all():
            raise LayoutError('mixed CDR encapsulations in one topic')
        for path, off, dtype, count in numeric:
            width = dtype.itemsize * (count or 1)
            block = np.ascontiguousarray(mat[:, off:off + width]).view(dtype)
            values = block.reshape(len(rows)) if count is None else block.reshape(len(rows), count)
            column = columns.get(path)
            if column is None:
                column = columns[path] = np.empty((n,) + values.shape[1:], dtype=dtype)
            column[rows] = values
        for path, off, nbytes in strings:
            raw = mat[:, off:off + max(nbytes - 1, 0)]
            column = columns.get(path)
            if column is None:
                column = columns[path] = np.empty(n, dtype=object)
            if (raw == raw[0]).all():
                column[rows] = bytes(raw[0]).decode('utf-8', 'replace')
            else:
                column[rows] = [bytes(r).decode('utf-8', 'replace') for r in raw]
    return columns


# --- reading a recording ---------------------------------------------------------------------

@dataclass
class TopicData:
    """All messages of one topic: log times and either columns or decoded objects."""

    topic: str
    type_name: str
    log_time: np.ndarray                       # int64 ns
    columns: dict[str, np.ndarray] | None = None
    messages: list | None = None               # mcap_ros2 objects, for types with sequences

    def __len__(self) -> int:
        return len(self.log_time)


def read_topics(path: str | Path, topics: Iterable[str] | None = None,
                notes: list[str] | None = None) -> dict[str, TopicData]:
    """Every topic of an MCAP file (or the given ones), decoded as described in the module doc.

    A file without a summary (recorder killed) is read forward up to its last complete record;
    that is said in `notes` when a list is given.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    wanted = set(topics) if topics is not None else None
    raw: dict[int, list] = {}
    times: dict[int, list] = {}
    channels, schemas = {}, {}
    truncated = None

    def take(records) -> None:
        for schema, channel, message in records:
            if wanted is not None and channel.topic not in wanted:
                continue
            cid = channel.id
            if cid not in raw:
                raw[cid], times[cid] = [], []
                channels[cid], schemas[cid] = channel, schema
            raw[cid].append(message.data)
            times[cid].append(message.log_time)

    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        try:
            summary = reader.get_summary()
        except Exception:  # a recording cut short has no footer/summary
            summary = None
        if summary is not None:
            take(reader.iter_messages(log_time_order=False))
        else:
            # A killed recorder leaves complete chunks and a torn last record: read forward to it.
            from mcap.reader import NonSeekingReader

            stream.seek(0)
            try:
                take(NonSeekingReader(stream).iter_messages(log_time_order=False))
            except Exception as error:  # the torn record
                truncated = f'{type(error).__name__}: {error}'
    if truncated is not None and notes is not None:
        notes.append(f'{path}: no summary, read up to the last complete record ({truncated})')
    elif summary is None and notes is not None:
        notes.append(f'{path}: no summary (recording not finalised)')
    factory = DecoderFactory()
    out = {}
    for cid, payloads in raw.items():
        channel, schema = channels[cid], schemas[cid]
        log_time = np.asarray(times[cid], dtype=np.int64)
        data = TopicData(channel.topic, schema.name if schema else '', log_time)
        defs = parse_schema(schema.name, schema.data.decode()) if schema else None
        root = '{}/{}'.format(*split_type_name(schema.name)[::2]) if schema else ''
        if defs is not None and root in defs and not has_sequences(defs, root):
            try:
                data.columns = decode_columns(defs, root, payloads)
            except LayoutError:
                data.columns = None
        if data.columns is None and schema is not None:
            decode = factory.decoder_for(channel.message_encoding, schema)
            data.messages = [decode(p) for p in payloads]
        out[channel.topic] = data
    return out


@dataclass(frozen=True)
class TopicNames:
    """Which recorded topics feed which quantity: matched on the topic's last name token, so a
    namespaced graph (/uav1/odom) is found too."""

    odom: str = 'odom'
    pose: str = 'pose'
    reference: str = 'reference'
    tracking_error: str = 'tracking_error'
    cmd: str = 'cmd'
    disturbance: str = 'disturbance'
    status: str = 'status'
    obstacles: str = 'obstacles'
    path: str = 'path'
    rosout: str = 'rosout'


@dataclass(frozen=True)
class Shape:
    """One obstacle primitive from a visualization_msgs/Marker (world frame, m)."""

    kind: str                    # 'cylinder' | 'sphere' | 'cube'
    center: np.ndarray           # (3,)
    quaternion: np.ndarray       # (4,) [x, y, z, w]
    size: np.ndarray             # (3,) full extents (marker scale): diameter x, y; height z
    color: np.ndarray            # (4,) RGBA 0..1
    name: str                    # marker ns/id


@dataclass
class Series:
    """Samples of one stream on the simulated-time axis."""

    t: np.ndarray                # s, simulated time (header stamps), increasing
    log_time: np.ndarray         # ns, wall time of reception
    values: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class RunData:
    """A recording as arrays (SI, world ENU / body FLU, quaternions [x, y, z, w])."""

    source: str
    odom: Series | None = None          # position (N,3), quaternion (N,4), velocity_body, angular_velocity
    reference: Series | None = None     # position (N,3), quaternion (N,4)
    tracking_error: Series | None = None   # error (N,3) = reference - position, m
    cmd: Series | None = None           # thrust (N,), torque (N,3), step (N,)
    disturbance: Series | None = None   # force (N,3), torque (N,3) in `disturbance_frame`
    disturbance_frame: str = 'base_link'
    status: Series | None = None        # step, real_time_factor, crashed, rejected, saturated
    path: np.ndarray | None = None      # (M,3) planned path, world
    obstacles: list[Shape] = field(default_factory=list)
    logs: list[tuple[int, int, str, str]] = field(default_factory=list)   # (log ns, level, node, text)
    topics: dict[str, int] = field(default_factory=dict)   # topic -> messages in the file
    notes: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        spans = [s.t[-1] - s.t[0] for s in (self.odom, self.reference, self.cmd) if s is not None and len(s)]
        return float(max(spans)) if spans else 0.0


def _find(topics: dict[str, TopicData], name: str, type_name: str) -> TopicData | None:
    for topic in sorted(topics):
        data = topics[topic]
        if topic.rsplit('/', 1)[-1] == name and data.type_name == type_name:
            return data
    return None


def _stamp_seconds(cols: dict[str, np.ndarray], prefix: str = 'header.stamp.') -> np.ndarray:
    return cols[prefix + 'sec'].astype(np.float64) + cols[prefix + 'nanosec'].astype(np.float64) * 1e-9


def _vec(cols, prefix: str, names: str = 'xyz') -> np.ndarray:
    return np.column_stack([cols[f'{prefix}.{c}'] for c in names]).astype(np.float64)


def _last_run(t: np.ndarray) -> tuple[np.ndarray, bool]:
    """Indices of the samples kept: after the last backwards jump, one per stamp (the last copy)."""
    back = np.flatnonzero(np.diff(t) < 0)
    start = int(back[-1]) + 1 if len(back) else 0
    seg = t[start:]
    # The last copy of each stamp: reverse, take first occurrences, map back.
    rev_unique, rev_index = np.unique(seg[::-1], return_index=True)
    keep = np.sort(len(seg) - 1 - rev_index) + start
    return keep, bool(len(back))


def _series(data: TopicData, values: dict[str, np.ndarray], notes: list[str], t=None) -> Series:
    t = _stamp_seconds(data.columns) if t is None else t
    keep, reset = _last_run(t)
    if reset:
        notes.append(f'{data.topic}: stamps go backwards (plant reset); kept the last run')
    if len(keep) < len(t) and not reset:
        notes.append(f'{data.topic}: {len(t) - len(keep)} repeated stamps dropped')
    return Series(t[keep], data.log_time[keep], {k: v[keep] for k, v in values.items()})


def run_from_topics(topics: dict[str, TopicData], source: str = '',
                    names: TopicNames = TopicNames()) -> RunData:
    """RunData from read_topics output; missing topics leave their fields None."""
    run = RunData(source=source, topics={t: len(d) for t, d in topics.items()})
    notes = run.notes
    odom = _find(topics, names.odom, 'nav_msgs/msg/Odometry')
    if odom is not None and odom.columns is not None and len(odom):
        c = odom.columns
        run.odom = _series(odom, {
            'position': _vec(c, 'pose.pose.position'),
            'quaternion': _vec(c, 'pose.pose.orientation', 'xyzw'),
            'velocity_body': _vec(c, 'twist.twist.linear'),
            'angular_velocity': _vec(c, 'twist.twist.angular')}, notes)
    elif (pose := _find(topics, names.pose, 'geometry_msgs/msg/PoseStamped')) is not None and len(pose):
        c = pose.columns
        run.odom = _series(pose, {'position': _vec(c, 'pose.position'),
                                  'quaternion': _vec(c, 'pose.orientation', 'xyzw')}, notes)
        notes.append(f'no odometry; vehicle pose from {pose.topic}')
    ref = _find(topics, names.reference, 'geometry_msgs/msg/PoseStamped')
    if ref is not None and ref.columns is not None and len(ref):
        c = ref.columns
        run.reference = _series(ref, {'position': _vec(c, 'pose.position'),
                                      'quaternion': _vec(c, 'pose.orientation', 'xyzw')}, notes)
    err = _find(topics, names.tracking_error, 'geometry_msgs/msg/Vector3Stamped')
    if err is not None and err.columns is not None and len(err):
        run.tracking_error = _series(err, {'error': _vec(err.columns, 'vector')}, notes)
    cmd = _find(topics, names.cmd, 'quad_msgs/msg/ThrustTorque')
    if cmd is not None and cmd.columns is not None and len(cmd):
        c = cmd.columns
        run.cmd = _series(cmd, {'thrust': c['thrust'].astype(np.float64), 'torque': _vec(c, 'torque'),
                                'step': c['step'].astype(np.int64)}, notes)
    dist = _find(topics, names.disturbance, 'geometry_msgs/msg/WrenchStamped')
    if dist is not None and dist.columns is not None and len(dist):
        c = dist.columns
        run.disturbance = _series(dist, {'force': _vec(c, 'wrench.force'),
                                         'torque': _vec(c, 'wrench.torque')}, notes)
        run.disturbance_frame = str(c['header.frame_id'][-1]) or 'base_link'
    status = _find(topics, names.status, 'quad_msgs/msg/SimStatus')
    if status is not None and status.columns is not None and len(status):
        c = status.columns
        run.status = _series(status, {k: c[k] for k in ('step', 'real_time_factor', 'crashed',
                                                        'rejected_commands', 'saturated_commands')}, notes)
    path = _find(topics, names.path, 'nav_msgs/msg/Path')
    if path is not None and path.messages:
        last = path.messages[-1]
        run.path = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                             for p in last.poses], dtype=np.float64).reshape(-1, 3)
    markers = _find(topics, names.obstacles, 'visualization_msgs/msg/MarkerArray')
    if markers is not None and markers.messages:
        run.obstacles = shapes_from_markers(markers.messages[-1].markers, notes)
    rosout = _find(topics, names.rosout, 'rcl_interfaces/msg/Log')
    if rosout is not None and rosout.messages:
        run.logs = [(int(t), int(m.level), m.name, m.msg) for t, m in zip(rosout.log_time, rosout.messages)]
    return run


MARKER_KINDS = {1: 'cube', 2: 'sphere', 3: 'cylinder'}   # visualization_msgs/Marker type values


def shapes_from_markers(markers, notes: list[str] | None = None) -> list[Shape]:
    """Obstacle primitives of a MarkerArray, read generically from type, pose, scale and color.

    Markers are replayed in order: DELETEALL (3) clears what came before, DELETE (2) removes one
    ns/id, ADD/MODIFY (0) sets it. Types other than cube/sphere/cylinder are skipped (noted).
    """
    shapes: dict[tuple[str, int], Shape] = {}
    skipped = 0
    for m in markers:
        key = (m.ns, m.id)
        if m.action == 3:
            shapes.clear()
            continue
        if m.action == 2:
            shapes.pop(key, None)
            continue
        kind = MARKER_KINDS.get(m.type)
        if kind is None:
            skipped += 1
            continue
        p, q, s, c = m.pose.position, m.pose.orientation, m.scale, m.color
        quat = np.array([q.x, q.y, q.z, q.w], dtype=np.float64)
        norm = np.linalg.norm(quat)
        shapes[key] = Shape(kind, np.array([p.x, p.y, p.z], dtype=np.float64),
                            quat / norm if norm > 0 else np.array([0.0, 0.0, 0.0, 1.0]),
                            np.array([s.x, s.y, s.z], dtype=np.float64),
                            np.array([c.r, c.g, c.b, c.a if c.a > 0 else 1.0], dtype=np.float64),
                            f'{m.ns}/{m.id}')
    if skipped and notes is not None:
        notes.append(f'{skipped} obstacle markers of unsupported types skipped')
    return list(shapes.values())


def read_run(path: str | Path, names: TopicNames = TopicNames()) -> RunData:
    """RunData of an MCAP recording (see the module doc for times and decoding)."""
    notes: list[str] = []
    run = run_from_topics(read_topics(path, notes=notes), str(path), names)
    run.notes[:0] = notes
    return run


# --- rotation helpers ------------------------------------------------------------------------

def rotate(quaternions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate rows of `vectors` by rows of unit quaternions [x, y, z, w] (body -> world)."""
    u, w = quaternions[:, :3], quaternions[:, 3:4]
    return vectors + 2 * np.cross(u, np.cross(u, vectors) + w * vectors)


# --- Rerun -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class ReplayConfig:
    """How a run looks in Rerun (lengths in m, forces in N)."""

    arrow_scale: float = 0.3          # m of arrow per N of disturbance force
    torque_arrow_scale: float = 2.0   # m of arrow per N·m of disturbance torque
    arrow_threshold: float = 1e-6     # N or N·m; smaller disturbances draw no arrow
    axis_length: float = 1.2          # m, body axes (drawn larger than the 0.5 m airframe to be seen in a 20 m scene)
    body_half_size: tuple[float, float, float] = (0.35, 0.35, 0.06)   # m, vehicle box
    point_radius: float = 0.08        # m, reference marker
    line_radius: float = 0.03         # m, path and trajectory lines


@dataclass(frozen=True)
class ConvertResult:
    """What convert() wrote."""

    rrd: str
    entities: tuple[str, ...]
    samples: int              # rows sent on the sim_time timeline
    read_seconds: float       # s reading + decoding the MCAP
    log_seconds: float        # s building and writing the Rerun recording
    success: bool
    message: str


COLORS = {'actual': (230, 120, 30), 'reference': (60, 130, 230), 'x': (220, 60, 60),
          'y': (60, 180, 75), 'z': (60, 100, 230), 'path': (40, 200, 120),
          'trajectory': (255, 150, 40), 'arrow': (255, 40, 200), 'torque_arrow': (40, 230, 230),
          'thrust': (200, 200, 200)}


def _columns(rr, t: np.ndarray, log_ns: np.ndarray):
    return [rr.TimeColumn(SIM_TIME, duration=t), rr.TimeColumn(LOG_TIME, timestamp=log_ns * 1e-9)]


def log_run(run: RunData, recording, config: ReplayConfig = ReplayConfig()) -> list[str]:
    """Send `run` to a Rerun RecordingStream with send_columns; returns the entity paths."""
    import rerun as rr

    entities: list[str] = []

    def static(entity: str, *archetypes) -> None:
        for archetype in archetypes:
            recording.log(entity, archetype, static=True)
        entities.append(entity)

    def scalars(entity: str, series: Series, values: np.ndarray, name: str, color) -> None:
        static(entity, rr.SeriesLines(names=name, colors=[color], widths=1.5))
        rr.send_columns(entity, indexes=_columns(rr, series.t, series.log_time),
                        columns=rr.Scalars.columns(scalars=values.astype(np.float64)),
                        recording=recording)

    static('/world', rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    by_kind: dict[str, list[Shape]] = {}
    for shape in run.obstacles:
        by_kind.setdefault(shape.kind, []).append(shape)
    for kind, shapes in by_kind.items():
        centers = np.array([s.center for s in shapes])
        quats = np.array([s.quaternion for s in shapes])
        sizes = np.array([s.size for s in shapes])
        colors = (np.array([s.color for s in shapes]) * 255).astype(np.uint8)
        labels = [s.name for s in shapes]
        if kind == 'cylinder':
            archetype = rr.Cylinders3D(lengths=sizes[:, 2], radii=sizes[:, :2].mean(axis=1) / 2,
                                       centers=centers, quaternions=quats, colors=colors,
                                       fill_mode='solid')
        elif kind == 'sphere':
            archetype = rr.Ellipsoids3D(half_sizes=sizes / 2, centers=centers, quaternions=quats,
                                        colors=colors, fill_mode='solid')
        else:
            archetype = rr.Boxes3D(half_sizes=sizes / 2, centers=centers, quaternions=quats,
                                   colors=colors, fill_mode='solid')
        static(f'/world/obstacles/{kind}s', archetype)
        recording.log(f'/world/obstacles/{kind}s', rr.AnyValues(marker=labels), static=True)
    if run.path is not None and len(run.path) > 1:
        static('/world/path', rr.LineStrips3D([run.path], colors=[COLORS['path']],
                                              radii=config.line_radius))
    if run.reference is not None and len(run.reference):
        ref = run.reference
        static('/world/reference/line', rr.LineStrips3D([ref.values['position']],
                                                        colors=[COLORS['reference']],
                                                        radii=config.line_radius / 2))
        static('/world/reference', rr.Points3D.from_fields(colors=[COLORS['reference']],
                                                            radii=config.point_radius))
        rr.send_columns('/world/reference', indexes=_columns(rr, ref.t, ref.log_time),
                        columns=rr.Points3D.columns(positions=ref.values['position']),
                        recording=recording)
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/position/{axis}/reference', ref, ref.values['position'][:, i],
                    f'{axis} reference', COLORS['reference'])
    if run.odom is not None and len(run.odom):
        od = run.odom
        static('/world/trajectory', rr.LineStrips3D([od.values['position']],
                                                    colors=[COLORS['trajectory']],
                                                    radii=config.line_radius))
        static('/world/vehicle', rr.TransformAxes3D(axis_length=config.axis_length))
        rr.send_columns('/world/vehicle', indexes=_columns(rr, od.t, od.log_time),
                        columns=rr.Transform3D.columns(translation=od.values['position'],
                                                       quaternion=od.values['quaternion']),
                        recording=recording)
        static('/world/vehicle/body', rr.Boxes3D(half_sizes=[config.body_half_size],
                                                 colors=[(90, 90, 100)], fill_mode='solid'))
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/position/{axis}/actual', od, od.values['position'][:, i],
                    f'{axis} flown', COLORS['actual'])
    if run.tracking_error is not None and len(run.tracking_error):
        te = run.tracking_error
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/tracking_error/{axis}', te, te.values['error'][:, i], f'e{axis}', COLORS[axis])
        scalars('/plots/tracking_error/norm', te, np.linalg.norm(te.values['error'], axis=1),
                '|e|', (200, 200, 200))
    if run.cmd is not None and len(run.cmd):
        cm = run.cmd
        scalars('/plots/command/thrust', cm, cm.values['thrust'], 'thrust N', COLORS['thrust'])
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/command/torque/{axis}', cm, cm.values['torque'][:, i],
                    f'torque {axis} N·m', COLORS[axis])
    if run.disturbance is not None and len(run.disturbance):
        di = run.disturbance
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/disturbance/force/{axis}', di, di.values['force'][:, i],
                    f'force {axis} N ({run.disturbance_frame})', COLORS[axis])
            scalars(f'/plots/disturbance/torque/{axis}', di, di.values['torque'][:, i],
                    f'torque {axis} N·m', COLORS[axis])
        entities += _log_disturbance_arrows(rr, run, recording, config)
    if run.status is not None and len(run.status):
        scalars('/plots/status/real_time_factor', run.status,
                run.status.values['real_time_factor'].astype(np.float64), 'real-time factor',
                (180, 180, 180))
    if run.logs:
        levels = {10: 'DEBUG', 20: 'INFO', 30: 'WARN', 40: 'ERROR', 50: 'FATAL'}
        log_ns = np.array([entry[0] for entry in run.logs], dtype=np.int64)
        rr.send_columns('/logs', indexes=[rr.TimeColumn(LOG_TIME, timestamp=log_ns * 1e-9)],
                        columns=rr.TextLog.columns(
                            text=[f'[{e[2]}] {e[3]}' for e in run.logs],
                            level=[levels.get(e[1], 'INFO') for e in run.logs]),
                        recording=recording)
        entities.append('/logs')
    return sorted(set(entities))


def _log_disturbance_arrows(rr, run: RunData, recording, config: ReplayConfig) -> list[str]:
    """Force and torque arrows while a pulse acts; an empty row ends each pulse so it vanishes.

    Wrenches in base_link are drawn under the vehicle's transform (so in the body frame, from its
    centre); in any other frame they are taken as world vectors anchored at the vehicle position.
    """
    di = run.disturbance
    body_frame = run.disturbance_frame in ('base_link', 'body', '')
    entities = []
    for part, scale, color in (('force', config.arrow_scale, COLORS['arrow']),
                               ('torque', config.torque_arrow_scale, COLORS['torque_arrow'])):
        vectors = di.values[part]
        active = np.linalg.norm(vectors, axis=1) > config.arrow_threshold
        if not active.any():
            continue
        # Rows sent: every active sample, the first sample and the first one after each pulse.
        edges = np.flatnonzero(np.diff(active.astype(np.int8)) != 0) + 1
        rows = np.union1d(np.flatnonzero(active), np.concatenate([[0], edges]))
        on = active[rows]
        shown = vectors[rows][on] * scale
        if body_frame:
            entity, origins = f'/world/vehicle/disturbance/{part}', np.zeros_like(shown)
        else:
            entity = f'/world/disturbance/{part}'
            origins = np.zeros_like(shown)
            if run.odom is not None and len(run.odom):
                idx = np.clip(np.searchsorted(run.odom.t, di.t[rows][on]), 0, len(run.odom) - 1)
                origins = run.odom.values['position'][idx]
        recording.log(entity, rr.Arrows3D.from_fields(colors=[color], radii=0.03), static=True)
        columns = rr.Arrows3D.columns(vectors=shown, origins=origins)
        rr.send_columns(entity, indexes=_columns(rr, di.t[rows], di.log_time[rows]),
                        columns=columns.partition(on.astype(np.int64)), recording=recording)
        entities.append(entity)
    return entities


def _open_recording(application_id: str, mcap_path, rrd_path, spawn: bool, caller: str):
    """A recording stream named after the MCAP, saving to `rrd_path` or spawning a viewer."""
    import rerun as rr

    recording = rr.RecordingStream(application_id, recording_id=Path(mcap_path).stem)
    if rrd_path is not None:
        recording.save(str(rrd_path))
    elif spawn:
        recording.spawn()
    else:
        raise ValueError(f'{caller} needs rrd_path or spawn=True')
    return recording


def convert(mcap_path: str | Path, rrd_path: str | Path | None = None,
            config: ReplayConfig = ReplayConfig(), names: TopicNames = TopicNames(),
            spawn: bool = False, application_id: str = APPLICATION_ID,
            run: RunData | None = None) -> ConvertResult:
    """Convert a recording: to an .rrd file (with the replay blueprint embedded) or a viewer.

    Pass `run` (read_run of the same file) to skip reading the MCAP again.
    """
    from quad_bringup.blueprint import replay_blueprint

    started = time.perf_counter()
    if run is None:
        run = read_run(mcap_path, names)
    read_seconds = time.perf_counter() - started
    started = time.perf_counter()
    recording = _open_recording(application_id, mcap_path, rrd_path, spawn, 'convert')
    recording.send_blueprint(replay_blueprint(), make_active=True, make_default=True)
    entities = log_run(run, recording, config)
    recording.flush()
    samples = sum(len(s) for s in (run.odom, run.reference, run.tracking_error, run.cmd,
                                   run.disturbance, run.status) if s is not None)
    recording.disconnect()
    log_seconds = time.perf_counter() - started
    missing = [n for n, s in (('odometry', run.odom), ('reference', run.reference)) if s is None]
    message = '; '.join(run.notes + ([f'missing: {", ".join(missing)}'] if missing else [])) or 'ok'
    return ConvertResult(str(rrd_path) if rrd_path else '', tuple(entities), samples, read_seconds,
                         log_seconds, success=not missing, message=message)


def rrd_entities(rrd_path: str | Path) -> dict[str, int]:
    """{entity path: rows} of the first recording in an .rrd (read back with rerun.chunk)."""
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for chunk in RrdReader(rrd_path).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def import_with_rerun(mcap_path: str | Path, rrd_path: str | Path | None = None,
                      spawn: bool = False, application_id: str = 'quadstack') -> ConvertResult:
    """Rerun's own MCAP importer, nothing of ours, plus the MCAP blueprint embedded in the file
    (an .rbl opened beside a .mcap is not applied by rerun 0.41, see quad_bringup.blueprint)."""
    from quad_bringup.blueprint import mcap_blueprint

    started = time.perf_counter()
    recording = _open_recording(application_id, mcap_path, rrd_path, spawn, 'import_with_rerun')
    recording.send_blueprint(mcap_blueprint(), make_active=True, make_default=True)
    recording.log_file_from_path(str(mcap_path))
    recording.flush()
    recording.disconnect()
    entities = tuple(sorted(rrd_entities(rrd_path))) if rrd_path is not None else ()
    return ConvertResult(str(rrd_path or ''), entities, 0, 0.0, time.perf_counter() - started,
                         True, 'rerun MCAP importer')


def screenshot(recording_path: str | Path, png_path: str | Path, *, window_size: str = '1600x900',
               sim_time: float | None = None, timeline: str = SIM_TIME, settle: float = 3.0,
               timeout: float = 90.0, blueprint: str | Path | None = None) -> list[str]:
    """Render a recording headless to a PNG; returns the problems the views report (empty: fine).

    Needs a Vulkan driver (Debian: mesa-vulkan-drivers, software llvmpipe is enough). Starts
    `rerun --headless` on 127.0.0.1 and a free port, opens the file, waits until it is loaded
    and `settle` s more (views fetch their chunks on demand), pauses at `sim_time` s on
    `timeline` ('sim_time' of a replay, 'ros2_timestamp' of Rerun's MCAP import) if given,
    saves the screenshot and stops the viewer.
    """
    import os
    import signal
    import socket
    import subprocess
    import tempfile

    from rerun.experimental import ViewerClient

    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    runtime = tempfile.mkdtemp(prefix='rerun-xdg-')
    # A config of its own with analytics off: the headless viewer sends nothing anywhere.
    config_home = Path(runtime) / 'config'
    (config_home / 'rerun').mkdir(parents=True)
    (config_home / 'rerun' / 'analytics.json').write_text('{"analytics_enabled": false}')
    env = dict(os.environ, WGPU_BACKEND=os.environ.get('WGPU_BACKEND', 'vulkan'),
               XDG_RUNTIME_DIR=runtime, XDG_CONFIG_HOME=str(config_home))
    command = ['rerun', '--headless', '--bind', '127.0.0.1', '--port', str(port),
               '--window-size', window_size, '--hide-welcome-screen']
    viewer = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        client = None
        while client is None:
            if viewer.poll() is not None:
                raise RuntimeError(f'rerun --headless exited with {viewer.returncode} '
                                   '(is a Vulkan driver installed? apt-get install mesa-vulkan-drivers)')
            if time.monotonic() > deadline:
                raise TimeoutError('headless viewer did not answer')
            try:
                client = ViewerClient.connect(f'rerun+http://127.0.0.1:{port}/proxy')
                client.get_state()
            except Exception:  # not listening yet
                client = None
                time.sleep(0.2)
        if blueprint is not None:
            client.open(str(Path(blueprint).resolve()), navigate=False)
        client.open(str(Path(recording_path).resolve()))
        while client.get_state().loading:
            if time.monotonic() > deadline:
                raise TimeoutError(f'{recording_path} did not finish loading')
            time.sleep(0.2)
        if sim_time is not None and timeline == SIM_TIME:
            client.set_time(timeline, duration=float(sim_time), play_state='paused')
        elif sim_time is not None:      # the importer's header-stamp timeline is a timestamp
            client.set_time(timeline, timestamp=float(sim_time), play_state='paused')
        else:
            client.set_time(play_state='paused')
        time.sleep(settle)
        problems = [f'{view.name}: {report.severity}: {report.summary}'
                    for view in client.get_state().views for report in view.reports]
        client.save_screenshot(str(Path(png_path).resolve()))
        return problems
    finally:
        with _suppress_process_errors():
            os.killpg(viewer.pid, signal.SIGTERM)
        try:
            viewer.wait(10)
        except subprocess.TimeoutExpired:
            with _suppress_process_errors():
                os.killpg(viewer.pid, signal.SIGKILL)
            viewer.wait(5)


def _suppress_process_errors():
    import contextlib

    return contextlib.suppress(ProcessLookupError, PermissionError)
