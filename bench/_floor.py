#!/usr/bin/env python3
"""The transport floor of the lockstep loop: the fastest round trip two rclpy processes make.

Two bare processes bounce the serialised bytes of the loop's two messages: a *driver* (the
plant's role) publishes a nav_msgs/Odometry and waits for the answer, an *echo* (the
controller's role) waits for the odometry and answers with a quad_msgs/ThrustTorque. Each
publishes bytes serialised once at start-up (``Publisher.publish(bytes)``), takes the other's
raw (serialised) message, and waits on its one subscription with a bare rclpy wait set: no
executor, no conversion to Python objects, no computation. The QoS is the loop's
(quad_util.qos): writers ``STREAM_QOS`` (reliable, depth 10,000), readers ``LOCKSTEP_QOS``
(best-effort, depth 100); the topics are the loop's (``odom``, ``cmd``) with frames of the
plant's length (``world``, ``base_link``), so every byte on the wire has the loop's size.

Like the loop, each round is numbered: the driver writes the round into the odometry's
header stamp (8 bytes patched into the serialised message), the echo copies that stamp into
its command, and the driver counts only the answer to the pending round. A best-effort sample
can be lost: like the plant, the driver then re-sends the pending odometry after
``RESEND_AFTER`` s (a late answer to a re-sent round is ignored, so no second message ever
circulates), and reports how often it did.

``floor_round_trips(env, n)`` runs one measurement (both processes fresh, on the domain and
environment given) and returns round trips per second over `n` round trips after a warm-up;
bench/bench_lockstep.py and bench/bench_mission.py measure against it in the same run.
``python bench/_floor.py [--round-trips N]`` measures it alone on a leased domain.
"""
from __future__ import annotations

import argparse
import json
import struct
import subprocess
import sys
import time
from pathlib import Path

WARM_UP = 200            # round trips before the clock starts (discovery, first allocations)
RESEND_AFTER = 0.1       # s without an answer before the driver publishes the odometry again
MATCH_TIMEOUT = 60.0     # s for the two processes to discover each other
_STAMP = struct.Struct('<iI')   # header.stamp sec, nanosec: the first field after the encapsulation
_STAMP_END = 4 + _STAMP.size


def _telemetry(role: str) -> list:
    """(message type, topic, serialised bytes) of what the loop publishes per step beside its
    lockstep message: the plant /clock and disturbance, the controller reference and
    tracking_error (pose, /tf and status are decimated in the loop and left out here)."""
    from geometry_msgs.msg import PoseStamped, Vector3Stamped, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from rclpy.serialization import serialize_message

    if role == 'driver':
        wrench = WrenchStamped()
        wrench.header.frame_id = 'base_link'
        return [(Clock, '/clock', serialize_message(Clock())), (WrenchStamped, 'disturbance', serialize_message(wrench))]
    pose, error = PoseStamped(), Vector3Stamped()
    pose.header.frame_id = error.header.frame_id = 'world'
    return [(PoseStamped, 'reference', serialize_message(pose)), (Vector3Stamped, 'tracking_error', serialize_message(error))]


def _payloads() -> tuple[bytes, bytes]:
    """Serialised Odometry and ThrustTorque with the plant's and controller's frame names."""
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import ThrustTorque
    from rclpy.serialization import serialize_message

    odom = Odometry()
    odom.header.frame_id = 'world'
    odom.child_frame_id = 'base_link'
    odom.pose.pose.orientation.w = 1.0
    cmd = ThrustTorque()
    cmd.header.frame_id = 'base_link'
    cmd.thrust = 9.81
    return serialize_message(odom), serialize_message(cmd)


class _Endpoint:
    """One process's node, its publisher of pre-serialised bytes and its one raw subscription
    waited on with a bare wait set."""

    def __init__(self, role: str, telemetry: bool = False):
        import rclpy
        from nav_msgs.msg import Odometry
        from quad_msgs.msg import ThrustTorque
        from quad_util.qos import LOCKSTEP_QOS, STREAM_QOS
        from rclpy.impl.implementation_singleton import rclpy_implementation

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node(f'floor_{role}')
        odom_bytes, cmd_bytes = _payloads()
        if role == 'driver':
            self.pub = self.node.create_publisher(Odometry, 'odom', STREAM_QOS)
            self.sub = self.node.create_subscription(ThrustTorque, 'cmd', lambda _: None, LOCKSTEP_QOS, raw=True)
            self.payload = odom_bytes
        else:
            self.pub = self.node.create_publisher(ThrustTorque, 'cmd', STREAM_QOS)
            self.sub = self.node.create_subscription(Odometry, 'odom', lambda _: None, LOCKSTEP_QOS, raw=True)
            self.payload = cmd_bytes
        # With ``telemetry``: also what the loop publishes per step, after the lockstep message
        self.extra = [(self.node.create_publisher(kind, topic, STREAM_QOS).publish, data)
                      for kind, topic, data in (_telemetry(role) if telemetry else [])]
        self.context = self.node.context
        self.wait_set = rclpy_implementation.WaitSet(1, 0, 0, 0, 0, 0, self.context.handle)

    def wait_and_take(self, timeout_ns: int) -> bytes | None:
        """Wait up to `timeout_ns` for the subscription; the serialised message taken, or None."""
        ws, sub = self.wait_set, self.sub
        ws.clear_entities()
        with sub.handle:
            ws.add_subscription(sub.handle)
        ws.wait(timeout_ns)
        if not ws.is_ready('subscription', 0):
            return None
        with sub.handle:
            taken = sub.handle.take_message(sub.msg_type, True)
        return None if taken is None else taken[0]

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def _echo(telemetry: bool) -> None:
    """Answer every odometry with the command bytes, stamped like it, until SIGINT."""
    end = _Endpoint('echo', telemetry)
    publish, head, tail, extra = end.pub.publish, end.payload[:4], end.payload[_STAMP_END:], end.extra
    try:
        while end.context.ok():
            odom = end.wait_and_take(500_000_000)
            if odom is not None:
                publish(head + odom[4:_STAMP_END] + tail)
                for publish_extra, data in extra:
                    publish_extra(data)
    except (KeyboardInterrupt, end.rclpy.executors.ExternalShutdownException):
        pass
    finally:
        end.close()


SINK_BATCH = 0.02        # s between the sink's wake-ups, as the recorder's default batch_period


def _sink() -> None:
    """The lightest recorder: reliable raw subscriptions (the recorder's QoS) to the loop's six
    per-step topics (odom, cmd and both sides' ``_telemetry``), waited on with one bare wait set
    every SINK_BATCH s at nice 5 like the recorder, every ready message taken and dropped
    (nothing decoded or written), until SIGINT."""
    import os

    import rclpy
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import ThrustTorque
    from quad_util.qos import STREAM_QOS
    from rclpy.impl.implementation_singleton import rclpy_implementation

    os.nice(5)
    rclpy.init()
    node = rclpy.create_node('floor_sink')
    topics = [(Odometry, 'odom'), (ThrustTorque, 'cmd')]
    topics += [(kind, topic) for role in ('driver', 'echo') for kind, topic, _ in _telemetry(role)]
    subs = [node.create_subscription(kind, topic, lambda _: None, STREAM_QOS, raw=True) for kind, topic in topics]
    wait_set = rclpy_implementation.WaitSet(len(subs), 0, 0, 0, 0, 0, node.context.handle)
    try:
        while node.context.ok():
            wait_set.clear_entities()
            for sub in subs:
                with sub.handle:
                    wait_set.add_subscription(sub.handle)
            wait_set.wait(500_000_000)
            for sub in subs:
                with sub.handle:
                    while sub.handle.take_message(sub.msg_type, True) is not None:
                        pass
            time.sleep(SINK_BATCH)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def process_cpu_seconds(pid: int) -> float:
    """User + system CPU s of process `pid`, all its threads (/proc/<pid>/stat)."""
    import os

    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _drive(round_trips: int, echo_pid: int | None, telemetry: bool = False, sink: bool = False) -> dict:
    """Time `round_trips` round trips after WARM_UP; prints and returns the figures, with the
    CPU both processes spent per round trip (the echo's if `echo_pid` is given)."""
    end = _Endpoint('driver', telemetry)
    try:
        deadline = time.monotonic() + MATCH_TIMEOUT
        readers = 2 if sink else 1    # the echo, and the sink when there is one
        while (end.pub.get_subscription_count() < readers or end.sub.get_publisher_count() == 0
               or (sink and end.node.count_subscribers('tracking_error') == 0)):
            if time.monotonic() > deadline:
                raise RuntimeError('the floor echo process never matched')
            time.sleep(0.01)
        publish, wait_and_take = end.pub.publish, end.wait_and_take
        head, tail = end.payload[:4], end.payload[_STAMP_END:]
        resend_ns = int(RESEND_AFTER * 1e9)
        resends = stale = done = 0
        t0 = None
        stamp = _STAMP.pack(0, done)
        publish(head + stamp + tail)
        while done < WARM_UP + round_trips:
            answer = wait_and_take(resend_ns)
            if answer is None:
                resends += 1
                if resends > 100:
                    raise RuntimeError('the floor echo stopped answering (100 re-sends)')
                publish(head + stamp + tail)
                continue
            if answer[4:_STAMP_END] != stamp:
                stale += 1   # the second answer to a re-sent round
                continue
            done += 1
            if done == WARM_UP:
                t0, cpu0 = time.perf_counter(), time.process_time()
                echo0 = process_cpu_seconds(echo_pid) if echo_pid else 0.0
            stamp = _STAMP.pack(0, done)
            publish(head + stamp + tail)
            for publish_extra, data in end.extra:
                publish_extra(data)
        elapsed = time.perf_counter() - t0
        cpu = time.process_time() - cpu0 + (process_cpu_seconds(echo_pid) - echo0 if echo_pid else 0.0)
        return {'round_trips_per_s': round_trips / elapsed, 'round_trips': round_trips,
                'cpu_us_per_round_trip': 1e6 * cpu / round_trips,
                'seconds': elapsed, 'resends': resends, 'stale_answers': stale}
    finally:
        end.close()


def floor_round_trips(env: dict, round_trips: int, timeout: float = 300.0, telemetry: bool = False,
                      sink: bool = False) -> dict:
    """One measurement of the transport floor (two fresh processes on `env`'s ROS domain;
    with ``telemetry`` each also publishes the loop's per-step telemetry, raw, see ``_telemetry``;
    with ``sink`` a third process takes every message of the six per-step topics, see ``_sink``):
    ``round_trips_per_s``, ``cpu_us_per_round_trip`` (both processes, all threads; /proc
    counts in 10 ms ticks, so take a few thousand round trips), ``resends``, ``stale_answers``."""
    from quad_bringup.launch import NodeProcess

    here = str(Path(__file__).resolve())
    flag = (['--telemetry'] if telemetry else []) + (['--sink'] if sink else [])
    sink_process = (subprocess.Popen([sys.executable, here, '--role', 'sink'], env=env, start_new_session=True,
                                     stdin=subprocess.DEVNULL) if sink else None)
    echo = subprocess.Popen([sys.executable, here, '--role', 'echo', *flag], env=env, start_new_session=True,
                            stdin=subprocess.DEVNULL)
    try:
        out = subprocess.run([sys.executable, here, '--role', 'driver', '--round-trips', str(round_trips),
                              '--echo-pid', str(echo.pid), *flag],
                             env=env, capture_output=True, text=True, timeout=timeout)
        if out.returncode != 0:
            raise RuntimeError(f'floor driver failed (exit {out.returncode}): {out.stderr.strip()[-2000:]}')
        return json.loads(out.stdout.strip().splitlines()[-1])
    finally:
        NodeProcess('floor_echo', [], Path('/dev/null'), env, echo).stop()
        if sink_process is not None:
            NodeProcess('floor_sink', [], Path('/dev/null'), env, sink_process).stop()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--role', choices=['driver', 'echo', 'sink'], default=None,
                        help='run one side (internal; without it: measure the floor once on a leased domain)')
    parser.add_argument('--round-trips', type=int, default=3000, help='round trips timed after the warm-up')
    parser.add_argument('--echo-pid', type=int, default=None, help='(driver) count this process\'s CPU too')
    parser.add_argument('--telemetry', action='store_true',
                        help='also publish the loop\'s per-step telemetry (/clock, disturbance, reference, tracking_error)')
    parser.add_argument('--sink', action='store_true',
                        help='with a third process taking every message of the six per-step topics (the lightest recorder)')
    args = parser.parse_args()
    if args.role == 'echo':
        _echo(args.telemetry)
        return 0
    if args.role == 'sink':
        _sink()
        return 0
    if args.role == 'driver':
        print(json.dumps(_drive(args.round_trips, args.echo_pid, args.telemetry, args.sink)), flush=True)
        return 0
    from quad_bringup.launch import DomainLease, ros_environment

    with DomainLease() as lease:
        result = floor_round_trips(ros_environment(lease.domain_id), args.round_trips, telemetry=args.telemetry,
                                   sink=args.sink)
    rate = result['round_trips_per_s']
    print(f'transport floor: {rate:.0f} round trips/s ({rate / 250:.2f}x real time at 250 Hz), '
          f'{result["cpu_us_per_round_trip"]:.0f} us CPU per round trip, {result["resends"]} re-sends')
    return 0


if __name__ == '__main__':
    sys.exit(main())
