"""Maps, obstacles, scenario files, validation codes and the exact distance geometry."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from quad_planner.problem import (
    OBSTACLE_KINDS,
    ErrorCode,
    Hill,
    Obstacle,
    PlanningError,
    PlanningProblem,
    ScenarioError,
    Terrain,
    available_maps,
    default_problem,
    load_map,
    load_scenario,
    obstacle_clearance,
    point_clearance,
    problem_from_dict,
    segment_segment_distance,
    segment_vertical_distance,
    validate,
)

SRV = Path(__file__).resolve().parents[2] / "quad_msgs" / "srv" / "PlanPath.srv"


def one_obstacle_problem(**changes):
    base = dict(
        start=[0.0, 0.0, 10.0], goal=[200.0, 0.0, 10.0], bounds_min=[-100.0, -100.0, 0.0],
        bounds_max=[300.0, 100.0, 100.0], obstacles=(Obstacle("cylinder", [100.0, 0.0, 0.0], 20.0, 30.0),),
        safety_margin=5.0, n_waypoints=6,
    )
    base.update(changes)
    return PlanningProblem(**base)


def code_of(problem, **kw):
    with pytest.raises(PlanningError) as info:
        validate(problem, **kw)
    return info.value.code


# --------------------------------------------------------------------------- maps
def test_bundled_maps_exist_and_validate():
    names = available_maps()
    for name in ("default", "empty", "small", "hills"):
        assert name in names
        validate(load_map(name))


def test_default_map_is_paper_scale_and_cluttered():
    p = default_problem()
    assert p.name == "default"
    assert np.allclose(p.bounds_max - p.bounds_min, [1000.0, 1000.0, 200.0])
    assert p.n_waypoints == 12
    assert 15 <= len(p.obstacles) <= 25
    assert {ob.kind for ob in p.obstacles} == {"hemisphere", "cylinder"}
    assert all(40.0 <= ob.radius <= 120.0 for ob in p.obstacles)
    # The straight line must be blocked, by more than one obstacle.
    assert (obstacle_clearance(p, p.start, p.goal) < 0).sum() >= 2
    assert 800.0 < p.straight_distance < 1000.0
    # start and goal near opposite corners
    assert np.all(p.start[:2] < 200.0) and np.all(p.goal[:2] > 700.0)


def test_unknown_map_lists_valid_names():
    with pytest.raises(ValueError, match="default"):
        load_map("no_such_map")


@pytest.mark.skipif(not SRV.exists(), reason="quad_msgs not next to quad_planner")
def test_error_codes_match_the_service_definition():
    constants = dict(re.findall(r"^uint8\s+([A-Z_]+)\s*=\s*(\d+)", SRV.read_text(), flags=re.M))
    assert constants, "no constants parsed"
    assert {k: int(v) for k, v in constants.items()} == {c.name: c.value for c in ErrorCode}


# ---------------------------------------------------------------------- obstacles
def test_obstacle_kinds_and_type_codes():
    for code, kind in enumerate(OBSTACLE_KINDS):
        ob = Obstacle.from_type_code(code, [1, 2, 0], 5.0, 7.0)
        assert ob.kind == kind and ob.type_code == code
    assert Obstacle("hemisphere", [0, 0, 0], 5.0, 99.0).height == 0.0
    with pytest.raises(ValueError, match="hemisphere, cylinder"):
        Obstacle("cone", [0, 0, 0], 5.0)
    with pytest.raises(ValueError, match="0 \\(hemisphere\\)"):
        Obstacle.from_type_code(7, [0, 0, 0], 5.0)


def test_point_clearance_hemisphere_and_dome_cylinder():
    hemi = one_obstacle_problem(obstacles=(Obstacle("hemisphere", [0, 0, 0], 10.0),))
    assert point_clearance(hemi, [0.0, 0.0, 15.0]) == pytest.approx(5.0)
    assert point_clearance(hemi, [6.0, 8.0, 0.0]) == pytest.approx(0.0)
    assert point_clearance(hemi, [3.0, 4.0, 0.0]) == pytest.approx(-5.0)
    cyl = one_obstacle_problem(obstacles=(Obstacle("cylinder", [0, 0, 0], 10.0, 30.0),))
    assert point_clearance(cyl, [13.0, 0.0, 15.0]) == pytest.approx(3.0)  # beside the body
    assert point_clearance(cyl, [0.0, 0.0, 42.0]) == pytest.approx(2.0)  # above the dome
    assert point_clearance(cyl, [0.0, 0.0, 35.0]) == pytest.approx(-5.0)  # inside the dome
    # 45 degrees up the dome from its centre, 4 m outside
    p = np.array([14.0 / math.sqrt(2), 0.0, 30.0 + 14.0 / math.sqrt(2)])
    assert point_clearance(cyl, p) == pytest.approx(4.0)


def test_segment_clearance_sees_obstacles_between_waypoints():
    p = one_obstacle_problem()
    # Both ends far outside, the middle crosses the cylinder axis.
    clear = obstacle_clearance(p, np.array([0.0, 0.0, 10.0]), np.array([200.0, 0.0, 10.0]))
    assert clear[0] == pytest.approx(-20.0)
    # Passing beside at 25 m from the axis: 5 m clearance.
    clear = obstacle_clearance(p, np.array([0.0, 25.0, 10.0]), np.array([200.0, 25.0, 10.0]))
    assert clear[0] == pytest.approx(5.0)
    # Passing over the dome top (30 + 20 = 50 m) at 57 m.
    clear = obstacle_clearance(p, np.array([0.0, 0.0, 57.0]), np.array([200.0, 0.0, 57.0]))
    assert clear[0] == pytest.approx(7.0)


def test_segment_distances_match_brute_force():
    rng = np.random.default_rng(4)
    n = 400
    p0, p1 = rng.uniform(-50, 50, (n, 3)), rng.uniform(-50, 50, (n, 3))
    p1[:20] = p0[:20]  # degenerate path segments
    p1[20:40, 2] = p0[20:40, 2]  # horizontal ones
    cx, cy = rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
    z0 = rng.uniform(-20, 0, n)
    z1 = z0 + rng.uniform(0, 40, n)
    z1[:30] = z0[:30]  # hemisphere cores (points)
    fast = segment_vertical_distance(p0, p1, cx, cy, z0, z1)
    general = segment_segment_distance(p0, p1, np.c_[cx, cy, z0], np.c_[cx, cy, z1])
    np.testing.assert_allclose(fast, general, atol=1e-9)
    s = np.linspace(0.0, 1.0, 4001)
    pts = p0[:, None, :] + s[None, :, None] * (p1 - p0)[:, None, :]
    zc = np.clip(pts[..., 2], z0[:, None], z1[:, None])
    brute = np.sqrt((pts[..., 0] - cx[:, None]) ** 2 + (pts[..., 1] - cy[:, None]) ** 2
                    + (pts[..., 2] - zc) ** 2).min(axis=1)
    # Sampling can only overestimate the true minimum, by at most a few mm here.
    assert np.all(brute >= fast - 1e-9)
    assert np.all(brute - fast < 5e-3)


# --------------------------------------------------------------------- validation
@pytest.mark.parametrize("field,value", [
    ("start", [np.nan, 0.0, 10.0]), ("goal", [200.0, np.inf, 10.0]), ("bounds_min", [np.nan, 0, 0]),
])
def test_non_finite_inputs_are_invalid(field, value):
    assert code_of(one_obstacle_problem(**{field: value})) == ErrorCode.INVALID_REQUEST


@pytest.mark.parametrize("changes", [
    dict(goal=[0.0, 0.0, 10.0]),  # start == goal
    dict(bounds_min=[300.0, -100.0, 0.0]),  # min >= max
    dict(z_min=50.0, z_max=40.0),
    dict(z_max=500.0),  # above the box
    dict(safety_margin=-1.0),
    dict(max_turn_angle=0.0),
    dict(max_climb_angle=math.pi / 2),
    dict(n_waypoints=2),
    dict(obstacles=(Obstacle("cylinder", [100.0, 50.0, 0.0], -3.0, 5.0),)),
    dict(obstacles=(Obstacle("cylinder", [100.0, 50.0, 0.0], 3.0, -5.0),)),
    dict(weight_length=0.0),
])
def test_bad_parameters_are_invalid(changes):
    assert code_of(one_obstacle_problem(**changes)) == ErrorCode.INVALID_REQUEST


def test_wrong_shape_is_invalid():
    with pytest.raises(PlanningError) as info:
        one_obstacle_problem(start=[0.0, 0.0])
    assert info.value.code == ErrorCode.INVALID_REQUEST


@pytest.mark.parametrize("changes,code", [
    (dict(start=[-150.0, 0.0, 10.0]), ErrorCode.START_OUT_OF_BOUNDS),
    (dict(start=[0.0, 0.0, 95.0], z_max=90.0), ErrorCode.START_OUT_OF_BOUNDS),  # above the ceiling
    (dict(goal=[200.0, 0.0, 1.0], z_min=2.0), ErrorCode.GOAL_OUT_OF_BOUNDS),  # below the floor
    (dict(goal=[350.0, 0.0, 10.0]), ErrorCode.GOAL_OUT_OF_BOUNDS),
    (dict(start=[100.0, 5.0, 10.0]), ErrorCode.START_OCCUPIED),  # inside the cylinder
    (dict(start=[100.0, 23.0, 10.0]), ErrorCode.START_OCCUPIED),  # inside the 5 m margin only
    (dict(goal=[100.0, 0.0, 45.0]), ErrorCode.GOAL_OCCUPIED),  # inside the dome
    (dict(terrain=Terrain((Hill(0.0, 0.0, 8.0, 20.0),))), ErrorCode.START_OCCUPIED),  # 2 m above a hill
])
def test_start_and_goal_checks(changes, code):
    assert code_of(one_obstacle_problem(**changes)) == code


def test_margin_boundary_is_accepted():
    validate(one_obstacle_problem(start=[100.0, 25.5, 10.0]))  # 5.5 m clearance > 5 m margin


def test_empty_map_only_rejected_when_obstacles_required():
    p = one_obstacle_problem(obstacles=())
    validate(p)
    assert code_of(p, require_obstacles=True) == ErrorCode.EMPTY_MAP


def test_planning_error_carries_code_and_message():
    err = PlanningError(3, "goal blocked")
    assert err.code is ErrorCode.GOAL_OCCUPIED and err.message == "goal blocked"
    assert "GOAL_OCCUPIED" in str(err)


# ----------------------------------------------------------------- scenario files
def write(tmp_path, data):
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_scenario_round_trip(tmp_path):
    p = load_map("hills")
    q = load_scenario(write(tmp_path, p.to_dict()))
    for key in ("start", "goal", "bounds_min", "bounds_max"):
        np.testing.assert_allclose(getattr(q, key), getattr(p, key))
    for key in ("z_min", "z_max", "safety_margin", "max_turn_angle", "max_climb_angle", "n_waypoints"):
        assert getattr(q, key) == pytest.approx(getattr(p, key))
    assert [ob.to_dict() for ob in q.obstacles] == [ob.to_dict() for ob in p.obstacles]
    assert q.terrain.hills == p.terrain.hills


def test_angles_in_yaml_are_degrees():
    p = problem_from_dict({"start": [0, 0, 5], "goal": [10, 0, 5], "max_turn_angle_deg": 30})
    assert p.max_turn_angle == pytest.approx(math.radians(30))


@pytest.mark.parametrize("data,field", [
    ({"goal": [1, 2, 3]}, "start"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "colour": "red"}, "colour"),
    ({"start": [0, 0], "goal": [10, 0, 5]}, "start"),
    ({"start": [0, 0, 5], "goal": [10, 0, "x"]}, "goal[2]"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "obstacles": [{"kind": "cylinder", "center": [1, 1, 0], "radius": 2}]},
     "obstacles[0].height"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "obstacles": [{"kind": "hemisphere", "center": [1, 1, 0], "radius": 0}]},
     "obstacles[0].radius"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "obstacles": [{"kind": "box", "center": [1, 1, 0], "radius": 1}]},
     "obstacles[0].kind"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "terrain": {"hills": [{"x": 0, "y": 0, "height": 1}]}},
     "terrain.hills[0].sigma"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "n_waypoints": 7.5}, "n_waypoints"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "best_known": {"cost": 1.1}}, "best_known.length"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "best_known": {"cost": -1.0, "length": 12.0}}, "best_known.cost"),
    ({"start": [0, 0, 5], "goal": [10, 0, 5], "best_known": {"cost": 1.1, "length": 12.0, "by": "me"}},
     "best_known.by"),
])
def test_scenario_errors_name_the_field(tmp_path, data, field):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, data))
    assert f"'{field}" in str(info.value)


def test_load_scenario_validates(tmp_path):
    data = load_map("small").to_dict()
    data["start"] = list(data["obstacles"][0]["center"][:2]) + [5.0]
    with pytest.raises(PlanningError) as info:
        load_scenario(write(tmp_path, data))
    assert info.value.code == ErrorCode.START_OCCUPIED
    assert load_scenario(write(tmp_path, data), validate_problem=False).name == "small"


def test_problem_is_frozen_and_replace_works():
    p = load_map("small")
    with pytest.raises(Exception):
        p.safety_margin = 1.0
    with pytest.raises(ValueError):
        p.start[0] = 3.0  # read-only array
    q = p.replace(goal=[150.0, 190.0, 10.0])
    assert q.goal[1] == 190.0 and p.goal[1] == 180.0


def test_best_known_record_loads_round_trips_and_goes_with_a_changed_problem(tmp_path):
    p = load_map("baffles")
    assert p.best_known.cost > 1.0 and p.best_known.length > p.straight_distance
    assert "bench/best_known.py" in p.best_known.how
    q = load_scenario(write(tmp_path, p.to_dict()))
    assert q.best_known == p.best_known
    # a record describes exactly this problem: renaming keeps it, any other change drops it
    assert p.replace(name="copy").best_known == p.best_known
    assert p.replace(start=[60.0, 471.0, 25.0]).best_known is None
    assert p.replace(obstacles=()).best_known is None
    assert "best_known" not in load_map("default").to_dict()
