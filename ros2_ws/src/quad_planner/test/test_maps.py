"""The bundled maps that test search (baffles, decoy, ridge) have the geometry they claim.

Checked with planar geometry of our own (quad_planner.free_space and a few lines
here), never the planner's cost code.  For each map:

(a) **The straight line runs through at least three obstacles by at least 0.8 of
    their radius.**  For an obstacle of radius r, let d be the smallest horizontal
    distance from the straight start-goal segment to the obstacle's axis, at the
    point of the segment where it is smallest; "through by 0.8 of the radius"
    means the penetration depth r - d >= 0.8 r (d <= 0.2 r) with that point's
    altitude inside the obstacle's core height range [base, base + height].
(b) **Flying over is impossible**: *every* obstacle of these maps (so in
    particular each one the straight line crosses and each one forming a wall or
    the ridge) is a dome-cylinder whose body covers the whole flight band,
    base <= z_min and base + height >= z_max; its cross-section is then its full
    radius at every flight altitude, and the problem is planar.
(c) **Three corridors (homotopy classes) whose best routes differ by 10-40 %.**
    Routes are planar and clear every obstacle's disc inflated by the safety
    margin; lengths are horizontal, on 48-gon visibility graphs
    (free_space.shortest_route, "feasible": an upper bound within 0.2 % of the
    disc geometry).  L1 is the shortest route of all.  A corridor is the set of
    gaps (between two named neighbouring columns) a route may use; the other
    gaps are plugged by a disc between their two columns and the shortest route
    re-solved.  Checked: (i) the route of the first corridor is the overall
    shortest, L1; (ii) the plugs are inactive, i.e. each corridor's route keeps
    at least 5 m from every plug, so it is locally shortest in the real map and
    therefore the best route of its homotopy class; (iii) the corridors are
    pairwise distinct homotopy classes: the loop formed by two routes winds
    around the centre of at least one obstacle; (iv) for the other corridors
    L / L1 - 1 lies in [0.10, 0.40]; (v) the lengths equal those stated in the
    map file's comment (to 0.5 m).
"""
from __future__ import annotations

import numpy as np
import pytest

from quad_planner import free_space as fs
from quad_planner.problem import load_map

#: A gap flank that is a point of the map box's edge rather than a column.
EDGE = "box edge"
#: Per map: corridors as {name: (open gaps, horizontal length stated in the map file, m)}
#: and the gaps as pairs of flanks: column centres (x, y), or (EDGE, (x, y)).
MAPS = {
    "baffles": {
        "gaps": {
            "A south": ((322, 190), (328, 405)), "A north": ((334, 682), (327, 845)),
            "B south": ((652, 270), (650, 512)), "B north": ((653, 778), (651, 975)),
        },
        "corridors": {
            "A south + B south": (("A south", "B south"), 949.0),
            "A north + B south": (("A north", "B south"), 1142.1),
            "A north + B north": (("A north", "B north"), 1165.8),
        },
    },
    "decoy": {
        "gaps": {
            "A south": ((324, 148), (329, 282)), "A north": ((327, 562), (326, 790)),
            "B south": ((648, 85), (651, 318)), "B north": ((652, 860), (EDGE, (652, 1000))),
        },
        "corridors": {
            "A south + B south": (("A south", "B south"), 1104.9),
            "A north + B north": (("A north", "B north"), 1273.2),
            "A north + B south": (("A north", "B south"), 1273.6),
        },
    },
    "ridge": {
        "gaps": {
            "pass near (568, 312)": ((495, 391), (639, 234)),
            "pass near (168, 712)": ((101, 777), (242, 641)),
            "pass near (780, 100)": ((701, 170), (854, 25)),
        },
        "corridors": {
            "pass near (568, 312)": (("pass near (568, 312)",), 982.4),
            "pass near (168, 712)": (("pass near (168, 712)",), 1151.3),
            "pass near (780, 100)": (("pass near (780, 100)",), 1310.4),
        },
    },
}
SIDES = 48


def straight_line_penetrations(problem):
    """Per obstacle: penetration depth ratio (r - d) / r of the straight line (see (a)); -inf if out of height range."""
    a, b = problem.start, problem.goal
    out = []
    for ob in problem.obstacles:
        ab = b[:2] - a[:2]
        t = float(np.clip(np.dot(ob.center[:2] - a[:2], ab) / np.dot(ab, ab), 0.0, 1.0))
        point = a + t * (b - a)
        d = float(np.linalg.norm(point[:2] - ob.center[:2]))
        in_range = ob.center[2] <= point[2] <= ob.center[2] + ob.height
        out.append((ob.radius - d) / ob.radius if in_range else -np.inf)
    return np.array(out)


@pytest.fixture(scope="module", params=sorted(MAPS))
def bundled(request):
    return request.param, load_map(request.param), MAPS[request.param]


def test_straight_line_runs_through_three_obstacles(bundled):
    _, p, _ = bundled
    depth = straight_line_penetrations(p)
    assert np.count_nonzero(depth >= 0.8) >= 3, np.round(depth, 3)


def test_every_obstacle_covers_the_flight_band_at_full_radius(bundled):
    _, p, _ = bundled
    for i, ob in enumerate(p.obstacles):
        assert ob.kind == "cylinder", i
        assert ob.center[2] <= p.z_min and ob.center[2] + ob.height >= p.z_max, (i, ob.center, ob.height)


def _flank(problem, spec):
    if spec[0] == EDGE:
        xy = np.asarray(spec[1], dtype=float)
        on_edge = np.isclose(xy, problem.bounds_min[:2]) | np.isclose(xy, problem.bounds_max[:2])
        assert on_edge.any(), f"{xy} is not on the map box's edge"
        return xy
    for ob in problem.obstacles:
        if np.allclose(ob.center[:2], spec):
            return ob.center[:2]
    raise AssertionError(f"no obstacle at {spec}: the map changed, update MAPS")


def _plug(problem, pair):
    """A disc midway between the gap's two flanks, reaching both: with them it closes the gap."""
    c0, c1 = (_flank(problem, spec) for spec in pair)
    return np.array([*(0.5 * (c0 + c1)), 0.5 * float(np.linalg.norm(c1 - c0))])


def test_three_corridors_whose_best_routes_differ_by_10_to_40_percent(bundled):
    name, p, spec = bundled
    discs = fs.column_discs(p, inflate=p.safety_margin)
    box = (p.bounds_min[:2], p.bounds_max[:2])
    best = fs.shortest_route(p.start, p.goal, discs, kind="feasible", sides=SIDES, box=box)
    lower = fs.shortest_route(p.start, p.goal, discs, kind="lower", sides=SIDES)
    assert lower.length <= best.length <= lower.length * 1.002
    routes = {}
    for corridor, (open_gaps, stated) in spec["corridors"].items():
        plugs = np.array([_plug(p, pair) for gap, pair in spec["gaps"].items() if gap not in open_gaps])
        route = fs.shortest_route(p.start, p.goal, np.vstack([discs, plugs]), kind="feasible", sides=SIDES, box=box)
        assert route is not None, corridor
        pts = route.points
        plug_clearance = (fs.segment_point_distance(pts[:-1, None], pts[1:, None], plugs[None, :, :2])
                          - plugs[None, :, 2]).min()
        assert plug_clearance >= 5.0, f"{corridor}: a plug is active ({plug_clearance:.1f} m)"
        assert route.length == pytest.approx(stated, abs=0.5), f"{name}/{corridor}: stated {stated}, got {route.length}"
        routes[corridor] = route
    names = list(routes)
    assert routes[names[0]].length == pytest.approx(best.length, rel=1e-9)
    centres = np.array([ob.center[:2] for ob in p.obstacles])
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert np.any(fs.loop_windings(routes[a].points, routes[b].points, centres) != 0), (a, b)
    for corridor in names[1:]:
        excess = routes[corridor].length / best.length - 1.0
        assert 0.10 <= excess <= 0.40, (corridor, excess)


def test_best_known_record_is_consistent_with_the_geometry(bundled):
    """The recorded best plan is no shorter than any path can be, and lies in the best corridor."""
    name, p, spec = bundled
    record = p.best_known
    assert record is not None and f"--map {name}" in record.how
    bound = fs.path_length_lower_bound(p, sides=SIDES)
    # The cost's length term alone is a * (collision-free waypoint polyline length) / straight line.
    assert record.cost >= p.weight_length * bound / p.straight_distance * (1 - 1e-9)
    assert record.length >= bound * (1 - 1e-9)
    second = sorted(stated for _, stated in spec["corridors"].values())[1]
    assert record.length < second


def test_every_held_out_generated_map_has_a_best_known_record_and_resolve_attaches_it():
    from quad_planner.maps import list_maps, resolve_map
    from quad_planner import free_space
    from quad_planner.maps import generated_best_known

    records = generated_best_known()
    for spec in list_maps("test"):
        if not spec.startswith("generated/"):
            continue
        problem = resolve_map(spec)
        assert problem.best_known == records[spec]
        # A real path: no better than the planar lower bound on any path's length allows.
        assert problem.best_known.cost >= free_space.path_length_lower_bound(problem) / problem.straight_distance
        assert "bench/best_known.py" in problem.best_known.how


def test_best_known_update_keeps_the_better_record(tmp_path):
    from quad_planner.maps import generated_best_known, update_generated_best_known
    from quad_planner.problem import BestKnown

    path = tmp_path / "best.yaml"
    update_generated_best_known({"generated/test/0": BestKnown(1.2, 900.0, "a")}, path)
    _, changed = update_generated_best_known({"generated/test/0": BestKnown(1.3, 950.0, "b"),
                                              "generated/test/1": BestKnown(1.1, 800.0, "c")}, path)
    assert changed == 1
    got = generated_best_known(path)
    assert got["generated/test/0"].how == "a" and got["generated/test/1"].cost == 1.1
    path.write_text("maps: {default: {cost: 1.0, length: 1.0}}\n")
    with pytest.raises(ValueError, match="generated/<split>/<i>"):
        generated_best_known(path)
