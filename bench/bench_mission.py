#!/usr/bin/env python3
"""The whole graph on the paper spiral, with every message recorded, against the transport floor.

Each repeat measures, back to back on this machine's loopback:

* the transport floor (bench/_floor.py, the same code bench/bench_lockstep.py measures): two
  bare processes bouncing the raw bytes of an Odometry and a ThrustTorque with the loop's QoS,
  `--floor-round-trips` round trips;
* the orchestrator's `paper_spiral` scenario (plant, controller and recorder as separate
  processes, lockstep at 250 Hz, 40 s simulated): the flight's steps per wall second from the
  plant's start to its last step, the real-time factor, the recorder's catch-up after the last
  step (resolution: its 1 s status period), the messages in the bag read back, and whether
  every step's messages are in it (zero loss: one odometry, clock, disturbance per step, one
  cmd, reference and tracking_error per answered step).

* the recorded floor: the same floor publishing the loop's per-step telemetry too, with a
  third bare process taking every message of the six per-step topics with the recorder's
  reliable QoS and batching (``_floor._sink``: nothing decoded or written): what recording
  every message costs the transport before any of the stack's own work.

Goals: the mission's steps/s at least 0.7 x the floor's round trips/s, as the median of the
ratios of the back-to-back pairs (issue #16), and at least 4x real time (issue: orchestration),
with every message recorded. The recorded floor / floor is printed beside it: the ratio no
mission that records every message can pass.
Run from a shell with `source scripts/env.sh`:  python bench/bench_mission.py [--repeats 3]
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from quad_bringup import mission, scenario
from quad_bringup.launch import DomainLease, ros_environment

from _floor import floor_round_trips  # from bench/, the script's folder

PER_STEP = ('/odom', '/clock', '/disturbance', '/cmd', '/reference', '/tracking_error')
FLOOR_GOAL, RTF_GOAL = 0.7, 4.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--controller', default='ladrc', choices=['pid', 'lqr', 'ladrc'])
    parser.add_argument('--duration', type=float, default=None, help='simulated s (default: the whole spiral)')
    parser.add_argument('--floor-round-trips', type=int, default=5000, help='round trips per floor measurement')
    args = parser.parse_args()
    scn = scenario.load('paper_spiral')
    rate_hz = scn.tracking.control_rate_hz
    rows = []
    lossless = False
    print(f'load average before: {os.getloadavg()[0]:.2f}', flush=True)
    for r in range(args.repeats):
        with DomainLease() as lease:
            env = ros_environment(lease.domain_id)
            floor = floor_round_trips(env, args.floor_round_trips)['round_trips_per_s']
            recorded = floor_round_trips(env, args.floor_round_trips, telemetry=True, sink=True)['round_trips_per_s']
        out = Path(tempfile.mkdtemp(prefix='bench_mission_'))
        try:
            (result,) = mission.run(scn, [args.controller], out, duration=args.duration, progress=False)
            steps = round(result.sim_time * rate_hz)
            short = {t: result.topics.get(t, 0) for t in PER_STEP if result.topics.get(t, 0) < steps}
            lossless = not short
            total = sum(result.topics.values())
            steps_per_s = steps / result.wall_time
            rows.append((result.sim_time, result.wall_time, result.real_time_factor, steps_per_s, floor,
                         steps_per_s / floor, result.catch_up_time, total, lossless, recorded / floor))
            print(f'run {r + 1}: floor {floor:.0f} round trips/s (recorded floor {recorded:.0f}/s, '
                  f'{recorded / floor:.2f}); {result.sim_time:.1f} s simulated in '
                  f'{result.wall_time:.1f} s, {steps_per_s:.0f} steps/s (x{result.real_time_factor:.2f}), '
                  f'/ floor {steps_per_s / floor:.2f}, recorder caught up {result.catch_up_time:.1f} s later, '
                  f'{total} messages (load {os.getloadavg()[0]:.2f})', flush=True)
            if short:
                print(f'  MISSING steps: {short} of {steps} steps in the bag; run kept in {out}', flush=True)
        finally:
            if lossless:
                shutil.rmtree(out, ignore_errors=True)
    print(f'\n{"run":>4} {"sim s":>7} {"wall s":>7} {"RTF":>6} {"steps/s":>8} {"floor/s":>8} {"/floor":>7} '
          f'{"catch-up s":>10} {"messages":>9}  every step recorded  recorded floor / floor')
    for i, (sim, wall, rtf, sps, floor, ratio, catch_up, total, lossless, recorded) in enumerate(rows, 1):
        print(f'{i:>4} {sim:7.1f} {wall:7.1f} {rtf:6.2f} {sps:8.0f} {floor:8.0f} {ratio:7.2f} {catch_up:10.1f} '
              f'{total:9d}  {"yes" if lossless else "NO":<19}  {recorded:.2f}')
    rtf = statistics.median(r[2] for r in rows)
    paired = statistics.median(r[5] for r in rows)
    lossless = all(r[8] for r in rows)
    print(f'\nmission / transport floor: median of paired ratios {paired:.2f} (goal >= {FLOOR_GOAL}: '
          f'{"met" if paired >= FLOOR_GOAL and lossless else "NOT met"}); the recorded floor alone: '
          f'{statistics.median(r[9] for r in rows):.2f} of the floor')
    print(f'median real-time factor {rtf:.2f} (goal >= {RTF_GOAL} with zero loss: '
          f'{"met" if rtf >= RTF_GOAL and lossless else "NOT met"})')
    print(f'load average after: {os.getloadavg()[0]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
