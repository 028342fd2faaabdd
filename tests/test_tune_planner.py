"""The planner tuning protocol (bench/tune_planner.py) on a tiny budget: train maps only, one
budget and seeded candidates for every algorithm, plans run by the campaign engine."""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import tune_planner  # noqa: E402
from quad_planner.maps import list_maps  # noqa: E402


def test_the_protocol_file_tunes_all_six_with_one_budget():
    protocol = tune_planner.load_protocol()
    assert set(protocol["box"]) == {"hamt_aisl_pso", "damt_pso", "aisl_pso", "pso", "ga", "aco"}
    assert protocol["budget"] == {"max_iterations": 50, "population_size": 180}


def test_candidates_are_seeded_valid_and_start_with_the_defaults():
    protocol = tune_planner.load_protocol()
    draws = [tune_planner.draw_candidates("damt_pso", protocol["box"]["damt_pso"], 5,
                                          np.random.default_rng(3), protocol["budget"]) for _ in range(2)]
    assert draws[0] == draws[1] and draws[0][0] == {}
    box = protocol["box"]["damt_pso"]
    for cand in draws[0][1:]:
        assert box["n_subswarms"]["int"][0] <= cand["n_subswarms"] <= box["n_subswarms"]["int"][1]
        assert box["c1"][0] <= cand["c1"] <= box["c1"][1]


def test_a_tiny_tuning_run_plans_train_maps_only_and_scores_every_candidate():
    protocol = tune_planner.load_protocol()
    protocol["budget"] = {"max_iterations": 4, "population_size": 16}
    protocol["search"].update(candidates=3, maps=2, seeds=1)
    protocol["confirm"].update(maps=1, seeds=1)
    report = tune_planner.tune(protocol, ["pso"], workers=2, progress=False)
    train = set(list_maps("train"))
    assert set(report["search_maps"]) | set(report["confirm_maps"]) <= train
    assert not set(report["search_maps"]) & set(report["confirm_maps"])
    entry = report["algorithms"]["pso"]
    assert len(entry["scores"]) == 3 and all(s >= 1.0 for s in entry["scores"])  # cost >= its lower bound
    assert entry["best"] == int(np.argmin(entry["scores"]))
    assert report["plans"] == 3 * 2 + (2 if entry["best"] else 0)
    assert entry["adopt"] in (True, False)


def test_config_defaults_are_the_adopted_tuning_result():
    """The defaults are what bench/tune_planner.py adopted (bench/tuning/tuning_result.json)."""
    import json

    from quad_campaign.trials import _plan_parts

    result = json.loads((Path(tune_planner.BENCH_DIR) / "tuning" / "tuning_result.json").read_text())
    adopted = {name: e["best_params"] for name, e in result["algorithms"].items() if e["adopt"]}
    assert adopted, "the stored tuning adopted nothing"
    for name, params in adopted.items():
        tuned = _plan_parts({"algorithm": name, "map": "small", **params})[2]
        default = _plan_parts({"algorithm": name, "map": "small"})[2]
        for field in type(default).__dataclass_fields__:
            assert np.allclose(getattr(default, field), getattr(tuned, field), atol=1e-4) \
                if isinstance(getattr(default, field), (float, tuple)) and field.startswith(("parameter_prior",)) \
                else getattr(default, field) == getattr(tuned, field), (name, field)
