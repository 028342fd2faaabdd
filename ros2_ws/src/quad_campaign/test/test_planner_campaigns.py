"""The planner campaigns report on the held-out maps and say which maps are held out."""
import math
import re

import pytest

from quad_campaign import load_campaign
from quad_campaign.trials import get_kind, map_split
from quad_planner.maps import list_maps

PLANNER_CAMPAIGNS = ("paper_tables_1_2", "hamt_ablation", "paper_sensitivity")


@pytest.mark.parametrize("name", PLANNER_CAMPAIGNS)
def test_every_held_out_map_is_planned_and_no_train_map(name):
    camp = load_campaign(name)
    maps = {t.params["map"] for t in camp.trials()}
    assert set(list_maps("test")) <= maps
    assert not maps & set(list_maps("train"))
    text = camp.differs_from_paper
    assert re.search(r"held.out", text) and "generated/test/0..19" in text


@pytest.mark.parametrize("name", ("paper_tables_1_2", "hamt_ablation"))
def test_pooled_held_out_table_and_test_use_the_gap_to_best_known(name):
    camp = load_campaign(name)
    assert any(t.get("where", {}).get("split") == "test" and "cost_gap" in t["metrics"] for t in camp.tables)
    assert any(t.get("where", {}).get("split") == "test" and t["metric"] == "cost_gap" for t in camp.tests)


def test_tables_1_2_have_an_equal_budget_row_per_baseline():
    camp = load_campaign("paper_tables_1_2")
    rows = {t.labels["row"]: t.params for t in camp.trials() if t.params["map"] == "baffles" and t.seed_index == 0}
    for name in ("damt_pso", "aisl_pso", "pso", "ga", "aco"):
        assert rows[f"{name}@9000"]["population_size"] == 180


def test_plan_metrics_name_the_split_and_the_gap_to_best_known():
    kind = get_kind("plan")
    budget = {"max_iterations": 3, "population_size": 12, "algorithm": "pso"}
    held = kind.run({"map": "generated/test/0", **budget}, 0)
    assert held["split"] == "test" and math.isfinite(held["best_known"])
    assert held["cost_gap"] == pytest.approx(held["cost"] / held["best_known"] - 1.0)
    plain = kind.run({"map": "small", **budget}, 0)
    assert plain["split"] == "" and math.isnan(plain["cost_gap"])
    assert map_split("generated/train/3") == "train" and map_split("decoy") == "test"
