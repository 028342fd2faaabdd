"""The results table (parquet + CSV) and ``summary.md``: tables, ratios, significance tests.

One row per trial. Columns, in order: the bookkeeping columns (``spec.BOOKKEEPING_COLUMNS``:
trial, trial_key, point, seed_index, seed, status ok|error|lost, error, attempts,
failed_attempts, wall_time s, node_id, code_version), the factors (their labels), the
parameters, then the metrics (list metrics such as ``convergence`` as list columns in parquet,
JSON text in CSV). Rows are sorted by ``trial``. The same campaign gives the same table whatever
the number of workers or machines except the columns of :data:`VARYING_COLUMNS`.

Campaign entries read here (all optional; ``where`` filters rows by column values, a list
meaning "any of"):

``tables``: ``[{name, rows: [factor, ..], cols: [factor] (optional), metrics: [..], where: {..}}]``
    one markdown table per entry: per cell n, mean +- std (sample std, ddof 1) and the 95 %
    confidence interval of the mean from Student's t with n - 1 degrees of freedom
    (mean +- t_0.975,n-1 * std / sqrt(n)). Non-finite values are left out of a cell's n.
``ratios``: ``[{name, metric, numerator: {col: value}, denominator: {col: value}, by: [..], where}]``
    ratio of the two means per ``by`` group.
``tests``: ``[{metric, factor, baseline, by: [..], methods: [welch, mannwhitney], where}]``
    each level of ``factor`` against ``baseline`` per ``by`` group: Welch's t test
    (scipy.stats.ttest_ind, equal_var=False) and/or the Mann-Whitney U test
    (scipy.stats.mannwhitneyu, two-sided); p-values as printed by scipy, not corrected for
    multiple comparisons (the number of comparisons is printed beside them).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from .trials import TIMING_METRICS

__all__ = ["rows_to_table", "write_outputs", "summary_markdown", "parse_tables", "parse_ratios",
           "parse_tests", "VARYING_COLUMNS", "cell_stats", "select", "comparable"]

#: Columns that may differ between two runs of the same campaign: wall-clock measurements and
#: where a trial ran; attempts / failed_attempts too when a worker or node died.
VARYING_COLUMNS = ("wall_time", "node_id") + TIMING_METRICS + ("attempts", "failed_attempts")

TEST_METHODS = ("welch", "mannwhitney")


def _error(camp, key, message):
    from .spec import CampaignError

    return CampaignError(camp.source, key, message)


def _columns_of(camp) -> set:
    return set(camp.factor_names) | set(camp.parameter_names) | {"status", "seed", "seed_index", "kind"}


def _check_where(where, camp, key) -> dict:
    if where is None:
        return {}
    if not isinstance(where, Mapping):
        raise _error(camp, key, f"expected a mapping {{column: value}}, got {where!r}")
    for col in where:
        if col not in _columns_of(camp) and not camp.kind.knows_metric(col):
            raise _error(camp, f"{key}.{col}", "not a factor, parameter or metric of this campaign")
    return dict(where)


def _check_factor_list(value, camp, key) -> tuple:
    if value is None:
        return ()
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list):
        raise _error(camp, key, f"expected a list of factor names, got {value!r}")
    for v in value:
        if v not in _columns_of(camp):
            raise _error(camp, key, f"unknown factor {v!r}; factors: {', '.join(camp.factor_names)}")
    return tuple(value)


def _check_metric(value, camp, key) -> str:
    if not isinstance(value, str) or not camp.kind.knows_metric(value):
        raise _error(camp, key, f"unknown metric {value!r} of kind {camp.kind.name}; valid: "
                                f"{', '.join(camp.kind.metrics)}")
    return value


def _entries(spec, camp, key) -> list:
    if spec is None:
        return []
    if not isinstance(spec, list) or not all(isinstance(e, Mapping) for e in spec):
        raise _error(camp, key, "expected a list of mappings")
    return spec


def _check_keys(entry, allowed, camp, key):
    extra = sorted(set(entry) - set(allowed))
    if extra:
        raise _error(camp, f"{key}.{extra[0]}", f"unknown key; allowed: {', '.join(allowed)}")


def parse_tables(spec, camp) -> tuple:
    out = []
    for i, e in enumerate(_entries(spec, camp, "tables")):
        key = f"tables[{i}]"
        _check_keys(e, ("name", "rows", "cols", "metrics", "where"), camp, key)
        metrics = e.get("metrics") or list(camp.metrics)
        if not metrics:
            raise _error(camp, f"{key}.metrics", "no metrics: name some here or in the top-level metrics")
        out.append({"name": str(e.get("name", f"Table {i + 1}")),
                    "rows": _check_factor_list(e.get("rows"), camp, f"{key}.rows"),
                    "cols": _check_factor_list(e.get("cols"), camp, f"{key}.cols"),
                    "metrics": tuple(_check_metric(m, camp, f"{key}.metrics") for m in metrics),
                    "where": _check_where(e.get("where"), camp, f"{key}.where")})
        if len(out[-1]["cols"]) > 1:
            raise _error(camp, f"{key}.cols", "at most one column factor")
    return tuple(out)


def parse_ratios(spec, camp) -> tuple:
    out = []
    for i, e in enumerate(_entries(spec, camp, "ratios")):
        key = f"ratios[{i}]"
        _check_keys(e, ("name", "metric", "numerator", "denominator", "by", "where"), camp, key)
        for part in ("numerator", "denominator"):
            if not isinstance(e.get(part), Mapping) or not e[part]:
                raise _error(camp, f"{key}.{part}", "expected a mapping {factor: level}")
        out.append({"name": str(e.get("name", f"ratio {i + 1}")),
                    "metric": _check_metric(e.get("metric"), camp, f"{key}.metric"),
                    "numerator": _check_where(e["numerator"], camp, f"{key}.numerator"),
                    "denominator": _check_where(e["denominator"], camp, f"{key}.denominator"),
                    "by": _check_factor_list(e.get("by"), camp, f"{key}.by"),
                    "where": _check_where(e.get("where"), camp, f"{key}.where")})
    return tuple(out)


def parse_tests(spec, camp) -> tuple:
    out = []
    for i, e in enumerate(_entries(spec, camp, "tests")):
        key = f"tests[{i}]"
        _check_keys(e, ("name", "metric", "factor", "baseline", "by", "methods", "where"), camp, key)
        factor = e.get("factor")
        if factor not in camp.factor_names:
            raise _error(camp, f"{key}.factor", f"unknown factor {factor!r}; factors: "
                                                f"{', '.join(camp.factor_names)}")
        levels = [str(x) for x in next(f for f in camp.factors if f.name == factor).labels]
        if str(e.get("baseline")) not in levels:
            raise _error(camp, f"{key}.baseline", f"{e.get('baseline')!r} is not a level of "
                                                  f"{factor}; levels: {', '.join(levels)}")
        methods = e.get("methods", list(TEST_METHODS))
        if not isinstance(methods, list) or not methods or any(m not in TEST_METHODS for m in methods):
            raise _error(camp, f"{key}.methods", f"expected a list of {', '.join(TEST_METHODS)}, got {methods!r}")
        out.append({"name": str(e.get("name", f"test {i + 1}")),
                    "metric": _check_metric(e.get("metric"), camp, f"{key}.metric"),
                    "factor": factor, "baseline": str(e["baseline"]),
                    "by": _check_factor_list(e.get("by"), camp, f"{key}.by"),
                    "methods": tuple(methods),
                    "where": _check_where(e.get("where"), camp, f"{key}.where")})
    return tuple(out)


# --- the table ---------------------------------------------------------------------------------
def _cell_value(value):
    if isinstance(value, (list, tuple, dict)):
        return value
    if hasattr(value, "item"):
        return value.item()
    return value


def column_order(camp, rows: list[dict]) -> list[str]:
    from .spec import BOOKKEEPING_COLUMNS

    cols = list(BOOKKEEPING_COLUMNS) + list(camp.factor_names)
    cols += [p for p in camp.parameter_names if p not in cols]
    seen = set(cols)
    metric_cols = []
    for r in rows:
        for k in r.get("metrics", {}):
            if k not in seen:
                seen.add(k)
                metric_cols.append(k)
    ordered = [m for m in camp.kind.metrics if m in metric_cols]
    ordered += sorted((m for m in metric_cols if m not in ordered), key=_natural)
    return cols + ordered


def _natural(name: str):
    import re

    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def flat_rows(camp, rows: list[dict]) -> tuple[list[str], list[dict]]:
    """Journal rows (bookkeeping + ``labels``/``params``/``metrics``) as flat dicts by column."""
    cols = column_order(camp, rows)
    out = []
    for r in sorted(rows, key=lambda r: r["trial"]):
        flat = {k: r.get(k) for k in cols}
        flat.update(r.get("labels", {}))
        for k, v in r.get("params", {}).items():
            if k not in camp.factor_names:
                flat[k] = v
        for k, v in r.get("metrics", {}).items():
            flat[k] = v
        out.append({k: _cell_value(flat.get(k)) for k in cols})
    return cols, out


def rows_to_table(camp, rows: list[dict]):
    """A ``pyarrow.Table`` of journal rows (module docstring)."""
    import pyarrow as pa

    cols, flat = flat_rows(camp, rows)
    arrays = {}
    for c in cols:
        values = [r[c] for r in flat]
        arrays[c] = _arrow_column(c, values)
    return pa.table(arrays)


def _arrow_column(name: str, values: list):
    import pyarrow as pa

    if name == "failed_attempts":
        return pa.array([list(v or []) for v in values], type=pa.list_(pa.string()))
    if any(isinstance(v, dict) for v in values) or (
            any(isinstance(v, (list, tuple)) for v in values)
            and not all(v is None or (isinstance(v, (list, tuple)) and all(_is_num(x) for x in v))
                        for v in values)):
        return pa.array([None if v is None else json.dumps(v) for v in values], type=pa.string())
    if any(isinstance(v, (list, tuple)) for v in values):
        return pa.array([None if v is None else [float(x) for x in v] for v in values],
                        type=pa.list_(pa.float64()))
    kinds = {type(v) for v in values if v is not None}
    if kinds <= {bool}:
        return pa.array(values, type=pa.bool_())
    if kinds <= {int}:
        return pa.array(values, type=pa.int64())
    if kinds <= {int, float}:
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    if kinds <= {str}:
        return pa.array(values, type=pa.string())
    return pa.array([None if v is None else (v if isinstance(v, str) else json.dumps(v))
                     for v in values], type=pa.string())


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def comparable(table, drop: Iterable[str] = VARYING_COLUMNS) -> list[dict]:
    """Rows of a table without the columns that may differ between runs, floats as their exact
    ``float.hex`` text (so NaN equals NaN and equality is bit for bit)."""
    names = [c for c in table.column_names if c not in set(drop)]
    return [{k: _exact(v) for k, v in row.items()} for row in table.select(names).to_pylist()]


def _exact(value):
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, list):
        return [_exact(v) for v in value]
    return value


# --- statistics --------------------------------------------------------------------------------
def cell_stats(values: Iterable) -> dict:
    """n, mean, std (ddof 1), 95 % t-interval of the mean of the finite values."""
    from scipy import stats

    x = np.array([float(v) for v in values if v is not None and _finite(v)], dtype=float)
    n = int(x.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    mean = float(x.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "std": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    std = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.975, n - 1)) * std / math.sqrt(n)
    return {"n": n, "mean": mean, "std": std, "ci_low": mean - half, "ci_high": mean + half}


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _matches(row: Mapping, where: Mapping) -> bool:
    for k, want in where.items():
        have = row.get(k)
        options = want if isinstance(want, list) else [want]
        if not any(_same(have, o) for o in options):
            return False
    return True


def _same(a, b) -> bool:
    if _is_num(a) and _is_num(b):
        return float(a) == float(b)
    return str(a) == str(b) if not isinstance(a, bool) and not isinstance(b, bool) else a == b


def select(rows: list[dict], where: Mapping) -> list[dict]:
    """Rows with status ok that match ``where``."""
    return [r for r in rows if r.get("status") == "ok" and _matches(r, where)]


def _levels(camp, rows: list[dict], name: str) -> list:
    for f in camp.factors:
        if f.name == name:
            return list(f.labels)
    return sorted({r.get(name) for r in rows}, key=lambda v: (str(type(v)), v))


def _fmt(v: float, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    a = abs(v)
    if a != 0 and (a >= 1e5 or a < 1e-3):
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}"


def _stat_text(s: dict) -> str:
    if s["n"] == 0:
        return "–"
    if s["n"] == 1:
        return f"{_fmt(s['mean'])} (n=1)"
    return f"{_fmt(s['mean'])} ± {_fmt(s['std'])} [{_fmt(s['ci_low'])}, {_fmt(s['ci_high'])}] (n={s['n']})"


def _group_keys(camp, rows, by) -> list[tuple]:
    if not by:
        return [()]
    combos = [()]
    for b in by:
        combos = [c + (lv,) for c in combos for lv in _levels(camp, rows, b)]
    return combos


def _table_md(camp, flat: list[dict], spec: dict) -> list[str]:
    lines = [f"### {spec['name']}", ""]
    rows_f, cols_f = spec["rows"], spec["cols"]
    base = select(flat, spec["where"])
    col_levels = _levels(camp, base, cols_f[0]) if cols_f else [None]
    for metric in spec["metrics"]:
        header = list(rows_f) + ([f"{cols_f[0]}={c}" for c in col_levels] if cols_f else [metric])
        lines.append(f"**{metric}** — mean ± std [95 % CI] (n)" if cols_f else
                     f"**{metric}** — mean ± std [95 % CI] (n)")
        lines.append("")
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "---|" * len(header))
        for key in _group_keys(camp, base, rows_f):
            cells = []
            sub = [r for r in base if all(_same(r.get(f), v) for f, v in zip(rows_f, key))]
            if not sub:
                continue
            for c in col_levels:
                part = sub if c is None else [r for r in sub if _same(r.get(cols_f[0]), c)]
                cells.append(_stat_text(cell_stats(r.get(metric) for r in part)))
            lines.append("| " + " | ".join([str(k) for k in key] + cells) + " |")
        lines.append("")
    return lines


def _ratio_md(camp, flat: list[dict], spec: dict) -> list[str]:
    lines = [f"### {spec['name']}", "",
             f"mean {spec['metric']} of {_describe(spec['numerator'])} / mean of "
             f"{_describe(spec['denominator'])}", ""]
    by = spec["by"]
    header = list(by) + ["numerator mean", "denominator mean", "ratio"]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    base = select(flat, spec["where"])
    for key in _group_keys(camp, base, by):
        sub = [r for r in base if all(_same(r.get(f), v) for f, v in zip(by, key))]
        num = cell_stats(r.get(spec["metric"]) for r in sub if _matches(r, spec["numerator"]))
        den = cell_stats(r.get(spec["metric"]) for r in sub if _matches(r, spec["denominator"]))
        ratio = num["mean"] / den["mean"] if den["n"] and num["n"] and den["mean"] != 0 else math.nan
        lines.append("| " + " | ".join([str(k) for k in key]
                                        + [_fmt(num["mean"]), _fmt(den["mean"]), _fmt(ratio)]) + " |")
    lines.append("")
    return lines


def significance(a: list[float], b: list[float], method: str) -> tuple[float, float]:
    """(statistic, p-value) of ``method`` on two samples (NaN when undefined)."""
    from scipy import stats

    x = np.array([float(v) for v in a if _finite(v)])
    y = np.array([float(v) for v in b if _finite(v)])
    if x.size < 2 or y.size < 2:
        return math.nan, math.nan
    if method == "welch":
        if x.std() == 0 and y.std() == 0:
            return math.nan, math.nan
        r = stats.ttest_ind(x, y, equal_var=False)
    else:
        r = stats.mannwhitneyu(x, y, alternative="two-sided")
    return float(r.statistic), float(r.pvalue)


def _tests_md(camp, flat: list[dict], spec: dict) -> list[str]:
    by, factor, metric = spec["by"], spec["factor"], spec["metric"]
    base = select(flat, spec["where"])
    levels = [lv for lv in _levels(camp, base, factor) if str(lv) != spec["baseline"]
              and any(_same(r.get(factor), lv) and _finite(r.get(metric)) for r in base)]
    n_comp = len(levels) * max(len(_group_keys(camp, base, by)), 1)
    lines = [f"### {spec['name']}: {metric}, each {factor} vs {spec['baseline']}", "",
             f"{n_comp} comparisons per method; p-values uncorrected.", ""]
    header = list(by) + [factor, "mean", f"mean ({spec['baseline']})", "difference"]
    for m in spec["methods"]:
        header += ["Welch t, p" if m == "welch" else "Mann-Whitney U, p"]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key in _group_keys(camp, base, by):
        sub = [r for r in base if all(_same(r.get(f), v) for f, v in zip(by, key))]
        ref = [r.get(metric) for r in sub if _same(r.get(factor), spec["baseline"])]
        ref_s = cell_stats(ref)
        for lv in levels:
            vals = [r.get(metric) for r in sub if _same(r.get(factor), lv)]
            s = cell_stats(vals)
            if s["n"] == 0:
                continue
            cells = [str(k) for k in key] + [str(lv), _fmt(s["mean"]), _fmt(ref_s["mean"]),
                                               _fmt(s["mean"] - ref_s["mean"])]
            for m in spec["methods"]:
                stat, p = significance(vals, ref, m)
                cells.append(f"{_fmt(stat)}, p={_fmt(p, 3)}")
            lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def _describe(where: Mapping) -> str:
    return ", ".join(f"{k}={v}" for k, v in where.items())


def summary_markdown(camp, table, wall_time: float | None = None, workers: Any = None) -> str:
    """Text of ``summary.md``."""
    flat = table.to_pylist()
    status = {}
    for r in flat:
        status[r["status"]] = status.get(r["status"], 0) + 1
    lines = [f"# Campaign {camp.name}", ""]
    if camp.description:
        lines += [camp.description, ""]
    if camp.differs_from_paper:
        lines += ["**How it differs from the paper.** " + camp.differs_from_paper, ""]
    nodes = sorted({r["node_id"] for r in flat if r.get("node_id")})
    versions = sorted({f"{r['kind']} {r['code_version']}" for r in flat})
    lines += [f"- source: `{camp.source}`; trial kind `{camp.kind.name}`; code version "
              + (", ".join(f"`{v}`" for v in versions) or "-"),
              f"- trials: {len(flat)} ("
              + ", ".join(f"{k} {v}" for k, v in sorted(status.items())) + ")"
              + (f"; wall time {wall_time:.1f} s" if wall_time is not None else "")
              + (f"; workers {workers}" if workers is not None else "")
              + f"; Ray nodes {len(nodes)}",
              f"- seeds: {camp.seed_count} (seed = {camp.seed_base} + seed index, shared by every "
              "factor level; trials the seed cannot change ran once)",
              "- cells: mean ± sample std [95 % confidence interval of the mean, Student's t with "
              "n − 1 degrees of freedom] (n finite values); only trials with status ok", ""]
    failed = [r for r in flat if r["status"] != "ok"]
    if failed:
        lines += ["## Failed trials", "", "| trial | status | attempts | error |", "|---|---|---|---|"]
        for r in failed[:50]:
            err = (r.get("error") or "").strip().splitlines()
            lines.append(f"| {r['trial']} | {r['status']} | {r['attempts']} | "
                         f"{(err[-1] if err else '').replace('|', '/')[:200]} |")
        if len(failed) > 50:
            lines.append(f"| … | {len(failed) - 50} more | | |")
        lines.append("")
    tables = camp.tables or ((_default_table(camp),) if camp.metrics or camp.factors else ())
    if tables:
        lines += ["## Tables", ""]
        for spec in tables:
            lines += _table_md(camp, flat, spec)
    if camp.ratios:
        lines += ["## Ratios", ""]
        for spec in camp.ratios:
            lines += _ratio_md(camp, flat, spec)
    if camp.tests:
        lines += ["## Significance tests", ""]
        for spec in camp.tests:
            lines += _tests_md(camp, flat, spec)
    return "\n".join(lines).rstrip() + "\n"


def _default_table(camp) -> dict:
    metrics = camp.metrics or tuple(m for m in camp.kind.metrics[:4])
    return {"name": "All factors", "rows": camp.factor_names, "cols": (), "metrics": metrics,
            "where": {}}


def write_outputs(camp, table, output: str | os.PathLike, wall_time: float | None = None,
                  workers: Any = None, figures: bool = True) -> list[Path]:
    """results.parquet, results.csv, summary.md and the figures into ``output``."""
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq
    import pyarrow as pa

    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    tmp = out / "results.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / "results.parquet")
    written.append(out / "results.parquet")
    csv_cols = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_list(col.type):
            csv_cols[name] = pa.array([None if v is None else json.dumps(v) for v in col.to_pylist()],
                                      type=pa.string())
        else:
            csv_cols[name] = col
    pcsv.write_csv(pa.table(csv_cols), out / "results.csv")
    written.append(out / "results.csv")
    (out / "summary.md").write_text(summary_markdown(camp, table, wall_time, workers), encoding="utf-8")
    written.append(out / "summary.md")
    if figures and camp.figures and table.num_rows:
        from .figures import draw_figures

        written += draw_figures(camp, table.to_pylist(), out)
    return written

