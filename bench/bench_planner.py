#!/usr/bin/env python3
"""Path-planner quality and speed: the paper's Tables 1-2 protocol, side by side in one run.

Every algorithm of the registry (HAMT-AISL-PSO, DAMT-PSO, AISL-PSO, PSO, GA, ACO) plans
``--runs`` independent seeded paths on the same map through ``quad_planner.planning.plan``,
run as ``plan`` trials by the campaign engine (quad_campaign's Python API, Ray; ``--workers``
CPUs, or a cluster with ``RAY_ADDRESS``),
so decoding, B-spline smoothing, the dense collision check and its repair/retry are all
included, exactly as a planner node would run them.  Seeds ``seed0 .. seed0 + runs - 1`` are
shared by all algorithms.  Reported per algorithm:

* Table 1: cost (eq. 18 as implemented in ``quad_planner.cost``: normalised path length
  plus obstacle threat; 1.0 is the straight line's length) mean / std / min / max over the
  successful runs, success rate, and the optimality gap to the best-known cost;
* Table 2: smoothed path length (m) mean / std / min / max;
* Table 3: wall time per plan (s; the whole ``plan()`` call), objective evaluations,
  optimiser attempts.  Times are measured twice: inside the campaign engine's workers during
  the parallel runs (``--workers`` plans share the cores), and afterwards for ``--timing-runs``
  plans per algorithm one at a time in this process, the algorithms taking turns seed by
  seed (how a planner node runs; the speed goal uses this median).

Next to our numbers stand the paper's (Tables 1-2, MATLAB, their own map and cost scale,
so only ratios such as "mean / PSO mean" are comparable).

Outside baseline: pyswarms' ``GlobalBestPSO`` (c1 = c2 = 1.5, w = 0.7) on the same cost,
a registry plug-in (``pyswarms_plugin.py``, imported by the engine's workers), with the standard PSO budget (120 x 50)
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

Today's implementation side by side (issue 16): the planner as of ``--baseline`` (a git
revision, default the commit before the compiled cost; its ``quad_planner`` package is
extracted from this clone's history into a temporary directory and imported next to the
current one) against the current one, in the same process:

* ``--speed``: median wall (and CPU) time of a whole ``plan()`` per algorithm, old and new
  alternating seed by seed after a warm-up, their ratio, and the goal (HAMT-AISL-PSO at the
  paper's budget <= 40 ms); plus the numba compile time of the kernels on a cold cache, on a
  warm one, and with a read-only package (numba's user cache).
* ``--equivalence``: ``--runs`` seeds per algorithm planned by both, one plan at a time in
  this process (the old package exists only in this process's temporary folder, so these
  plans do not go through the campaign engine; neither do ``--speed``'s timed plans, which are
  sequential by design); how many plans are
  bit-identical and identical to 1e-9, and, where any differ, a two-sided Mann-Whitney U
  test (scipy) of their costs and smoothed lengths.

``--baseline numpy`` compares with this tree's numpy cost backend instead (no git needed).
"""
from __future__ import annotations

import os

# One BLAS thread per process: the engine's workers already fill the cores.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from quad_planner.maps import MAP_SPEC_HELP, resolve_map  # noqa: E402
from quad_planner.optimizers import OPTIMIZERS  # noqa: E402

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
GOAL_FAST_PLAN = 0.040    # s, median HAMT plan at the paper's budget with the compiled planner (issue 16)
#: The commit before the compiled cost and swarm bookkeeping: "today's implementation" of --speed/--equivalence.
BASELINE_REV = "485e7cc01ac10e76bb97424b85942f35b33ef971"
PLANNER_PACKAGE = "ros2_ws/src/quad_planner/quad_planner"


# --------------------------------------------------------------------------
# the plans, on the campaign engine
# --------------------------------------------------------------------------
#: Case label -> the plan kind's ``algorithm`` of the pyswarms rows (a plug-in module of this folder).
PYSWARMS_CASES = {"pyswarms_gbest": "pyswarms_plugin:pyswarms_gbest",
                  "pyswarms_gbest_eq": "pyswarms_plugin:pyswarms_gbest_eq"}


def _have_pyswarms() -> bool:
    """pyswarms importable? If so, its rows are registered in this process too (sequential timing)."""
    try:
        import pyswarms  # noqa: F401
    except Exception:
        return False
    import pyswarms_plugin  # noqa: F401  (registers pyswarms_gbest / _eq; this folder is first on the path)

    return True


def _result_row(kind: str, row: dict) -> dict:
    """A flat engine row as the tables' per-plan record."""
    algorithm = row["case"]
    iterations = row.get("max_iterations") or OPTIMIZERS[algorithm][1]().max_iterations
    return {
        "kind": kind, "algorithm": algorithm, "seed": row["seed"], "success": bool(row["success"]),
        "error": row["error_code"], "cost": float(row["cost"]), "length": float(row["length"]),
        "min_clearance": float(row["min_clearance"]), "max_curvature": float(row["max_curvature"]),
        "time": float(row["planning_time"]), "nfev": int(row["nfev"]), "attempts": int(row["plan_attempts"]),
        "convergence": np.asarray(row["convergence"], float), "iterations": int(iterations),
    }


def run_benchmark_plans(args, bench_algorithms):
    """The reference runs and the benchmark runs of ``--map`` on the campaign engine, as records."""
    import quad_campaign
    from planner_trials import importable_in_workers, run_plans

    importable_in_workers()
    reference = {}
    for name in ("hamt_aisl_pso", "pso"):
        if name in OPTIMIZERS and args.reference_seeds > 0:
            base_it = OPTIMIZERS[name][1]().max_iterations
            reference[name] = {"algorithm": name, "max_iterations": base_it * args.reference_factor}
    bench = {name: {"algorithm": PYSWARMS_CASES.get(name, name)} for name in bench_algorithms}
    results = []
    with quad_campaign.session(workers=args.workers):
        if reference:
            rows = run_plans("bench_planner_reference", reference, [args.map], args.reference_seeds, 10_000)
            results += [_result_row("reference", r) for r in rows]
        rows = run_plans("bench_planner", bench, [args.map], args.runs, args.seed0)
        results += [_result_row("bench", r) for r in rows]
    return results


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
    from quad_planner.planning import plan, warm_up

    warm_up()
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
          f"(seeds {args.seed0}..{args.seed0 + args.runs - 1}), campaign engine with {args.workers} workers")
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


def output_stem(args) -> str:
    """``<out>/planner_<map spec made file-name safe>``."""
    return os.path.join(args.out, "planner_" + "".join(c if c.isalnum() or c in "-_" else "_" for c in args.map))


def save(summary, algorithms, results, best_known, args, goal_rows):
    os.makedirs(args.out, exist_ok=True)
    stem = output_stem(args)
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


# --------------------------------------------------------------------------
# today's implementation side by side (--speed, --equivalence)
# --------------------------------------------------------------------------
def extract_baseline(rev: str, dest: str) -> str:
    """Write ``quad_planner`` as of git revision ``rev`` to ``dest/quad_planner_baseline``; returns ``dest``.

    The package imports itself relatively, so it runs under that name beside the current one.
    """
    listing = subprocess.run(["git", "-C", _ROOT, "ls-tree", "-r", "--name-only", rev, PLANNER_PACKAGE],
                             capture_output=True, text=True)
    if listing.returncode != 0 or not listing.stdout.strip():
        raise SystemExit(f"--baseline {rev}: no {PLANNER_PACKAGE} at that revision in this clone "
                         f"({listing.stderr.strip() or 'empty'}); fetch the history or use --baseline numpy")
    for path in listing.stdout.split():
        target = os.path.join(dest, "quad_planner_baseline", os.path.relpath(path, PLANNER_PACKAGE))
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "wb") as fh:
            fh.write(subprocess.run(["git", "-C", _ROOT, "show", f"{rev}:{path}"], capture_output=True,
                                    check=True).stdout)
    return dest


def _import_package(name: str, directory: str):
    """Import the package in ``directory`` as ``name`` (its submodules import relatively)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, os.path.join(directory, "__init__.py"),
                                                      submodule_search_locations=[directory])
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


class Planners:
    """``old`` and ``new`` plan functions on one map: ``plan(which, algorithm, seed) -> PlanResult``.

    ``baseline_dir`` holds the extracted baseline package (None: the numpy cost backend of this
    tree is "old").  Each implementation gets the map through its own scenario loader.
    """

    def __init__(self, map_spec: str, baseline_dir: str | None):
        from quad_planner.planning import PlannerOptions, plan

        self.problem = resolve_map(map_spec)
        self._new = plan
        if baseline_dir is None:
            numpy_options = PlannerOptions(cost_backend="numpy")
            self._old = lambda problem, algorithm, seed: plan(problem, algorithm, seed=seed, options=numpy_options)
            self.old_problem = self.problem
        else:
            _import_package("quad_planner_baseline", os.path.join(baseline_dir, "quad_planner_baseline"))
            old = importlib.import_module("quad_planner_baseline.planning")
            old_problem = importlib.import_module("quad_planner_baseline.problem")
            self._old = lambda problem, algorithm, seed: old.plan(problem, algorithm, seed=seed)
            # best_known is a note in the map file, not part of the problem (and newer than the baseline).
            spec = {k: v for k, v in self.problem.to_dict().items() if k != "best_known"}
            self.old_problem = old_problem.problem_from_dict(spec, source=map_spec)

    def plan(self, which: str, algorithm: str, seed: int):
        if which == "old":
            return self._old(self.old_problem, algorithm, seed)
        return self._new(self.problem, algorithm, seed=seed)


def _plan_pair(planners, which: str, algorithm: str, seed: int) -> dict:
    res = planners.plan(which, algorithm, seed)
    return {"which": which, "algorithm": algorithm, "seed": seed, "success": bool(res.success),
            "cost": float(res.cost), "length": float(res.length), "path": np.asarray(res.path, float),
            "waypoints": np.asarray(res.waypoints, float)}


def _same(a, b, rtol):
    if a.shape != b.shape:
        return False
    if rtol == 0.0:
        return bool(np.array_equal(a, b))
    return bool(np.allclose(a, b, rtol=rtol, atol=rtol * max(1.0, float(np.abs(b).max(initial=0.0)))))


def equivalence(args, algorithms, baseline_dir):
    """Plan seeds seed0 .. seed0 + runs - 1 with both implementations; compare plan by plan."""
    from scipy.stats import mannwhitneyu

    # One process, one plan at a time: the old implementation is a package extracted into a
    # temporary folder of this process only, which the campaign engine's workers cannot import.
    planners = Planners(args.map, baseline_dir)
    tasks = [(which, name, args.seed0 + i) for i in range(args.runs) for name in algorithms for which in ("old", "new")]
    results = {}
    t0 = time.perf_counter()
    step = max(len(tasks) // 10, 1)
    for k, (which, name, seed) in enumerate(tasks, 1):
        results[(which, name, seed)] = _plan_pair(planners, which, name, seed)
        if k % step == 0 or k == len(tasks):
            print(f"  {k}/{len(tasks)} plans done, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    rows = []
    for name in algorithms:
        pairs = [(results[("old", name, args.seed0 + i)], results[("new", name, args.seed0 + i)])
                 for i in range(args.runs)]
        bit = sum(o["success"] == n["success"] and o["cost"] == n["cost"] and _same(o["path"], n["path"], 0.0)
                  for o, n in pairs)
        close = sum(o["success"] == n["success"] and abs(o["cost"] - n["cost"]) <= 1e-9 * abs(o["cost"])
                    and _same(o["path"], n["path"], 1e-9) for o, n in pairs)
        row = {"algorithm": name, "runs": args.runs, "bit_identical": bit, "identical_1e-9": close}
        for which, k in (("old", 0), ("new", 1)):
            ok = [p[k] for p in pairs if p[k]["success"]]
            row[f"success_{which}"] = len(ok)
            row[f"cost_{which}"] = [r["cost"] for r in ok]
            row[f"length_{which}"] = [r["length"] for r in ok]
        for key in ("cost", "length"):
            a, b = row[f"{key}_old"], row[f"{key}_new"]
            row[f"p_{key}"] = (float(mannwhitneyu(a, b, alternative="two-sided").pvalue)
                               if a and b and a != b else 1.0)
        rows.append(row)
    return rows


def print_equivalence(rows, args, baseline_label):
    print(f"\nEquivalence: '{args.map}', seeds {args.seed0}..{args.seed0 + args.runs - 1}, old = {baseline_label}, "
          f"new = this tree (compiled)")
    head = (f"{'algorithm':16s} {'bit-identical':>13s} {'within 1e-9':>11s} {'success old/new':>15s} "
            f"{'cost old (mean +- std)':>22s} {'new':>19s} {'MW p cost':>9s} {'MW p length':>11s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        def stats(values):
            return f"{np.mean(values):.5f} +- {np.std(values):.4f}" if values else "n/a"
        print(f"{LABELS.get(r['algorithm'], r['algorithm']):16s} {r['bit_identical']:>8d}/{r['runs']:<4d} "
              f"{r['identical_1e-9']:>6d}/{r['runs']:<4d} {r['success_old']:>7d}/{r['success_new']:<7d} "
              f"{stats(r['cost_old']):>22s} {stats(r['cost_new']):>19s} {r['p_cost']:9.3f} {r['p_length']:11.3f}")
    print("MW p: two-sided Mann-Whitney U test of the successful runs' costs / smoothed lengths (1.000 where the "
          "samples are equal)")


def speed_table(planners, algorithms, runs):
    """Median wall and CPU time of plan() per algorithm and implementation, alternating old/new seed by seed."""
    times = {(w, a): ([], []) for w in ("old", "new") for a in algorithms}
    for name in algorithms:  # one untimed plan each, so that first-call costs stay out
        for which in ("old", "new"):
            planners.plan(which, name, 10_000)
    for seed in range(runs):
        for name in algorithms:
            order = ("old", "new") if seed % 2 == 0 else ("new", "old")
            for which in order:
                cpu = time.process_time()
                res = planners.plan(which, name, seed)
                times[(which, name)][1].append(time.process_time() - cpu)
                times[(which, name)][0].append(res.planning_time)
    return {key: (float(np.median(w)), float(np.median(c))) for key, (w, c) in times.items()}


_JIT_PROBE = """import time
t0 = time.perf_counter()
from quad_planner.planning import warm_up
t1 = time.perf_counter()
print(t1 - t0, warm_up())
"""


def _probe(env, read_only=None):
    """(import s, warm-up s) of a fresh interpreter; ``read_only``: a directory mounted read-only for it
    (a private mount namespace via unshare, so nothing else sees it)."""
    cmd = [sys.executable, "-c", _JIT_PROBE]
    if read_only is not None:
        cmd = ["unshare", "--mount", "sh", "-c", 'mount --bind "$1" "$1" && mount -o remount,bind,ro "$1" && '
               'exec "$2" -c "$3"', "sh", read_only, sys.executable, _JIT_PROBE]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    except OSError as exc:
        return None, [str(exc)]
    if out.returncode != 0:
        return None, (out.stderr.strip().splitlines() or ["failed"])[-1:]
    imp, compile_s = (float(v) for v in out.stdout.split()[-2:])
    return (imp, compile_s), None


def jit_times():
    """Seconds to import quad_planner and warm every kernel (planning.warm_up) in a fresh process:
    on a cold numba cache, on the cache that run wrote, and from a read-only copy of the package
    (as an install under /opt would be: numba then uses its user-wide cache directory)."""
    rows = []
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(
        importlib.import_module("quad_planner").__file__)))
    with tempfile.TemporaryDirectory(prefix="planner_jit_") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"))
        env["PYTHONPATH"] = package_root + os.pathsep + env.get("PYTHONPATH", "")
        rows.append(("cold cache (compiles)", *_probe(env)))
        rows.append(("warm cache (loads)", *_probe(env)))
        ro = os.path.join(tmp, "readonly")
        shutil.copytree(os.path.join(package_root, "quad_planner"), os.path.join(ro, "quad_planner"),
                        ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copytree(os.path.join(package_root, "config"), os.path.join(ro, "config"))
        env_ro = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env_ro["PYTHONPATH"] = ro + os.pathsep + env_ro.get("PYTHONPATH", "")
        env_ro["XDG_CACHE_HOME"] = os.path.join(tmp, "user_cache")  # numba's user-wide cache goes here
        rows.append(("read-only package, 1st run", *_probe(env_ro, read_only=ro)))
        rows.append(("read-only package, 2nd run", *_probe(env_ro, read_only=ro)))
    return rows


def print_speed(speeds, algorithms, runs, baseline_label, jit):
    print(f"\nPlan time, old = {baseline_label} vs new = this tree, {runs} seeded plans each, alternating; "
          f"medians of the whole plan() call (wall; CPU in brackets)")
    head = (f"{'algorithm':16s} {'old (ms)':>16s} {'new (ms)':>16s} {'old/new':>8s}  goal")
    print(head)
    print("-" * (len(head) + 30))
    for name in algorithms:
        (ow, oc), (nw, nc) = speeds[("old", name)], speeds[("new", name)]
        goal = ""
        if name == PROPOSED:
            goal = (f"<= {1e3 * GOAL_FAST_PLAN:.0f} ms: {'PASS' if nw <= GOAL_FAST_PLAN else 'FAIL'} "
                    f"(ratio to goal {nw / GOAL_FAST_PLAN:.2f})")
        print(f"{LABELS.get(name, name):16s} {1e3 * ow:7.1f} ({1e3 * oc:6.1f}) {1e3 * nw:7.1f} ({1e3 * nc:6.1f}) "
              f"{ow / nw:8.2f}  {goal}")
    if jit:
        print("\nFirst use of the compiled kernels (fresh process: import quad_planner, then planning.warm_up())")
        for label, times, err in jit:
            if times is None:
                print(f"  {label:28s} failed: {err[0]}")
            else:
                print(f"  {label:28s} import {times[0]:5.2f} s   warm-up {times[1]:6.2f} s")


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
    parser.add_argument("--workers", type=int, default=2, help="CPUs of the campaign engine's embedded Ray instance")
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
    parser.add_argument("--speed", action="store_true",
                        help="only the old-vs-new plan time table and the kernels' compile times (--runs plans per "
                             "algorithm and implementation; 20 is plenty)")
    parser.add_argument("--equivalence", action="store_true",
                        help="only the old-vs-new plan comparison over --runs seeds per algorithm")
    parser.add_argument("--baseline", default=BASELINE_REV,
                        help="git revision of the 'old' planner for --speed/--equivalence, or 'numpy' (this tree "
                             "with the numpy cost backend); default: the commit before the compiled planner")
    parser.add_argument("--no-jit", action="store_true", help="--speed without the compile-time probes")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.workers < 1:
        parser.error("--runs and --workers must be >= 1")

    problem, algorithms = map_and_algorithms(parser, args.map, args.algorithms)
    if args.speed or args.equivalence:
        return compare_with_baseline(args, algorithms)
    use_pyswarms = not args.no_pyswarms and _have_pyswarms()
    if not args.no_pyswarms and not use_pyswarms:
        print("pyswarms not installed (requirements-bench.txt): outside baseline skipped", file=sys.stderr)
    bench_algorithms = algorithms + (["pyswarms_gbest", "pyswarms_gbest_eq"] if use_pyswarms else [])

    t0 = time.perf_counter()
    results = run_benchmark_plans(args, bench_algorithms)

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


def compare_with_baseline(args, algorithms):
    """The --speed / --equivalence modes."""
    with tempfile.TemporaryDirectory(prefix="planner_baseline_") as tmp:
        if args.baseline == "numpy":
            baseline_dir, label = None, "this tree, numpy cost backend"
        else:
            baseline_dir, label = extract_baseline(args.baseline, tmp), f"git {args.baseline[:12]}"
        os.makedirs(args.out, exist_ok=True)
        stem = output_stem(args)
        if args.speed:
            from quad_planner.planning import warm_up

            planners = Planners(args.map, baseline_dir)
            warm_up()
            print(f"  timing {args.runs} plans per algorithm and implementation", file=sys.stderr, flush=True)
            speeds = speed_table(planners, algorithms, args.runs)
            jit = [] if args.no_jit else jit_times()
            print_speed(speeds, algorithms, args.runs, label, jit)
            with open(stem + "_speed.json", "w") as fh:
                json.dump({"map": args.map, "runs": args.runs, "baseline": label,
                           "median_wall_s": {f"{w}/{a}": v[0] for (w, a), v in speeds.items()},
                           "median_cpu_s": {f"{w}/{a}": v[1] for (w, a), v in speeds.items()},
                           "jit": [{"case": c, "import_s": t and t[0], "warm_up_s": t and t[1], "error": e}
                                   for c, t, e in jit]}, fh, indent=2)
            print(f"\nsaved {stem}_speed.json")
        if args.equivalence:
            rows = equivalence(args, algorithms, baseline_dir)
            print_equivalence(rows, args, label)
            with open(stem + "_equivalence.json", "w") as fh:
                json.dump({"map": args.map, "baseline": label, "rows": rows}, fh, indent=2)
            print(f"\nsaved {stem}_equivalence.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
