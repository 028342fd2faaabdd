"""`ros2 run quad_bringup recorder`: record every topic of the ROS 2 graph to a rosbag2 bag folder
(metadata.yaml + an MCAP file) that ros2 bag, rosbags, Foxglove and Rerun read.

    ros2 run quad_bringup recorder -o run_bag [--topics /odom /cmd ...]
    ros2 run quad_bringup recorder --ros-args -p output:=run_bag -p compression:=lz4

The folder is quad_bringup.recorder.bag's (layout, metadata, crash recovery), its MCAP file
quad_bringup.recorder.mcap_writer's (format and durability); the readiness status it publishes is
quad_bringup.recorder.status. Every setting is a ROS parameter (RecorderConfig: described, ranged,
read-only where it cannot change while recording); the command line options set them.

Loss: each topic is subscribed RELIABLE when every publisher offers RELIABLE and TRANSIENT_LOCAL
when every publisher offers it (rosbag2's rule), so latched topics published before the recorder
started are delivered on subscription. The DDS reader queue is deep (10,000 per topic: the C++
receive threads keep accepting while Python is busy), and each callback takes everything queued
on every subscription, which keeps the executor's per-wake-up cost out of the per-message
budget (in lockstep all topics of a step arrive together). What cannot be helped: a publisher
with KEEP_LAST depth d overwrites samples the recorder has not acknowledged once it is d behind,
so a CPU-starved recorder can still lose data (bench/bench_recorder.py measures the margin).

Bad payloads: every message is checked against its type's CDR layout before it is written
(quad_util.cdr.CdrLayout, a few microseconds); bytes that are no message of the type (short,
truncated, oversized, garbage) are counted per topic (status ``rejected``), logged at most every
2 s per topic and kind, and not written, so the file only holds messages every reader can
decode. A 0-byte payload never reaches any reader (Fast DDS drops it, see quad_util.qos); with
these reliable subscriptions it also holds back that one publisher's later samples until its
history forgets it -- the price of losing nothing from every other publisher.

A file that cannot be written (a full disk, a lost mount): the recorder logs
``cannot write <path>: <reason>``, cuts the file back to its last complete record (a chunk
and its indexes), publishes state ``failed`` and exits with code 3; what it had written stays
readable by a non-seeking MCAP reader.

Topic selection, the QoS choice and the configuration are pure; the Recorder node (composition
rather than a Node subclass) and main() import rclpy when they run, so this module imports
without it.
"""
from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from quad_bringup.mcap_schema import QosOffer, canonical_type_name
from quad_bringup.recorder.bag import BagError, BagRecording
from quad_bringup.recorder.mcap_writer import COMPRESSIONS, RecordingSummary, format_summary
from quad_bringup.recorder.status import RecorderStatus, TopicStatus, absolute_topic
from quad_util.config import READ_ONLY, check_settings, setting

EXIT_WRITE_FAILED = 3
FINAL_QUIET = 0.1   # s without a message that ends the final drain


class RecordingFailed(RuntimeError):
    """The output file could not be written; the message names the path and the reason."""


@dataclass(frozen=True)
class RecorderConfig:
    """The recorder's ROS parameters (``ros2 param describe /recorder <name>``); the command line
    options of ``main`` are a shorthand for them. Times in seconds, sizes in bytes."""

    output: str = setting('', 'bag folder to write: metadata.yaml and <folder name>_0.mcap (rosbag2 layout)',
                          change=READ_ONLY)
    topics: tuple = setting((), 'record only these topics (absolute names); empty: every topic',
                            change=READ_ONLY, items=str)
    exclude: str = setting('', 'regular expression; matching topics are not recorded', change=READ_ONLY)
    include_hidden: bool = setting(False, "also topics with a '_'-prefixed name token", change=READ_ONLY)
    discovery_period: float = setting(0.2, 'time between graph polls', 's', gt=0.0, le=60.0, change=READ_ONLY)
    depth: int = setting(10000, 'subscription KEEP_LAST depth: DDS keeps receiving (C++ threads) while '
                         'Python stalls, up to this many messages per topic', ge=1, le=1_000_000,
                         change=READ_ONLY)
    drain_limit: int = setting(2000, 'messages taken per callback before yielding', ge=1, le=1_000_000)
    batch_period: float = setting(0.02, 'least time between two wake-ups to take messages: the recorder takes '
                                  'batches instead of competing with the lockstep loop at every step '
                                  '(0: take every message as it comes)', 's', ge=0.0, le=1.0,
                                  change=READ_ONLY)
    nice: int = setting(5, 'os.nice increment of the recorder process at start (0: none): under CPU '
                        'contention the lockstep pair runs first, the recorder catches up from its queues '
                        'and the writers\' 10,000-sample histories', ge=0, le=19, change=READ_ONLY)
    compression: str = setting('zstd', 'chunk compression', choices=COMPRESSIONS, change=READ_ONLY)
    chunk_size: int = setting(1024 * 1024, 'uncompressed messages per chunk', 'B', ge=1, le=1 << 30,
                              change=READ_ONLY)
    max_chunk_age: float = setting(1.0, 'a chunk (and metadata.yaml) reaches the disk at most this long '
                                   'after its first message: what SIGKILL can lose', 's', gt=0.0, le=3600.0)
    status_period: float = setting(1.0, 'time between periodic status messages', 's', gt=0.0, le=3600.0)
    progress_period: float = setting(5.0, 'time between progress log lines', 's', gt=0.0, le=3600.0)
    final_drain_timeout: float = setting(1.0, 'time spent taking queued messages at shutdown', 's',
                                         ge=0.0, le=600.0)
    overwrite: bool = setting(False, 'replace a bag already in the output folder', change=READ_ONLY)

    def __post_init__(self):
        check_settings(self)
        if self.exclude:
            try:
                re.compile(self.exclude)
            except re.error as exc:
                raise ValueError(f'exclude = {self.exclude!r} is no regular expression: {exc}') from None
        if Path(self.output).suffix == '.mcap':
            raise ValueError(f'output = {self.output!r}: the recorder writes a bag folder (metadata.yaml and '
                             'the MCAP inside it); name the folder, e.g. run_bag')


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


# --- the node ----------------------------------------------------------------------------------

class Recorder:
    """The rclpy side: polls the graph, subscribes raw, writes into a BagRecording.

    Its settings are the node's parameters (RecorderConfig, declared with
    quad_util.params.LiveParameters); ``overrides`` (rclpy Parameters, e.g. from the command
    line) take precedence over ``--ros-args -p``. Raises ParameterError for an invalid
    configuration and BagError for an output folder it may not use.
    Composition rather than a Node subclass keeps this module importable without rclpy.
    """

    def __init__(self, overrides: Sequence = (), context=None, node_name: str = 'recorder'):
        from diagnostic_msgs.msg import DiagnosticStatus
        from quad_util.params import LiveParameters, ParameterError
        from quad_util.qos import LATCHED_QOS

        import rclpy

        self.node = rclpy.create_node(node_name, context=context, parameter_overrides=list(overrides))
        self.log = self.node.get_logger()
        self.params = LiveParameters(self.node, {'': RecorderConfig}, apply=self._apply)
        config = self.config = self.params['']
        if not config.output:
            raise ParameterError('no output bag folder: give -o FOLDER (or --ros-args -p output:=FOLDER)')
        self.recording = BagRecording(config.output, config.compression, config.chunk_size,
                                      config.overwrite)
        self._append = self.recording.recording.write   # the per-message path, one call shorter
        from quad_util.node import ThrottledWarning
        self._warn = ThrottledWarning(self.log)
        self._subscriptions: dict[str, object] = {}      # topic -> rclpy Subscription
        self._hot: list = []                             # the same subscriptions, for the executor
        self._channels: dict[str, int] = {}
        self._skipped: set[str] = set()                  # types we cannot import (warned once)
        self._matched: dict[str, int] = {}
        self._layouts: dict[int, object] = {}            # channel id -> quad_util.cdr.CdrLayout
        self._rejected: dict[str, int] = {}              # topic -> payloads refused
        self.failure: str | None = None                  # why the file could not be written
        self._last_progress = (time.monotonic(), 0)
        self._status_pub = self.node.create_publisher(DiagnosticStatus, '~/status', LATCHED_QOS)
        self.status_topic = self._status_pub.topic_name
        self._discovery_timer = self.node.create_timer(config.discovery_period, self.discover)
        self._flush_timer = self._status_timer = None
        self._start_timers(config)
        self.log.info(f'recording to the bag folder {config.output} '
                      f'({"topics " + ", ".join(config.topics) if config.topics else "all topics"})')
        self.discover()
        self.publish_status()

    def _start_timers(self, config: RecorderConfig) -> None:
        for timer in (self._flush_timer, self._status_timer):
            if timer is not None:
                self.node.destroy_timer(timer)
        self._flush_timer = self.node.create_timer(min(config.max_chunk_age / 2, 0.25), self._flush_old_chunk)
        self._status_timer = self.node.create_timer(config.status_period, self.publish_status)

    def _apply(self, changes) -> None:
        self.config = self.params['']
        if any({'max_chunk_age', 'status_period'} & set(c.fields) for c in changes):
            self._start_timers(self.config)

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
        from quad_util.cdr import CdrLayout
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
        try:
            channel_id = self.recording.add_channel(topic, type_name, offers, type_hash)
        except OSError as exc:   # metadata.yaml is rewritten for every new topic
            self._fail(exc)
        self._channels[topic] = channel_id
        self._layouts[channel_id] = CdrLayout.of(msg_class)
        self._rejected[topic] = 0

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
        from quad_util.cdr import MalformedMessage

        try:
            self._layouts[channel_id].check(data)
        except MalformedMessage as exc:
            topic = self.recording.channel_topic(channel_id)
            self._rejected[topic] += 1
            self._warn(f'{topic}.{exc.kind}', f'not recording a payload on {topic} ({len(data)} B): {exc} '
                       f'({self._rejected[topic]} rejected on this topic so far)')
            return
        received = info.get('received_timestamp') or time.time_ns()
        sent = info.get('source_timestamp') or received
        try:
            self._append(channel_id, data, received, sent)
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        """Stop on a file that cannot be written: say so, keep what is readable, raise."""
        # Name the file that failed: the bag's MCAP, or its metadata.yaml.
        self.failure = f'cannot write {exc.filename or self.recording.path}: {exc.strerror or exc}'
        self.recording.abandon()
        self.log.error(f'{self.failure}; stopping. The {self.recording.durable_messages} messages of its '
                       'complete chunks stay readable (the file has no summary section)')
        try:
            self.publish_status('failed')
        except Exception:  # noqa: BLE001 - the status is a courtesy; the error is logged above
            pass
        raise RecordingFailed(self.failure)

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
        try:
            self.recording.flush_if_older(self.config.max_chunk_age)
        except OSError as exc:
            self._fail(exc)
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
                               self.recording.topics[topic].messages, self._rejected[topic])
            for topic in self._subscriptions}, sum(self._rejected.values()))

    def publish_status(self, state: str = 'recording') -> None:
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

        status = self.status(state)
        msg = DiagnosticStatus(level=DiagnosticStatus.ERROR if state == 'failed' else DiagnosticStatus.OK,
                               name=self.node.get_fully_qualified_name(),
                               message=self.failure if state == 'failed' else f'{state} {len(status.topics)} topics',
                               hardware_id=str(self.config.output))
        msg.values = [KeyValue(key=k, value=v) for k, v in status.to_key_values()]
        self._status_pub.publish(msg)

    def finish(self) -> RecordingSummary:
        """Take what is still queued, publish 'finished', close the file.

        Messages still in flight (in Fast DDS's shared-memory port, or a reliable sample being
        repaired) reach the queues a little later, all the more so for a recorder that runs
        niced: it drains until the queues stayed empty for FINAL_QUIET s, within
        ``final_drain_timeout``."""
        now = time.monotonic()
        deadline, last_taken = now + self.config.final_drain_timeout, now
        while now < deadline and now - last_taken < FINAL_QUIET:
            if self.drain_all():
                last_taken = time.monotonic()
            else:
                time.sleep(0.005)
            now = time.monotonic()
        try:
            summary = self.recording.close()
        except OSError as exc:
            self._fail(exc)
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


# --- command line ----------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    defaults = RecorderConfig()
    p = argparse.ArgumentParser(
        prog='recorder', description='Record ROS 2 topics to a rosbag2 bag folder (metadata.yaml and an '
        'MCAP file, "ros2" profile) that ros2 bag info/play, rosbags, Foxglove and Rerun open. Stop with '
        'SIGINT/SIGTERM to finalise it. Readiness: diagnostic_msgs/DiagnosticStatus on /<node>/status '
        '("recording N topics").',
        epilog='Every option sets the ROS parameter of the same name (underscores for dashes), which can '
        'also be given as --ros-args -p NAME:=VALUE or a params file; an option wins over both. '
        '`ros2 param describe /recorder` lists them with their ranges.')
    p.add_argument('-o', '--output', default=None, metavar='FOLDER',
                   help='bag folder to write (created; refused if not empty unless --overwrite)')
    group = p.add_mutually_exclusive_group()
    group.add_argument('--topics', nargs='+', default=None, metavar='TOPIC', help='record only these topics')
    group.add_argument('-a', '--all', action='store_true',
                       help='record every topic (default when --topics is not given)')
    p.add_argument('--exclude', default=None, metavar='REGEX', help='skip topics matching REGEX')
    p.add_argument('--include-hidden', action='store_true', default=None,
                   help='with --all, also hidden topics')
    p.add_argument('--compression', choices=COMPRESSIONS, default=None,
                   help=f'chunk compression (default {defaults.compression})')
    p.add_argument('--chunk-size', type=int, default=None, help=f'bytes per chunk (default {defaults.chunk_size})')
    p.add_argument('--max-chunk-age', type=float, default=None,
                   help=f's; a chunk is written at most this long after its first message '
                        f'(default {defaults.max_chunk_age:g})')
    p.add_argument('--depth', type=int, default=None, help=f'subscription queue depth (default {defaults.depth})')
    p.add_argument('--batch-period', type=float, default=None,
                   help=f's between wake-ups taking messages (default {defaults.batch_period:g}; 0: every message)')
    p.add_argument('--nice', type=int, default=None,
                   help=f'lower the recorder\'s CPU priority by this much (default {defaults.nice}; 0: unchanged)')
    p.add_argument('--discovery-period', type=float, default=None,
                   help=f's between graph polls (default {defaults.discovery_period:g})')
    p.add_argument('--status-period', type=float, default=None,
                   help=f's between status messages (default {defaults.status_period:g})')
    p.add_argument('--node-name', default='recorder')
    p.add_argument('--overwrite', action='store_true', default=None, help='replace a bag in the output folder')
    return p


def overrides_from_args(args: argparse.Namespace) -> list:
    """The parameters the given options stand for (options left out leave their parameter alone)."""
    from rclpy.parameter import Parameter

    given = {'output': args.output, 'exclude': args.exclude, 'include_hidden': args.include_hidden,
             'compression': args.compression, 'chunk_size': args.chunk_size,
             'max_chunk_age': args.max_chunk_age, 'depth': args.depth, 'batch_period': args.batch_period,
             'nice': args.nice,
             'discovery_period': args.discovery_period, 'status_period': args.status_period,
             'overwrite': args.overwrite}
    if args.topics:
        given['topics'] = [absolute_topic(t) for t in args.topics]
    return [Parameter(name, value=value) for name, value in given.items() if value is not None]


def recorder_command(output: str | Path, topics: Sequence[str] = (), *extra: str) -> list[str]:
    """argv that starts the recorder as its own process (for NodeProcess / subprocess):
    ``ros2 run quad_bringup recorder -o OUTPUT [--topics ...] [extra ...]``."""
    cmd = ['ros2', 'run', 'quad_bringup', 'recorder', '-o', str(output)]
    if topics:
        cmd += ['--topics', *topics]
    return cmd + list(extra)


def main(argv: Sequence[str] | None = None) -> int:
    import rclpy
    from quad_util import profiling
    from quad_util.executor import HotPathExecutor
    from quad_util.params import ParameterError
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    args = build_parser().parse_args(argv)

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
    code = 0
    try:
        recorder = Recorder(overrides_from_args(args), node_name=args.node_name)
        # rclpy's executor would spend most of the recorder's CPU rebuilding its wait set (on
        # a 2-core machine, CPU the lockstep loop needs): wait on the subscriptions alone.
        if recorder.config.nice:
            os.nice(recorder.config.nice)
        executor = HotPathExecutor(recorder.hot_subscriptions, batch_period=recorder.config.batch_period)
        executor.add_node(recorder.node)
        sampler = profiling.start_from_environment()
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        profiling.finish(sampler, args.node_name)
        summary = recorder.finish()
    except (ParameterError, BagError) as exc:
        print(f'recorder: {exc}', file=sys.stderr)
        code = 2
    except RecordingFailed as exc:
        print(f'recorder: {exc}', file=sys.stderr, flush=True)
        code = EXIT_WRITE_FAILED
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if recorder is not None:
            if summary is None and getattr(recorder, 'recording', None) is not None \
                    and recorder.failure is None:
                try:
                    summary = recorder.recording.close('interrupted')
                except OSError as exc:
                    recorder.recording.abandon()
                    print(f'recorder: cannot write {recorder.config.output}: {exc.strerror or exc}', file=sys.stderr)
                    code = EXIT_WRITE_FAILED
            recorder.destroy()
        rclpy.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    if summary is not None:
        print(format_summary(summary), flush=True)
    return code
