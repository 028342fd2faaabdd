#!/usr/bin/env python3
"""Best-known solution of maps: long-budget runs of several algorithms, the best of them.

Each algorithm in ``--algorithms`` plans ``--seeds`` seeded paths on every map (``--map``, any
spec of ``quad_planner.maps.resolve_map``, repeatable, or every map of ``--split``) through
``quad_planner.planning.plan`` with ``--factor`` times its paper iteration budget (Table 3;
population unchanged).  The plans run on the campaign engine (quad_campaign, Ray; ``--workers``
CPUs).  Prints every run (cost = eq. 18 as implemented, 1.0 = the straight line's length;
smoothed length in m), the best run, the planar geometry of ``quad_planner.free_space`` for
comparison (a lower bound on any path's length, and the shortest route clearing every column by
the safety margin), and the ``best_known`` block to paste into a bundled map's YAML file.

``--write`` stores the records of generated maps (``generated/<split>/<i>``) in quad_planner's
``config/best_known_generated.yaml`` (keyed by spec; kept where this run is not better), where
``resolve_map`` finds them (``problem.best_known``).

Examples::

    nice -n 10 python bench/best_known.py --map baffles --factor 10 --seeds 5   # the bundled records
    nice -n 10 python bench/best_known.py --split test --generated-only \\
        --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco --factor 10 --seeds 2 --write
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import bench_planner  # noqa: E402  (python puts this folder first on the import path)
from planner_trials import run_plans  # noqa: E402
from quad_planner import free_space  # noqa: E402
from quad_planner.maps import MAP_SPEC_HELP, list_maps, resolve_map  # noqa: E402
from quad_planner.optimizers import OPTIMIZERS  # noqa: E402
from quad_planner.planning import MAX_ITERATIONS_CAP  # noqa: E402
from quad_planner.problem import BestKnown  # noqa: E402


def command(args, algorithms) -> str:
    """The command line that reproduces a record."""
    where = (f"--split {args.split}" + (" --generated-only" if args.generated_only else "")) if args.split else \
        " ".join(f"--map {m}" for m in args.map)
    return (f"python bench/best_known.py {where} --factor {args.factor} --seeds {args.seeds}"
            + (f" --seed0 {args.seed0}" if args.seed0 else "")
            + (f" --algorithms {','.join(algorithms)}" if algorithms != ["hamt_aisl_pso", "pso"] else ""))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--map", action="append", default=None, help=f"map spec (repeatable): {MAP_SPEC_HELP}")
    parser.add_argument("--split", default=None, help="every map of this split of config/map_splits.yaml")
    parser.add_argument("--generated-only", action="store_true", help="with --split: only its generated maps")
    parser.add_argument("--algorithms", default="hamt_aisl_pso,pso", help="comma-separated registry names")
    parser.add_argument("--factor", type=int, default=10, help="multiple of the paper's iteration budget")
    parser.add_argument("--seeds", type=int, default=5, help="seeds per algorithm and map (seed0 .. seed0 + seeds - 1)")
    parser.add_argument("--seed0", type=int, default=0, help="first seed")
    parser.add_argument("--workers", type=int, default=2, help="CPUs of the embedded Ray instance")
    parser.add_argument("--write", action="store_true",
                        help="store the generated maps' records in quad_planner's config/best_known_generated.yaml")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.workers < 1 or args.factor < 1:
        parser.error("--seeds, --workers and --factor must be >= 1")
    if args.split and args.map:
        parser.error("give --map or --split, not both")
    try:
        maps = list(list_maps(args.split)) if args.split else (args.map or ["default"])
    except ValueError as exc:
        parser.error(f"--split {args.split}: {exc}")
    if args.generated_only:
        maps = [m for m in maps if m.startswith("generated/")]
    args.map = maps
    algorithms = None
    for spec in maps:
        _, algorithms = bench_planner.map_and_algorithms(parser, spec, args.algorithms)
    cases = {}
    for name in algorithms:
        iterations = OPTIMIZERS[name][1]().max_iterations * args.factor
        if iterations > MAX_ITERATIONS_CAP:
            parser.error(f"{name}: {iterations} iterations exceed the planner's cap {MAX_ITERATIONS_CAP}")
        cases[name] = {"algorithm": name, "max_iterations": iterations}

    t0 = time.perf_counter()
    rows = run_plans("best_known", cases, maps, args.seeds, args.seed0, workers=args.workers)
    how = command(args, algorithms)
    records = {}
    for spec in maps:
        problem = resolve_map(spec)
        mine = [r for r in rows if r["map"] == spec]
        print(f"\nbest-known search on map '{spec}': {args.factor}x the paper's iterations, "
              f"seeds {args.seed0}..{args.seed0 + args.seeds - 1}")
        print(f"{'algorithm':16s} {'seed':>5s} {'iter.':>6s} {'cost':>9s} {'length m':>9s}  result")
        for r in sorted(mine, key=lambda r: (r["case"], r["seed"])):
            print(f"{r['case']:16s} {r['seed']:5d} {r['max_iterations']:6d} {r['cost']:9.5f} {r['length']:9.1f}  "
                  f"{'ok' if r['success'] else r['error_code']}")
        lower = free_space.path_length_lower_bound(problem)
        route = free_space.route_exists(problem, sides=48)
        print(f"straight line {problem.straight_distance:.1f} m; geometric lower bound on any path {lower:.1f} m; "
              f"shortest route clearing every column by the margin "
              + (f"{route.length:.1f} m" if route is not None else "none (obstacles may have to be flown over)"))
        if problem.best_known is not None:
            print(f"recorded: cost {problem.best_known.cost:.5f}, length {problem.best_known.length:.1f} m")
        ok = [r for r in mine if r["success"]]
        if not ok:
            print(f"{spec}: no successful run, no best-known solution", file=sys.stderr)
            continue
        best = min(ok, key=lambda r: r["cost"])
        records[spec] = BestKnown(cost=round(best["cost"], 5), length=round(best["length"], 1),
                                  how=f"best of {', '.join(algorithms)} at {args.factor}x the paper iterations "
                                      f"({best['case']} seed {best['seed']}): {how}")
        print(f"best_known:\n  cost: {records[spec].cost:.5f}\n  length: {records[spec].length:.1f}\n"
              f"  how: \"{records[spec].how}\"")
    if args.write:
        from quad_planner.maps import update_generated_best_known

        generated = {k: v for k, v in records.items() if k.startswith("generated/")}
        path, changed = update_generated_best_known(generated)
        print(f"\n{changed} of {len(generated)} generated maps' records written to {path}")
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    return 0 if records else 1


if __name__ == "__main__":
    sys.exit(main())
