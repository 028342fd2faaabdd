#!/usr/bin/env python3
"""Campaign engine overhead: the same ``plan`` trials on the engine (Ray) and on a bare process pool.

Protocol. One campaign of ``--trials`` (200) ``plan`` trials: quad_planner's ``plan()`` with
``--algorithm`` (HAMT-AISL-PSO, the paper budget 180 x 50) on ``--map`` (default), seeds
0 .. trials - 1. The same trials run

* (a) on the engine, ``quad_campaign.engine.execute`` with 2 workers (an embedded Ray
  instance started and shut down by the call, no output folder), and with 1 worker;
* (b) on a bare ``concurrent.futures.ProcessPoolExecutor`` with 2 (and 1) processes calling
  the same trial function (``quad_campaign.trials.get_kind("plan").run``), results collected
  in trial order.

The runs alternate (pool 2, engine 2, engine 1, pool 1) and both sides count everything a user
waits for: the engine's Ray start-up and shutdown, the pool's process start-up; workers import
the packages on their first trial on both sides. The engine's time without Ray start-up and
shutdown is printed beside it. Both sides must produce the same metrics (checked, timing
metrics excluded).

Goals (printed with pass/fail): engine overhead at most 10 % (wall time of (a) with 2 workers
/ (b) with 2 processes - 1), and engine trials/s with 2 workers at least 1.8x that with 1
worker on 2 cores. Also printed: the overhead split into what a command pays once (Ray's start
and stop, its workers' start-up and warm-up: the run's time outside any trial) and the rest per
trial, and the campaign size from which the overhead goal holds end to end at
that split (``--trials N`` measures any size). This machine is shared: compare the numbers of
one run side by side.

Run: ``source scripts/env.sh; python bench/bench_campaign.py`` (about 3 minutes).
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

from quad_campaign.engine import execute  # noqa: E402
from quad_campaign.spec import campaign_from_dict  # noqa: E402
from quad_campaign.trials import TIMING_METRICS, get_kind  # noqa: E402

GOAL_OVERHEAD = 0.10
GOAL_SPEEDUP = 1.8


def _plan_trial(args):
    params, seed = args
    return get_kind("plan").run(params, seed)


def pool_run(trials, processes):
    """(wall s, metrics per trial) of the trials on a bare process pool."""
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=processes) as pool:
        results = list(pool.map(_plan_trial, [(t.params, t.seed) for t in trials], chunksize=1))
    return time.perf_counter() - t0, results


def engine_run(camp, workers):
    """(wall s incl. Ray start/stop, wall s without them, s the workers spent inside trials per
    worker, metrics per trial) on the engine."""
    t0 = time.perf_counter()
    run = execute(camp, workers=workers, progress=False, figures=False)
    wall = time.perf_counter() - t0
    rows = sorted(run.rows, key=lambda r: r["trial"])
    in_trials = sum(r["wall_time"] for r in rows) / workers
    return wall, wall - run.startup_time - run.shutdown_time, in_trials, [r["metrics"] for r in rows]


def same(a, b) -> bool:
    """The metrics of two runs are equal, timing excluded (a NaN, e.g. the gap to a best-known cost
    the map does not record, equals a NaN)."""
    def strip(metrics):
        return [json.dumps({k: v for k, v in m.items() if k not in TIMING_METRICS}, sort_keys=True, default=str)
                for m in metrics]
    return strip(a) == strip(b)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=200, help="plan trials (default: %(default)s)")
    ap.add_argument("--algorithm", default="hamt_aisl_pso")
    ap.add_argument("--map", default="default")
    args = ap.parse_args(argv)
    camp = campaign_from_dict({"kind": "plan", "settings": {"map": args.map, "algorithm": args.algorithm},
                               "seeds": {"count": args.trials, "base": 0}}, source="bench_campaign")
    trials = camp.trials()
    print(f"{len(trials)} plan trials: {args.algorithm} on map {args.map}, seeds 0..{len(trials) - 1}; "
          f"{os.cpu_count()} cores", flush=True)

    pool2, pool2_metrics = pool_run(trials, 2)
    print(f"  pool   2 processes: {pool2:7.2f} s", flush=True)
    eng2, eng2_core, eng2_trials, eng2_metrics = engine_run(camp, 2)
    print(f"  engine 2 workers:   {eng2:7.2f} s ({eng2_core:.2f} s without Ray start/stop)", flush=True)
    eng1, eng1_core, _, eng1_metrics = engine_run(camp, 1)
    print(f"  engine 1 worker:    {eng1:7.2f} s ({eng1_core:.2f} s without Ray start/stop)", flush=True)
    pool1, pool1_metrics = pool_run(trials, 1)
    print(f"  pool   1 process:   {pool1:7.2f} s", flush=True)

    n = len(trials)
    print()
    print(f"{'run':<22}{'wall s':>9}{'trials/s':>10}{'w/o Ray start/stop':>20}")
    for label, wall, core in (("engine, 2 workers", eng2, eng2_core), ("pool, 2 processes", pool2, None),
                              ("engine, 1 worker", eng1, eng1_core), ("pool, 1 process", pool1, None)):
        extra = f"{core:9.2f} s {n / core:6.2f}/s" if core is not None else ""
        print(f"{label:<22}{wall:9.2f}{n / wall:10.2f}{extra:>20}")
    print()
    identical = same(eng2_metrics, pool2_metrics) and same(eng1_metrics, eng2_metrics) \
        and same(pool1_metrics, pool2_metrics)
    print(f"same metrics on every run (timing excluded): {'yes' if identical else 'NO'}")
    overhead = eng2 / pool2 - 1.0
    overhead_core = eng2_core / pool2 - 1.0
    speedup = eng1 / eng2
    speedup_core = eng1_core / eng2_core
    pool_speedup = pool1 / pool2
    print(f"engine overhead vs pool (2 workers): {100 * overhead:+.1f} % end to end, "
          f"{100 * overhead_core:+.1f} % without Ray start/stop  "
          f"(goal <= {100 * GOAL_OVERHEAD:.0f} %: {'PASS' if overhead <= GOAL_OVERHEAD else 'FAIL'})")
    # Where the overhead goes: Ray's start and stop, and the workers' start and warm-up (time of
    # the run outside any trial), are paid once per command; the rest scales with the trials.
    fixed = eng2 - eng2_trials
    per_trial = (eng2_trials - pool2) / n
    budget = GOAL_OVERHEAD * pool2 / n - per_trial     # per trial, left for the fixed cost
    crossover = (f"the goal holds end to end from about {fixed / budget:,.0f} such trials"
                 if budget > 0 else "no campaign size meets the goal end to end")
    print(f"engine overhead split (2 workers): {eng2 - eng2_core:.2f} s Ray start + stop and "
          f"{eng2_core - eng2_trials:.2f} s worker start-up and warm-up, once per command; "
          f"{1e3 * per_trial:+.2f} ms per trial in the trials ({100 * per_trial * n / pool2:+.1f} % of "
          f"the pool's {1e3 * pool2 / n:.1f} ms); {crossover}")
    print(f"engine trials/s, 2 vs 1 workers: {speedup:.2f}x end to end, {speedup_core:.2f}x without "
          f"Ray start/stop; pool {pool_speedup:.2f}x  (goal >= {GOAL_SPEEDUP}x: "
          f"{'PASS' if speedup >= GOAL_SPEEDUP else 'FAIL'})")
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
