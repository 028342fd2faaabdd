"""Spherical encoding and the vectorised path cost (eqs. 18-20)."""
from __future__ import annotations


import numpy as np
import pytest

from quad_planner.cost import PathCost
from quad_planner.encoding import SphericalEncoding, wrap_angle
from quad_planner.optimizers.base import Objective
from quad_planner.problem import Hill, Obstacle, PlanningProblem, Terrain, load_map


def corridor(obstacles=(), **changes):
    """A 200 m straight-line problem along +x with room on every side."""
    base = dict(start=[0.0, 0.0, 20.0], goal=[200.0, 0.0, 20.0], bounds_min=[-100.0, -150.0, 0.0],
                bounds_max=[300.0, 150.0, 100.0], obstacles=tuple(obstacles), n_waypoints=6, safety_margin=10.0)
    base.update(changes)
    return PlanningProblem(**base)


def random_rows(obj, n, seed=0):
    rng = np.random.default_rng(seed)
    return obj.lower + rng.random((n, obj.dim)) * (obj.upper - obj.lower)


def rows_near(obj, x, n, scale, seed=0):
    """Rows scattered around ``x`` by ``scale`` of the box width (clipped to the box)."""
    rng = np.random.default_rng(seed)
    X = x + scale * rng.standard_normal((n, obj.dim)) * (obj.upper - obj.lower)
    return np.clip(X, obj.lower, obj.upper)


@pytest.fixture(scope="module")
def default_optimum():
    """A feasible decision vector on the default map (a short standard-PSO run)."""
    from quad_planner.optimizers import pso

    obj = PathCost(load_map("default"))
    res = pso.minimize(obj, pso.Config(max_iterations=25, population_size=60), np.random.default_rng(1))
    assert res.cost < obj.penalty
    return res.x


# ---------------------------------------------------------------------- encoding
def test_dimension_and_bounds():
    p = load_map("default")
    enc = SphericalEncoding(p)
    assert enc.dim == 3 * (p.n_waypoints - 2) == 30
    lo, hi = enc.lower.reshape(-1, 3), enc.upper.reshape(-1, 3)
    assert np.all(lo[:, 0] > 0) and np.all(hi[:, 0] > lo[:, 0])
    assert hi[0, 1] == pytest.approx(p.max_initial_heading)
    np.testing.assert_allclose(hi[1:, 1], p.max_turn_angle)
    np.testing.assert_allclose(hi[:, 2], p.max_climb_angle)
    np.testing.assert_allclose(lo, -hi * np.array([0, 1, 1]) + lo * np.array([1, 0, 0]))


def test_decoded_polylines_respect_the_limits():
    p = load_map("default")
    enc = SphericalEncoding(p)
    X = random_rows(enc, 64)
    W = enc.decode(X)
    assert W.shape == (64, p.n_waypoints, 3)
    np.testing.assert_allclose(W[:, 0], np.broadcast_to(p.start, (64, 3)))
    np.testing.assert_allclose(W[:, -1], np.broadcast_to(p.goal, (64, 3)))
    seg = np.diff(W[:, :-1], axis=1)  # free segments only
    np.testing.assert_allclose(np.linalg.norm(seg, axis=-1), X[:, 0::3])
    climb = np.arctan2(seg[..., 2], np.hypot(seg[..., 0], seg[..., 1]))
    assert np.all(np.abs(climb) <= p.max_climb_angle + 1e-9)
    heading = np.arctan2(seg[..., 1], seg[..., 0])
    assert np.all(np.abs(wrap_angle(np.diff(heading, axis=1))) <= p.max_turn_angle + 1e-9)
    first = wrap_angle(heading[:, 0] - enc.reference_heading)
    assert np.all(np.abs(first) <= p.max_initial_heading + 1e-9)


def test_encode_inverts_decode():
    enc = SphericalEncoding(load_map("default"))
    X = random_rows(enc, 10, seed=2)
    for x in X:
        np.testing.assert_allclose(enc.encode(enc.decode(x)), x, atol=1e-9)


def test_straight_line_is_representable():
    p = load_map("default")
    enc = SphericalEncoding(p)
    W = enc.decode(enc.straight_line())
    direction = (p.goal - p.start) / p.straight_distance
    offsets = W - p.start
    np.testing.assert_allclose(np.cross(offsets, direction), 0.0, atol=1e-9)
    assert np.linalg.norm(np.diff(W, axis=0), axis=1).sum() == pytest.approx(p.straight_distance)


# -------------------------------------------------------------------------- cost
def test_path_cost_is_an_objective_and_counts_evaluations():
    obj = PathCost(load_map("small"))
    assert isinstance(obj, Objective)
    obj.evaluate(random_rows(obj, 7))
    obj.evaluate(random_rows(obj, 5)[0])
    assert obj.nfev == 8


def test_vectorised_evaluation_equals_row_by_row():
    for name in ("default", "hills"):
        obj = PathCost(load_map(name))
        X = np.concatenate([random_rows(obj, 20, seed=5),
                            rows_near(obj, obj.encoding.straight_line(), 20, 0.02, seed=5)])
        batch = obj.evaluate(X)
        rows = np.array([obj.evaluate(x[None])[0] for x in X])
        np.testing.assert_array_equal(batch, rows)
        assert np.all(np.isfinite(batch))


def test_empty_map_cost_is_the_length_ratio():
    p = load_map("empty")
    obj = PathCost(p)
    assert obj.evaluate(obj.encoding.straight_line())[0] == pytest.approx(p.weight_length)
    terms = obj.terms(obj.decode(rows_near(obj, obj.encoding.straight_line(), 30, 0.05)))
    feasible = terms.feasible
    assert feasible.sum() > 5
    np.testing.assert_allclose(terms.cost[feasible], p.weight_length * terms.length[feasible] / p.straight_distance)


def test_collisions_dominate_every_feasible_cost(default_optimum):
    obj = PathCost(load_map("default"))
    X = np.concatenate([rows_near(obj, default_optimum, 300, 0.01, seed=9), random_rows(obj, 100, seed=9)])
    terms = obj.terms(obj.decode(X))
    assert terms.feasible.sum() > 20 and (~terms.feasible).sum() > 20
    assert terms.cost[terms.feasible].max() < obj.penalty <= terms.cost[~terms.feasible].min()
    # The straight line crosses four obstacles.
    straight = obj.terms(obj.decode(obj.encoding.straight_line()))
    assert not straight.feasible[0] and straight.min_clearance[0] < 0
    assert straight.cost[0] > obj.penalty


def test_threat_grows_inside_the_margin_and_penalty_with_depth():
    ob = Obstacle("cylinder", [100.0, 0.0, 0.0], 20.0, 60.0)
    obj = PathCost(corridor([ob]))
    costs = []
    # Polylines passing the cylinder at lateral offsets y: clearance = y - 20 m.
    offsets = [45.0, 30.0, 27.0, 22.0, 15.0, 5.0]
    for y in offsets:
        W = np.array([[0, 0, 20], [50, y, 20], [100, y, 20], [150, y, 20], [175, y / 2, 20], [200, 0, 20]], float)
        costs.append(obj.terms(W))
    length_term = [t.length[0] / 200.0 for t in costs]
    threat = [t.threat[0] for t in costs]
    assert threat[0] == 0.0 and threat[1] == 0.0  # clearance 25 and 10 m: outside the margin
    assert threat[2] == pytest.approx(((10 - 7) / 10) ** 2)
    assert threat[3] == pytest.approx(((10 - 2) / 10) ** 2)
    assert all(t.feasible[0] for t in costs[:4]) and not any(t.feasible[0] for t in costs[4:])
    assert costs[2].cost[0] == pytest.approx(length_term[2] + threat[2])
    # deeper inside costs more
    assert costs[5].violation[0] > costs[4].violation[0] > 0
    assert costs[5].cost[0] > costs[4].cost[0] > obj.penalty


def test_segments_are_checked_between_waypoints():
    # Waypoints on both sides of a thin obstacle, none inside: still a collision.
    ob = Obstacle("hemisphere", [100.0, 0.0, 0.0], 30.0)
    obj = PathCost(corridor([ob]))
    W = np.array([[0, 0, 20], [40, 0, 20], [60, 0, 20], [140, 0, 20], [160, 0, 20], [200, 0, 20]], float)
    assert np.all(np.linalg.norm(W - ob.center, axis=1) > 30.0)
    terms = obj.terms(W)
    assert not terms.feasible[0] and terms.min_clearance[0] == pytest.approx(np.hypot(0, 20) - 30.0)


def test_closing_segment_turn_and_climb_limits():
    obj = PathCost(corridor())
    # overshooting the goal: the closing segment turns back by 180 degrees
    back = np.array([[0, 0, 20], [60, 0, 20], [120, 0, 20], [180, 0, 20], [240, 0, 20], [200, 0, 20]], float)
    assert not obj.terms(back).feasible[0]
    # dropping 60 m onto the goal over 20 m horizontally: climb far beyond 30 degrees
    steep = np.array([[0, 0, 20], [60, 0, 40], [120, 0, 60], [150, 0, 75], [180, 0, 80], [200, 0, 20]], float)
    assert not obj.terms(steep).feasible[0]
    fine = np.array([[0, 0, 20], [40, 5, 20], [80, 10, 20], [120, 10, 20], [160, 5, 20], [200, 0, 20]], float)
    assert obj.terms(fine).feasible[0]


def test_altitude_and_box_limits():
    obj = PathCost(corridor(z_min=10.0, z_max=60.0))
    base = np.array([[0, 0, 20], [40, 0, 20], [80, 0, 20], [120, 0, 20], [160, 0, 20], [200, 0, 20]], float)
    assert obj.terms(base).feasible[0]
    for i, axis, value in ((2, 2, 5.0), (2, 2, 65.0), (3, 1, 160.0)):
        W = base.copy()
        W[i, axis] = value
        terms = obj.terms(W)
        assert not terms.feasible[0], (i, axis, value)


def test_terrain_is_an_obstacle():
    hill = Terrain((Hill(100.0, 0.0, 50.0, 30.0),))
    obj = PathCost(corridor(terrain=hill, z_max=100.0))
    low = np.array([[0, 0, 20], [40, 0, 20], [80, 0, 20], [120, 0, 20], [160, 0, 20], [200, 0, 20]], float)
    terms = obj.terms(low)
    assert not terms.feasible[0] and terms.min_clearance[0] == pytest.approx(20.0 - 50.0, abs=0.5)
    high = np.array([[0, 0, 20], [40, 0, 42], [80, 0, 65], [120, 0, 65], [160, 0, 42], [200, 0, 20]], float)
    terms = obj.terms(high)
    assert terms.feasible[0] and terms.min_clearance[0] > 0


def test_cost_weights_scale_the_terms():
    ob = Obstacle("cylinder", [100.0, 0.0, 0.0], 20.0, 60.0)
    W = np.array([[0, 0, 20], [50, 25, 20], [100, 25, 20], [150, 25, 20], [175, 12.5, 20], [200, 0, 20]], float)
    one = PathCost(corridor([ob])).terms(W)
    two = PathCost(corridor([ob], weight_length=2.0, weight_threat=3.0)).terms(W)
    assert two.cost[0] == pytest.approx(2.0 * one.length_ratio[0] + 3.0 * one.threat[0])
    assert one.threat[0] > 0
