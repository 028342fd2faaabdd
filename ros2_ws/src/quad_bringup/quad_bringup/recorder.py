"""Record every topic of the ROS 2 graph to an MCAP file that rosbag2, Foxglove and Rerun read.

    ros2 run quad_bringup recorder -o run.mcap [--topics /odom /cmd ...]

File format (MCAP "ros2" profile, as rosbag2_storage_mcap writes it in Jazzy):
  - schemas: name ``pkg/msg/Type``, encoding ``ros2msg``, full definition (quad_bringup.mcap_schema);
  - channels: message encoding ``cdr``; metadata ``offered_qos_profiles`` (the publishers' QoS
    as the graph reports them, YAML) and ``topic_type_hash`` (``RIHS01_…``);
  - messages: the serialised CDR bytes as received (raw subscriptions, never re-encoded);
    ``log_time`` = DDS reception time and ``publish_time`` = DDS source timestamp (the
    publisher's wall clock at publish), both ns since the Unix epoch, exactly the pair rosbag2
    records. Simulated time lives in the messages' header stamps; ``sequence`` is the recorder's
    per-channel count (1, 2, …), so a gap can never hide in it;
  - chunked (1 MiB), zstd-compressed, with message indexes, statistics and summary offsets.

Loss: each topic is subscribed RELIABLE when every publisher offers RELIABLE and TRANSIENT_LOCAL
when every publisher offers it (rosbag2's rule), so latched topics published before the recorder
started are delivered on subscription. The DDS reader queue is deep (10,000 per topic: the C++
receive threads keep accepting while Python is busy), and each callback takes everything queued
on every subscription, which keeps the executor's per-wake-up cost out of the per-message
budget (in lockstep all topics of a step arrive together). What cannot be helped: a publisher
with KEEP_LAST depth d overwrites samples the recorder has not acknowledged once it is d behind,
so a CPU-starved recorder can still lose data (bench/bench_recorder.py measures the margin).

Durability: a chunk is closed and written at most `max_chunk_age` seconds after its first
message; a recorder killed with SIGKILL leaves a file that a non-seeking MCAP reader reads up to
its last complete chunk. SIGINT/SIGTERM drain the queues, close the chunk and write the summary.

Readiness (for the orchestrator; no sleeps): the recorder publishes
``diagnostic_msgs/msg/DiagnosticStatus`` on ``/<node name>/status`` (``/recorder/status``),
RELIABLE + TRANSIENT_LOCAL depth 1, whenever its subscriptions or their matched publishers change
and every `status_period` seconds. ``message`` reads ``recording N topics``; ``values`` hold
``state``, ``output``, ``messages`` and one entry per recorded topic, key the topic name, value
``<type> matched_publishers=<n> messages=<n>``. RecorderStatus.from_message parses it and
RecorderStatus.covers(...) tells whether given topics are matched with enough publishers. The same
"recording N topics" line goes to the log.

The pure parts (config, topic selection, QoS choice, MCAP writing, status parsing) do not import
rclpy; Recorder and main() do.
"""
from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

from quad_bringup.mcap_schema import (MESSAGE_ENCODING, PROFILE, QosOffer, channel_metadata,
                                      canonical_type_name, message_definition)

COMPRESSIONS = ('zstd', 'lz4', 'none')
LIBRARY = 'quadstack-recorder'


@dataclass(frozen=True)
class RecorderConfig:
    """Recorder settings. Times in seconds, sizes in bytes."""

    output: str = 'run.mcap'
    topics: tuple[str, ...] = ()         # record these (absolute names); empty: every topic
    exclude: str = ''                    # regex; matching topics are not recorded
    include_hidden: bool = False         # also topics with a '_'-prefixed name token
    discovery_period: float = 0.2        # s between graph polls
    depth: int = 10000                   # subscription KEEP_LAST depth: DDS keeps receiving (C++ threads)
                                         # while Python stalls, up to this many messages per topic
    drain_limit: int = 2000              # messages taken per callback before yielding
    compression: str = 'zstd'            # zstd | lz4 | none (chunk compression)
    chunk_size: int = 1024 * 1024        # B of uncompressed messages per chunk
    max_chunk_age: float = 1.0           # s; bounds what SIGKILL can lose
    status_period: float = 1.0           # s between periodic status messages
    progress_period: float = 5.0         # s between progress log lines
    final_drain_timeout: float = 1.0     # s spent taking queued messages at shutdown
    overwrite: bool = False              # replace an existing output file

    def __post_init__(self):
        if self.compression not in COMPRESSIONS:
            raise ValueError(f'unknown compression {self.compression!r}; valid: {", ".join(COMPRESSIONS)}')
        for name in ('discovery_period', 'max_chunk_age', 'status_period', 'progress_period'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0 s, got {getattr(self, name)!r}')
        if self.depth < 1 or self.drain_limit < 1 or self.chunk_size < 1:
            raise ValueError('depth, drain_limit and chunk_size must be >= 1')
        if self.exclude:
            re.compile(self.exclude)


# --- topic selection and QoS ------------------------------------------------------------------

def is_hidden(topic: str) -> bool:
    """ROS hidden names: any token starting with '_' (rcl's convention, `ros2 topic list -a`)."""
    return any(token.startswith('_') for token in topic.split('/') if token)


def select_topics(graph: Iterable[tuple[str, Sequence[str]]], config: RecorderConfig,
                  own: Iterable[str] = ()) -> list[tuple[str, str]]:
    """(topic, type) pairs to record from get_topic_names_and_types() output.

    Explicit `config.topics` are taken as given (hidden or not); otherwise every visible topic.
    `own` names (the recorder's status topic) are never recorded. A topic advertised with several
    types is recorded with its first type.
    """
    wanted = {absolute_topic(t) for t in config.topics}
    exclude = re.compile(config.exclude) if config.exclude else None
    own = set(own)
    chosen = []
    for name, types in graph:
        if not types or name in own:
            continue
        if wanted:
            if name not in wanted:
                continue
        elif is_hidden(name) and not config.include_hidden:
            continue
        if exclude is not None and exclude.search(name):
            continue
        chosen.append((name, canonical_type_name(types[0])))
    return chosen


def absolute_topic(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


@dataclass(frozen=True)
class RequestQos:
    """What the recorder asks for on one topic (history is always KEEP_LAST `depth`)."""

    reliability: str   # 'reliable' | 'best_effort'
    durability: str    # 'transient_local' | 'volatile'
    depth: int


def request_qos(offers: Sequence[QosOffer], depth: int) -> RequestQos:
    """rosbag2's adaptation: the strongest request every offer is compatible with.

    RELIABLE only if all publishers are reliable (a reliable reader does not match a best-effort
    writer); TRANSIENT_LOCAL only if all are, likewise.
    """
    reliable = bool(offers) and all(o.reliability == 'reliable' for o in offers)
    latched = bool(offers) and all(o.durability == 'transient_local' for o in offers)
    return RequestQos('reliable' if reliable else 'best_effort',
                      'transient_local' if latched else 'volatile', depth)


# --- MCAP writing ----------------------------------------------------------------------------

class _UnbufferedFile:
    """A write-through file for mcap.Writer: every record the writer emits (a whole chunk and its
    message indexes) reaches the OS at once, so SIGKILL cannot leave half of a chunk in a Python
    buffer. mcap.Writer wraps RawIOBase objects in a BufferedWriter, hence no subclassing."""

    def __init__(self, path: Path, overwrite: bool):
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        self._fd = os.open(path, flags, 0o644)
        self._offset = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
            self._offset += written
        return len(data)

    def tell(self) -> int:
        return self._offset

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


@dataclass
class TopicStats:
    topic: str
    type_name: str
    channel_id: int
    messages: int = 0
    bytes: int = 0
    first_log_time: int = 0   # ns
    last_log_time: int = 0    # ns


@dataclass(frozen=True)
class RecordingSummary:
    """What a finished recording holds (a value; format_summary renders it)."""

    path: str
    messages: int
    bytes_written: int           # message payload bytes
    file_size: int               # B on disk
    wall_duration: float         # s from open to close
    topics: tuple[TopicStats, ...]
    success: bool
    message: str


class McapRecording:
    """An MCAP file being written with the ROS 2 profile; one channel per topic."""

    def __init__(self, path: str | Path, compression: str = 'zstd', chunk_size: int = 1024 * 1024,
                 overwrite: bool = False):
        from mcap.writer import CompressionType, Writer

        if compression not in COMPRESSIONS:
            raise ValueError(f'unknown compression {compression!r}; valid: {", ".join(COMPRESSIONS)}')
        self.path = Path(path)
        self._file = _UnbufferedFile(self.path, overwrite)
        kind = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}[compression]
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kind)
        self._writer.start(profile=PROFILE, library=_library_string())
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicStats] = {}
        self._by_channel: dict[int, TopicStats] = {}
        self.messages = 0
        self.bytes = 0
        self._unflushed_since: float | None = None   # monotonic time of the oldest unflushed message
        self._opened = time.monotonic()
        self.closed: RecordingSummary | None = None

    def add_channel(self, topic: str, type_name: str, offers: Sequence[QosOffer] = (),
                    type_hash: str = '') -> int:
        """Register `topic`; returns its channel id. The schema is shared per type."""
        if topic in self.topics:
            raise ValueError(f'topic {topic} already has a channel')
        type_name = canonical_type_name(type_name)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            definition = message_definition(type_name)
            schema_id = self._writer.register_schema(definition.name, definition.encoding,
                                                     definition.data)
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(topic, MESSAGE_ENCODING, schema_id,
                                                   channel_metadata(offers, type_hash))
        stats = TopicStats(topic, type_name, channel_id)
        self.topics[topic] = stats
        self._by_channel[channel_id] = stats
        return channel_id

    def write(self, channel_id: int, data: bytes, log_time: int, publish_time: int) -> None:
        """Append one serialised message; times in ns since the Unix epoch."""
        stats = self._by_channel[channel_id]
        stats.messages += 1
        stats.bytes += len(data)
        if stats.messages == 1:
            stats.first_log_time = log_time
        stats.last_log_time = log_time
        self._writer.add_message(channel_id, log_time, data, publish_time, sequence=stats.messages)
        self.messages += 1
        self.bytes += len(data)
        if self._unflushed_since is None:
            self._unflushed_since = time.monotonic()

    def flush_if_older(self, max_age: float) -> bool:
        """Close the chunk in progress if its oldest message waited `max_age` s; True if it did."""
        if self._unflushed_since is None or time.monotonic() - self._unflushed_since < max_age:
            return False
        self.flush()
        return True

    def flush(self) -> None:
        """Write the chunk in progress now (a SIGKILL after this loses nothing written so far)."""
        self._writer.flush()
        self._unflushed_since = None

    def close(self, message: str = 'finished') -> RecordingSummary:
        """Write the summary section and close the file; idempotent."""
        if self.closed is None:
            self._writer.finish()
            self._file.close()
            self.closed = RecordingSummary(
                path=str(self.path), messages=self.messages, bytes_written=self.bytes,
                file_size=self.path.stat().st_size, wall_duration=time.monotonic() - self._opened,
                topics=tuple(self.topics.values()), success=True, message=message)
        return self.closed


def _library_string() -> str:
    try:
        from importlib.metadata import version
        return f'{LIBRARY}; mcap {version("mcap")}'
    except Exception:  # metadata missing in an unusual install; the string is informative only
        return LIBRARY


def format_summary(summary: RecordingSummary) -> str:
    """A per-topic table: messages, bytes and mean receive rate over wall time."""
    rows = [f'{"topic":<28} {"type":<36} {"messages":>9} {"kB":>9} {"wall Hz":>8}']
    for t in sorted(summary.topics, key=lambda s: s.topic):
        span = (t.last_log_time - t.first_log_time) * 1e-9
        rate = (t.messages - 1) / span if t.messages > 1 and span > 0 else 0.0
        rows.append(f'{t.topic:<28} {t.type_name:<36} {t.messages:>9} {t.bytes / 1e3:>9.1f} {rate:>8.1f}')
    rows.append(f'{"total":<28} {len(summary.topics):>3} topics{"":<25} {summary.messages:>9} '
                f'{summary.bytes_written / 1e3:>9.1f}')
    rows.append(f'{summary.path}: {summary.file_size / 1e3:.1f} kB on disk, '
                f'{summary.wall_duration:.1f} s, {summary.message}')
    return '\n'.join(rows)


# --- status (readiness) ----------------------------------------------------------------------

@dataclass(frozen=True)
class TopicStatus:
    type_name: str
    matched_publishers: int
    messages: int


@dataclass(frozen=True)
class RecorderStatus:
    """A parsed /recorder/status message."""

    state: str                         # 'recording' | 'finished'
    output: str
    messages: int
    topics: dict[str, TopicStatus] = field(default_factory=dict)

    def to_key_values(self) -> list[tuple[str, str]]:
        pairs = [('state', self.state), ('output', self.output), ('messages', str(self.messages))]
        for topic in sorted(self.topics):
            t = self.topics[topic]
            pairs.append((topic, f'{t.type_name} matched_publishers={t.matched_publishers} '
                                 f'messages={t.messages}'))
        return pairs

    @classmethod
    def from_key_values(cls, pairs: Iterable[tuple[str, str]]) -> 'RecorderStatus':
        plain, topics = {}, {}
        for key, value in pairs:
            if key.startswith('/'):
                type_name, *fields = value.split()
                numbers = dict(f.split('=', 1) for f in fields)
                topics[key] = TopicStatus(type_name, int(numbers['matched_publishers']),
                                          int(numbers['messages']))
            else:
                plain[key] = value
        return cls(plain.get('state', ''), plain.get('output', ''), int(plain.get('messages', 0)),
                   topics)

    @classmethod
    def from_message(cls, msg) -> 'RecorderStatus':
        """From a diagnostic_msgs/msg/DiagnosticStatus published by the recorder."""
        return cls.from_key_values((kv.key, kv.value) for kv in msg.values)

    def covers(self, topics: Iterable[str], min_publishers: dict[str, int] | None = None) -> bool:
        """True when recording and every topic is subscribed with at least `min_publishers[topic]`
        (default 1) publishers matched; the orchestrator checks this before starting a run."""
        need = min_publishers or {}
        return self.state == 'recording' and all(
            absolute_topic(t) in self.topics
            and self.topics[absolute_topic(t)].matched_publishers >= need.get(t, 1) for t in topics)


# --- the node ----------------------------------------------------------------------------------

class Recorder:
    """The rclpy side: polls the graph, subscribes raw, writes into a McapRecording.

    Composition rather than a Node subclass keeps this module importable without rclpy.
    """

    def __init__(self, config: RecorderConfig, context=None, node_name: str = 'recorder'):
        from diagnostic_msgs.msg import DiagnosticStatus
        from quad_util.qos import LATCHED_QOS

        import rclpy

        self.config = config
        self.node = rclpy.create_node(node_name, context=context)
        self.log = self.node.get_logger()
        self.recording = McapRecording(config.output, config.compression, config.chunk_size,
                                       config.overwrite)
        self._subscriptions: dict[str, object] = {}      # topic -> rclpy Subscription
        self._hot: list = []                             # the same subscriptions, for the executor
        self._channels: dict[str, int] = {}
        self._skipped: set[str] = set()                  # types we cannot import (warned once)
        self._matched: dict[str, int] = {}
        self._last_progress = (time.monotonic(), 0)
        self._status_pub = self.node.create_publisher(DiagnosticStatus, '~/status', LATCHED_QOS)
        self.status_topic = self._status_pub.topic_name
        self._discovery_timer = self.node.create_timer(config.discovery_period, self.discover)
        self._flush_timer = self.node.create_timer(min(config.max_chunk_age / 2, 0.25),
                                                   self._flush_old_chunk)
        self._status_timer = self.node.create_timer(config.status_period, self.publish_status)
        self.log.info(f'recording to {config.output} '
                      f'({"topics " + ", ".join(config.topics) if config.topics else "all topics"})')
        self.discover()
        self.publish_status()

    # graph polling -------------------------------------------------------------------------
    def discover(self) -> None:
        graph = self.node.get_topic_names_and_types()
        changed = False
        for topic, type_name in select_topics(graph, self.config, own=[self.status_topic]):
            if topic in self._subscriptions or topic in self._skipped:
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue   # QoS follows the publishers; a topic with none yet is revisited later
            changed |= self._subscribe(topic, type_name, infos)
        matched = {t: s.get_publisher_count() for t, s in self._subscriptions.items()}
        if changed or matched != self._matched:
            self._matched = matched
            self.publish_status()
        if changed:
            self.log.info(f'recording {len(self._subscriptions)} topics: '
                          f'{", ".join(sorted(self._subscriptions))}')

    def _subscribe(self, topic: str, type_name: str, infos) -> bool:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        msg_class = _import_message(type_name)
        if msg_class is None:
            self._skipped.add(topic)
            self.log.warning(f'not recording {topic}: message type {type_name} is not importable')
            return False
        offers = [QosOffer.from_profile(i.qos_profile) for i in infos
                  if canonical_type_name(i.topic_type) == type_name]
        want = request_qos(offers, self.config.depth)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=want.depth,
            reliability=(ReliabilityPolicy.RELIABLE if want.reliability == 'reliable'
                         else ReliabilityPolicy.BEST_EFFORT),
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if want.durability == 'transient_local'
                        else DurabilityPolicy.VOLATILE))
        type_hash = next((str(i.topic_type_hash) for i in infos
                          if canonical_type_name(i.topic_type) == type_name), '')
        channel_id = self.recording.add_channel(topic, type_name, offers, type_hash)
        self._channels[topic] = channel_id

        def on_message(data, info, channel_id=channel_id):
            self._write(channel_id, data, info)
            # In lockstep every topic of a step arrives at once: take them all in this wake-up.
            self.drain_all()

        self._subscriptions[topic] = self.node.create_subscription(msg_class, topic, on_message,
                                                                    qos, raw=True)
        self._hot = list(self._subscriptions.values())
        self.log.info(f'subscribed {topic} [{type_name}] {want.reliability}, {want.durability}, '
                      f'{len(offers)} publisher(s)')
        return True

    def hot_subscriptions(self) -> list:
        """Every recorded topic's subscription (what ``HotPathExecutor`` waits on)."""
        return self._hot

    # message path ----------------------------------------------------------------------------
    def _write(self, channel_id: int, data: bytes, info: dict) -> None:
        received = info.get('received_timestamp') or time.time_ns()
        sent = info.get('source_timestamp') or received
        self.recording.write(channel_id, data, received, sent)

    def _drain(self, subscription, channel_id: int) -> None:
        # The executor rebuilds its wait set for every message it hands out; taking what is
        # already queued here costs a fraction of that and keeps bursts from overflowing.
        for _ in range(self.config.drain_limit):
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, True)
            if taken is None:
                return
            self._write(channel_id, taken[0], taken[1])

    def drain_all(self) -> int:
        """Take every queued message of every subscription; returns how many."""
        before = self.recording.messages
        for topic, subscription in self._subscriptions.items():
            self._drain(subscription, self._channels[topic])
        return self.recording.messages - before

    def _flush_old_chunk(self) -> None:
        self.recording.flush_if_older(self.config.max_chunk_age)
        now = time.monotonic()
        last_time, last_count = self._last_progress
        if now - last_time >= self.config.progress_period and self.recording.messages != last_count:
            rate = (self.recording.messages - last_count) / (now - last_time)
            self.log.info(f'{self.recording.messages} messages written '
                          f'({rate:.0f}/s, {len(self._subscriptions)} topics)')
            self._last_progress = (now, self.recording.messages)

    # status --------------------------------------------------------------------------------
    def status(self, state: str = 'recording') -> RecorderStatus:
        return RecorderStatus(state, str(self.config.output), self.recording.messages, {
            topic: TopicStatus(self.recording.topics[topic].type_name,
                               self._subscriptions[topic].get_publisher_count(),
                               self.recording.topics[topic].messages)
            for topic in self._subscriptions})

    def publish_status(self, state: str = 'recording') -> None:
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

        status = self.status(state)
        msg = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.node.get_fully_qualified_name(),
                               message=f'{state} {len(status.topics)} topics',
                               hardware_id=str(self.config.output))
        msg.values = [KeyValue(key=k, value=v) for k, v in status.to_key_values()]
        self._status_pub.publish(msg)

    def finish(self) -> RecordingSummary:
        """Take what is still queued, publish 'finished', close the file."""
        deadline = time.monotonic() + self.config.final_drain_timeout
        while time.monotonic() < deadline and self.drain_all():
            pass
        summary = self.recording.close()
        try:
            self.publish_status('finished')
        except Exception:  # the context may already be shut down; the file is what matters
            pass
        return summary

    def destroy(self) -> None:
        self.node.destroy_node()


def _import_message(type_name: str):
    import importlib

    package, namespace, name = canonical_type_name(type_name).split('/')
    try:
        return getattr(importlib.import_module(f'{package}.{namespace}'), name)
    except (ImportError, AttributeError):
        return None


# --- a sample recording without a graph ---------------------------------------------------------

SAMPLE_TOPICS = ('/clock', '/odom', '/pose', '/disturbance', '/status', '/cmd', '/reference',
                 '/tracking_error', '/obstacles', '/path')


def write_sample_recording(path: str | Path, duration: float, rng, rate_hz: float = 250.0,
                           pose_rate_hz: float = 50.0, status_rate_hz: float = 5.0,
                           overwrite: bool = False, compression: str = 'zstd',
                           start_ns: int = 1_700_000_000_000_000_000) -> RecordingSummary:
    """Write the recording a spiral flight of the quadstack graph would produce, without a graph.

    Same topics, types, frames and stamps as the plant/controller/planner nodes (odom, clock,
    disturbance, cmd, reference, tracking_error at `rate_hz`; pose at `pose_rate_hz`; status at
    `status_rate_hz`; latched obstacles and path first), real CDR from rclpy's serializer, written
    through McapRecording. The flight is the paper's spiral (radius 5 m, 3 turns, z 3 -> 10 m)
    tracked by a damped second-order response, with four pulse disturbances whose start times and
    directions come from `rng` (numpy.random.Generator). Log and publish times are `start_ns` plus
    the simulated time, so the same seed writes the same messages. For converter tests, benchmarks
    and docs.
    """
    import numpy as np
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped, Vector3Stamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from quad_msgs.msg import SimStatus, ThrustTorque
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from visualization_msgs.msg import Marker, MarkerArray

    dt = 1.0 / rate_hz
    steps = int(round(duration * rate_hz))
    t = np.arange(steps) * dt
    turns, radius, z0, z1 = 3.0, 5.0, 3.0, 10.0
    phase = 2 * np.pi * turns * t / max(duration, dt)
    ref = np.column_stack([radius * np.cos(phase), radius * np.sin(phase),
                           z0 + (z1 - z0) * t / max(duration, dt)])
    ref_vel = np.gradient(ref, dt, axis=0)
    ref_acc = np.gradient(ref_vel, dt, axis=0)
    mass = 1.0
    pulse_starts = np.sort(rng.uniform(0.1, 0.9, 4)) * duration
    pulse_dirs = rng.normal(size=(4, 3)) * np.array([1.0, 1.0, 0.3])
    pulse_dirs *= 3.0 / np.linalg.norm(pulse_dirs, axis=1, keepdims=True)   # 3 N pulses
    force = np.zeros((steps, 3))
    for start, f in zip(pulse_starts, pulse_dirs):
        force[(t >= start) & (t < start + 0.5)] = f
    # A feed-forward tracker with damped second-order error dynamics (omega 4 rad/s, zeta 0.9)
    # stands in for the closed loop: the error comes from the start and the pulses only.
    omega, zeta = 4.0, 0.9
    pos = np.empty_like(ref)
    vel = np.zeros(3)
    p = ref[0].copy()
    for k in range(steps):
        pos[k] = p
        acc = (ref_acc[k] + omega**2 * (ref[k] - p) + 2 * zeta * omega * (ref_vel[k] - vel)
               + force[k] / mass)
        vel = vel + acc * dt
        p = p + vel * dt
    yaw = np.unwrap(np.arctan2(np.gradient(pos[:, 1]), np.gradient(pos[:, 0])))
    roll = np.clip(0.05 * force[:, 1], -0.3, 0.3)
    pitch = np.clip(-0.05 * force[:, 0], -0.3, 0.3)
    quat = _quaternion_from_rpy(roll, pitch, yaw)

    # Around and inside the spiral, clear of it: x, y, base z, radius, cylinder height (0: hemisphere).
    obstacles = [(0.0, 0.0, 0.0, 1.5, 6.0), (8.5, 2.0, 0.0, 1.2, 8.0), (-8.0, -4.0, 0.0, 2.0, 0.0),
                 (2.0, -9.0, 0.0, 2.5, 0.0)]
    rec = McapRecording(path, compression=compression, overwrite=overwrite)
    t0 = int(start_ns)
    ids = {}

    def channel(topic, type_name, latched=False):
        offer = QosOffer(durability='transient_local' if latched else 'volatile')
        ids[topic] = rec.add_channel(topic, type_name, [offer])

    for topic, type_name, latched in (
            ('/obstacles', 'visualization_msgs/msg/MarkerArray', True),
            ('/path', 'nav_msgs/msg/Path', True), ('/clock', 'rosgraph_msgs/msg/Clock', False),
            ('/odom', 'nav_msgs/msg/Odometry', False), ('/disturbance', 'geometry_msgs/msg/WrenchStamped', False),
            ('/pose', 'geometry_msgs/msg/PoseStamped', False), ('/status', 'quad_msgs/msg/SimStatus', False),
            ('/cmd', 'quad_msgs/msg/ThrustTorque', False), ('/reference', 'geometry_msgs/msg/PoseStamped', False),
            ('/tracking_error', 'geometry_msgs/msg/Vector3Stamped', False)):
        channel(topic, type_name, latched)

    def put(topic, msg, stamp_ns):
        log_time = t0 + stamp_ns
        rec.write(ids[topic], serialize_message(msg), log_time, log_time)

    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = 'world'
    markers.markers.append(clear)
    for i, (x, y, zb, r, h) in enumerate(obstacles):
        pieces = ([(Marker.CYLINDER, zb + h / 2, (2 * r, 2 * r, h))] if h > 0 else []) + \
            [(Marker.SPHERE, zb + h, (2 * r,) * 3)]
        for j, (kind, z, scale) in enumerate(pieces):
            m = Marker(type=kind, action=Marker.ADD, id=2 * i + j,
                       ns='obstacle/cylinder' if h > 0 else 'obstacle/hemisphere')
            m.header.frame_id = 'world'
            m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = scale
            m.color.r, m.color.g, m.color.b, m.color.a = 0.55, 0.55, 0.6, 0.8
            markers.markers.append(m)
    put('/obstacles', markers, 0)
    planned = PathMsg()
    planned.header.frame_id = 'world'
    for point in ref[::max(1, steps // 200)]:
        ps = PoseStamped()
        ps.header.frame_id = 'world'
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in point)
        ps.pose.orientation.w = 1.0
        planned.poses.append(ps)
    put('/path', planned, 0)

    pose_every = max(1, int(round(rate_hz / pose_rate_hz)))
    status_every = max(1, int(round(rate_hz / status_rate_hz)))
    hover = mass * 9.81
    for k in range(steps):
        ns = int(round(t[k] * 1e9))
        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, 'world', 'base_link'
        pp, q = odom.pose.pose.position, odom.pose.pose.orientation
        pp.x, pp.y, pp.z = (float(v) for v in pos[k])
        q.x, q.y, q.z, q.w = (float(v) for v in quat[k])
        put('/odom', odom, ns)
        put('/clock', Clock(clock=stamp), ns)
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = stamp, 'base_link'
        body_force = _rotate(quat[k], force[k], inverse=True)
        wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (float(v) for v in body_force)
        put('/disturbance', wrench, ns)
        if k % pose_every == 0:
            pose = PoseStamped(header=odom.header, pose=odom.pose.pose)
            put('/pose', pose, ns)
        if k % status_every == 0:
            status = SimStatus(step=k, sim_time=float(t[k]), lockstep=True, real_time_factor=1.0)
            status.header.stamp, status.header.frame_id = stamp, 'world'
            put('/status', status, ns)
        cmd = ThrustTorque(step=k, thrust=float(hover + mass * omega**2 * (ref[k, 2] - pos[k, 2])))
        cmd.header.stamp, cmd.header.frame_id = stamp, 'base_link'
        cmd.torque.x, cmd.torque.y = float(0.02 * roll[k]), float(0.02 * pitch[k])
        put('/cmd', cmd, ns)
        reference = PoseStamped()
        reference.header.stamp, reference.header.frame_id = stamp, 'world'
        rp = reference.pose.position
        rp.x, rp.y, rp.z = (float(v) for v in ref[k])
        reference.pose.orientation.w = 1.0
        put('/reference', reference, ns)
        err = Vector3Stamped()
        err.header = reference.header
        err.vector.x, err.vector.y, err.vector.z = (float(v) for v in ref[k] - pos[k])
        put('/tracking_error', err, ns)
    return rec.close()


def _quaternion_from_rpy(roll, pitch, yaw):
    """[x, y, z, w] rows for intrinsic Z-Y-X (yaw, pitch, roll) angles in rad."""
    import numpy as np

    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy])


def _rotate(q, v, inverse=False):
    """Rotate vector v by unit quaternion q = [x, y, z, w] (its inverse if `inverse`)."""
    import numpy as np

    u = -np.asarray(q[:3]) if inverse else np.asarray(q[:3])
    w = q[3]
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)


# --- command line ----------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    defaults = RecorderConfig()
    p = argparse.ArgumentParser(
        prog='recorder', description='Record ROS 2 topics to an MCAP file (rosbag2-compatible '
        '"ros2" profile). Stop with SIGINT/SIGTERM to finalise the file. Readiness: '
        'diagnostic_msgs/DiagnosticStatus on /<node>/status ("recording N topics").')
    p.add_argument('-o', '--output', required=True, help='MCAP file to write')
    group = p.add_mutually_exclusive_group()
    group.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                       help='record only these topics')
    group.add_argument('-a', '--all', action='store_true',
                       help='record every topic (default when --topics is not given)')
    p.add_argument('--exclude', default='', metavar='REGEX', help='skip topics matching REGEX')
    p.add_argument('--include-hidden', action='store_true', help='with --all, also hidden topics')
    p.add_argument('--compression', choices=COMPRESSIONS, default=defaults.compression)
    p.add_argument('--chunk-size', type=int, default=defaults.chunk_size, help='bytes per chunk')
    p.add_argument('--max-chunk-age', type=float, default=defaults.max_chunk_age,
                   help='s; a chunk is written at most this long after its first message')
    p.add_argument('--depth', type=int, default=defaults.depth, help='subscription queue depth')
    p.add_argument('--discovery-period', type=float, default=defaults.discovery_period,
                   help='s between graph polls')
    p.add_argument('--status-period', type=float, default=defaults.status_period)
    p.add_argument('--node-name', default='recorder')
    p.add_argument('--overwrite', action='store_true', help='replace an existing output file')
    return p


def config_from_args(args: argparse.Namespace) -> RecorderConfig:
    return RecorderConfig(
        output=args.output, topics=tuple(absolute_topic(t) for t in args.topics),
        exclude=args.exclude, include_hidden=args.include_hidden, compression=args.compression,
        chunk_size=args.chunk_size, max_chunk_age=args.max_chunk_age, depth=args.depth,
        discovery_period=args.discovery_period, status_period=args.status_period,
        overwrite=args.overwrite)


def recorder_command(output: str | Path, topics: Sequence[str] = (), *extra: str) -> list[str]:
    """argv that starts the recorder as its own process (for NodeProcess / subprocess):
    ``ros2 run quad_bringup recorder -o OUTPUT [--topics ...] [extra ...]``."""
    cmd = ['ros2', 'run', 'quad_bringup', 'recorder', '-o', str(output)]
    if topics:
        cmd += ['--topics', *topics]
    return cmd + list(extra)


def main(argv: Sequence[str] | None = None) -> int:
    import rclpy
    from quad_util.executor import HotPathExecutor
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    args = build_parser().parse_args(argv)
    config = config_from_args(args)
    if Path(config.output).exists() and not config.overwrite:
        print(f'recorder: {config.output} exists (use --overwrite)', file=sys.stderr)
        return 2

    # Own handlers: the first SIGINT/SIGTERM only ends the spin loop, so queued messages are
    # taken and the summary written while the context is still valid; a second one aborts.
    stop = []

    def request_stop(signum, frame):
        if stop:
            raise KeyboardInterrupt
        stop.append(signum)

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=['recorder', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    recorder = None
    summary = None
    try:
        recorder = Recorder(config, node_name=args.node_name)
        # rclpy's executor would spend most of the recorder's CPU rebuilding its wait set (on
        # a 2-core machine, CPU the lockstep loop needs): wait on the subscriptions alone.
        executor = HotPathExecutor(recorder.hot_subscriptions)
        executor.add_node(recorder.node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        summary = recorder.finish()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if recorder is not None:
            if summary is None:
                summary = recorder.recording.close('interrupted')
            recorder.destroy()
        rclpy.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    if summary is not None:
        print(format_summary(summary), flush=True)
    return 0
