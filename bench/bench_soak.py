#!/usr/bin/env python3
"""Soak: a long lockstep flight (plant, controller, recorder) -- memory, recorder lag, loss.

The three nodes run as their own processes (`ros2 run`, a leased ROS_DOMAIN_ID, loopback DDS),
the controller hovering the plant at 2 m for `--steps` lockstep steps (default 200,000 = 800 s
simulated at 250 Hz). Every `--sample-period` s of wall time the bench samples the resident
memory (VmRSS) of each node process, the plant's step and the recorder's /odom count from its
status (published every 0.2 s, the plant's at 10 Hz of simulated time, so a sample is accurate
to a few hundred messages), so the recorder's lag is plant steps + 1 - recorded odometry. After the flight the
recording is read back and every step is counted on every per-step topic.

Printed: the samples; per process the RSS slope after warm-up (the first `--warmup` of the
steps) in MB per 100k steps, by least squares, with its first and last RSS; the lag's mean, max
and slope; the messages per topic and how many steps are missing (goal: 0). Goals: RSS slope
< 1 MB per 100k steps for every process, no growth of the lag, zero loss.

Run:  source scripts/env.sh && nice -n 10 python bench/bench_soak.py [--steps 200000]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

PERIOD_NS = 4_000_000                  # 250 Hz, the nodes' default control rate
# topic -> steps it holds beyond `steps`: odometry (and its clock) for steps 0..N, the controller's
# answers to each of them (the last one too), the disturbance of each step integrated (0..N-1).
PER_STEP_TOPICS = {'/odom': 1, '/clock': 1, '/cmd': 1, '/disturbance': 0, '/reference': 1,
                   '/tracking_error': 1}
GOAL_SLOPE = 1.0                        # MB per 100k steps


def rss_mb(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


class Probe:
    def __init__(self, domain_id: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticStatus
        from quad_msgs.msg import SimStatus
        from quad_util.qos import LATCHED_QOS
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from quad_bringup.recorder.status import RecorderStatus

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('soak_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.plant = None
        self.recorder = None
        self.node.create_subscription(SimStatus, 'status', lambda m: setattr(self, 'plant', m),
                                      QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_subscription(DiagnosticStatus, '/recorder/status',
                                      lambda m: setattr(self, 'recorder', RecorderStatus.from_message(m)),
                                      LATCHED_QOS)

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def wait(self, predicate, timeout: float, what: str, nodes) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            for node in nodes:
                if node.poll() is not None:
                    sys.exit(f'soak: {node.name} died:\n{node.log_tail(20)}')
            if time.monotonic() > deadline:
                sys.exit(f'soak: timed out waiting for {what}')
            self.spin(0.05)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def slope_per_100k(steps, values) -> float:
    if len(steps) < 2 or np.ptp(steps) == 0:
        return float('nan')
    return float(np.polyfit(np.asarray(steps, float), np.asarray(values, float), 1)[0] * 100_000)


def count_steps(path: Path) -> dict[str, tuple[int, int]]:
    """topic -> (messages, distinct steps) of the per-step topics, from the finished file."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    seen = {topic: set() for topic in PER_STEP_TOPICS}
    counts = dict.fromkeys(PER_STEP_TOPICS, 0)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=list(PER_STEP_TOPICS)):
            stamp = msg.clock if channel.topic == '/clock' else msg.header.stamp
            seen[channel.topic].add((stamp.sec * 10**9 + stamp.nanosec) // PERIOD_NS)
            counts[channel.topic] += 1
    return {topic: (counts[topic], len(seen[topic])) for topic in PER_STEP_TOPICS}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--steps', type=int, default=200_000, help='lockstep steps to fly (default 200000)')
    parser.add_argument('--sample-period', type=float, default=5.0, help='s of wall time between samples')
    parser.add_argument('--warmup', type=float, default=0.2, help='fraction of the steps left out of the slopes')
    parser.add_argument('--output', type=Path, default=None, help='folder for the recording and logs '
                        '(default: a temporary one, removed)')
    parser.add_argument('--plant-param', action='append', default=[], metavar='NAME:=VALUE',
                        help="an extra plant parameter, e.g. status_rate_hz:=250.0 (repeatable): with "
                        "status and pose every step every writer's 10,000-sample history is full by step "
                        "10,000, which tells history filling from a leak")
    args = parser.parse_args(argv)
    if args.steps < 100 or not 0.0 <= args.warmup < 1.0:
        parser.error('--steps must be >= 100 and --warmup in [0, 1)')

    from quad_bringup.launch import DomainLease, NodeProcess, ros_environment, stop_all
    from quad_bringup.recorder.node import recorder_command

    temporary = None if args.output else tempfile.TemporaryDirectory(prefix='soak-')
    out = args.output or Path(temporary.name)
    out.mkdir(parents=True, exist_ok=True)
    lease = DomainLease()
    env = ros_environment(lease.domain_id)
    recording = out / 'soak'             # the bag folder
    params = lambda **kv: ['--ros-args', *[a for k, v in kv.items() for a in ('-p', f'{k}:={v}')]]  # noqa: E731
    nodes = [
        # A status every 0.2 s: the lag is read from it, so its age is the lag's resolution.
        NodeProcess('recorder', recorder_command(recording, (), '--overwrite', '--status-period', '0.2'),
                    out / 'logs' / 'recorder.log', env),
        NodeProcess('plant', ['ros2', 'run', 'quad_sim', 'plant', *params(
            initial_position='[0.0, 0.0, 2.0]', autostart='false', stop_time=repr(args.steps * PERIOD_NS * 1e-9)),
            *[a for extra in args.plant_param for a in ('-p', extra)]],
            out / 'logs' / 'plant.log', env),
        NodeProcess('controller', ['ros2', 'run', 'quad_control', 'controller', *params(
            reference='hover', **{'hover.position': '[0.0, 0.0, 2.0]'})], out / 'logs' / 'controller.log', env),
    ]
    probe = Probe(lease.domain_id)
    samples = []     # (wall s, step, recorded odom, rss recorder, rss plant, rss controller)
    try:
        for node in nodes:
            node.start()
        topics = list(PER_STEP_TOPICS)
        probe.wait(lambda: probe.plant is not None and probe.plant.odom_subscribers >= 2
                   and probe.plant.cmd_publishers >= 1 and probe.recorder is not None
                   and probe.recorder.covers(topics), 60.0, 'the graph to connect', nodes)
        from std_srvs.srv import Trigger
        client = probe.node.create_client(Trigger, 'start')
        future = client.call_async(Trigger.Request())
        probe.wait(future.done, 30.0, "the plant's start service", nodes)
        pids = [node.node_pid() for node in nodes]
        wall0 = time.monotonic()
        print(f'soak: {args.steps} steps, sampling every {args.sample_period:g} s '
              f'(domain {lease.domain_id}, output {out})', flush=True)
        while True:
            probe.spin(args.sample_period)
            for node in nodes:
                if node.poll() is not None:
                    sys.exit(f'soak: {node.name} died:\n{node.log_tail(20)}')
            step = probe.plant.step
            recorded = probe.recorder.topics['/odom'].messages if '/odom' in probe.recorder.topics else 0
            samples.append((time.monotonic() - wall0, step, recorded, *(rss_mb(pid) for pid in pids)))
            print(f'  {samples[-1][0]:7.1f} s  step {step:>7}  lag {step + 1 - recorded:>6}  RSS MB '
                  + ' '.join(f'{v:7.1f}' for v in samples[-1][3:]), flush=True)
            if probe.plant.finished:
                break
        wall = time.monotonic() - wall0
        probe.wait(lambda: probe.recorder.topics['/odom'].messages >= args.steps + 1, 120.0,
                   'the recorder to catch up', nodes)
        stop_all(nodes[1:])
        nodes[0].stop(timeout=60.0)
    finally:
        stop_all(nodes)
        probe.close()
        lease.release()

    from quad_bringup.recorder.bag import storage_files

    counts = count_steps(storage_files(recording)[0])
    rows = np.array(samples)
    warm = rows[:, 1] >= args.warmup * args.steps
    moving = rows[rows[:, 1] > 0]
    rate = (moving[-1, 1] - moving[0, 1]) / (moving[-1, 0] - moving[0, 0]) if len(moving) > 1 else float('nan')
    print(f'\nsoak: {args.steps} lockstep steps in {wall:.1f} s wall ({rate:.0f} steps/s while flying, '
          f'{rate * PERIOD_NS * 1e-9:.2f}x real time), {len(rows)} samples, '
          f'slopes over steps >= {args.warmup * args.steps:.0f}')
    print(f'{"process":<12} {"RSS first MB":>13} {"RSS last MB":>12} {"slope MB/100k steps":>20} {"goal":>8}')
    worst = 0.0
    for i, name in enumerate(('recorder', 'plant', 'controller')):
        slope = slope_per_100k(rows[warm, 1], rows[warm, 3 + i])
        worst = max(worst, abs(slope))
        print(f'{name:<12} {rows[0, 3 + i]:>13.1f} {rows[-1, 3 + i]:>12.1f} {slope:>20.2f} {"< %g" % GOAL_SLOPE:>8}')
    lag = rows[:, 1] + 1 - rows[:, 2]
    lag_slope = slope_per_100k(rows[warm, 1], lag[warm])
    print(f'recorder lag (odometry behind the plant): mean {lag.mean():.0f}, max {lag.max():.0f}, '
          f'slope {lag_slope:+.0f} messages per 100k steps after warm-up')
    # Messages beyond the distinct steps are re-sends (the plant's odometry while it waited, the
    # controller's answer to it, its failsafe after the flight ended): counted, never missing.
    print(f'{"topic":<16} {"messages":>9} {"distinct steps":>15} {"missing":>8}')
    lost = 0
    for topic, extra in PER_STEP_TOPICS.items():
        messages, distinct = counts[topic]
        missing = args.steps + extra - distinct
        lost += missing
        print(f'{topic:<16} {messages:>9} {distinct:>15} {missing:>8}')
    print(f'verdict: RSS slope {worst:.2f} MB/100k steps ({"ok" if worst < GOAL_SLOPE else "ABOVE GOAL"}), '
          f'{lost} steps missing ({"ok" if lost == 0 else "LOSS"})')
    if temporary is not None:
        temporary.cleanup()
    return 0 if lost == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
