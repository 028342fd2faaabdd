"""The planner tuning protocol (bench/tune_planner.py) on a tiny budget: train maps only, one
budget and seeded candidates for every algorithm, plans run by the campaign engine; and the
Config defaults are the stored tuning result."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from quad_campaign.trials import _plan_parts
from quad_planner.maps import list_maps

BENCH = Path(__file__).resolve().parents[1] / "bench"
TINY = ["--algorithms", "pso,damt_pso", "--candidates", "3", "--maps", "2", "--seeds", "1",
        "--confirm-maps", "1", "--iterations", "4", "--population", "16", "--workers", "2"]


def test_the_protocol_file_tunes_all_six_with_one_budget():
    protocol = yaml.safe_load((BENCH / "tuning" / "planner_tuning.yaml").read_text())
    assert set(protocol["box"]) == {"hamt_aisl_pso", "damt_pso", "aisl_pso", "pso", "ga", "aco"}
    assert protocol["budget"] == {"max_iterations": 50, "population_size": 180}


def _tune(out: Path) -> dict:
    proc = subprocess.run([sys.executable, str(BENCH / "tune_planner.py"), *TINY, "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Config defaults to adopt" in proc.stdout
    return json.loads((out / "tuning.json").read_text())


def test_a_tiny_tuning_run_is_seeded_plans_train_maps_only_and_scores_every_candidate(tmp_path):
    first, second = _tune(tmp_path / "a"), _tune(tmp_path / "b")
    train = set(list_maps("train"))
    assert set(first["search_maps"]) | set(first["confirm_maps"]) <= train
    assert not set(first["search_maps"]) & set(first["confirm_maps"])
    box = first["protocol"]["box"]["damt_pso"]
    for name in ("pso", "damt_pso"):
        a, b = first["algorithms"][name], second["algorithms"][name]
        assert a["candidates"] == b["candidates"] and a["scores"] == b["scores"]   # same seeds, same numbers
        assert a["candidates"][0] == {} and len(a["scores"]) == 3
        assert all(s >= 1.0 for s in a["scores"])          # no cost is below the map's lower bound
        assert a["best"] == int(np.argmin(a["scores"]))
    for cand in first["algorithms"]["damt_pso"]["candidates"][1:]:
        assert box["n_subswarms"]["int"][0] <= cand["n_subswarms"] <= box["n_subswarms"]["int"][1]
        assert box["c1"][0] <= cand["c1"] <= box["c1"][1]


def test_config_defaults_are_the_adopted_tuning_result():
    """The defaults are what bench/tune_planner.py adopted (bench/tuning/tuning_result.json)."""
    result = json.loads((BENCH / "tuning" / "tuning_result.json").read_text())
    adopted = {name: e["best_params"] for name, e in result["algorithms"].items() if e["adopt"]}
    assert adopted, "the stored tuning adopted nothing"
    for name, params in adopted.items():
        tuned = _plan_parts({"algorithm": name, "map": "small", **params})[2]
        default = _plan_parts({"algorithm": name, "map": "small"})[2]
        for field in type(default).__dataclass_fields__:
            got, want = getattr(default, field), getattr(tuned, field)
            if field.startswith("parameter_prior"):     # rounded to 4 digits in the source
                assert np.allclose(got, want, atol=1e-4), (name, field)
            else:
                assert got == want, (name, field)
