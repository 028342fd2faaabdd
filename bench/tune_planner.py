#!/usr/bin/env python3
"""Retune every planner on the training maps: one protocol, one budget per algorithm.

Reads the protocol file (``--protocol``, default ``bench/tuning/planner_tuning.yaml``: its
comment is the protocol in words): for each algorithm, a seeded random search over a declared
box of its ``Config`` fields -- candidate 0 is the current defaults -- where every candidate is
scored on the same train maps and seeds at the same evaluation budget, by the mean of cost /
lower bound (``quad_planner.free_space``: no path's cost is below it, so maps weigh alike).
The best candidate is then confirmed against the defaults on other train maps and seeds
(paired by map and seed; Wilcoxon signed-rank): it is adopted if its mean is lower with
p < ``confirm.alpha``. Every plan runs on the campaign engine
(quad_campaign, Ray): one campaign for the search of all algorithms, one for the confirmation.

Prints the search and confirmation tables and the Config defaults to adopt (where the tuned
setting wins the confirmation); writes ``tuning.json`` (every candidate and score) to ``--out``.
Only train-split maps are planned; the held-out (test) maps are never seen here.

Example::

    nice -n 10 python bench/tune_planner.py --workers 2
    python bench/tune_planner.py --algorithms pso --candidates 3 --maps 2 --seeds 1 --confirm-maps 2 \
        --iterations 5 --population 20                                                          # quick
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from planner_trials import run_plans  # noqa: E402

BENCH_DIR = Path(__file__).resolve().parent
DEFAULT_PROTOCOL = BENCH_DIR / "tuning" / "planner_tuning.yaml"
TRAIN_SPLIT = "train"


def load_protocol(path: str | os.PathLike = DEFAULT_PROTOCOL) -> dict:
    """The protocol file as a dict (keys budget, failure_score, search, confirm, box)."""
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    missing = {"budget", "failure_score", "search", "confirm", "box"} - set(data or {})
    if missing:
        raise ValueError(f"{path}: missing key(s) {', '.join(sorted(missing))}")
    return data


def draw_candidates(algorithm: str, box: dict, count: int, rng: np.random.Generator, budget: dict) -> list[dict]:
    """``count`` parameter sets for ``algorithm``: ``{}`` (the defaults) first, then uniform draws
    in ``box`` (``[low, high]`` floats, ``{int: [low, high]}`` whole numbers, anything else a
    fixed setting) that the plan kind's validation accepts (a refused draw is drawn again)."""
    from quad_campaign.trials import ParamError, get_kind

    kind = get_kind("plan")
    fixed = {k: v for k, v in box.items() if not isinstance(v, (list, dict))}
    ranges = {k: v for k, v in box.items() if k not in fixed}
    out = [{}]
    while len(out) < count:
        params = dict(fixed)
        for name, spec in ranges.items():
            if isinstance(spec, dict):
                low, high = spec["int"]
                params[name] = int(rng.integers(int(low), int(high) + 1))
            else:
                params[name] = round(float(rng.uniform(float(spec[0]), float(spec[1]))), 4)
        try:
            kind.validate({"algorithm": algorithm, "map": "small", **budget, **params})
        except ParamError:
            continue
        out.append(params)
    return out


def lower_bounds(maps) -> dict[str, float]:
    """Per map: the lowest cost any collision-free path can have (length lower bound / straight line)."""
    from quad_planner import free_space
    from quad_planner.maps import resolve_map

    out = {}
    for spec in maps:
        problem = resolve_map(spec)
        out[spec] = free_space.path_length_lower_bound(problem) / problem.straight_distance
    return out


def normalised(row: dict, bounds: dict, failure_score: float) -> float:
    """A plan's score: cost / the map's lower bound; a failed plan max(that, failure_score)."""
    ratio = row["cost"] / bounds[row["map"]] if math.isfinite(row["cost"]) else math.inf
    return ratio if row["success"] else max(failure_score, ratio if math.isfinite(ratio) else failure_score)


def tune(protocol: dict, algorithms, workers: int | None = None, progress: bool = True) -> dict:
    """Search and confirmation (module docstring); returns every candidate, score and decision."""
    from quad_campaign import session
    from quad_planner.maps import list_maps
    from scipy.stats import wilcoxon

    budget, search, confirm = protocol["budget"], protocol["search"], protocol["confirm"]
    failure = float(protocol["failure_score"])
    train = list_maps(TRAIN_SPLIT)
    k_search, k_confirm = int(search["maps"]), int(confirm["maps"])
    if k_search + k_confirm > len(train):
        raise ValueError(f"search.maps + confirm.maps = {k_search + k_confirm} > {len(train)} train maps")
    search_maps, confirm_maps = train[:k_search], train[k_search:k_search + k_confirm]
    bounds = lower_bounds(search_maps + confirm_maps)
    names = list(protocol["box"])
    candidates = {}
    cases = {}
    for name in algorithms:
        rng = np.random.default_rng(int(search["seed"]) + names.index(name))
        candidates[name] = draw_candidates(name, protocol["box"][name], int(search["candidates"]), rng, budget)
        for i, params in enumerate(candidates[name]):
            cases[f"{name}#{i}"] = {"algorithm": name, **budget, **params}
    report = {"protocol": protocol, "search_maps": search_maps, "confirm_maps": confirm_maps,
              "lower_bounds": bounds, "algorithms": {}}
    with session(workers=workers):
        t0 = time.perf_counter()
        rows = run_plans("planner_tuning_search", cases, search_maps, int(search["seeds"]), 0,
                         workers=workers, progress=progress)
        report["search_wall_time"] = time.perf_counter() - t0
        confirm_cases = {}
        for name in algorithms:
            scores = []
            for i in range(len(candidates[name])):
                mine = [normalised(r, bounds, failure) for r in rows if r["case"] == f"{name}#{i}"]
                scores.append(float(np.mean(mine)))
            best = int(np.argmin(scores))
            report["algorithms"][name] = {"candidates": candidates[name], "scores": scores, "best": best,
                                          "best_params": candidates[name][best]}
            if best != 0:
                confirm_cases[f"{name}#default"] = {"algorithm": name, **budget}
                confirm_cases[f"{name}#tuned"] = {"algorithm": name, **budget, **candidates[name][best]}
        t0 = time.perf_counter()
        crow = run_plans("planner_tuning_confirm", confirm_cases, confirm_maps, int(confirm["seeds"]),
                         int(confirm["first_seed"]), workers=workers, progress=progress) if confirm_cases else []
        report["confirm_wall_time"] = time.perf_counter() - t0
    report["plans"] = len(rows) + len(crow)
    for name in algorithms:
        entry = report["algorithms"][name]
        if entry["best"] == 0:
            entry.update(adopt=False, confirm=None)
            continue
        key = lambda r: (r["map"], r["seed"])  # noqa: E731
        d = sorted((r for r in crow if r["case"] == f"{name}#default"), key=key)
        t = sorted((r for r in crow if r["case"] == f"{name}#tuned"), key=key)
        a = np.array([normalised(r, bounds, failure) for r in d])
        b = np.array([normalised(r, bounds, failure) for r in t])
        p = float(wilcoxon(a, b).pvalue) if np.any(a != b) else 1.0
        entry["confirm"] = {"default_mean": float(a.mean()), "default_std": float(a.std(ddof=1)),
                            "tuned_mean": float(b.mean()), "tuned_std": float(b.std(ddof=1)),
                            "n": int(a.size), "wilcoxon_p": p,
                            "default_failures": int(sum(not r["success"] for r in d)),
                            "tuned_failures": int(sum(not r["success"] for r in t))}
        entry["adopt"] = bool(b.mean() < a.mean() and p < float(protocol["confirm"].get("alpha", 0.05)))
    return report


def print_report(report: dict) -> None:
    proto = report["protocol"]
    s, c = proto["search"], proto["confirm"]
    print(f"\nPlanner tuning on the train split: {s['candidates']} candidates per algorithm (candidate 0 = the "
          f"defaults), each on {len(report['search_maps'])} train maps x {s['seeds']} seeds at "
          f"{proto['budget']['population_size']} x {proto['budget']['max_iterations']}; confirmation on "
          f"{len(report['confirm_maps'])} other train maps x {c['seeds']} seeds (from seed {c['first_seed']}). "
          f"Score = mean cost / lower bound (1.0 unreachable; failure >= {proto['failure_score']}).")
    head = (f"{'algorithm':14s} {'search: default':>15s} {'best':>7s} {'#':>3s} | {'confirm: default':>22s} "
            f"{'tuned':>22s} {'p (Wilcoxon)':>12s} adopt")
    print(head)
    print("-" * len(head))
    for name, e in report["algorithms"].items():
        conf = e["confirm"]
        if conf is None:
            tail = f"{'(defaults best)':>22s} {'':>22s} {'':>12s} no"
        else:
            tail = (f"{conf['default_mean']:.4f} +- {conf['default_std']:.4f} ({conf['default_failures']}f) "
                    f"{conf['tuned_mean']:.4f} +- {conf['tuned_std']:.4f} ({conf['tuned_failures']}f) "
                    f"{conf['wilcoxon_p']:12.3g} {'yes' if e['adopt'] else 'no'}")
        print(f"{name:14s} {e['scores'][0]:15.4f} {min(e['scores']):7.4f} {e['best']:3d} | {tail}")
    print("\nConfig defaults to adopt (quad_planner/optimizers/<algorithm>.py):")
    for name, e in report["algorithms"].items():
        if e["adopt"]:
            print(f"  {name}: {json.dumps(e['best_params'])}")
    print(f"\n{report['plans']} plans; search {report['search_wall_time']:.0f} s, "
          f"confirmation {report['confirm_wall_time']:.0f} s wall")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--protocol", default=str(DEFAULT_PROTOCOL), help="protocol YAML file")
    parser.add_argument("--algorithms", default=None, help="comma-separated subset of the protocol's algorithms")
    parser.add_argument("--candidates", type=int, default=None, help="override search.candidates (quick runs)")
    parser.add_argument("--maps", type=int, default=None, help="override search.maps")
    parser.add_argument("--seeds", type=int, default=None, help="override search.seeds")
    parser.add_argument("--confirm-maps", type=int, default=None, help="override confirm.maps")
    parser.add_argument("--iterations", type=int, default=None, help="override budget.max_iterations (quick runs)")
    parser.add_argument("--population", type=int, default=None, help="override budget.population_size")
    parser.add_argument("--workers", type=int, default=2, help="CPUs of the campaign engine's embedded Ray instance")
    parser.add_argument("--out", default=str(BENCH_DIR / "results" / "tuning"), help="output directory")
    args = parser.parse_args(argv)
    try:
        protocol = load_protocol(args.protocol)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        parser.error(f"--protocol: {exc}")
    for key, section, field in (("candidates", "search", "candidates"), ("maps", "search", "maps"),
                                ("seeds", "search", "seeds"), ("confirm_maps", "confirm", "maps"),
                                ("iterations", "budget", "max_iterations"),
                                ("population", "budget", "population_size")):
        value = getattr(args, key)
        if value is not None:
            if value < 1:
                parser.error(f"--{key.replace('_', '-')} must be >= 1")
            protocol[section][field] = value
    algorithms = list(protocol["box"]) if not args.algorithms else [a.strip() for a in args.algorithms.split(",")]
    unknown = [a for a in algorithms if a not in protocol["box"]]
    if unknown:
        parser.error(f"unknown algorithm(s) {unknown}; the protocol tunes {', '.join(protocol['box'])}")
    report = tune(protocol, algorithms, workers=args.workers)
    print_report(report)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "tuning.json")
    with open(path, "w") as fh:
        json.dump(report, fh, indent=1)
    print(f"saved {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
