"""plan(): result values, error codes, budgets, determinism, the smoothed-path check and repair."""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from quad_planner.cost import PathCost
from quad_planner.optimizers import OPTIMIZERS, pso
from quad_planner.optimizers.base import OptimizerResult
from quad_planner.planning import (
    MAX_ITERATIONS_CAP,
    POPULATION_CAP,
    PlannerOptions,
    PlanResult,
    check_path,
    make_config,
    plan,
)
from quad_planner.problem import ErrorCode, Obstacle, PlanningProblem, load_map, obstacle_clearance
from quad_planner.smoothing import smooth_path

FAST = {"max_iterations": 30, "population_size": 40}
CORE_MODULES = ["quad_planner", "quad_planner.problem", "quad_planner.encoding", "quad_planner.cost",
                "quad_planner.smoothing", "quad_planner.planning", "quad_planner.optimizers",
                "quad_planner.optimizers.base", "quad_planner.optimizers.pso", "quad_planner.optimizers.ga",
                "quad_planner.optimizers.aco"]


@pytest.fixture(scope="module")
def small():
    return load_map("small")


@pytest.fixture(scope="module")
def small_result(small):
    return plan(small, "pso", config=FAST, seed=3)


def independent_clearance(problem, path):
    """Clearance of the published samples' chords, recomputed without the planner's check."""
    pts = np.asarray(path)
    return float(obstacle_clearance(problem, pts[:-1], pts[1:]).min())


# ------------------------------------------------------------------- success path
def test_successful_result_fields(small, small_result):
    r = small_result
    assert isinstance(r, PlanResult)
    assert r.success and r.error_code == ErrorCode.SUCCESS and r.algorithm == "pso" and r.seed == 3
    assert r.path.shape == (200, 3)
    assert r.waypoints.shape == (small.n_waypoints, 3)
    np.testing.assert_allclose(r.path[0], small.start, atol=1e-9)
    np.testing.assert_allclose(r.path[-1], small.goal, atol=1e-9)
    np.testing.assert_allclose(r.waypoints[[0, -1]], [small.start, small.goal])
    assert r.min_clearance >= 0.0
    assert independent_clearance(small, r.path) >= r.min_clearance - 1e-6
    # r.length comes from the dense check samples; the 200 chords are a hair shorter
    assert r.length == pytest.approx(np.linalg.norm(np.diff(r.path, axis=0), axis=1).sum(), rel=1e-3)
    assert r.length >= small.straight_distance
    assert r.max_curvature > 0 and math.isfinite(r.max_curvature)
    assert len(r.convergence) == FAST["max_iterations"] and r.nit == FAST["max_iterations"] * r.attempts
    assert np.all(np.diff(r.convergence) <= 0) and r.convergence[-1] == pytest.approx(r.cost)
    # base.py contract: the initial population is iteration 0
    assert r.nfev == FAST["population_size"] * FAST["max_iterations"] * r.attempts
    assert r.planning_time > 0
    assert r.to_dict()["error_name"] == "SUCCESS"


def test_smoothed_path_is_inside_limits(small, small_result):
    p = small_result.path
    assert np.all(p[:, 2] >= small.z_min - 1e-3) and np.all(p[:, 2] <= small.z_max + 1e-3)
    assert np.all(p[:, :2] >= small.bounds_min[:2] - 1e-3) and np.all(p[:, :2] <= small.bounds_max[:2] + 1e-3)


def test_same_seed_same_path_other_seed_other_path(small, small_result):
    again = plan(small, "pso", config=FAST, seed=3)
    np.testing.assert_array_equal(again.path, small_result.path)
    np.testing.assert_array_equal(again.waypoints, small_result.waypoints)
    assert again.cost == small_result.cost
    other = plan(small, "pso", config=FAST, seed=4)
    assert not np.array_equal(other.path, small_result.path)


def test_rng_and_seed_inputs():
    p = load_map("empty")
    a = plan(p, "pso", config=FAST, rng=np.random.default_rng(11))
    b = plan(p, "pso", config=FAST, seed=11)
    assert a.seed is None and b.seed == 11
    np.testing.assert_array_equal(a.path, b.path)
    assert plan(p, "pso", config=FAST).seed == 0
    with pytest.raises(ValueError):
        plan(p, "pso", rng=np.random.default_rng(1), seed=1)


def test_default_algorithm_and_empty_name_are_hamt(small):
    if "hamt_aisl_pso" not in OPTIMIZERS:
        pytest.skip("hamt_aisl_pso not registered yet")
    r = plan(small, "", config=FAST, seed=0)
    assert r.algorithm == "hamt_aisl_pso" and r.success


# ------------------------------------------------------------------ error values
def test_unknown_algorithm_is_a_value_listing_names(small):
    r = plan(small, "dijkstra")
    assert not r.success and r.error_code == ErrorCode.UNKNOWN_ALGORITHM
    for name in OPTIMIZERS:
        assert name in r.message
    assert r.path.shape == (0, 3)


@pytest.mark.parametrize("changes,code", [
    (dict(start=[np.nan, 0.0, 5.0]), ErrorCode.INVALID_REQUEST),
    (dict(start=[70.0, 75.0, 5.0]), ErrorCode.START_OCCUPIED),
    (dict(goal=[250.0, 180.0, 12.0]), ErrorCode.GOAL_OUT_OF_BOUNDS),
])
def test_validation_failures_are_values(small, changes, code):
    r = plan(small.replace(**changes), "pso", config=FAST)
    assert not r.success and r.error_code == code and r.message


def test_empty_override_map(small):
    empty = small.replace(obstacles=())
    assert plan(empty, "pso", config=FAST, options=PlannerOptions(require_obstacles=True)).error_code \
        == ErrorCode.EMPTY_MAP
    assert plan(empty, "pso", config=FAST).success


def test_budget_caps_and_overrides():
    cfg = make_config("pso", max_iterations=7, population_size=9)
    assert (cfg.max_iterations, cfg.population_size) == (7, 9)
    assert make_config("pso") == pso.Config()
    assert make_config("pso", {"c1": 2.0}).c1 == 2.0
    for kw in (dict(max_iterations=MAX_ITERATIONS_CAP + 1), dict(population_size=POPULATION_CAP + 1)):
        r = plan(load_map("small"), "pso", config=dict(kw))
        assert r.error_code == ErrorCode.BUDGET_EXCEEDED, kw
    assert plan(load_map("small"), "pso", config={"max_iterations": 0}).error_code == ErrorCode.INVALID_REQUEST
    assert plan(load_map("small"), "pso", config={"speed": 3}).error_code == ErrorCode.INVALID_REQUEST
    assert plan(load_map("small"), "pso", config=42).error_code == ErrorCode.INVALID_REQUEST


# ------------------------------------------------- smoothed-path check and repair
CORNER = np.sqrt(0.5)
CORNER_PATH = np.array([[0, 0, 20], [50, 0, 20], [100, 0, 20], [100 + 50 * CORNER, 50 * CORNER, 20],
                        [100 + 100 * CORNER, 100 * CORNER, 20], [100 + 150 * CORNER, 150 * CORNER, 20]], float)


def corner_problem():
    """A feasible polyline (2.5 m clear of a thin post) whose 6-point spline bulges into the post."""
    return PlanningProblem(start=CORNER_PATH[0], goal=CORNER_PATH[-1], bounds_min=[-50, -50, 0],
                           bounds_max=[300, 200, 60], n_waypoints=6, safety_margin=1.0,
                           max_turn_angle=math.radians(60),
                           obstacles=(Obstacle("cylinder", [19.6, 5.5, 0.0], 3.0, 40.0),))


@dataclasses.dataclass(frozen=True)
class FixedConfig:
    max_iterations: int = 1
    population_size: int = 2


def fixed_optimizer(waypoints):
    """An 'optimiser' that always answers the given polyline (to drive plan()'s checks)."""

    def minimize(objective, config, rng):
        x = objective.encoding.encode(waypoints)
        cost = float(objective.evaluate(x[None])[0])
        return OptimizerResult(x=x, cost=cost, convergence=np.array([cost]), nfev=1, nit=1, success=True,
                               message="fixed")

    return minimize, FixedConfig


def test_check_path_flags_a_cutting_spline():
    p = corner_problem()
    assert PathCost(p).terms(CORNER_PATH).feasible[0]
    check = check_path(p, smooth_path(CORNER_PATH))
    assert not check.ok and check.min_clearance < 0 and "obstacles[0]" in check.reason


def test_cutting_spline_is_repaired_never_returned(monkeypatch):
    monkeypatch.setitem(OPTIMIZERS, "fixed", fixed_optimizer(CORNER_PATH))
    p = corner_problem()
    no_repair = plan(p, "fixed", options=PlannerOptions(max_repairs=0, max_attempts=2))
    assert not no_repair.success and no_repair.error_code == ErrorCode.NO_VALID_PATH
    assert no_repair.min_clearance < 0 and no_repair.attempts == 2
    repaired = plan(p, "fixed")
    assert repaired.success and repaired.repairs >= 1 and repaired.min_clearance >= 0
    assert independent_clearance(p, repaired.path) >= 0
    np.testing.assert_allclose(repaired.waypoints, CORNER_PATH, atol=1e-9)


def test_infeasible_optimum_is_no_valid_path(monkeypatch):
    p = load_map("small")
    straight = p.start + np.linspace(0, 1, p.n_waypoints)[:, None] * (p.goal - p.start)
    monkeypatch.setitem(OPTIMIZERS, "fixed", fixed_optimizer(straight))
    r = plan(p, "fixed", options=PlannerOptions(max_attempts=3))
    assert not r.success and r.error_code == ErrorCode.NO_VALID_PATH
    assert r.attempts == 3 and "infeasible" in r.message


def test_required_clearance_option(small, small_result):
    strict = plan(small, "pso", config=FAST, seed=3,
                  options=PlannerOptions(required_clearance=small_result.min_clearance + 50.0, max_attempts=1))
    assert not strict.success and strict.error_code == ErrorCode.NO_VALID_PATH


# ------------------------------------------------------------------ pure core
def test_core_imports_without_rclpy():
    # A fresh interpreter, so no test module's imports leak in; mapping
    # 'rclpy' to None makes any 'import rclpy' raise ImportError.
    code = ("import sys, importlib; sys.modules['rclpy'] = None; "
            "[importlib.import_module(m) for m in sys.argv[1:]]; "
            "from quad_planner.optimizers import OPTIMIZERS; print(sorted(OPTIMIZERS))")
    out = subprocess.run([sys.executable, "-c", code, *CORE_MODULES], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    for name in ("pso", "ga", "aco"):
        assert name in out.stdout
