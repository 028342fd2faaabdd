#!/usr/bin/env python3
"""Path-planner quality and speed: the paper's Tables 1-2 protocol, side by side in one run.

Every algorithm of the registry (HAMT-AISL-PSO, DAMT-PSO, AISL-PSO, PSO, GA, ACO) plans
``--runs`` independent seeded paths on the same map through ``quad_planner.planning.plan``,
so decoding, B-spline smoothing, the dense collision check and its repair/retry are all
included, exactly as a planner node would run them.  Seeds ``seed0 .. seed0 + runs - 1`` are
shared by all algorithms.  Reported per algorithm:

* Table 1: cost (eq. 18 as implemented in ``quad_planner.cost``: normalised path length
  plus obstacle threat; 1.0 is the straight line's length) mean / std / min / max over the
  successful runs, success rate, and the optimality gap to the best-known cost;
* Table 2: smoothed path length (m) mean / std / min / max;
* Table 3: wall time per plan (s; the whole ``plan()`` call), objective evaluations,
  optimiser attempts.  Times are measured twice: inside the worker processes during the
  parallel runs (``--workers`` plans share the cores), and afterwards for ``--timing-runs``
  plans per algorithm one at a time in this process, the algorithms taking turns seed by
  seed (how a planner node runs; the speed goal uses this median).

Next to our numbers stand the paper's (Tables 1-2, MATLAB, their own map and cost scale,
so only ratios such as "mean / PSO mean" are comparable).

Outside baseline: pyswarms' ``GlobalBestPSO`` (c1 = c2 = 1.5, w = 0.7) on the same cost,
plugged into the registry for this process only, with the standard PSO budget (120 x 50)
and with HAMT-AISL-PSO's budget (180 x 50, "equal budget").  It is optional
(requirements-bench.txt); without pyswarms those rows are skipped.

Best-known reference: HAMT-AISL-PSO and PSO with ``--reference-factor`` (20) times the
iterations on ``--reference-seeds`` seeds; the best cost seen anywhere in the run (reference
or benchmark runs, and the map file's ``best_known`` record if it has one) is the best-known
cost.  ``--map`` takes any map spec of ``quad_planner.maps.resolve_map`` (bundled name,
``generated/<split>/<i>``, ``gen:<seed>`` or a YAML path).

Goals (printed with pass/fail, whatever the numbers are): HAMT-AISL-PSO's mean cost at
least 25 % below PSO's (the paper reports 25.20 %) and its cost std the lowest; at least
10 % below pyswarms at equal budget; within 2 % of the best-known cost; a plan in under
0.5 s (median sequential wall time).

Outputs (``--out``): ``planner_<map>.npz`` (per-run arrays and convergence curves),
``planner_<map>_convergence.csv`` (mean best cost per iteration), ``planner_<map>.json``
(summary) and, with ``--png``, ``planner_<map>_convergence.png``.

Quick mode: ``--runs 10``.
"""
from __future__ import annotations

import os

# One BLAS thread per worker process: the workers already fill the cores.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import atexit  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402

import numpy as np  # noqa: E402

from quad_planner.maps import MAP_SPEC_HELP, resolve_map  # noqa: E402
from quad_planner.optimizers import OPTIMIZERS  # noqa: E402
from quad_planner.optimizers.base import OptimizerResult  # noqa: E402

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

PAPER_ALGORITHMS = ("pso", "damt_pso", "aisl_pso", "hamt_aisl_pso", "ga", "aco")
PROPOSED = "hamt_aisl_pso"
LABELS = {
    "pso": "traditional PSO", "damt_pso": "DAMT-PSO", "aisl_pso": "AISL-PSO",
    "hamt_aisl_pso": "HAMT-AISL-PSO", "ga": "GA", "aco": "ACO",
    "pyswarms_gbest": "pyswarms 120x50", "pyswarms_gbest_eq": "pyswarms 180x50",
}
# Paper Table 1 (cost: mean, std, min, max) and Table 2 (path length m: mean, std).
PAPER_TABLE1 = {
    "pso": (7015.12, 664.86, 6350.26, 7679.98), "damt_pso": (5726.41, 27.23, 5699.18, 5753.64),
    "aisl_pso": (6156.34, 8.00, 6148.34, 6164.34), "hamt_aisl_pso": (5247.42, 7.75, 5239.67, 5255.17),
    "ga": (6738.46, 611.85, 6126.61, 7350.30), "aco": (8023.53, 192.83, 7830.70, 8216.36),
}
PAPER_TABLE2 = {
    "pso": (1206.17, 174.52), "damt_pso": (978.87, 17.20), "aisl_pso": (1092.40, 66.41),
    "hamt_aisl_pso": (959.48, 6.18), "ga": (1131.89, 79.68), "aco": (1087.16, 40.74),
}
GOAL_VS_PSO = 0.75        # HAMT mean cost <= 75 % of PSO's
GOAL_VS_PYSWARMS = 0.90   # <= 90 % of pyswarms at equal budget
GOAL_VS_BEST = 1.02       # <= 102 % of the best-known cost
GOAL_PLAN_TIME = 0.5      # s, median wall time of one HAMT plan


# --------------------------------------------------------------------------
# pyswarms as a registry plug-in (this process and its workers only)
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class PyswarmsConfig:
    """pyswarms GlobalBestPSO settings; defaults = the brief's "default-ish" options."""

    max_iterations: int = 50
    population_size: int = 120
    c1: float = 1.5
    c2: float = 1.5
    w: float = 0.7


@dataclasses.dataclass(frozen=True)
class PyswarmsEqualBudgetConfig(PyswarmsConfig):
    """The same, with HAMT-AISL-PSO's population (equal evaluation budget)."""

    population_size: int = 180


_PYSWARMS_LOG_CFG = None


def _quiet_pyswarms():
    """Point pyswarms' reporter at a null logging config.

    By default pyswarms (already at import) writes ``report.log`` into the current
    directory and installs root handlers; its documented ``LOG_CFG`` variable overrides
    that, so this must run before the first ``import pyswarms``.
    """
    global _PYSWARMS_LOG_CFG
    if _PYSWARMS_LOG_CFG is None:
        fd, path = tempfile.mkstemp(prefix="pyswarms_log_", suffix=".yaml")
        atexit.register(lambda: os.path.exists(path) and os.remove(path))
        with os.fdopen(fd, "w") as fh:
            fh.write("version: 1\ndisable_existing_loggers: false\n"
                     "handlers: {silent: {class: logging.NullHandler}}\n"
                     "loggers: {pyswarms: {handlers: [silent], level: WARNING, propagate: false}}\n")
        _PYSWARMS_LOG_CFG = path
    os.environ["LOG_CFG"] = _PYSWARMS_LOG_CFG


def pyswarms_minimize(objective, config: PyswarmsConfig, rng: np.random.Generator) -> OptimizerResult:
    """Run pyswarms' GlobalBestPSO on ``objective`` with the registry's contract."""
    _quiet_pyswarms()
    import pyswarms

    # pyswarms draws from numpy's global generator; seed it from our stream so
    # the run is reproducible from the plan seed.
    np.random.seed(int(rng.integers(0, 2**31 - 1)))
    lower = np.asarray(objective.lower, float)
    upper = np.asarray(objective.upper, float)
    opt = pyswarms.single.GlobalBestPSO(
        n_particles=config.population_size, dimensions=objective.dim,
        options={"c1": config.c1, "c2": config.c2, "w": config.w}, bounds=(lower, upper))
    cost, pos = opt.optimize(objective.evaluate, iters=config.max_iterations, verbose=False)
    conv = np.minimum.accumulate(np.asarray(opt.cost_history, dtype=float))
    return OptimizerResult(x=np.asarray(pos, float), cost=float(cost), convergence=conv,
                           nfev=config.population_size * config.max_iterations, nit=config.max_iterations,
                           success=bool(np.isfinite(cost)), message="pyswarms GlobalBestPSO finished")


def _have_pyswarms() -> bool:
    _quiet_pyswarms()
    try:
        import pyswarms  # noqa: F401
    except Exception:
        return False
    return True


def _register_plugins(use_pyswarms: bool) -> None:
    if use_pyswarms:
        OPTIMIZERS.setdefault("pyswarms_gbest", (pyswarms_minimize, PyswarmsConfig))
        OPTIMIZERS.setdefault("pyswarms_gbest_eq", (pyswarms_minimize, PyswarmsEqualBudgetConfig))


# --------------------------------------------------------------------------
# worker side
# --------------------------------------------------------------------------
_PROBLEM = None


def _init_worker(map_spec: str, use_pyswarms: bool) -> None:
    global _PROBLEM
    from quad_planner.maps import resolve_map

    _register_plugins(use_pyswarms)
    _PROBLEM = resolve_map(map_spec)


def _run_one(task):
    """One ``plan()`` call; returns plain numbers (cheap to pickle)."""
    from quad_planner.planning import plan

    kind, algorithm, seed, changes = task
    _, config_cls = OPTIMIZERS[algorithm]
    cfg = dataclasses.replace(config_cls(), **changes) if changes else config_cls()
    res = plan(_PROBLEM, algorithm, config=cfg, seed=seed)
    return {
        "kind": kind, "algorithm": algorithm, "seed": seed, "success": bool(res.success),
        "error": res.error_code.name, "cost": float(res.cost), "length": float(res.length),
        "min_clearance": float(res.min_clearance), "max_curvature": float(res.max_curvature),
        "time": float(res.planning_time), "nfev": int(res.nfev), "attempts": int(res.attempts),
        "convergence": np.asarray(res.convergence, float), "iterations": int(cfg.max_iterations),
    }


# --------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------
def _stats(values):
    v = np.asarray(values, float)
    if v.size == 0:
        return (float("nan"),) * 4
    return float(v.mean()), float(v.std()), float(v.min()), float(v.max())


def _fmt(x, spec=".4f"):
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def sequential_timing(problem, algorithms, runs):
    """Median wall time of ``plan()`` per algorithm, one plan at a time in this process.

    The algorithms take turns seed by seed, so load from elsewhere hits them alike;
    this is how a planner node runs (one request at a time), unlike the parallel
    runs above, where two plans share the cores.
    """
    from quad_planner.planning import plan

    times = {name: [] for name in algorithms}
    for seed in range(runs):
        for name in algorithms:
            times[name].append(plan(problem, name, seed=seed).planning_time)
    return {name: float(np.median(t)) if t else float("nan") for name, t in times.items()}


def summarise(results, algorithms, best_known):
    summary = {}
    for name in algorithms:
        rows = [r for r in results if r["kind"] == "bench" and r["algorithm"] == name]
        ok = [r for r in rows if r["success"]]
        cost = _stats([r["cost"] for r in ok])
        length = _stats([r["length"] for r in ok])
        times = np.array([r["time"] for r in rows])
        conv = np.array([r["convergence"] for r in ok if len(r["convergence"]) == r["iterations"]])
        summary[name] = {
            "runs": len(rows), "successes": len(ok),
            "first_attempt_successes": sum(r["success"] and r["attempts"] == 1 for r in rows),
            "cost_mean": cost[0], "cost_std": cost[1], "cost_min": cost[2], "cost_max": cost[3],
            "length_mean": length[0], "length_std": length[1], "length_min": length[2], "length_max": length[3],
            "time_mean": float(times.mean()) if times.size else float("nan"),
            "time_median": float(np.median(times)) if times.size else float("nan"),
            "time_max": float(times.max()) if times.size else float("nan"),
            "nfev_mean": float(np.mean([r["nfev"] for r in rows])) if rows else float("nan"),
            "attempts_mean": float(np.mean([r["attempts"] for r in rows])) if rows else float("nan"),
            "gap": cost[0] / best_known - 1.0 if np.isfinite(best_known) else float("nan"),
            "convergence_mean": conv.mean(axis=0) if conv.size else np.zeros(0),
            "convergence_runs": conv,
        }
    return summary


def print_tables(summary, algorithms, best_known, reference_rows, args):
    pso = summary.get("pso", {})
    print(f"\nquad_planner benchmark: map '{args.map}', {args.runs} seeded runs per algorithm "
          f"(seeds {args.seed0}..{args.seed0 + args.runs - 1}), {args.workers} worker processes")
    print("cost = eq. 18 as implemented (normalised length + threat; straight line = 1.0); "
          "statistics over successful runs")
    print("\nTable 1 - cost")
    head = (f"{'algorithm':18s} {'mean':>8s} {'std':>8s} {'min':>8s} {'max':>8s} {'success':>8s} "
            f"{'gap':>7s} | {'mean/PSO':>8s} {'paper':>6s} | {'paper mean':>10s} {'paper std':>9s} "
            f"{'paper min':>9s} {'paper max':>9s}")
    print(head)
    print("-" * len(head))
    for name in algorithms:
        s = summary[name]
        p = PAPER_TABLE1.get(name)
        ratio = s["cost_mean"] / pso["cost_mean"] if pso else float("nan")
        pratio = p[0] / PAPER_TABLE1["pso"][0] if p else None
        paper = (f"{p[0]:10.2f} {p[1]:9.2f} {p[2]:9.2f} {p[3]:9.2f}" if p else f"{'-':>10s} {'-':>9s} {'-':>9s} {'-':>9s}")
        print(f"{LABELS.get(name, name):18s} {_fmt(s['cost_mean']):>8s} {_fmt(s['cost_std']):>8s} "
              f"{_fmt(s['cost_min']):>8s} {_fmt(s['cost_max']):>8s} {s['successes']:>4d}/{s['runs']:<3d} "
              f"{_fmt(100 * s['gap'], '6.2f')}% | {_fmt(ratio, '.3f'):>8s} {_fmt(pratio, '.3f'):>6s} | {paper}")
    print(f"gap = mean / best-known - 1; best-known cost {best_known:.5f}")

    print("\nTable 2 - smoothed path length (m)")
    head = (f"{'algorithm':18s} {'mean':>8s} {'std':>8s} {'min':>8s} {'max':>8s} | {'mean/PSO':>8s} "
            f"{'paper':>6s} | {'paper mean':>10s} {'paper std':>9s}")
    print(head)
    print("-" * len(head))
    for name in algorithms:
        s = summary[name]
        p = PAPER_TABLE2.get(name)
        ratio = s["length_mean"] / pso["length_mean"] if pso else float("nan")
        pratio = p[0] / PAPER_TABLE2["pso"][0] if p else None
        paper = f"{p[0]:10.2f} {p[1]:9.2f}" if p else f"{'-':>10s} {'-':>9s}"
        print(f"{LABELS.get(name, name):18s} {_fmt(s['length_mean'], '.1f'):>8s} {_fmt(s['length_std'], '.1f'):>8s} "
              f"{_fmt(s['length_min'], '.1f'):>8s} {_fmt(s['length_max'], '.1f'):>8s} | {_fmt(ratio, '.3f'):>8s} "
              f"{_fmt(pratio, '.3f'):>6s} | {paper}")

    print(f"\nTable 3 - wall time per plan (whole plan() call, s) and effort; 'parallel' = the runs above "
          f"({args.workers} at a time), 'sequential' = median of {args.timing_runs} plans one at a time")
    head = (f"{'algorithm':18s} {'sequential':>10s} {'par. mean':>9s} {'par. median':>11s} {'par. max':>8s} "
            f"{'nfev':>7s} {'attempts':>8s} {'1st-try ok':>10s}")
    print(head)
    print("-" * len(head))
    for name in algorithms:
        s = summary[name]
        print(f"{LABELS.get(name, name):18s} {_fmt(s['time_sequential'], '.3f'):>10s} {s['time_mean']:9.3f} "
              f"{s['time_median']:11.3f} {s['time_max']:8.3f} {s['nfev_mean']:7.0f} {s['attempts_mean']:8.2f} "
              f"{s['first_attempt_successes']:>6d}/{s['runs']:<3d}")

    if reference_rows:
        print(f"\nBest-known reference ({args.reference_factor}x iterations)")
        for r in sorted(reference_rows, key=lambda r: (r["algorithm"], r["seed"])):
            print(f"  {LABELS.get(r['algorithm'], r['algorithm']):16s} seed {r['seed']:<6d} "
                  f"{r['iterations']:5d} it  cost {r['cost']:.5f}  length {r['length']:.1f} m  "
                  f"{'ok' if r['success'] else r['error']}  {r['time']:.1f} s")


def goals(summary, best_known):
    """List of (goal, target, measured, ratio-to-target, pass)."""
    out = []
    h = summary.get(PROPOSED)
    if h is None:
        return out
    if "pso" in summary:
        v = h["cost_mean"] / summary["pso"]["cost_mean"]
        out.append(("HAMT mean cost / PSO mean cost", f"<= {GOAL_VS_PSO:.2f}", f"{v:.4f}", v / GOAL_VS_PSO,
                    v <= GOAL_VS_PSO))
    others = {k: s["cost_std"] for k, s in summary.items() if k != PROPOSED and np.isfinite(s["cost_std"])}
    if others:
        rival = min(others, key=others.get)
        v = h["cost_std"] / others[rival] if others[rival] > 0 else float("inf")
        out.append((f"HAMT cost std / lowest other ({LABELS.get(rival, rival)})", "< 1.00", f"{v:.4f}", v, v < 1.0))
    if "pyswarms_gbest_eq" in summary:
        v = h["cost_mean"] / summary["pyswarms_gbest_eq"]["cost_mean"]
        out.append(("HAMT mean cost / pyswarms (equal budget)", f"<= {GOAL_VS_PYSWARMS:.2f}", f"{v:.4f}",
                    v / GOAL_VS_PYSWARMS, v <= GOAL_VS_PYSWARMS))
    if np.isfinite(best_known):
        v = h["cost_mean"] / best_known
        out.append(("HAMT mean cost / best-known cost", f"<= {GOAL_VS_BEST:.2f}", f"{v:.4f}", v / GOAL_VS_BEST,
                    v <= GOAL_VS_BEST))
    v = h["time_sequential"] if np.isfinite(h["time_sequential"]) else h["time_median"]
    label = "sequential" if np.isfinite(h["time_sequential"]) else "parallel"
    out.append((f"HAMT median plan wall time, {label} (s)", f"< {GOAL_PLAN_TIME:.2f}", f"{v:.3f}",
                v / GOAL_PLAN_TIME, v < GOAL_PLAN_TIME))
    return out


def print_goals(rows, summary, best_known):
    print("\nGoals (ratio = measured / target)")
    head = f"{'goal':48s} {'target':>8s} {'measured':>9s} {'ratio':>6s}  result"
    print(head)
    print("-" * len(head))
    for goal, target, measured, ratio, ok in rows:
        print(f"{goal:48s} {target:>8s} {measured:>9s} {ratio:6.3f}  {'PASS' if ok else 'FAIL'}")
    if "pso" in summary and np.isfinite(best_known):
        floor = best_known / summary["pso"]["cost_mean"]
        print(f"note: even the best-known cost is {floor:.4f} x PSO's mean here, i.e. at most "
              f"{100 * (1 - floor):.1f} % below it (the cost's floor is the straight line, 1.0)")


def save(summary, algorithms, results, best_known, args, goal_rows):
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, "planner_" + "".join(c if c.isalnum() or c in "-_" else "_" for c in args.map))
    arrays = {"best_known": np.array(best_known)}
    for name in algorithms:
        rows = [r for r in results if r["kind"] == "bench" and r["algorithm"] == name]
        for key in ("seed", "success", "cost", "length", "min_clearance", "max_curvature", "time", "nfev", "attempts"):
            arrays[f"{name}/{key}"] = np.array([r[key] for r in rows])
        arrays[f"{name}/convergence"] = summary[name]["convergence_runs"]
        arrays[f"{name}/convergence_mean"] = summary[name]["convergence_mean"]
    np.savez(stem + ".npz", **arrays)
    curves = {n: summary[n]["convergence_mean"] for n in algorithms if summary[n]["convergence_mean"].size}
    if curves:
        n_it = max(len(c) for c in curves.values())
        with open(stem + "_convergence.csv", "w") as fh:
            fh.write("iteration," + ",".join(curves) + "\n")
            for k in range(n_it):
                fh.write(str(k) + "," + ",".join(f"{c[k]:.6g}" if k < len(c) else "" for c in curves.values()) + "\n")
    scalars = {n: {k: v for k, v in summary[n].items() if not isinstance(v, np.ndarray)} for n in algorithms}
    with open(stem + ".json", "w") as fh:
        json.dump({"map": args.map, "runs": args.runs, "seed0": args.seed0, "best_known": best_known,
                   "algorithms": scalars,
                   "goals": [dict(goal=g, target=t, measured=m, ratio=r, passed=bool(p)) for g, t, m, r, p in goal_rows],
                   "paper_table1": PAPER_TABLE1, "paper_table2": PAPER_TABLE2}, fh, indent=2)
    if args.png and curves:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4.5))
        for name, c in curves.items():
            ax.plot(np.arange(len(c)), c, label=LABELS.get(name, name))
        ax.set_yscale("log")
        ax.set_xlabel("iteration")
        ax.set_ylabel("mean best cost (log)")
        ax.set_title(f"Mean convergence, map '{args.map}', {args.runs} runs")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(stem + "_convergence.png", dpi=120)
    print(f"\nsaved {stem}.npz, {stem}_convergence.csv, {stem}.json" + (", PNG" if args.png else ""))


def map_and_algorithms(parser: argparse.ArgumentParser, map_spec: str, algorithms_csv: str):
    """The problem a ``--map`` spec names and the ``--algorithms`` list, or a parser error naming what is valid."""
    from quad_planner.problem import PlanningError

    try:
        problem = resolve_map(map_spec)
    except (ValueError, PlanningError) as exc:
        parser.error(f"--map {map_spec}: {exc}")
    algorithms = [a.strip() for a in algorithms_csv.split(",") if a.strip()]
    unknown = [a for a in algorithms if a not in OPTIMIZERS]
    if unknown:
        parser.error(f"unknown algorithm(s) {unknown}; valid: {', '.join(OPTIMIZERS)}")
    return problem, algorithms


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=100, help="seeded runs per algorithm (quick mode: 10)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument("--map", default="default", help=f"map spec: {MAP_SPEC_HELP}")
    parser.add_argument("--seed0", type=int, default=0, help="first seed")
    parser.add_argument("--algorithms", default=",".join(PAPER_ALGORITHMS),
                        help="comma-separated registry names (default: the paper's six)")
    parser.add_argument("--no-pyswarms", action="store_true", help="skip the pyswarms baseline")
    parser.add_argument("--reference-seeds", type=int, default=2,
                        help="seeds of each long-budget reference run (0: no reference)")
    parser.add_argument("--reference-factor", type=int, default=20, help="iteration multiplier of the reference")
    parser.add_argument("--timing-runs", type=int, default=5,
                        help="plans per algorithm timed one at a time after the parallel runs (0: skip)")
    parser.add_argument("--out", default=os.path.join(_ROOT, "bench", "results"), help="output directory")
    parser.add_argument("--png", action="store_true", help="also save the convergence plot")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.workers < 1:
        parser.error("--runs and --workers must be >= 1")

    problem, algorithms = map_and_algorithms(parser, args.map, args.algorithms)
    use_pyswarms = not args.no_pyswarms and _have_pyswarms()
    if not args.no_pyswarms and not use_pyswarms:
        print("pyswarms not installed (requirements-bench.txt): outside baseline skipped", file=sys.stderr)
    _register_plugins(use_pyswarms)
    bench_algorithms = algorithms + (["pyswarms_gbest", "pyswarms_gbest_eq"] if use_pyswarms else [])

    tasks = []
    for name in ("hamt_aisl_pso", "pso"):
        if name in OPTIMIZERS:
            base_it = OPTIMIZERS[name][1]().max_iterations
            for j in range(args.reference_seeds):
                tasks.append(("reference", name, 10_000 + j, {"max_iterations": base_it * args.reference_factor}))
    # Long reference runs first, then seeds interleaved across algorithms, so the
    # pool stays balanced and every algorithm sees the same load.
    for i in range(args.runs):
        for name in bench_algorithms:
            tasks.append(("bench", name, args.seed0 + i, {}))

    t0 = time.perf_counter()
    results = []
    with ProcessPoolExecutor(max_workers=args.workers, initializer=_init_worker,
                             initargs=(args.map, use_pyswarms)) as pool:
        futures = [pool.submit(_run_one, t) for t in tasks]
        step = max(len(futures) // 10, 1)
        for k, fut in enumerate(as_completed(futures), 1):
            results.append(fut.result())
            if k % step == 0 or k == len(futures):
                print(f"  {k}/{len(futures)} plans done, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)

    reference_rows = [r for r in results if r["kind"] == "reference"]
    costs = [r["cost"] for r in results if r["success"]]
    if problem.best_known is not None:
        # The map file's record (a longer search) counts as one more run.
        costs.append(problem.best_known.cost)
    best_known = float(min(costs)) if costs else float("nan")
    summary = summarise(results, bench_algorithms, best_known)
    if args.timing_runs > 0:
        print(f"  sequential timing: {args.timing_runs} plans per algorithm", file=sys.stderr, flush=True)
        seq = sequential_timing(problem, bench_algorithms, args.timing_runs)
    else:
        seq = {}
    for name in bench_algorithms:
        summary[name]["time_sequential"] = seq.get(name, float("nan"))
    print_tables(summary, bench_algorithms, best_known, reference_rows, args)
    goal_rows = goals(summary, best_known)
    print_goals(goal_rows, summary, best_known)
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    save(summary, bench_algorithms, results, best_known, args, goal_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
