"""Campaign figures (matplotlib, Agg backend, PNG), drawn from the results rows.

Entries of a campaign's ``figures`` list (``where`` filters rows as in results.py; ``by``
draws one figure per level of that factor; only trials with status ok are drawn):

* ``{type: box, metric, x: factor, by, where}``: a box plot of the metric per level of ``x``
  (whiskers at 1.5 IQR, every trial's value as a dot).
* ``{type: curve, metric: convergence, group: factor, by, where}``: a list metric against its
  index (iterations): the mean per ``group`` level as a line and mean +- one sample std as a
  band (Fig. 8 of the paper); a log axis when the values span more than 50x.
* ``{type: heatmap, metric, x: factor, y: factor, by, where, stat: mean|std}``: the mean (or
  std) of the metric on the x-y grid with the numbers written in the cells (Fig. 11).
* ``{type: factor, metric, factors: [..] (default: every factor), group: factor, where}``:
  one plot per factor: the mean of the metric per level with its 95 % t-interval as error
  bars, a line per ``group`` level, the other factors pooled (Figs. 12-14, robustness).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .results import _check_factor_list, _check_keys, _check_metric, _check_where, _entries, \
    _error, _levels, _same, cell_stats, select

__all__ = ["parse_figures", "draw_figures", "FIGURE_TYPES"]

FIGURE_TYPES = {
    "box": ("type", "name", "metric", "x", "by", "where"),
    "curve": ("type", "name", "metric", "group", "by", "where"),
    "heatmap": ("type", "name", "metric", "x", "y", "by", "where", "stat"),
    "factor": ("type", "name", "metric", "factors", "group", "where"),
}


def parse_figures(spec, camp) -> tuple:
    out = []
    for i, e in enumerate(_entries(spec, camp, "figures")):
        key = f"figures[{i}]"
        kind = e.get("type")
        if kind not in FIGURE_TYPES:
            raise _error(camp, f"{key}.type", f"unknown figure type {kind!r}; valid: {', '.join(FIGURE_TYPES)}")
        _check_keys(e, FIGURE_TYPES[kind], camp, key)
        fig = {"type": kind, "metric": _check_metric(e.get("metric"), camp, f"{key}.metric"),
               "where": _check_where(e.get("where"), camp, f"{key}.where"),
               "by": _check_factor_list(e.get("by"), camp, f"{key}.by")}
        for axis in ("x", "y", "group"):
            if axis in FIGURE_TYPES[kind] and e.get(axis) is not None:
                fig[axis] = _check_factor_list(e.get(axis), camp, f"{key}.{axis}")[0]
        for axis in {"box": ("x",), "heatmap": ("x", "y"), "curve": (), "factor": ()}[kind]:
            if axis not in fig:
                raise _error(camp, f"{key}.{axis}", f"a {kind} figure needs {axis}: a factor")
        if kind == "factor":
            fig["factors"] = _check_factor_list(e.get("factors"), camp, f"{key}.factors") or camp.factor_names
        if kind == "heatmap":
            fig["stat"] = e.get("stat", "mean")
            if fig["stat"] not in ("mean", "std"):
                raise _error(camp, f"{key}.stat", f"mean or std, got {fig['stat']!r}")
        fig["name"] = str(e.get("name") or f"{kind}_{fig['metric']}")
        out.append(fig)
    return tuple(out)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(text)).strip("_") or "x"


def _by_groups(camp, rows, by):
    if not by:
        yield "", rows
        return
    for lv in _levels(camp, rows, by[0]):
        sub = [r for r in rows if _same(r.get(by[0]), lv)]
        if sub:
            yield f"{by[0]}={lv}", sub


def draw_figures(camp, rows: list[dict], output: Path) -> list[Path]:
    """Draw every figure of the campaign into ``output``; returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for fig_spec in camp.figures:
        base = select(rows, fig_spec["where"])
        draw = {"box": _box, "curve": _curve, "heatmap": _heatmap, "factor": _factor}[fig_spec["type"]]
        if fig_spec["type"] == "factor":
            groups = [("", base)]
        else:
            groups = list(_by_groups(camp, base, fig_spec["by"]))
        for suffix, sub in groups:
            for name_suffix, fig in draw(camp, fig_spec, sub, plt):
                title_bits = [camp.name, fig_spec["name"]] + [s for s in (suffix, name_suffix) if s]
                fig.suptitle(" — ".join(title_bits), fontsize=9)
                path = output / (_slug("_".join([fig_spec["name"]] + [s for s in (suffix, name_suffix) if s]))
                                 + ".png")
                fig.savefig(path, dpi=110, bbox_inches="tight")
                plt.close(fig)
                written.append(path)
    return written


def _values(rows, metric):
    return [float(r[metric]) for r in rows if r.get(metric) is not None and _finite(r[metric])]


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _box(camp, spec, rows, plt):
    levels = _levels(camp, rows, spec["x"])
    data, names = [], []
    for lv in levels:
        vals = _values([r for r in rows if _same(r.get(spec["x"]), lv)], spec["metric"])
        if vals:
            data.append(vals)
            names.append(str(lv))
    if not data:
        return
    fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(data) + 2), 3.6))
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(names) + 1), names)
    rng = np.random.default_rng(0)  # the dots' horizontal scatter only
    for i, vals in enumerate(data, start=1):
        ax.plot(i + rng.uniform(-0.12, 0.12, len(vals)), vals, ".", ms=3, alpha=0.5, color="C0")
    ax.set_xlabel(spec["x"])
    ax.set_ylabel(spec["metric"])
    ax.tick_params(axis="x", labelrotation=20)
    ax.grid(alpha=0.3)
    yield "", fig


def _curve(camp, spec, rows, plt):
    group = spec.get("group")
    levels = _levels(camp, rows, group) if group else [None]
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    drawn = False
    floor = math.inf
    span = []
    for i, lv in enumerate(levels):
        sub = rows if lv is None else [r for r in rows if _same(r.get(group), lv)]
        curves = [np.asarray(r[spec["metric"]], dtype=float) for r in sub
                  if isinstance(r.get(spec["metric"]), (list, tuple)) and len(r[spec["metric"]])]
        if not curves:
            continue
        length = max(len(c) for c in curves)
        # Runs that stopped early (or are shorter) hold their last value, as a best-so-far does.
        stack = np.array([np.concatenate([c, np.full(length - len(c), c[-1])]) for c in curves])
        mean = stack.mean(axis=0)
        std = stack.std(axis=0, ddof=1) if len(curves) > 1 else np.zeros(length)
        k = np.arange(length)
        floor = min(floor, float(stack.min()))
        span += [float(stack.min()), float(stack.max())]
        ax.plot(k, mean, color=f"C{i}", label=f"{lv} (n={len(curves)})" if lv is not None else f"n={len(curves)}")
        # On a log axis the band is cut at the smallest value seen (mean - std may be <= 0).
        ax.fill_between(k, np.maximum(mean - std, floor) if floor > 0 else mean - std, mean + std,
                        color=f"C{i}", alpha=0.2)
        drawn = True
    if not drawn:
        plt.close(fig)
        return
    # Penalised infeasible starts can sit orders of magnitude above the final costs.
    if floor > 0 and max(span) / floor > 50:
        ax.set_yscale("log")
    ax.set_xlabel("iteration")
    ax.set_ylabel(f"{spec['metric']} (mean ± std)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    yield "", fig


def _heatmap(camp, spec, rows, plt):
    xs, ys = _levels(camp, rows, spec["x"]), _levels(camp, rows, spec["y"])
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            s = cell_stats(r.get(spec["metric"]) for r in rows
                           if _same(r.get(spec["x"]), x) and _same(r.get(spec["y"]), y))
            grid[i, j] = s[spec["stat"]]
    if np.all(np.isnan(grid)):
        return
    fig, ax = plt.subplots(figsize=(max(4.5, 0.8 * len(xs) + 2.5), max(3.0, 0.5 * len(ys) + 1.5)))
    im = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.set_yticks(range(len(ys)), [str(y) for y in ys])
    ax.set_xlabel(spec["x"])
    ax.set_ylabel(spec["y"])
    for i in range(len(ys)):
        for j in range(len(xs)):
            if not np.isnan(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.4g}", ha="center", va="center", fontsize=6, color="w")
    fig.colorbar(im, ax=ax, label=f"{spec['stat']} {spec['metric']}")
    yield "", fig


def _factor(camp, spec, rows, plt):
    group = spec.get("group")
    glevels = _levels(camp, rows, group) if group else [None]
    for factor in spec["factors"]:
        if factor == group:
            continue
        levels = _levels(camp, rows, factor)
        fig, ax = plt.subplots(figsize=(max(4.5, 0.8 * len(levels) + 2.5), 3.6))
        drawn = False
        for i, g in enumerate(glevels):
            sub = rows if g is None else [r for r in rows if _same(r.get(group), g)]
            means, lows, highs = [], [], []
            for lv in levels:
                s = cell_stats(r.get(spec["metric"]) for r in sub if _same(r.get(factor), lv))
                means.append(s["mean"])
                lows.append(s["mean"] - s["ci_low"] if s["n"] > 1 else 0.0)
                highs.append(s["ci_high"] - s["mean"] if s["n"] > 1 else 0.0)
            if all(math.isnan(m) for m in means):
                continue
            offset = (i - (len(glevels) - 1) / 2) * 0.06
            ax.errorbar(np.arange(len(levels)) + offset, means, yerr=[lows, highs], marker="o",
                        ms=4, capsize=3, color=f"C{i}", label=str(g) if g is not None else None)
            drawn = True
        if not drawn:
            plt.close(fig)
            continue
        ax.set_xticks(range(len(levels)), [str(lv) for lv in levels])
        ax.set_xlabel(factor)
        ax.set_ylabel(f"{spec['metric']} (mean, 95 % CI)")
        ax.tick_params(axis="x", labelrotation=15)
        ax.grid(alpha=0.3)
        if group:
            ax.legend(fontsize=7, title=group, title_fontsize=7)
        yield f"vs_{factor}", fig
