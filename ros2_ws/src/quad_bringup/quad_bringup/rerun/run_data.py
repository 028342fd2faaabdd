"""A recording as arrays: RunData (odometry, reference, commands, disturbance, status, map, path).

Times: ``sim_time`` is the messages' header stamp (the plant's simulated time, s), ``log_time``
the MCAP log time (wall clock of reception). The plant re-publishes a pending odometry while it
waits in lockstep; repeated stamps are dropped (the last copy is kept). A stamp going backwards
(plant reset) starts a new run; RunData keeps the last run and says so in `notes`.

Conventions: world ENU "world", body FLU "base_link", quaternions [x, y, z, w], SI units.

Decoding is quad_bringup.rerun.decoder's; this module turns its per-topic columns into the
quantities of a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quad_bringup.rerun.decoder import TopicData, read_topics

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
    controller_switch: str = 'controller_switch'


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


@dataclass(frozen=True)
class Switch:
    """A controller switch (quad_msgs/ControllerSwitch) as it happened in the run."""

    t: float                     # s, simulated time of the first step the new law answered
    log_time: int                # ns, wall time of reception
    step: int
    from_controller: str
    to_controller: str
    reason: str                  # parameter | schedule | gains
    changed: tuple[str, ...]
    bumpless: bool

    def text(self) -> str:
        what = (f'{self.from_controller} -> {self.to_controller}' if self.from_controller != self.to_controller
                else f'{self.to_controller}: new gains')
        return (f'controller {what} at step {self.step} ({self.reason}: {", ".join(self.changed)}; '
                + ('bumpless)' if self.bumpless else 'from rest)'))


@dataclass
class RunData:
    """A recording as arrays (SI, world ENU / body FLU, quaternions [x, y, z, w])."""

    source: str
    odom: Series | None = None          # position (N,3), quaternion (N,4), velocity_body, angular_velocity
    pose: Series | None = None          # the plant's TRUE pose: position (N,3), quaternion (N,4)
    reference: Series | None = None     # position (N,3), quaternion (N,4)
    tracking_error: Series | None = None   # error (N,3) = reference - position, m
    cmd: Series | None = None           # thrust (N,), torque (N,3), step (N,)
    disturbance: Series | None = None   # force (N,3), torque (N,3) in `disturbance_frame`
    disturbance_frame: str = 'base_link'
    status: Series | None = None        # step, real_time_factor, crashed, rejected, saturated
    path: np.ndarray | None = None      # (M,3) planned path, world
    obstacles: list[Shape] = field(default_factory=list)
    logs: list[tuple[int, int, str, str]] = field(default_factory=list)   # (log ns, level, node, text)
    switches: list[Switch] = field(default_factory=list)   # controller switches, in time order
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
    pose = _find(topics, names.pose, 'geometry_msgs/msg/PoseStamped')
    if pose is not None and pose.columns is not None and len(pose):
        c = pose.columns
        run.pose = _series(pose, {'position': _vec(c, 'pose.position'),
                                  'quaternion': _vec(c, 'pose.orientation', 'xyzw')}, notes)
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
    switches = _find(topics, names.controller_switch, 'quad_msgs/msg/ControllerSwitch')
    if switches is not None and switches.messages:
        run.switches = sorted((Switch(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, int(t), int(m.step),
                                      m.from_controller, m.to_controller, m.reason, tuple(m.changed),
                                      bool(m.bumpless))
                               for t, m in zip(switches.log_time, switches.messages)), key=lambda s: s.log_time)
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


#: Streams every vehicle of a world shares: in a recording of several, each vehicle's RunData has them.
SHARED_STREAMS = ('obstacles', 'rosout')


def vehicle_topics(topics: dict[str, TopicData], namespace: str) -> dict[str, TopicData]:
    """The topics of the vehicle in ``namespace`` (``/uav1/odom`` ...) and the shared ones."""
    prefix = f'/{namespace.strip("/")}/'
    return {t: d for t, d in topics.items()
            if t.startswith(prefix) or t.rsplit('/', 1)[-1] in SHARED_STREAMS}


def read_vehicle_runs(path: str | Path, namespaces, names: TopicNames = TopicNames()) -> dict[str, RunData]:
    """{namespace: RunData} of a recording of several vehicles, the file read once; each run is
    made of that vehicle's topics (its namespace) and the shared streams."""
    notes: list[str] = []
    topics = read_topics(path, notes=notes)
    runs = {}
    for namespace in namespaces:
        run = run_from_topics(vehicle_topics(topics, namespace), str(path), names)
        run.notes[:0] = notes
        runs[namespace] = run
    return runs


def read_run(path: str | Path, names: TopicNames = TopicNames()) -> RunData:
    """RunData of a recording, a bag folder or an MCAP file (see the module doc for times and
    decoding)."""
    notes: list[str] = []
    run = run_from_topics(read_topics(path, notes=notes), str(path), names)
    run.notes[:0] = notes
    return run


# --- rotation helpers ------------------------------------------------------------------------

def rotate(quaternions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate rows of `vectors` by rows of unit quaternions [x, y, z, w] (body -> world)."""
    u, w = quaternions[:, :3], quaternions[:, 3:4]
    return vectors + 2 * np.cross(u, np.cross(u, vectors) + w * vectors)
