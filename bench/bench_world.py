#!/usr/bin/env python3
"""Multi-vehicle lockstep speed: the world with 1, 2 and 4 vehicles, each with its controller.

Measured in one run, alternating (1, 2, 4, 1, 2, 4, ...), on this machine's loopback (own
leased ROS_DOMAIN_ID):

* N = 1: ``ros2 run quad_sim plant`` + one ``controller`` (the single-vehicle loop, un-namespaced;
  the plant is the world of one vehicle, quad_sim/README.md);
* N = 2, 4: ``ros2 run quad_sim world -p vehicles:=[uav1, ...]`` + one controller per vehicle
  (``__ns:=/uavK``), LADRC on the spiral, everything published as in a mission.

Steps are counted from the first vehicle's status messages (10 Hz of simulated time) from step
100 on. A world step advances every vehicle by one step, so the per-vehicle step rate R_N is
the world's step rate, and N * R_N is the vehicle-steps per second of the whole machine.

Goal (issue #16 item 4): the per-vehicle step rate within 1.3x of the single-vehicle loop's
per-core share. Precisely: the single-vehicle loop's rate R1 is what the machine (both cores)
gives one vehicle; N vehicles share the same machine, so each one's fair share is R1 / N, and
the goal is R_N >= R1 / (1.3 N), i.e. the scaling ratio N * R_N / R1 >= 1 / 1.3 = 0.77.

Run from a shell with `source scripts/env.sh`:  nice -n 10 python bench/bench_world.py [--repeats 3]
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from bench_lockstep import status_step_rate  # from bench/, the script's folder
from quad_bringup.launch import DomainLease, NodeProcess, ros_environment, stop_all

ROOT = Path(__file__).resolve().parents[1]
START = ['-p', 'initial_position:=[5.0, 0.0, 3.0]']   # the default spiral's first point
GOAL = 1.0 / 1.3


def vehicle_names(count: int) -> list[str]:
    return [f'uav{i + 1}' for i in range(count)]


def graph(count: int, env: dict, log_dir: Path) -> list[NodeProcess]:
    """The processes of a world of ``count`` vehicles (the lone plant for 1)."""
    controller = ['-p', 'spiral.duration:=600.0', '-p', 'controller_type:=ladrc']
    if count == 1:
        return [NodeProcess.ros2_run('plant', 'quad_sim', 'plant', ['--ros-args', *START], log_dir, env),
                NodeProcess.ros2_run('controller', 'quad_control', 'controller', ['--ros-args', *controller],
                                     log_dir, env)]
    names = vehicle_names(count)
    nodes = [NodeProcess.ros2_run('world', 'quad_sim', 'world',
                                  ['--ros-args', '-p', f'vehicles:=[{", ".join(names)}]', *START], log_dir, env)]
    nodes += [NodeProcess.ros2_run(f'controller_{name}', 'quad_control', 'controller',
                                   ['--ros-args', '-r', f'__ns:=/{name}', *controller], log_dir, env)
              for name in names]
    return nodes


def measure(count: int, env: dict, steps: int, log_dir: Path) -> float:
    """World steps per second (= each vehicle's step rate) over ``steps`` steps."""
    return status_step_rate(env, graph(count, env, log_dir), steps, log_dir,
                            topic='status' if count == 1 else '/uav1/status')['steps_per_s']


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--vehicles', type=int, nargs='+', default=[1, 2, 4],
                        help='world sizes to measure (1 must be among them: the reference)')
    parser.add_argument('--steps', type=int, default=2000, help='world steps per measurement')
    parser.add_argument('--repeats', type=int, default=3, help='alternating measurements of each size')
    args = parser.parse_args()
    if 1 not in args.vehicles:
        parser.error('--vehicles must include 1: the single-vehicle loop is the reference')
    rates: dict[int, list[float]] = {n: [] for n in args.vehicles}
    log_dir = ROOT / 'bench' / 'results' / 'world_logs'
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        for r in range(args.repeats):
            for n in args.vehicles:
                rates[n].append(measure(n, env, args.steps, log_dir))
            print(f'repeat {r + 1}/{args.repeats}: '
                  + ', '.join(f'{n} vehicle(s) {rates[n][-1]:.0f} steps/s' for n in args.vehicles), flush=True)

    r1 = statistics.median(rates[1])
    print(f'\n{"vehicles":>8} {"R_N steps/s":>12} {"min":>7} {"max":>7} {"N*R_N":>8} {"RTF":>6} '
          f'{"fair R1/N":>10} {"N*R_N/R1":>9}  goal >= {GOAL:.2f}')
    verdicts = []
    for n in args.vehicles:
        rn = statistics.median(rates[n])
        # Paired: each repeat's N-vehicle rate against the 1-vehicle rate measured beside it.
        paired = statistics.median(n * a / b for a, b in zip(rates[n], rates[1]))
        ratio = n * rn / r1
        met = n == 1 or (ratio >= GOAL and paired >= GOAL)
        if n > 1:
            verdicts.append((n, ratio, paired, met))
        print(f'{n:>8} {rn:>12.0f} {min(rates[n]):>7.0f} {max(rates[n]):>7.0f} {n * rn:>8.0f} {rn / 250:>6.2f} '
              f'{r1 / n:>10.0f} {ratio:>9.2f}  ' + ('(reference)' if n == 1 else ('met' if met else 'NOT met')))
    print('\nN*R_N/R1: ratio of medians; paired: median over repeats of N*R_N/R1 measured back to back')
    for n, ratio, paired, met in verdicts:
        print(f'{n} vehicles: ratio of medians {ratio:.2f}, paired {paired:.2f} -> goal {"met" if met else "NOT met"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
