"""Campaign files: expansion, seeds, keys, and refusals that name the file and the key."""
import math
import textwrap

import pytest

from quad_campaign.spec import (BOOKKEEPING_COLUMNS, CampaignError, available_campaigns,
                                campaign_from_dict, load_campaign)
from quad_campaign.trials import KINDS, get_kind


def write(tmp_path, text, name="c.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def refused(tmp_path, text, key, *words):
    path = write(tmp_path, text)
    with pytest.raises(CampaignError) as info:
        load_campaign(path)
    err = info.value
    assert err.source == str(path) and str(path) in str(err)
    assert err.key == key, str(err)
    for w in words:
        assert w in str(err), str(err)
    return err


def test_unknown_kind_is_refused_with_the_valid_ones(tmp_path):
    refused(tmp_path, "kind: fly\n", "kind", "'fly'", "plan", "track")


def test_unknown_top_level_key(tmp_path):
    refused(tmp_path, "kind: plan\nfactor: {algorithm: [pso]}\n", "factor", "allowed")


def test_unknown_factor_names_the_factor_and_the_valid_parameters(tmp_path):
    refused(tmp_path, """\
        kind: plan
        factors:
          algorithm: [pso]
          n_subswarm: [2, 3]
        """, "factors.n_subswarm", "not a parameter of plan", "w_start")


def test_unknown_setting(tmp_path):
    refused(tmp_path, "kind: track\nsettings: {gains: {kp_xyz: 1.0}}\n", "settings.gains.kp_xyz",
            "not a ladrc gain")


def test_empty_grid_and_empty_range_are_refused(tmp_path):
    refused(tmp_path, "kind: plan\nfactors: {algorithm: []}\n", "factors.algorithm", "empty")
    refused(tmp_path, "kind: plan\nfactors: {n_subswarms: {start: 5, stop: 2}}\n",
            "factors.n_subswarms", "empty range")
    refused(tmp_path, "kind: plan\nfactors: {n_subswarms: {start: 2, stop: 5, step: 0}}\n",
            "factors.n_subswarms.step", "must not be 0")


def test_out_of_range_values_are_refused_by_the_kinds_own_validation(tmp_path):
    # The optimiser config refuses n_subswarms = 0 (HAMT-AISL-PSO's own __post_init__).
    refused(tmp_path, "kind: plan\nfactors: {n_subswarms: [2, 0]}\n", "factors.n_subswarms",
            "n_subswarms must be >= 1", "n_subswarms=0")
    # The vehicle refuses a negative mass scale; the budget cap refuses 5000 iterations.
    refused(tmp_path, "kind: track\nfactors: {vehicle.mass_scale: [1.0, -0.5]}\n",
            "factors.vehicle.mass_scale", "must be > 0")
    refused(tmp_path, "kind: plan\nsettings: {max_iterations: 5000}\n", "settings.max_iterations",
            "exceeds the cap")
    refused(tmp_path, """\
        kind: track
        factors:
          plant:
            cases:
              nominal: {}
              broken: {vehicle: {motor_time_constant_scale: 0.0}}
        """, "factors.plant.cases.broken.vehicle.motor_time_constant_scale", "must be > 0")
    refused(tmp_path, "kind: track\nsettings: {noise: loud}\n", "settings.noise", "gps_imu")


def test_bad_yaml_names_the_file(tmp_path):
    err = refused(tmp_path, "kind: plan\nfactors: [unclosed\n", "", "not valid YAML")
    assert err.key == ""


def test_missing_file_and_unknown_bundled_name():
    with pytest.raises(CampaignError, match="bundled"):
        load_campaign("no_such_campaign")
    with pytest.raises(CampaignError, match="not found"):
        load_campaign("/nonexistent/c.yaml")


def test_tables_and_figures_are_checked_against_factors_and_metrics(tmp_path):
    base = "kind: plan\nfactors: {algorithm: [pso, ga]}\n"
    refused(tmp_path, base + "tables: [{rows: [algo], metrics: [cost]}]\n", "tables[0].rows",
            "unknown factor 'algo'")
    refused(tmp_path, base + "tables: [{rows: [algorithm], metrics: [costs]}]\n",
            "tables[0].metrics", "unknown metric 'costs'")
    refused(tmp_path, base + "figures: [{type: pie, metric: cost}]\n", "figures[0].type", "box")
    refused(tmp_path, base + "tests: [{metric: cost, factor: algorithm, baseline: aco}]\n",
            "tests[0].baseline", "not a level")


def test_grid_ranges_cases_zip_and_seeds():
    camp = campaign_from_dict({
        "kind": "plan", "settings": {"map": "small", "max_iterations": 3, "population_size": 20},
        "factors": {
            "n_subswarms": {"start": 2, "stop": 4},
            "inertia": {"zip": {"w_min": [0.25, 0.2], "w_max": [0.9, 0.9]}},
            "variant": {"cases": {"full": {}, "no_ac": {"adapt_parameters": False}}},
        },
        "seeds": {"count": 3, "base": 10},
    }, source="inline")
    points = camp.points()
    assert len(points) == 3 * 2 * 2
    kind, params, labels = points[-1]
    assert kind == "plan"
    assert params == {"map": "small", "max_iterations": 3, "population_size": 20, "n_subswarms": 4,
                      "w_min": 0.2, "w_max": 0.9, "adapt_parameters": False}
    assert labels == {"n_subswarms": 4, "inertia": "w_min=0.2, w_max=0.9", "variant": "no_ac"}
    trials = camp.trials()
    assert len(trials) == 12 * 3
    assert [t.seed for t in trials[:3]] == [10, 11, 12]
    # Common random numbers: seed index i has seed base + i at every grid point.
    assert {t.seed for t in trials if t.seed_index == 1} == {11}
    assert [t.trial for t in trials] == list(range(len(trials)))
    assert len({t.key for t in trials}) == len(trials)
    assert [t.key for t in camp.trials()] == [t.key for t in trials]
    assert len(camp.with_seeds(1).trials()) == 12


def test_linspace_values():
    camp = campaign_from_dict({"kind": "plan", "factors": {"w_max": {"linspace": [0.85, 1.0, 4]}},
                               "settings": {"max_iterations": 2}}, source="inline")
    assert [p["w_max"] for _, p, _ in camp.points()] == [0.85, 0.9, 0.95, 1.0]


def test_seeds_that_cannot_matter_run_once():
    camp = campaign_from_dict({"kind": "track", "factors": {"noise": ["none", "mocap"]},
                               "seeds": 5}, source="inline")
    trials = camp.trials()
    assert [t.labels["noise"] for t in trials] == ["none"] + ["mocap"] * 5


def test_relative_map_paths_are_relative_to_the_campaign(tmp_path):
    from quad_planner.problem import maps_dir

    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "mine.yaml").write_text((maps_dir() / "small.yaml").read_text())
    path = write(tmp_path, "kind: plan\nsettings: {map: maps/mine.yaml, max_iterations: 2}\n")
    camp = load_campaign(path)
    assert camp.points()[0][1]["map"] == str(tmp_path / "maps" / "mine.yaml")


def test_no_metric_collides_with_a_bookkeeping_column():
    for kind in KINDS.values():
        assert not set(kind.metrics) & set(BOOKKEEPING_COLUMNS), kind.name


@pytest.mark.parametrize("name", sorted(available_campaigns()))
def test_every_bundled_campaign_loads_and_says_how_it_differs(name):
    camp = load_campaign(name)
    assert camp.description and camp.differs_from_paper
    assert camp.trials()
    assert camp.tables


def test_trial_functions_are_deterministic_per_seed():
    plan = get_kind("plan")
    params = {"map": "small", "algorithm": "hamt_aisl_pso", "max_iterations": 4, "population_size": 20}
    a, b, c = plan.run(params, 3), plan.run(params, 3), plan.run(params, 4)
    for r in (a, b, c):
        r.pop("planning_time")
    assert a == b and a != c
    track = get_kind("track")
    tp = {"controller": "pid", "noise": "mocap", "spiral.duration": 4.0, "spiral.ramp_time": 1.0,
          "spiral.turns": 0.5, "pulse_jitter": 0.5}
    x, y, z = track.run(tp, 1), track.run(tp, 1), track.run(tp, 2)
    assert x == y and x != z
    assert math.isfinite(x["mae_x"]) and x["samples"] == 1000
