#!/usr/bin/env python3
"""Where does LADRC beat PID and LQR? Per factor level, from a tracking campaign's results.

Reads ``results.parquet`` of a finished ``track`` campaign (``paper_table4``,
``tracking_robustness``, ``tracking_uncertainty``: ``scripts/run_campaign.sh NAME``) and prints,
for every factor other than the controller and each of its levels (the other factors pooled),
every metric and every other controller: the baseline's and the other's mean +- std, the mean
difference (other - baseline) with its 95 % Welch confidence interval, Welch's t and the
Mann-Whitney U p-values (the campaign's own ``quad_campaign.results.significance``) and a
verdict: ``baseline lower`` / ``baseline higher`` when both tests give p < 0.05 (uncorrected:
the number of comparisons is printed), else ``no difference shown``. The same statistics as
the campaign's summary.md, gathered into one claim table.

    python bench/tracking_claims.py runs/campaign-tracking_robustness --where spiral.duration=40.0,25.0
    python bench/tracking_claims.py runs/campaign-paper_table4 --metrics mae_x,mae_y,mae_z,pulse_mae_x
    python bench/tracking_claims.py runs/campaign-tracking_robustness --compact --others PID,LQR \
        --where spiral.duration=40.0,25.0

``--compact`` prints one table per metric instead: a row per factor level, a column per other
controller, each cell ``difference (other - baseline) [95 % CI] (Welch p / Mann-Whitney p)``
with a verdict mark: ``+`` baseline lower, ``-`` baseline higher, ``=`` no difference shown.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from quad_campaign.results import cell_stats, select, significance

DEFAULT_METRICS = ("mae_x", "mae_y", "mae_z", "pulse_mae_x", "pulse_peak_max")
ALPHA = 0.05
#: Columns of a results table that are not factors (bookkeeping, parameters, metrics).
NOT_FACTORS = {"controller"}


def welch_interval(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """95 % Welch confidence interval of mean(b) - mean(a)."""
    from scipy import stats

    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    if se == 0.0:
        return math.nan, math.nan
    dof = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    half = float(stats.t.ppf(0.975, dof)) * se
    diff = float(b.mean() - a.mean())
    return diff - half, diff + half


def parse_where(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, _, values = item.partition("=")
        if not values:
            raise SystemExit(f"--where {item!r}: expected column=value[,value...]")
        parsed = []
        for v in values.split(","):
            try:
                parsed.append(float(v))
            except ValueError:
                parsed.append(v)
        out[key] = parsed
    return out


def factors_of(campaign: str) -> list[str]:
    """The factor names of a campaign (a bundled name or a campaign file), controller excluded."""
    from quad_campaign.spec import load_campaign

    return [n for n in load_campaign(campaign).factor_names if n not in NOT_FACTORS]


def fmt(v: float, digits: int = 4) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n\n", 1)[1])
    parser.add_argument("folder", type=Path, help="a campaign's output folder (holds results.parquet)")
    parser.add_argument("--metrics", default=",".join(DEFAULT_METRICS), help="comma-separated (default: %(default)s)")
    parser.add_argument("--baseline", default="LADRC", help="controller label compared against (default: %(default)s)")
    parser.add_argument("--campaign", default=None,
                        help="the campaign (name or file) the folder holds; default: from a folder named "
                             "campaign-<name>, the engine's default output")
    parser.add_argument("--factors", default=None,
                        help="comma-separated factors to split by (default: every factor of the campaign but "
                             "controller)")
    parser.add_argument("--where", nargs="*", default=[], help="filters column=value[,value...]")
    parser.add_argument("--others", default=None,
                        help="comma-separated controllers to compare with the baseline (default: all)")
    parser.add_argument("--compact", action="store_true", help="one table per metric, levels x controllers")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiply every value by this in the output (e.g. 1000: m -> mm)")
    args = parser.parse_args(argv)
    path = args.folder / "results.parquet"
    if not path.is_file():
        parser.error(f"{path} not found: run the campaign first (scripts/run_campaign.sh NAME --output {args.folder})")
    import pyarrow.parquet as pq

    rows = select(pq.read_table(path).to_pylist(), parse_where(args.where))
    if not rows:
        parser.error("no ok rows match the filters")
    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
    missing = [m for m in metrics if m not in rows[0]]
    if missing:
        parser.error(f"unknown metric(s) {missing}")
    if args.factors:
        factors = [f.strip() for f in args.factors.split(",")]
    else:
        name = args.campaign or args.folder.name.removeprefix("campaign-")
        try:
            factors = factors_of(name)
        except Exception as exc:   # noqa: BLE001 - any reason the campaign cannot be read
            parser.error(f"cannot read the campaign {name!r} for its factors ({exc}); give --campaign or --factors")
    unknown = [f for f in factors if f not in rows[0]]
    if unknown:
        parser.error(f"unknown factor(s) {unknown}")
    controllers = sorted({r["controller"] for r in rows})
    if args.baseline not in controllers:
        parser.error(f"--baseline {args.baseline!r} not among the controllers {controllers}")
    others = [c for c in controllers if c != args.baseline]
    if args.others:
        wanted = [c.strip() for c in args.others.split(",")]
        unknown = [c for c in wanted if c not in others]
        if unknown:
            parser.error(f"--others {unknown} not among the controllers {others}")
        others = wanted
    k = args.scale
    comparisons = 0
    lines = []
    tally = {}
    compact = {}   # metric -> [(factor, level, {other: cell})]
    for factor in factors:
        levels = sorted({r[factor] for r in rows}, key=lambda v: (str(type(v)), v))
        lines += [f"## By {factor}", "",
                  f"| {factor} | metric | vs | {args.baseline} mean ± std | other mean ± std | other − {args.baseline} "
                  "[95 % CI] | Welch p | Mann-Whitney p | n | verdict |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for level in levels:
            sub = [r for r in rows if r[factor] == level]
            for metric in metrics:
                base = k * np.array([float(r[metric]) for r in sub if r["controller"] == args.baseline
                                     and math.isfinite(float(r[metric]))])
                cells = {}
                compact.setdefault(metric, []).append((factor, level, cells))
                for other in others:
                    vals = k * np.array([float(r[metric]) for r in sub if r["controller"] == other
                                         and math.isfinite(float(r[metric]))])
                    if base.size < 2 or vals.size < 2:
                        continue
                    comparisons += 1
                    bs, os_ = cell_stats(base), cell_stats(vals)
                    low, high = welch_interval(base, vals)
                    _, p_w = significance(list(vals), list(base), "welch")
                    _, p_u = significance(list(vals), list(base), "mannwhitney")
                    if p_w < ALPHA and p_u < ALPHA:
                        verdict = f"{args.baseline} lower" if os_["mean"] > bs["mean"] else f"{args.baseline} higher"
                    else:
                        verdict = "no difference shown"
                    tally.setdefault((metric, other), []).append(verdict)
                    mark = {"no difference shown": "="}.get(verdict, "+" if "lower" in verdict else "-")
                    cells[other] = (f"{mark} {fmt(os_['mean'] - bs['mean'], 3)} [{fmt(low, 3)}, {fmt(high, 3)}] "
                                    f"({fmt(p_w, 2)} / {fmt(p_u, 2)}); {fmt(bs['mean'], 3)} vs {fmt(os_['mean'], 3)}")
                    lines.append(f"| {level} | {metric} | {other} | {fmt(bs['mean'])} ± {fmt(bs['std'], 2)} | "
                                 f"{fmt(os_['mean'])} ± {fmt(os_['std'], 2)} | {fmt(os_['mean'] - bs['mean'], 3)} "
                                 f"[{fmt(low, 3)}, {fmt(high, 3)}] | {fmt(p_w, 3)} | {fmt(p_u, 3)} | "
                                 f"{bs['n']}/{os_['n']} | {verdict} |")
        lines.append("")
    if args.compact:
        print(f"# {args.folder.name}: {args.baseline} against {', '.join(others)}"
              + (f", rows where {args.where}" if args.where else "") + f"; values x{k:g}")
        print(f"\ncell: other - {args.baseline} [95 % Welch CI] (Welch p / Mann-Whitney p); {args.baseline} mean "
              f"vs other mean. + {args.baseline} lower, - higher (both p < {ALPHA}), = no difference shown. "
              f"{comparisons} comparisons, uncorrected.\n")
        for metric, entries in compact.items():
            print(f"**{metric}**\n")
            print("| factor = level | n | " + " | ".join(others) + " |")
            print("|---|---|" + "---|" * len(others))
            for factor, level, cells in entries:
                n = sum(1 for r in rows if r[factor] == level and r["controller"] == args.baseline)
                print(f"| {factor} = {level} | {n} | " + " | ".join(cells.get(o, "–") for o in others) + " |")
            print()
        return 0
    print(f"# {args.folder.name}: {args.baseline} against {', '.join(others)}"
          + (f", rows where {args.where}" if args.where else ""))
    print(f"\n{comparisons} comparisons, each with Welch's t and Mann-Whitney U, alpha {ALPHA}, uncorrected.\n")
    print("| metric | vs | levels where " + args.baseline + " lower | higher | no difference shown |")
    print("|---|---|---|---|---|")
    for (metric, other), verdicts in tally.items():
        print(f"| {metric} | {other} | {verdicts.count(f'{args.baseline} lower')} | "
              f"{verdicts.count(f'{args.baseline} higher')} | {verdicts.count('no difference shown')} |")
    print()
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
