#!/usr/bin/env python3
"""The planner claims of quad_planner/README.md, from the results of the planner campaigns.

Reads ``results.parquet`` of ``paper_tables_1_2`` (``--tables``), ``hamt_ablation``
(``--ablation``) and ``paper_sensitivity`` (``--sensitivity``) runs (any of them) and prints
markdown tables over the held-out maps (split ``test``; successful plans): pooled by the gap to
the best-known cost (cost / best-known - 1, so that maps of different scale weigh alike) with
mean +- sample std, the 95 % t-interval of the mean, n, Welch's t and Mann-Whitney U p-values
against HAMT-AISL-PSO (the full variant); per map, HAMT-AISL-PSO against the best other
algorithm; the paper's Table 1-2 ratios beside ours. Statistics come from quad_campaign.results.

Example::

    scripts/run_campaign.sh paper_tables_1_2 --seeds 20 --output runs/t12
    python bench/planner_claims.py --tables runs/t12
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bench_planner import PAPER_TABLE1, PAPER_TABLE2

PROPOSED = "hamt_aisl_pso"
OTHERS = ("damt_pso", "aisl_pso", "pso", "ga", "aco")


def load(folder) -> list[dict]:
    import pyarrow.parquet as pq

    return [r for r in pq.read_table(Path(folder) / "results.parquet").to_pylist() if r["status"] == "ok"]


def _stats(values):
    from quad_campaign.results import cell_stats

    return cell_stats(values)


def _p(a, b, method):
    from quad_campaign.results import significance

    return significance(a, b, method)[1]


def _fmt_p(p):
    return "n/a" if not np.isfinite(p) else (f"{p:.2g}" if p >= 1e-4 else "<1e-4")


def _pct(s):
    return (f"{100 * s['mean']:.2f} ± {100 * s['std']:.2f} % [{100 * s['ci_low']:.2f}, {100 * s['ci_high']:.2f}]")


def held_out(rows, factor, level, metric="cost_gap"):
    return [r[metric] for r in rows if r[factor] == level and r["split"] == "test" and r["success"]]


def tables_report(rows) -> None:
    print("\n### Tables 1-2, held-out maps pooled (gap to best-known, successful plans)\n")
    print("| row | gap mean ± std [95 % CI] | n | success | mean cost / PSO's (ours; paper) | "
          "length / PSO's (ours; paper) | p vs HAMT (Welch; MW) |")
    print("|---|---|---|---|---|---|---|")
    base = held_out(rows, "row", PROPOSED)
    pso_cost = np.mean(held_out(rows, "row", "pso", "cost"))
    pso_len = np.mean(held_out(rows, "row", "pso", "length"))
    for row in (PROPOSED,) + OTHERS + tuple(f"{o}@9000" for o in OTHERS):
        gaps = held_out(rows, "row", row)
        s = _stats(gaps)
        allrows = [r for r in rows if r["row"] == row and r["split"] == "test"]
        succ = sum(bool(r["success"]) for r in allrows)
        name = row.split("@")[0]
        pc = PAPER_TABLE1[name][0] / PAPER_TABLE1["pso"][0]
        pl = PAPER_TABLE2[name][0] / PAPER_TABLE2["pso"][0]
        oc = np.mean(held_out(rows, "row", row, "cost")) / pso_cost
        ol = np.mean(held_out(rows, "row", row, "length")) / pso_len
        ptxt = "–" if row == PROPOSED else f"{_fmt_p(_p(gaps, base, 'welch'))}; {_fmt_p(_p(gaps, base, 'mannwhitney'))}"
        paper = f"{pc:.3f}" if "@" not in row else "–"
        paperl = f"{pl:.3f}" if "@" not in row else "–"
        print(f"| {row} | {_pct(s)} | {s['n']} | {succ}/{len(allrows)} | {oc:.3f}; {paper} | {ol:.3f}; {paperl} | {ptxt} |")
    maps = sorted({r["map"] for r in rows if r["split"] == "test"}, key=_map_order)
    for budget, suffix in (("equal budget (9000 evaluations each)", "@9000"), ("paper budgets (Table 3)", "")):
        print(f"\n### Per held-out map, {budget}: HAMT-AISL-PSO against the best other algorithm\n")
        print("| map | HAMT cost | HAMT gap | best other | its cost | p (Welch; MW) | HAMT rank of 6 |")
        print("|---|---|---|---|---|---|---|")
        lowest = sig_all = 0
        for m in maps:
            def costs(row, metric="cost"):
                return [r[metric] for r in rows if r["map"] == m and r["row"] == row and r["success"]]
            h = costs(PROPOSED)
            rivals = {o: costs(o + suffix) for o in OTHERS}
            means = {o: np.mean(v) for o, v in rivals.items() if v}
            best = min(means, key=means.get)
            rank = 1 + sum(v < np.mean(h) for v in means.values())
            pw = {o: _p(h, v, "welch") for o, v in rivals.items()}
            lowest += rank == 1
            sig_all += rank == 1 and all(p < 0.05 for p in pw.values())
            hs, bs = _stats(h), _stats(rivals[best])
            print(f"| {m} | {hs['mean']:.4f} ± {hs['std']:.4f} | {100 * np.mean(costs(PROPOSED, 'cost_gap')):.2f} % | "
                  f"{best}{suffix} | {bs['mean']:.4f} ± {bs['std']:.4f} | {_fmt_p(pw[best])}; "
                  f"{_fmt_p(_p(h, rivals[best], 'mannwhitney'))} | {rank} |")
        print(f"\nHAMT-AISL-PSO has the lowest mean cost on {lowest} of {len(maps)} held-out maps, and is significantly "
              f"(Welch p < 0.05) below each of the five on {sig_all}.")


def _map_order(m):
    return (1, int(m.rsplit("/", 1)[1])) if m.startswith("generated/") else (0, m)


def ablation_report(rows) -> None:
    print("\n### Ablation, held-out maps pooled (gap to best-known, successful plans)\n")
    print("| variant | gap mean ± std [95 % CI] | n | p vs full (Welch; MW) | maps where it is significantly "
          "worse / better than full (Welch p < 0.05) |")
    print("|---|---|---|---|---|")
    base = held_out(rows, "variant", "full")
    maps = sorted({r["map"] for r in rows if r["split"] == "test"}, key=_map_order)
    for v in ("full", "no_actor_critic", "no_q_topology", "neither", "fixed_ring"):
        g = held_out(rows, "variant", v)
        s = _stats(g)
        worse = better = 0
        for m in maps:
            a = [r["cost"] for r in rows if r["map"] == m and r["variant"] == v and r["success"]]
            b = [r["cost"] for r in rows if r["map"] == m and r["variant"] == "full" and r["success"]]
            if v != "full" and _p(a, b, "welch") < 0.05:
                worse += np.mean(a) > np.mean(b)
                better += np.mean(a) < np.mean(b)
        ptxt = "–" if v == "full" else f"{_fmt_p(_p(g, base, 'welch'))}; {_fmt_p(_p(g, base, 'mannwhitney'))}"
        print(f"| {v} | {_pct(s)} | {s['n']} | {ptxt} | {'–' if v == 'full' else f'{worse} / {better} of {len(maps)}'} |")


def sensitivity_report(rows) -> None:
    print("\n### Sensitivity, held-out maps pooled (mean gap to best-known, %, successful plans)\n")
    subs = sorted({r["n_subswarms"] for r in rows})
    ranges = list(dict.fromkeys(r["inertia"] for r in rows))
    print("| inertia \\ n_subswarms | " + " | ".join(str(s) for s in subs) + " |")
    print("|---|" + "---|" * len(subs))
    cells = {}
    for w in ranges:
        vals = []
        for s in subs:
            g = [r["cost_gap"] for r in rows if r["inertia"] == w and r["n_subswarms"] == s and r["success"]]
            cells[(w, s)] = g
            vals.append(f"{100 * np.mean(g):.2f}")
        print(f"| {w} | " + " | ".join(vals) + " |")
    best = min(cells, key=lambda k: np.mean(cells[k]))
    paper = ("[0.2, 0.8]", 5)
    print(f"\nbest cell {best[1]} subswarms x {best[0]}: {100 * np.mean(cells[best]):.2f} %; the paper's "
          f"{paper[1]} x {paper[0]}: {100 * np.mean(cells[paper]):.2f} % (Welch p {_fmt_p(_p(cells[best], cells[paper], 'welch'))}, "
          f"n = {len(cells[paper])} per cell)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--tables", help="output folder of a paper_tables_1_2 run")
    parser.add_argument("--ablation", help="output folder of a hamt_ablation run")
    parser.add_argument("--sensitivity", help="output folder of a paper_sensitivity run")
    args = parser.parse_args(argv)
    if not (args.tables or args.ablation or args.sensitivity):
        parser.error("give at least one of --tables, --ablation, --sensitivity")
    if args.tables:
        tables_report(load(args.tables))
    if args.ablation:
        ablation_report(load(args.ablation))
    if args.sensitivity:
        sensitivity_report(load(args.sensitivity))
    return 0


if __name__ == "__main__":
    sys.exit(main())
