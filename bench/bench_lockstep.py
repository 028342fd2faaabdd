#!/usr/bin/env python3
"""Lockstep loop speed through ROS: plant <-> controller nodes against the transport floor.

All three are measured in the same run, alternating (floor, ping-pong, lockstep per repeat),
on this machine's loopback (own leased ROS_DOMAIN_ID):

* transport floor (the reference row, bench/_floor.py): two bare processes bouncing the raw
  serialised bytes of an Odometry and a ThrustTorque, each waiting on its one subscription
  with a bare wait set, no executor, with the loop's QoS (quad_util.qos: reliable writers,
  best-effort LOCKSTEP_QOS readers): what the middleware allows at all;
* the same floor with the loop's per-step telemetry: each side also publishes, raw, what the
  loop publishes every step beside its lockstep message (the plant /clock and disturbance,
  the controller reference and tracking_error): what the loop's message count costs;
* ping-pong (the second reference): two bare rclpy processes (default executor, typed
  messages) bouncing the loop's message types, nav_msgs/Odometry one way and
  quad_msgs/ThrustTorque back: what plain rclpy code makes of the same transport;
* lockstep: `ros2 run quad_sim plant` and `ros2 run quad_control controller` (LADRC, spiral)
  in lockstep, everything they publish included (odom, /clock, disturbance, pose, status,
  cmd, reference, tracking_error), steps counted from the plant's status messages (10 Hz of
  simulated time, so the probe itself takes next to no CPU from the two cores it measures).

Also printed: the CPU both processes of the floor and of the loop spend per round trip / step
(user + system, all threads, /proc), the figure the machine's load disturbs least; and the
loop's arithmetic alone, in this process without ROS (the plant core's step at 1 kHz physics
and the LADRC law, as the two nodes run them, one after the other like the lockstep), beside
the time per step the 0.85 goal leaves for it over the floor with telemetry.

Goals, each as the median of the ratios of the back-to-back pairs of one repeat: lockstep /
floor >= 0.85 (issue #16), lockstep / ping-pong >= 0.67 (issue: plant node).
Run from a shell with `source scripts/env.sh`:  python bench/bench_lockstep.py [--repeats 7]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from quad_bringup.launch import DomainLease, NodeProcess, ros_environment, stop_all

from _floor import floor_round_trips, process_cpu_seconds  # from bench/, the script's folder

ROOT = Path(__file__).resolve().parents[1]

PONG = textwrap.dedent('''
    import rclpy
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import ThrustTorque
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    rclpy.init()
    node = rclpy.create_node('pong')
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(ThrustTorque, 'cmd', qos)
    def answer(msg):
        out = ThrustTorque()
        out.header = msg.header
        pub.publish(out)
    node.create_subscription(Odometry, 'odom', answer, qos)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
''')

PING = textwrap.dedent('''
    import sys, time
    import rclpy
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import ThrustTorque
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    rclpy.init()
    node = rclpy.create_node('ping')
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Odometry, 'odom', qos)
    got = [0]
    def on_cmd(msg):
        got[0] += 1
        msg_out.header.stamp.nanosec = got[0]
        pub.publish(msg_out)
    msg_out = Odometry()
    node.create_subscription(ThrustTorque, 'cmd', on_cmd, qos)
    while pub.get_subscription_count() == 0 or node.count_publishers('cmd') == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    n = int(sys.argv[1])
    pub.publish(msg_out)
    while got[0] < 50:
        rclpy.spin_once(node, timeout_sec=1.0)
    start, t0 = got[0], time.perf_counter()
    while got[0] < start + n:
        rclpy.spin_once(node, timeout_sec=1.0)
    print(n / (time.perf_counter() - t0))
''')


def ping_pong(env: dict, n: int) -> float:
    pong = subprocess.Popen([sys.executable, '-c', PONG], env=env, start_new_session=True)
    try:
        out = subprocess.run([sys.executable, '-c', PING, str(n)], env=env, capture_output=True, text=True,
                             timeout=300, check=True)
        return float(out.stdout.strip())
    finally:
        NodeProcess('pong', [], Path('/dev/null'), env, pong).stop()


def status_step_rate(env: dict, nodes: list[NodeProcess], n: int, log_dir: Path, topic: str = 'status') -> dict:
    """Start ``nodes`` and measure, from the plant's SimStatus on ``topic`` over ``n`` steps (from
    step 100 on, skipping the start-up), the steps per second and the CPU the nodes spend per
    step (``{'steps_per_s', 'cpu_us_per_step'}``); every node is stopped after."""
    import rclpy
    from quad_msgs.msg import SimStatus
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('bench_probe', context=context)
    marks = []   # (receive time, step, CPU s of plant + controller) of the statuses from step 100 on
    pids = []

    def on_status(msg):
        if msg.started and msg.step >= 100:
            if not pids:   # the nodes under their `ros2 run` wrappers, running by now
                pids.extend(process.node_pid() for process in nodes)
            marks.append((time.perf_counter(), msg.step, sum(process_cpu_seconds(p) for p in pids)))

    node.create_subscription(SimStatus, topic, on_status,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    for process in nodes:
        process.start()
    try:
        deadline = time.monotonic() + 300
        # The probe may match the plant after the loop has begun: time n steps from the first
        # status it sees past step 100.
        while (len(marks) < 2 or marks[-1][1] - marks[0][1] < n) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
            for process in nodes:
                if process.poll() is not None:
                    raise RuntimeError(f'{process.name} died: {process.log_tail(10)}')
        if len(marks) < 2:
            raise RuntimeError(f'no plant status seen past step 100 (logs in {log_dir})')
        (t0, s0, cpu0), (t1, s1, cpu1) = marks[0], marks[-1]
        return {'steps_per_s': (s1 - s0) / (t1 - t0), 'cpu_us_per_step': 1e6 * (cpu1 - cpu0) / (s1 - s0)}
    finally:
        stop_all(nodes)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def cores_alone_us(steps: int = 2500) -> float:
    """us per step of the loop's arithmetic without ROS: the plant core's ``Simulator.step``
    for one control period and the default controller's ``update`` (LADRC, the spiral's
    references computed beforehand, as the controller node prepares them off the critical path)."""
    from quad_control.references import Spiral, SpiralConfig
    from quad_control.registry import make_controller
    from quad_sim.dynamics import Simulator
    from quad_sim.state import QuadState
    from quad_sim.vehicle import VehicleParams, hover_rotor_speeds

    vehicle, dt = VehicleParams(), 1.0 / 250.0
    spiral = Spiral(SpiralConfig())
    references = [spiral(k * dt) for k in range(steps + 200)]
    start = QuadState.at_rest(spiral(0.0).position.tolist(), 0.0, hover_rotor_speeds(vehicle))
    simulator, controller = Simulator(vehicle, initial_state=start), make_controller('ladrc', vehicle)
    for k in range(200):   # warm-up: numba's kernels loaded, caches filled
        simulator.step(controller.update(simulator.time, simulator.state, references[k]), dt)
    t0 = time.perf_counter()
    for k in range(200, 200 + steps):
        simulator.step(controller.update(simulator.time, simulator.state, references[k]), dt)
    return 1e6 * (time.perf_counter() - t0) / steps


def lockstep(env: dict, n: int, log_dir: Path) -> dict:
    """Steps/s of the plant <-> controller loop over `n` steps, and the CPU both spend per step."""
    return status_step_rate(env, [
        NodeProcess.ros2_run('plant', 'quad_sim', 'plant', ['--ros-args', '-p', 'initial_position:=[5.0, 0.0, 3.0]'],
                             log_dir, env),
        NodeProcess.ros2_run('controller', 'quad_control', 'controller', ['--ros-args', '-p', 'spiral.duration:=600.0'],
                             log_dir, env)], n, log_dir)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=3000, help='round trips / steps per measurement')
    parser.add_argument('--repeats', type=int, default=7, help='alternating measurements of each')
    args = parser.parse_args()
    floor_name = 'transport floor (raw bytes, bare wait sets)'
    telemetry_name = 'floor + the loop\'s per-step telemetry'
    pong_name = 'bare ping-pong (Odometry -> ThrustTorque)'
    loop_name = 'plant <-> controller lockstep'
    rows = {floor_name: [], telemetry_name: [], pong_name: [], loop_name: []}
    cpu = {floor_name: [], telemetry_name: [], loop_name: []}   # us of CPU per round trip / step, both processes
    cores = []   # us per step of the plant core + LADRC law alone, no ROS (this process)
    print(f'load average before: {os.getloadavg()[0]:.2f}', flush=True)
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        log_dir = ROOT / 'bench' / 'results' / 'lockstep_logs'
        for r in range(args.repeats):
            floor = floor_round_trips(env, args.steps)
            rows[floor_name].append(floor['round_trips_per_s'])
            cpu[floor_name].append(floor['cpu_us_per_round_trip'])
            floor_telemetry = floor_round_trips(env, args.steps, telemetry=True)
            rows[telemetry_name].append(floor_telemetry['round_trips_per_s'])
            cpu[telemetry_name].append(floor_telemetry['cpu_us_per_round_trip'])
            rows[pong_name].append(ping_pong(env, args.steps))
            loop = lockstep(env, args.steps, log_dir)
            rows[loop_name].append(loop['steps_per_s'])
            cpu[loop_name].append(loop['cpu_us_per_step'])
            cores.append(cores_alone_us())
            floor, pong, loop = (rows[name][-1] for name in (floor_name, pong_name, loop_name))
            print(f'repeat {r + 1}/{args.repeats}: floor {floor:.0f}/s (with telemetry '
                  f'{rows[telemetry_name][-1]:.0f}/s), ping-pong {pong:.0f}/s, '
                  f'lockstep {loop:.0f} steps/s; lockstep / floor {loop / floor:.2f}, '
                  f'/ ping-pong {loop / pong:.2f}; CPU per round trip / step: floor {cpu[floor_name][-1]:.0f} us, '
                  f'lockstep {cpu[loop_name][-1]:.0f} us (load {os.getloadavg()[0]:.2f})', flush=True)
    print(f'\n{"loop":<44} {"median /s":>10} {"min":>8} {"max":>8}  {"RTF at 250 Hz":>13}  CPU us per step')
    medians = {}
    for name, values in rows.items():
        medians[name] = statistics.median(values)
        cpu_text = f'{statistics.median(cpu[name]):.0f}' if name in cpu else '-'
        print(f'{name:<44} {medians[name]:>10.0f} {min(values):>8.0f} {max(values):>8.0f}  '
              f'{medians[name] / 250:>12.2f}x  {cpu_text:>15}')
    # This machine's speed drifts by tens of percent within a minute: each repeat is measured
    # back to back, so the median of the paired ratios is the figure the goals are judged on.
    print()
    for reference, goal in ((floor_name, 0.85), (pong_name, 1 / 1.5)):
        paired = statistics.median(a / b for a, b in zip(rows[loop_name], rows[reference]))
        of_medians = medians[loop_name] / medians[reference]
        print(f'lockstep / {reference.split(" (")[0]}: median of paired ratios {paired:.2f} '
              f'(goal >= {goal:.2f}: {"met" if paired >= goal else "NOT met"}), ratio of medians {of_medians:.2f}')
    # Where the time per step goes, per repeat: the floor with the loop's telemetry is what the
    # transport costs; the rest is the loop's own work, of which the arithmetic is a part.
    transport = statistics.median(1e6 / v for v in rows[telemetry_name])
    budget = statistics.median(1e6 / (0.85 * a) - 1e6 / b for a, b in zip(rows[floor_name], rows[telemetry_name]))
    own = statistics.median(1e6 / a - 1e6 / b for a, b in zip(rows[loop_name], rows[telemetry_name]))
    print(f'per step: the floor with the loop\'s telemetry takes {transport:.0f} us; the 0.85 goal leaves '
          f'{budget:.0f} us beyond it for the loop\'s own work, which takes {own:.0f} us; of that, the '
          f'arithmetic alone (plant core at 1 kHz physics + LADRC law, no ROS, this process) '
          f'{statistics.median(cores):.0f} us')
    print(f'load average after: {os.getloadavg()[0]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
