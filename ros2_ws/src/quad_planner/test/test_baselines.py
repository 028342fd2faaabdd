"""Conformance of every registered optimiser (the registry decides which run).

Each algorithm in ``OPTIMIZERS`` must follow the contract of
``quad_planner.optimizers.base`` on a generic objective, find the straight line
on the empty map, and give collision-free smoothed paths on the cluttered maps.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_planner.free_space import path_length_lower_bound
from quad_planner.optimizers import OPTIMIZERS, available, get_optimizer
from quad_planner.planning import plan
from quad_planner.problem import load_map, obstacle_clearance

NAMES = list(OPTIMIZERS)
#: Table 3 budgets (MaxIt / MaxGen, nPop / PopSize / nAnt).
PAPER_BUDGETS = {"pso": (50, 120), "damt_pso": (50, 120), "aisl_pso": (50, 150), "hamt_aisl_pso": (50, 180),
                 "ga": (50, 120), "aco": (50, 80)}
#: Smoothed length over the straight line on the empty map.  ACO samples
#: every variable from 9 levels and keeps small zigzags of the short segments
#: it prefers; measured 0.65-1.35 % over 8 seeds, so it gets a wider bound.
EMPTY_MAP_TOLERANCE = {"aco": 0.015}


class ShiftedSphere:
    """A generic box-bounded Objective whose optimum (0) lies off-centre."""

    def __init__(self, dim=6):
        self.dim = dim
        self.lower = np.full(dim, -5.0)
        self.upper = np.full(dim, 10.0)
        self.optimum = np.linspace(-2.0, 7.0, dim)
        self.nfev = 0

    def evaluate(self, X):
        X = np.atleast_2d(X)
        self.nfev += len(X)
        return np.sum((X - self.optimum) ** 2, axis=1)


@pytest.fixture(scope="module")
def maps():
    return {name: load_map(name) for name in ("empty", "small", "default", "baffles", "decoy", "ridge")}


def test_registry_lists_the_baselines_and_rejects_unknown_names():
    assert {"pso", "ga", "aco"} <= set(NAMES)
    assert set(NAMES) <= set(PAPER_BUDGETS)
    assert available() == tuple(NAMES)
    assert get_optimizer("PSO") is OPTIMIZERS["pso"]
    with pytest.raises(ValueError) as info:
        get_optimizer("simulated_annealing")
    for name in NAMES:
        assert name in str(info.value)


@pytest.mark.parametrize("name", NAMES)
def test_config_is_frozen_with_paper_budget(name):
    _, config_cls = OPTIMIZERS[name]
    cfg = config_cls()
    assert dataclasses.is_dataclass(cfg)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.max_iterations = 3
    assert (cfg.max_iterations, cfg.population_size) == PAPER_BUDGETS[name]


@pytest.mark.parametrize("name", NAMES)
def test_result_contract_on_a_generic_objective(name):
    minimize, config_cls = OPTIMIZERS[name]
    cfg = dataclasses.replace(config_cls(), max_iterations=30, population_size=40)
    obj = ShiftedSphere()
    res = minimize(obj, cfg, np.random.default_rng(5))
    assert res.success and isinstance(res.message, str) and res.message
    assert res.x.shape == (obj.dim,)
    assert np.all(res.x >= obj.lower) and np.all(res.x <= obj.upper)
    assert res.cost == pytest.approx(float(ShiftedSphere().evaluate(res.x)[0]))
    assert res.nit == cfg.max_iterations == len(res.convergence)
    assert np.all(np.diff(res.convergence) <= 0.0)
    assert res.convergence[-1] == pytest.approx(res.cost)
    assert res.nfev == obj.nfev
    assert isinstance(res.history, dict)
    # random search in this box has an expected cost of ~190; every method must do far better
    assert res.cost < 5.0


#: Registered optimisers known to break the evaluation budget of the base.py
#: contract; strict, so the marker has to go when the optimiser is fixed.
BUDGET_NAMES = NAMES


class CountingSphere(ShiftedSphere):
    """ShiftedSphere that also records the costs of every batch."""

    def __init__(self, dim=6):
        super().__init__(dim)
        self.batches = []

    def evaluate(self, X):
        cost = super().evaluate(X)
        self.batches.append(cost.copy())
        return cost


@pytest.mark.parametrize("name", BUDGET_NAMES)
@pytest.mark.parametrize("iterations", [1, 2, 7, 50])
def test_nfev_is_population_times_iterations(name, iterations):
    """base.py: the initial population is iteration 0, so the budget is exactly nPop * MaxIt."""
    minimize, config_cls = OPTIMIZERS[name]
    cfg = dataclasses.replace(config_cls(), max_iterations=iterations, population_size=12)
    obj = CountingSphere()
    res = minimize(obj, cfg, np.random.default_rng(2))
    assert res.nfev == obj.nfev == sum(len(c) for c in obj.batches) == 12 * iterations
    assert res.nit == iterations and len(res.convergence) == iterations
    # iteration 0 is the initial population: its entry is that batch's best
    assert res.convergence[0] == obj.batches[0].min()
    assert res.convergence[-1] == pytest.approx(res.cost)


@pytest.mark.parametrize("name", BUDGET_NAMES)
def test_paper_budget_on_the_real_cost(name, maps):
    """The real objective counts every evaluation: nfev == nPop * MaxIt per optimiser run."""
    _, config_cls = OPTIMIZERS[name]
    cfg = config_cls()
    r = plan(maps["small"], name, seed=1)
    assert r.success, r.message
    assert r.nfev == cfg.population_size * cfg.max_iterations * r.attempts
    assert len(r.convergence) == cfg.max_iterations


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_result(name):
    minimize, config_cls = OPTIMIZERS[name]
    cfg = dataclasses.replace(config_cls(), max_iterations=10, population_size=20)
    a = minimize(ShiftedSphere(), cfg, np.random.default_rng(8))
    b = minimize(ShiftedSphere(), cfg, np.random.default_rng(8))
    c = minimize(ShiftedSphere(), cfg, np.random.default_rng(9))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.convergence, b.convergence)
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("name", NAMES)
def test_straight_line_on_the_empty_map(name, maps):
    p = maps["empty"]
    tol = EMPTY_MAP_TOLERANCE.get(name, 0.01)
    for seed in (0, 1, 2):
        r = plan(p, name, seed=seed)
        assert r.success, r.message
        assert p.straight_distance <= r.length * (1 + 1e-9) <= p.straight_distance * (1 + tol) * (1 + 1e-9), \
            (seed, r.length / p.straight_distance)


def assert_collision_free(problem, result):
    assert result.success, result.message
    pts = result.path
    assert obstacle_clearance(problem, pts[:-1], pts[1:]).min() >= 0.0
    assert result.min_clearance >= 0.0


@pytest.mark.parametrize("name", NAMES)
def test_collision_free_on_the_small_map(name, maps):
    for seed in (0, 1, 2):
        assert_collision_free(maps["small"], plan(maps["small"], name, seed=seed))


@pytest.mark.parametrize("map_name", ["default", "baffles", "decoy", "ridge"])
@pytest.mark.parametrize("name", NAMES)
def test_collision_free_and_no_shorter_than_geometry_allows(name, map_name, maps):
    """Paper-scale maps: a collision-free path, at least as long as the geometric lower bound.

    The bound (quad_planner.free_space.path_length_lower_bound) holds for every
    collision-free path: the straight line on the default map, whose obstacles
    can all be flown over, and the planar shortest route around the columns
    that reach above the ceiling (combined with the climb) on baffles, decoy and ridge.
    """
    p = maps[map_name]
    r = plan(p, name, seed=0)
    assert_collision_free(p, r)
    bound = path_length_lower_bound(p)
    assert bound * (1 - 1e-9) <= r.length < 2.0 * p.straight_distance
