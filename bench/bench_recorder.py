#!/usr/bin/env python3
"""Recorder throughput with zero loss, and replay conversion speed.

Part 1: a publisher process sends nav_msgs/Odometry on several topics at a fixed total rate
(reliable, volatile, KEEP_LAST depth like the plant's STREAM_QOS); the recorder (ros2 run
quad_bringup recorder, its own process) records them into a bag folder; the file is read back
and compared with what was sent. The rate doubles
until messages are lost or the publisher cannot keep up; the last loss-free rate is the
recorder's sustained rate. Goal: the graph's load, 250 Hz x 7 streamed topics = 1750 msg/s.

Part 2: a 60,000-message recording of the graph's topics (quad_bringup.recorder.sample.write_sample_recording)
is decoded with quad_bringup.rerun.decoder (column-wise CDR) and with mcap_ros2 per message, and
converted to .rrd. Goal: the whole conversion within 5 s.

Run:  source scripts/env.sh && python bench/bench_recorder.py [--rates 1000 2000 ...]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import textwrap
import time
from pathlib import Path

GOAL_RATE = 1750.0          # msg/s the recorder must sustain (250 Hz x 7 streams)
GOAL_CONVERT_S = 5.0        # s for a 60,000-message recording

PUBLISHER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.qos import QoSProfile, HistoryPolicy, ReliabilityPolicy
    from nav_msgs.msg import Odometry
    topics, rate, seconds, depth = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    rclpy.init()
    node = rclpy.create_node('bench_publisher')
    qos = QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [node.create_publisher(Odometry, f'stream{i}', qos) for i in range(topics)]
    while any(p.get_subscription_count() < 1 for p in pubs):
        rclpy.spin_once(node, timeout_sec=0.01)
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = 'world', 'base_link'
    total = int(rate * seconds)
    start = time.perf_counter()
    for k in range(total):
        msg.pose.pose.position.x = float(k)
        msg.header.stamp.sec, msg.header.stamp.nanosec = k // 1000, (k % 1000) * 1_000_000
        pubs[k % topics].publish(msg)
        delay = start + (k + 1) / rate - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    elapsed = time.perf_counter() - start
    print(f'SENT {total} {elapsed:.6f}', flush=True)
    try:
        rclpy.spin(node)
    except BaseException:
        pass
''')


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def count_messages(bag: Path) -> dict[str, int]:
    from mcap.reader import make_reader

    from quad_bringup.recorder.bag import storage_files

    (path,) = storage_files(bag)
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    return {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}


class StatusWatcher:
    """Follows /recorder/status from this process (its own rclpy context on the bench's domain)."""

    def __init__(self, domain_id: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticStatus
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from quad_bringup.recorder.status import RecorderStatus

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('bench_status', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.latest = None
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.node.create_subscription(
            DiagnosticStatus, '/recorder/status',
            lambda msg: setattr(self, 'latest', RecorderStatus.from_message(msg)), qos)

    def spin(self, seconds: float) -> None:
        self.executor.spin_once(timeout_sec=seconds)

    def spin_until(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.spin(0.05)
            if self.latest is not None and predicate(self.latest):
                return self.latest
        raise TimeoutError(f'timed out waiting for {what}')

    def settle(self, expected: int, topics, quiet: float, timeout: float) -> None:
        deadline, last, since = time.monotonic() + timeout, None, time.monotonic()
        while time.monotonic() < deadline:
            self.spin(0.05)
            got = sum(self.latest.topics[t].messages for t in topics if t in self.latest.topics)
            if got >= expected:
                return
            if got != last:
                last, since = got, time.monotonic()
            elif time.monotonic() - since > quiet:
                return

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def run_level(rate: float, topics: int, seconds: float, depth: int, workdir: Path) -> dict:
    from quad_bringup.launch import DomainLease, NodeProcess, ros_environment, stop_all
    from quad_bringup.recorder.node import recorder_command
    from quad_bringup.waiting import wait_for

    script = workdir / 'bench_publisher.py'
    script.write_text(PUBLISHER)
    output = workdir / f'bench_{int(rate)}'
    names = [f'/stream{i}' for i in range(topics)]
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        recorder = NodeProcess('recorder', recorder_command(output, names, '--overwrite', '--status-period', '0.25'),
                               workdir / f'recorder_{int(rate)}.log', env).start()
        publisher = NodeProcess('publisher', [sys.executable, str(script), str(topics), str(rate),
                                              str(seconds), str(depth)],
                                workdir / f'publisher_{int(rate)}.log', env).start()
        try:
            status = StatusWatcher(lease.domain_id)
            try:
                status.spin_until(lambda s: s.covers(names), 60, 'the recorder to match the publisher')
                pid = recorder.node_pid()   # the recorder itself, not the ros2 run wrapper
                cpu0, wall0 = cpu_seconds(pid), time.monotonic()
                line = wait_for(lambda: next((x for x in publisher.log_tail(5).splitlines()
                                              if x.startswith('SENT')), None) or status.spin(0.05),
                                seconds * 20 + 60, what='the publisher to finish')
                cpu1, wall1 = cpu_seconds(pid), time.monotonic()
                sent, elapsed = int(line.split()[1]), float(line.split()[2])
                # Reliable delivery may still be catching up: wait until the count stops moving.
                status.settle(sent, names, quiet=2.0, timeout=30.0)
            finally:
                status.close()
        finally:
            stop_all([recorder, publisher])
    counts = count_messages(output)
    recorded = sum(counts.get(n, 0) for n in names)
    return {'rate': rate, 'achieved': sent / elapsed, 'sent': sent, 'recorded': recorded,
            'lost': sent - recorded, 'cpu': (cpu1 - cpu0) / max(wall1 - wall0, 1e-9),
            'bytes': sum(f.stat().st_size for f in output.iterdir())}


def bench_conversion(messages: int, workdir: Path, seed: int) -> dict:
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from quad_bringup.recorder.sample import write_sample_recording
    from quad_bringup.rerun.convert import convert
    from quad_bringup.rerun.decoder import read_topics

    path = workdir / 'sample.mcap'
    per_second = 6 * 250 + 50 + 5          # topics of the sample at their rates
    write_sample_recording(path, messages / per_second, np.random.default_rng(seed), overwrite=True)
    start = time.perf_counter()
    topics = read_topics(path)
    columnar = time.perf_counter() - start
    n = sum(len(t) for t in topics.values())
    start = time.perf_counter()
    with open(path, 'rb') as f:
        per_message = sum(1 for _ in make_reader(f, decoder_factories=[DecoderFactory()])
                          .iter_decoded_messages(log_time_order=False))
    baseline = time.perf_counter() - start
    result = convert(path, workdir / 'sample.rrd')
    return {'messages': n, 'per_message_check': per_message, 'columnar_s': columnar,
            'mcap_ros2_s': baseline, 'convert_s': result.read_seconds + result.log_seconds,
            'rrd_bytes': (workdir / 'sample.rrd').stat().st_size}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument('--rates', type=float, nargs='+', default=[1750, 3500, 7000, 14000, 28000],
                   help='total publish rates to try, msg/s (ascending; stops at the first loss)')
    p.add_argument('--topics', type=int, default=7, help='topics the rate is spread over')
    p.add_argument('--seconds', type=float, default=4.0, help='s of publishing per rate')
    from quad_util.qos import STREAM_QOS
    p.add_argument('--depth', type=int, default=STREAM_QOS.depth,
                   help=f'publisher KEEP_LAST depth (the graph\'s streams, reliable and volatile: {STREAM_QOS.depth})')
    p.add_argument('--convert-messages', type=int, default=60000)
    p.add_argument('--seed', type=int, default=7, help='seed of the sample recording')
    p.add_argument('--skip-recorder', action='store_true')
    p.add_argument('--keep', action='store_true', help='keep the working folder')
    args = p.parse_args(argv)

    workdir = Path(tempfile.mkdtemp(prefix='bench_recorder_'))
    print(f'# working folder {workdir}; {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}')
    if not args.skip_recorder:
        print(f'\nRecorder, {args.topics} Odometry topics, publisher depth {args.depth}, '
              f'{args.seconds:.0f} s per rate')
        print(f'{"offered msg/s":>14} {"achieved":>9} {"sent":>7} {"recorded":>9} {"lost":>6} '
              f'{"rec CPU":>8} {"MB":>6} {"vs goal":>8}')
        best = None
        for rate in args.rates:
            row = run_level(rate, args.topics, args.seconds, args.depth, workdir)
            print(f'{row["rate"]:>14.0f} {row["achieved"]:>9.0f} {row["sent"]:>7} {row["recorded"]:>9} '
                  f'{row["lost"]:>6} {row["cpu"] * 100:>7.0f}% {row["bytes"] / 1e6:>6.2f} '
                  f'{row["achieved"] / GOAL_RATE:>7.2f}x', flush=True)
            publisher_limited = row['achieved'] < 0.9 * row['rate']
            if row['lost'] == 0:
                best = row
            if row['lost'] or publisher_limited:
                if publisher_limited and not row['lost']:
                    print('# the publisher could not reach the offered rate; higher rates not tried')
                break
        if best is None:
            print(f'sustained zero-loss rate: none of the tried rates (goal {GOAL_RATE:.0f} msg/s)')
        else:
            print(f'sustained zero-loss rate: {best["achieved"]:.0f} msg/s = '
                  f'{best["achieved"] / GOAL_RATE:.2f} x the goal of {GOAL_RATE:.0f} msg/s')
    row = bench_conversion(args.convert_messages, workdir, args.seed)
    print(f'\nConversion of a {row["messages"]}-message recording')
    print(f'{"step":<40} {"s":>7} {"msg/s":>10} {"vs goal":>8}')
    print(f'{"decode, column-wise (rerun.decoder)":<40} {row["columnar_s"]:>7.2f} '
          f'{row["messages"] / row["columnar_s"]:>10.0f}')
    print(f'{"decode, per message (mcap_ros2)":<40} {row["mcap_ros2_s"]:>7.2f} '
          f'{row["per_message_check"] / row["mcap_ros2_s"]:>10.0f}')
    print(f'{"convert to .rrd (read + send_columns)":<40} {row["convert_s"]:>7.2f} '
          f'{row["messages"] / row["convert_s"]:>10.0f} {GOAL_CONVERT_S / row["convert_s"]:>7.1f}x')
    print(f'column-wise decoding is {row["mcap_ros2_s"] / row["columnar_s"]:.1f}x faster than per-message; '
          f'.rrd {row["rrd_bytes"] / 1e6:.1f} MB')
    if not args.keep:
        import shutil
        shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
