#!/usr/bin/env python3
"""Real-time factor of the whole graph on the paper spiral, with every message recorded.

Runs the orchestrator's `paper_spiral` scenario (plant, controller and recorder as separate
processes, lockstep at 250 Hz, 40 s simulated) `--repeats` times and prints, per run, the
simulated and wall time of the flight, the real-time factor, the messages the recorder wrote
and their rate, and whether every step's messages are in the file (zero loss: one odometry,
clock, disturbance per step, one cmd, reference and tracking_error per answered step).

Goal (issue: orchestration): the whole paper-spiral mission >= 4x faster than real time on
this 2-core machine with every message recorded.
Run from a shell with `source scripts/env.sh`:  python bench/bench_mission.py [--repeats 2]
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from quad_bringup import mission, scenario

PER_STEP = ('/odom', '/clock', '/disturbance', '/cmd', '/reference', '/tracking_error')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--controller', default='ladrc', choices=['pid', 'lqr', 'ladrc'])
    parser.add_argument('--duration', type=float, default=None, help='simulated s (default: the whole spiral)')
    args = parser.parse_args()
    scn = scenario.load('paper_spiral')
    rows = []
    for r in range(args.repeats):
        out = Path(tempfile.mkdtemp(prefix='bench_mission_'))
        try:
            (result,) = mission.run(scn, [args.controller], out, duration=args.duration, progress=False)
            steps = round(result.sim_time * scn.tracking.control_rate_hz)
            lossless = all(result.topics.get(t, 0) >= steps for t in PER_STEP)
            total = sum(result.topics.values())
            rows.append((result.sim_time, result.wall_time, result.real_time_factor, total,
                         total / result.wall_time, lossless))
            print(f'run {r + 1}: {result.sim_time:.1f} s simulated in {result.wall_time:.1f} s, '
                  f'x{result.real_time_factor:.2f}, {total} messages', flush=True)
        finally:
            shutil.rmtree(out, ignore_errors=True)
    print(f'\n{"run":>4} {"sim s":>7} {"wall s":>7} {"RTF":>6} {"messages":>9} {"msg/s":>8}  every step recorded')
    for i, (sim, wall, rtf, total, rate, lossless) in enumerate(rows, 1):
        print(f'{i:>4} {sim:7.1f} {wall:7.1f} {rtf:6.2f} {total:9d} {rate:8.0f}  {"yes" if lossless else "NO"}')
    median = statistics.median(r[2] for r in rows)
    ok = median >= 4.0 and all(r[5] for r in rows)
    print(f'\nmedian real-time factor {median:.2f} (goal >= 4.0 with zero loss: {"met" if ok else "NOT met"})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
