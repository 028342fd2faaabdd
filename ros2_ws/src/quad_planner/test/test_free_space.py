"""The planar yardstick of quad_planner.free_space against closed-form geometry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from quad_planner import free_space as fs
from quad_planner.problem import Obstacle, PlanningProblem, load_map


def around_one_disc(d, radius):
    """Shortest route between two points at distance d on either side of a disc's centre (closed form).

    Two tangents of length sqrt(d^2 - R^2) and the arc between the tangent
    points, of angle pi - 2 acos(R / d).
    """
    return 2.0 * math.sqrt(d * d - radius * radius) + radius * (math.pi - 2.0 * math.acos(radius / d))


@pytest.mark.parametrize("radius", [20.0, 60.0, 99.0])
def test_routes_bracket_the_closed_form_around_one_disc(radius):
    exact = around_one_disc(100.0, radius)
    disc = np.array([[0.0, 0.0, radius]])
    upper = fs.shortest_route([-100.0, 0.0], [100.0, 0.0], disc, kind="feasible", sides=48)
    lower = fs.shortest_route([-100.0, 0.0], [100.0, 0.0], disc, kind="lower", sides=48)
    assert lower.length <= exact <= upper.length
    assert upper.length / lower.length - 1.0 < 2e-3
    # the feasible route clears the disc everywhere, not only at its vertices
    pts = upper.points
    assert fs.segment_point_distance(pts[:-1], pts[1:], np.zeros(2)).min() >= radius


def test_free_line_is_straight_and_blocked_ends_have_no_route():
    disc = np.array([[0.0, 50.0, 20.0]])
    route = fs.shortest_route([-100.0, 0.0], [100.0, 0.0], disc)
    assert route.length == pytest.approx(200.0) and len(route.points) == 2
    assert fs.shortest_route([0.0, 45.0], [100.0, 0.0], disc) is None  # start inside the disc
    # a wall of overlapping discs across a box leaves no way through
    wall = np.array([[0.0, y, 12.0] for y in range(-100, 101, 20)], dtype=float)
    assert fs.shortest_route([-50.0, 0.0], [50.0, 0.0], wall, box=((-80.0, -100.0), (80.0, 100.0))) is None
    with pytest.raises(ValueError, match="feasible, lower"):
        fs.shortest_route([0.0, 0.0], [1.0, 0.0], disc, kind="exact")


def test_winding_numbers_tell_the_two_sides_of_an_obstacle_apart():
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    assert fs.winding_number(square, [1.0, 1.0]) == 1
    assert fs.winding_number(square[::-1], [1.0, 1.0]) == -1
    assert fs.winding_number(square, [3.0, 1.0]) == 0
    north = np.array([[-10.0, 0.0], [0.0, 5.0], [10.0, 0.0]])
    south = np.array([[-10.0, 0.0], [0.0, -5.0], [10.0, 0.0]])
    assert fs.loop_windings(north, south, [[0.0, 0.0], [0.0, 20.0]]).tolist() == [-1, 0]
    assert fs.loop_windings(north, north, [[0.0, 0.0]]).tolist() == [0]


def band_problem(obstacle, z_min=10.0, z_max=150.0):
    return PlanningProblem(start=[-200.0, 0.0, 20.0], goal=[200.0, 0.0, 20.0], bounds_min=[-300.0, -300.0, 0.0],
                           bounds_max=[300.0, 300.0, 200.0], obstacles=(obstacle,), z_min=z_min, z_max=z_max)


def test_band_discs_are_the_narrowest_cross_section_over_the_flight_band():
    # a body above the ceiling: the full radius
    discs, index = fs.band_discs(band_problem(Obstacle("cylinder", [0.0, 0.0, 0.0], 40.0, 160.0)))
    assert discs.tolist() == [[0.0, 0.0, 40.0]] and index.tolist() == [0]
    # body ends 20 m below the ceiling, dome reaches above it: sqrt(40^2 - 20^2)
    discs, _ = fs.band_discs(band_problem(Obstacle("cylinder", [0.0, 0.0, 0.0], 40.0, 130.0)))
    assert discs[0, 2] == pytest.approx(math.sqrt(40.0**2 - 20.0**2))
    # a dome below the ceiling can be flown over: no band disc
    discs, _ = fs.band_discs(band_problem(Obstacle("hemisphere", [0.0, 0.0, 0.0], 100.0)))
    assert discs.shape == (0, 3)


def test_lower_bound_is_straight_line_without_band_discs_and_pythagoras_with_them():
    default = load_map("default")
    assert fs.path_length_lower_bound(default) == pytest.approx(default.straight_distance)
    p = band_problem(Obstacle("cylinder", [0.0, 0.0, 0.0], 60.0, 160.0)).replace(goal=[200.0, 0.0, 120.0])
    horizontal = around_one_disc(200.0, 60.0)
    bound = fs.path_length_lower_bound(p)
    assert math.hypot(horizontal * (1 - 2e-3), 100.0) <= bound <= math.hypot(horizontal, 100.0)


def test_route_exists_respects_margin_box_and_climb():
    ob = Obstacle("cylinder", [0.0, 0.0, 0.0], 60.0, 60.0)
    p = band_problem(ob)
    route = fs.route_exists(p)
    assert route is not None and route.length > 400.0
    pts = route.points
    assert fs.segment_point_distance(pts[:-1], pts[1:], np.zeros(2)).min() >= 60.0 + p.safety_margin
    # a box too narrow to pass the column with the margin
    assert fs.route_exists(p.replace(bounds_min=[-300.0, -65.0, 0.0], bounds_max=[300.0, 65.0, 200.0])) is None
    # a climb steeper than the limit over the whole route
    steep = p.replace(start=[-40.0, -100.0, 20.0], goal=[40.0, -100.0, 140.0], max_climb_angle=math.radians(30.0))
    assert fs.route_exists(steep) is None
