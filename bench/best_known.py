#!/usr/bin/env python3
"""Best-known solution of a map: long-budget HAMT-AISL-PSO and PSO runs, the best of them.

Each algorithm in ``--algorithms`` plans ``--seeds`` seeded paths on ``--map`` (any spec of
``quad_planner.maps.resolve_map``) through ``quad_planner.planning.plan`` with ``--factor``
times its paper iteration budget (Table 3; population unchanged).  Prints every run (cost
= eq. 18 as implemented, 1.0 = the straight line's length; smoothed length in m), the best
run, the planar geometry of ``quad_planner.free_space`` for comparison (a lower bound on any
path's length, and the shortest route clearing every column by the safety margin), and the
``best_known`` block to paste into the map's YAML file.

Example (what the bundled baffles / ridge records came from)::

    nice -n 10 python bench/best_known.py --map baffles --factor 10 --seeds 5
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402

import bench_planner  # noqa: E402  (its worker functions run the plans; python puts this folder first on the import path)
from quad_planner import free_space  # noqa: E402
from quad_planner.maps import MAP_SPEC_HELP  # noqa: E402
from quad_planner.optimizers import OPTIMIZERS  # noqa: E402
from quad_planner.planning import MAX_ITERATIONS_CAP  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--map", default="default", help=f"map spec: {MAP_SPEC_HELP}")
    parser.add_argument("--algorithms", default="hamt_aisl_pso,pso", help="comma-separated registry names")
    parser.add_argument("--factor", type=int, default=10, help="multiple of the paper's iteration budget")
    parser.add_argument("--seeds", type=int, default=5, help="seeds per algorithm (0 .. seeds - 1 + --seed0)")
    parser.add_argument("--seed0", type=int, default=0, help="first seed")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.workers < 1 or args.factor < 1:
        parser.error("--seeds, --workers and --factor must be >= 1")
    problem, algorithms = bench_planner.map_and_algorithms(parser, args.map, args.algorithms)
    tasks = []
    for name in algorithms:
        iterations = OPTIMIZERS[name][1]().max_iterations * args.factor
        if iterations > MAX_ITERATIONS_CAP:
            parser.error(f"{name}: {iterations} iterations exceed the planner's cap {MAX_ITERATIONS_CAP}")
        tasks += [("reference", name, args.seed0 + j, {"max_iterations": iterations}) for j in range(args.seeds)]

    t0 = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers, initializer=bench_planner._init_worker,
                             initargs=(args.map, False)) as pool:
        futures = [pool.submit(bench_planner._run_one, t) for t in tasks]
        for k, fut in enumerate(as_completed(futures), 1):
            rows.append(fut.result())
            print(f"  {k}/{len(futures)} plans done, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)

    print(f"\nbest-known search on map '{args.map}': {args.factor}x the paper's iterations, "
          f"seeds {args.seed0}..{args.seed0 + args.seeds - 1}")
    print(f"{'algorithm':16s} {'seed':>5s} {'iter.':>6s} {'cost':>9s} {'length m':>9s}  result")
    for r in sorted(rows, key=lambda r: (r["algorithm"], r["seed"])):
        print(f"{r['algorithm']:16s} {r['seed']:5d} {r['iterations']:6d} {r['cost']:9.5f} {r['length']:9.1f}  "
              f"{'ok' if r['success'] else r['error']}")
    ok = [r for r in rows if r["success"]]
    lower = free_space.path_length_lower_bound(problem)
    route = free_space.route_exists(problem, sides=48)
    print(f"\nstraight line {problem.straight_distance:.1f} m; geometric lower bound on any path {lower:.1f} m; "
          f"shortest route clearing every column by the margin "
          + (f"{route.length:.1f} m" if route is not None else "none (obstacles may have to be flown over)"))
    if problem.best_known is not None:
        print(f"recorded in the map: cost {problem.best_known.cost:.5f}, length {problem.best_known.length:.1f} m")
    if not ok:
        print("no successful run: no best-known solution", file=sys.stderr)
        return 1
    best = min(ok, key=lambda r: r["cost"])
    how = (f"best of {', '.join(algorithms)} at {args.factor}x the paper iterations, seeds "
           f"{args.seed0}-{args.seed0 + args.seeds - 1} ({best['algorithm']} seed {best['seed']}): "
           f"python bench/best_known.py --map {args.map} --factor {args.factor} --seeds {args.seeds}"
           + (f" --seed0 {args.seed0}" if args.seed0 else "")
           + (f" --algorithms {','.join(algorithms)}" if algorithms != ["hamt_aisl_pso", "pso"] else ""))
    print("\nbest_known:")
    print(f"  cost: {best['cost']:.5f}")
    print(f"  length: {best['length']:.1f}")
    print(f"  how: \"{how}\"")
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
