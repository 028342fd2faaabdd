"""Results table, statistics and summary from hand-made journal rows (no Ray)."""
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy import stats

from quad_campaign.results import (cell_stats, comparable, rows_to_table, significance,
                                   summary_markdown, write_outputs)
from quad_campaign.spec import campaign_from_dict


def campaign():
    return campaign_from_dict({
        "kind": "plan", "settings": {"map": "small", "max_iterations": 2, "population_size": 10},
        "factors": {"algorithm": ["pso", "ga"]}, "seeds": 5,
        "tables": [{"name": "T", "rows": ["algorithm"], "metrics": ["cost"]}],
        "ratios": [{"name": "R", "metric": "cost", "numerator": {"algorithm": "ga"},
                    "denominator": {"algorithm": "pso"}}],
        "tests": [{"metric": "cost", "factor": "algorithm", "baseline": "pso"}],
        "figures": [{"type": "box", "metric": "cost", "x": "algorithm"},
                    {"type": "curve", "metric": "convergence", "group": "algorithm"},
                    {"type": "factor", "metric": "cost"}],
    }, source="inline")


def fake_rows(camp, costs):
    rows = []
    for t, cost in zip(camp.trials(), costs):
        rows.append({"trial": t.trial, "trial_key": t.key, "kind": t.kind, "point": t.point,
                     "seed_index": t.seed_index, "seed": t.seed, "status": "ok", "error": "",
                     "attempts": 1, "failed_attempts": [], "wall_time": 0.1, "node_id": "n",
                     "code_version": "v", "labels": t.labels, "params": t.params,
                     "metrics": {"cost": cost, "success": True, "convergence": [cost + 1, cost]}})
    return rows


def test_cell_stats_uses_the_t_interval():
    x = [1.0, 2.0, 4.0, 7.0]
    s = cell_stats(x + [math.nan, None])
    assert s["n"] == 4 and s["mean"] == pytest.approx(3.5)
    assert s["std"] == pytest.approx(np.std(x, ddof=1))
    half = stats.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0
    assert (s["ci_low"], s["ci_high"]) == pytest.approx((3.5 - half, 3.5 + half))
    assert cell_stats([]).get("n") == 0 and math.isnan(cell_stats([2.0])["std"])


def test_significance_matches_scipy():
    a, b = [1.0, 1.2, 0.9, 1.1, 1.3], [1.5, 1.7, 1.4, 1.6, 1.9]
    assert significance(a, b, "welch")[1] == pytest.approx(stats.ttest_ind(a, b, equal_var=False).pvalue)
    assert significance(a, b, "mannwhitney")[1] == pytest.approx(
        stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)


def test_table_sorted_by_trial_with_list_columns_and_outputs(tmp_path):
    camp = campaign()
    costs = [1.0, 1.1, 1.2, 1.3, 1.4, 2.0, 2.2, 2.4, 2.6, 2.8]
    rows = fake_rows(camp, costs)
    table = rows_to_table(camp, list(reversed(rows)))
    assert table.column("trial").to_pylist() == list(range(10))
    assert table.column("algorithm").to_pylist()[:5] == ["pso"] * 5
    assert table.column("convergence").to_pylist()[0] == [2.0, 1.0]
    files = write_outputs(camp, table, tmp_path)
    names = {p.name for p in files}
    assert {"results.parquet", "results.csv", "summary.md"} <= names
    assert any(n.endswith(".png") for n in names)
    back = pq.read_table(tmp_path / "results.parquet")
    assert comparable(back) == comparable(table)
    text = (tmp_path / "summary.md").read_text()
    assert "1.2 ± 0.1581" in text           # pso: mean 1.2, sample std 0.158
    assert "| 2.4 | 1.2 | 2 |" in text       # ga / pso ratio of means
    assert "Welch t" in text and "Mann-Whitney U" in text
    csv = (tmp_path / "results.csv").read_text().splitlines()
    assert len(csv) == 11 and "convergence" in csv[0]


def test_failed_trials_are_listed_in_the_summary():
    camp = campaign()
    rows = fake_rows(camp, [1.0] * 10)
    rows[3].update(status="error", error="ValueError: boom\ntraceback", attempts=3, metrics={})
    text = summary_markdown(camp, rows_to_table(camp, rows))
    assert "## Failed trials" in text and "| 3 | error | 3 |" in text
    assert "ok 9" in text and "error 1" in text
