"""Seeded map generator, the train / held-out split and the one map resolver."""
from __future__ import annotations

import os
import re

import numpy as np
import pytest
import yaml

from quad_planner import free_space as fs
from quad_planner.mapgen import MapGenConfig, MapGenerationError, config_from_dict, generate
from quad_planner.maps import available_splits, list_maps, load_splits, resolve_map, splits_path
from quad_planner.planning import plan
from quad_planner.problem import ScenarioError, available_maps, load_map, maps_dir, validate

HARD = MapGenConfig(line_obstacles=4, tall_fraction=0.4, clutter_density=0.5)


def test_same_seed_same_map_and_different_seeds_differ():
    a, b, c = generate(HARD, 11), generate(HARD, 11), generate(HARD, 12)
    assert a.to_dict() == b.to_dict()
    assert a.to_dict()["obstacles"] != c.to_dict()["obstacles"]
    assert a.name == "gen:11"
    # a Generator is advanced by the draw: two draws from one stream differ, a fresh stream repeats
    rng = np.random.default_rng(11)
    first, second = generate(HARD, rng), generate(HARD, rng)
    assert first.to_dict()["obstacles"] == a.to_dict()["obstacles"]
    assert second.to_dict()["obstacles"] != first.to_dict()["obstacles"]


def footprint_gaps(p):
    xy = np.array([ob.center[:2] for ob in p.obstacles])
    r = np.array([ob.radius for ob in p.obstacles])
    gap = np.linalg.norm(xy[:, None] - xy[None], axis=-1) - r[:, None] - r[None]
    np.fill_diagonal(gap, np.inf)
    return gap, xy, r


@pytest.mark.parametrize("cfg", [MapGenConfig(), HARD], ids=["defaults", "hard"])
def test_generated_maps_follow_the_config_and_are_solvable(cfg):
    for seed in range(6):
        p = generate(cfg, seed)
        validate(p)
        assert len(p.obstacles) == cfg.n_obstacles
        gap, xy, r = footprint_gaps(p)
        assert gap.min() >= cfg.min_gap
        for end in (p.start, p.goal):
            assert np.min(np.linalg.norm(xy - end[:2], axis=1) - r) >= cfg.min_endpoint_distance
        assert np.linalg.norm(p.goal[:2] - p.start[:2]) >= cfg.min_start_goal_distance
        route = fs.route_exists(p)
        assert route is not None
        pts = route.points
        for ob in p.obstacles:
            assert fs.segment_point_distance(pts[:-1], pts[1:], ob.center[:2]).min() >= ob.radius + p.safety_margin
        # the first line_obstacles are tall and cross the straight line near their axis
        a, b = p.start[:2], p.goal[:2]
        for ob in p.obstacles[:cfg.line_obstacles]:
            assert ob.kind == "cylinder" and ob.height == cfg.body_height_tall > p.z_max
            assert fs.segment_point_distance(a, b, ob.center[:2]) <= cfg.line_offset * ob.radius + 1e-9


def test_hard_config_blocks_the_straight_line_and_raises_the_lower_bound():
    for seed in range(3):
        easy, hard = generate(MapGenConfig(), seed), generate(HARD, seed)
        assert fs.path_length_lower_bound(easy) == pytest.approx(easy.straight_distance)
        assert fs.path_length_lower_bound(hard) > hard.straight_distance * 1.005


def test_planner_solves_generated_held_out_maps():
    for spec in ("generated/test/0", "generated/test/1"):
        r = plan(resolve_map(spec), "hamt_aisl_pso", seed=0)
        assert r.success, (spec, r.message)


def test_impossible_config_fails_clearly_within_its_attempt_budget():
    crowded = MapGenConfig(n_obstacles=60, cylinder_radius=(90.0, 100.0), hemisphere_radius=(90.0, 100.0),
                           max_attempts=3, placement_tries=50)
    with pytest.raises(MapGenerationError, match="no solvable map in 3 attempts .*no free place"):
        generate(crowded, 0)
    # a column across a 200 m wide strip, wider than the strip with its margin: never a way round
    walled = MapGenConfig(bounds_max=(1000.0, 200.0, 200.0), start_region=((20.0, 100.0), (20.0, 100.0)),
                          goal_region=((980.0, 100.0), (980.0, 100.0)), n_obstacles=1, line_obstacles=1,
                          line_offset=0.0, cylinder_radius=(96.0, 99.0), max_attempts=2)
    with pytest.raises(MapGenerationError, match="2 attempts .no route clearing the columns by the safety margin: 2"):
        generate(walled, 0)


@pytest.mark.parametrize("changes, match", [
    (dict(cylinder_fraction=1.5), "cylinder_fraction"),
    (dict(line_offset=1.0), "line_offset"),
    (dict(line_obstacles=30), "line_obstacles"),
    (dict(z_min=50.0, start_altitude=(15.0, 40.0)), "start_altitude"),
    (dict(cylinder_radius=(80.0, 40.0)), "cylinder_radius"),
    (dict(min_endpoint_distance=5.0), "safety_margin"),
    (dict(start_region=((0.0, 0.0),)), "start_region"),
])
def test_bad_config_names_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        MapGenConfig(**changes)


def test_config_from_dict_rejects_unknown_fields_and_converts_lists():
    cfg = config_from_dict({"cylinder_radius": [30, 50], "n_obstacles": 5})
    assert cfg.cylinder_radius == (30.0, 50.0) and cfg.n_obstacles == 5
    with pytest.raises(ValueError, match="unknown map generator field 'obstacles'.*n_obstacles"):
        config_from_dict({"obstacles": 3})


# --------------------------------------------------------------------------- split and resolver
def test_splits_are_disjoint_and_hold_out_the_bundled_search_maps():
    splits = load_splits().splits
    assert set(available_splits()) == {"train", "test"}
    train, test = splits["train"], splits["test"]
    assert not set(train.seeds) & set(test.seeds)
    assert train.count >= 50 and test.count >= 20
    assert {"baffles", "decoy", "ridge"} <= set(test.bundled) and not set(train.bundled) & set(test.bundled)
    assert list_maps("test")[:3] == ("baffles", "decoy", "ridge")
    assert list_maps("train") == tuple(f"generated/train/{i}" for i in range(train.count))
    with pytest.raises(ValueError, match="valid splits: test, train"):
        list_maps("validation")


def test_generated_split_maps_are_their_seeds_with_the_split_generator():
    splits = load_splits()
    for split, i in (("train", 0), ("test", 19)):
        p = resolve_map(f"generated/{split}/{i}")
        seed = splits.splits[split].first_seed + i
        assert p.name == f"generated/{split}/{i}"
        assert p.to_dict()["obstacles"] == generate(splits.generator, seed).to_dict()["obstacles"]
    assert resolve_map("gen:3").to_dict()["obstacles"] == generate(MapGenConfig(), 3).to_dict()["obstacles"]


def test_resolve_map_takes_names_and_paths(tmp_path):
    for name in available_maps():
        assert resolve_map(name).to_dict() == load_map(name).to_dict()
    assert resolve_map(str(maps_dir() / "ridge.yaml")).name == "ridge"
    data = load_map("small").to_dict()
    data["name"] = "mine"
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(data))
    assert resolve_map(str(path)).name == "mine"
    path.write_text(yaml.safe_dump({**data, "obstacles": [{"kind": "pyramid", "center": [1, 2, 0], "radius": 3}]}))
    with pytest.raises(ScenarioError, match="obstacles\\[0\\].kind"):
        resolve_map(str(path))


@pytest.mark.parametrize("spec, match", [
    ("nowhere", "unknown map 'nowhere'.*bundled maps: .*baffles"),
    ("generated/train/50", "index out of range.*0..49"),
    ("generated/dev/0", "unknown map split 'dev'"),
    ("missing.yaml", "not found"),
    ("  ", "empty map spec"),
])
def test_resolve_map_errors_say_what_is_valid(spec, match):
    with pytest.raises(ValueError, match=match):
        resolve_map(spec)


def test_resolve_map_says_what_a_path_that_is_no_map_file_is(tmp_path):
    """A directory, an unreadable file, binary data or YAML that is no map: each said as such
    (a directory was once reported as 'not found')."""
    with pytest.raises(ValueError, match=re.escape(f"map file '{tmp_path}' is a directory, not a scenario YAML file")):
        resolve_map(str(tmp_path))
    with pytest.raises(ValueError, match="is a directory"):
        resolve_map(f"{tmp_path}{os.sep}")
    with pytest.raises(ValueError, match="map file '/dev/null' is not a regular file"):
        resolve_map("/dev/null")
    # /proc/self/mem is a regular file whose first page cannot be read (EIO), even by root.
    with pytest.raises(ValueError, match="map file '/proc/self/mem' is not readable: Input/output error"):
        resolve_map("/proc/self/mem")
    binary = tmp_path / "noise.yaml"
    binary.write_bytes(bytes(range(128, 256)))
    with pytest.raises(ValueError, match="is not a valid map: not UTF-8 text"):
        resolve_map(str(binary))
    text = tmp_path / "notes.yaml"
    text.write_text("just a sentence\n")
    with pytest.raises(ScenarioError, match=re.escape(f"map file '{text}' is not a valid map: top level must be a mapping")):
        resolve_map(str(text))
    with pytest.raises(ValueError, match="not found"):
        resolve_map(str(tmp_path / "missing" / "map.yaml"))


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads a file whatever its mode")
def test_resolve_map_says_a_file_it_may_not_read_is_not_readable(tmp_path):
    path = tmp_path / "locked.yaml"
    path.write_text(yaml.safe_dump(load_map("small").to_dict()))
    path.chmod(0)
    with pytest.raises(ValueError, match="is not readable: Permission denied"):
        resolve_map(str(path))


def write_splits(tmp_path, body):
    path = tmp_path / "splits.yaml"
    path.write_text(yaml.safe_dump(body))
    return path


def test_load_splits_refuses_overlaps_and_unknown_names(tmp_path):
    shipped = yaml.safe_load(splits_path().read_text())
    body = {"splits": {"a": {"generated": {"first_seed": 0, "count": 10}},
                       "b": {"generated": {"first_seed": 9, "count": 5}}}}
    with pytest.raises(ValueError, match="seed ranges of splits 'a' \\(0-9\\) and 'b' \\(9-13\\) overlap"):
        load_splits(write_splits(tmp_path, body))
    body = {"splits": {"a": {"bundled": ["ridge"]}, "b": {"bundled": ["ridge"]}}}
    with pytest.raises(ValueError, match="'ridge' is in both splits"):
        load_splits(write_splits(tmp_path, body))
    body = {"splits": {"a": {"bundled": ["atlantis"]}}}
    with pytest.raises(ValueError, match="unknown map 'atlantis'"):
        load_splits(write_splits(tmp_path, body))
    body = {**shipped, "generator": {"line_obstacles": -1}}
    with pytest.raises(ValueError, match="generator: .*line_obstacles"):
        load_splits(write_splits(tmp_path, body))
