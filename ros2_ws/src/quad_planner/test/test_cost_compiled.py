"""The compiled cost backend against the numpy reference, on every bundled map.

The compiled kernel is the numpy arithmetic written as scalar loops; the only
differences left are the last bit of ``arctan2`` and ``exp``, where numpy may
use its own SIMD versions.  Every cost and every cost term must agree to 1e-12
(relative), and feasibility exactly.  Maps added to ``config/maps`` are covered
automatically.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quad_planner.cost import (
    BACKENDS,
    PathCost,
    evaluate_polylines,
    nearest_chord_obstacle,
    warm_up,
)
from quad_planner.problem import Hill, Obstacle, PlanningProblem, Terrain, available_maps, load_map

RTOL = 1e-12
# Absolute slack per term, 1e-12 of its scale: a violation that is itself the excess of an
# angle over its limit (rad) or a threat ((margin - clearance) / margin)^2 near 0 can carry
# the last-bit difference of arctan2 / exp with no relative accuracy left.  The cost, O(1)
# and up, is held to 1e-12 relative without slack.
ATOL = {"length": 0.0, "length_ratio": 0.0, "threat": 1e-12, "violation": 1e-14, "min_clearance": 1e-9,
        "cost": 0.0}


def swarms(obj: PathCost, n: int, seed: int) -> np.ndarray:
    """Seeded decision vectors of every kind: uniform in the box (mostly infeasible),
    near the straight line (through obstacles), near a short PSO run's optimum (feasible,
    skirting obstacles and margins), on the box faces (turn and climb limits exactly), and
    beyond the box (waypoints outside the map)."""
    rng = np.random.default_rng(seed)
    span = obj.upper - obj.lower
    detour = feasible_detour(obj.problem, seed)
    rows = [obj.lower + rng.random((n, obj.dim)) * span, detour[None], obj.encoding.straight_line()[None]]
    for centre, scales in ((obj.encoding.straight_line(), (0.003, 0.03)), (detour, (0.001, 0.005, 0.02))):
        for scale in scales:
            rows.append(np.clip(centre + scale * rng.standard_normal((n, obj.dim)) * span, obj.lower, obj.upper))
    faces = obj.lower + rng.random((n, obj.dim)) * span
    corner = rng.random(faces.shape) < 0.5
    faces[corner] = np.where(rng.random(corner.sum()) < 0.5, obj.lower[np.nonzero(corner)[1]],
                             obj.upper[np.nonzero(corner)[1]])
    rows.append(faces)
    rows.append(obj.lower - 0.5 * span + 2.0 * rng.random((n, obj.dim)) * span)
    return np.concatenate(rows)


def feasible_detour(problem, seed):
    """A decision vector of a feasible path around the obstacles: a short PSO run, or
    HAMT-AISL-PSO at the paper's budget where that is not enough (maps built to trap search)."""
    from quad_planner.optimizers import hamt_aisl_pso, pso

    cost = PathCost(problem)
    res = pso.minimize(cost, pso.Config(max_iterations=15, population_size=40), np.random.default_rng(seed))
    if res.cost >= cost.penalty:
        res = hamt_aisl_pso.minimize(cost, hamt_aisl_pso.Config(), np.random.default_rng(seed))
    return res.x


def assert_terms_equal(ref, got, where):
    np.testing.assert_array_equal(got.feasible, ref.feasible, err_msg=where)
    for name, atol in ATOL.items():
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=RTOL, atol=atol,
                                   err_msg=f"{where}: {name}")


def synthetic_problems():
    """Problems the bundled maps lack: both kinds overlapping, no margin, a wide margin,
    terrain with cylinders, a flat terrain without hills, few waypoints, extreme limits."""
    obstacles = (Obstacle("cylinder", [100.0, 0.0, 0.0], 20.0, 40.0), Obstacle("hemisphere", [60.0, 30.0, 0.0], 35.0),
                 Obstacle("cylinder", [150.0, -25.0, 0.0], 6.0, 80.0), Obstacle("hemisphere", [130.0, 40.0, 0.0], 12.0),
                 Obstacle("cylinder", [40.0, -35.0, 5.0], 15.0, 10.0))
    base = PlanningProblem(start=[0.0, 0.0, 20.0], goal=[200.0, 0.0, 25.0], bounds_min=[-100.0, -150.0, 0.0],
                           bounds_max=[300.0, 150.0, 100.0], obstacles=obstacles, n_waypoints=7, safety_margin=15.0,
                           name="mixed")
    hills = Terrain((Hill(100.0, 20.0, 30.0, 25.0), Hill(40.0, -40.0, 15.0, 15.0)))
    return {
        "mixed": base,
        "mixed-no-margin": base.replace(safety_margin=0.0),
        "mixed-wide-margin": base.replace(safety_margin=60.0),
        "mixed-hills": base.replace(terrain=hills, safety_margin=8.0),
        "flat-terrain": base.replace(terrain=Terrain(()), obstacles=obstacles[:2]),
        "three-points": base.replace(n_waypoints=3),
        # (the straight line, feasible here, needs a climb of 1.4 degrees)
        "tight-turns": base.replace(obstacles=obstacles[1:], max_turn_angle=math.radians(0.01),
                                    max_climb_angle=math.radians(2.0)),
        "any-turn": base.replace(max_turn_angle=math.pi, max_climb_angle=math.radians(89.0)),
    }


PROBLEMS = {**{f"map:{name}": (lambda name=name: load_map(name)) for name in available_maps()},
            **{name: (lambda p=p: p) for name, p in synthetic_problems().items()}}


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_compiled_costs_equal_the_numpy_reference(name):
    problem = PROBLEMS[name]()
    ref, fast = PathCost(problem, backend="numpy"), PathCost(problem)
    assert fast.backend == "compiled" and ref.backend == "numpy"
    X = swarms(ref, 8 if problem.terrain is not None else 30, seed=sum(map(ord, name)))
    costs = fast.evaluate(X)
    expected = ref.evaluate(X)
    feasible = expected < ref.penalty
    # both kinds are exercised (with a 0.01 degree turn limit only the straight line is feasible)
    assert feasible.sum() >= (1 if name == "tight-turns" else 3) and (~feasible).sum() >= 3, (name, feasible.sum())
    np.testing.assert_allclose(costs, expected, rtol=RTOL, atol=0.0)
    assert fast.nfev == ref.nfev == len(X)
    W = ref.decode(X)
    assert_terms_equal(ref.terms(W), fast.terms(W), name)
    # evaluate() and terms() are one code path in the compiled backend too
    np.testing.assert_array_equal(fast.terms(W).cost, costs)


def test_most_costs_are_bit_identical():
    """Not a requirement (the 1e-12 test is), but a check that the kernel is the numpy
    arithmetic: only rows whose violation passes through arctan2 may differ."""
    problem = load_map("default")
    ref, fast = PathCost(problem, backend="numpy"), PathCost(problem)
    X = swarms(ref, 60, seed=1)
    same = fast.evaluate(X) == ref.evaluate(X)
    feasible = ref.evaluate(X) < ref.penalty
    assert same[feasible].all()
    assert same.mean() > 0.9


@pytest.mark.parametrize("name", ["mixed", "tight-turns", "any-turn", "flat-terrain"])
def test_arbitrary_polylines_with_vertical_and_degenerate_segments(name):
    problem = synthetic_problems()[name]
    rng = np.random.default_rng(7)
    W = rng.uniform([-120, -160, -5], [320, 160, 110], (60, 9, 3))
    W[:10, 3] = W[:10, 2]  # zero-length segments
    W[10:20, 4, :2] = W[10:20, 3, :2]  # vertical segments
    W[20:30, 5, 2] = W[20:30, 4, 2]  # level segments
    W[30:40, 2] = [100.0, 0.0, 30.0]  # a waypoint on a cylinder axis
    W[40:50, 1:] = W[40:50, :1] + np.cumsum(rng.normal(0, 1e-7, (10, 8, 3)), axis=1)  # sub-micrometre wiggles
    for n_points in (2, 3, 9):
        V = np.ascontiguousarray(W[:, :n_points])
        assert_terms_equal(evaluate_polylines(problem, V, backend="numpy"), evaluate_polylines(problem, V),
                           f"{name}, {n_points} points")


def test_angles_on_their_limits():
    """Junctions turning and segments climbing exactly at, just inside and just beyond the
    limits: the compiled kernel skips arctan2 only where the angle is provably inside.
    (Not exactly limit + tolerance: there the last bit of arctan2 decides feasibility.)"""
    problem = synthetic_problems()["mixed"].replace(obstacles=())
    turn, climb = problem.max_turn_angle, problem.max_climb_angle
    rows = []
    for dt in (-1e-6, -2e-9, -5e-10, 0.0, 5e-10, 2e-9, 1e-6):
        for dc in (-1e-6, -2e-9, 0.0, 5e-10, 2e-9, 1e-6):
            heading = np.array([0.3, turn + dt, -(turn + dt), turn + dt, -(turn + dt)]).cumsum()
            elevation = np.array([climb + dc, 0.0, -(climb + dc), climb + dc, 0.0])
            step = 30.0 * np.stack([np.cos(elevation) * np.cos(heading), np.cos(elevation) * np.sin(heading),
                                    np.sin(elevation)], axis=1)
            rows.append(np.concatenate([[problem.start], problem.start + np.cumsum(step, axis=0)]))
    W = np.array(rows)
    ref = evaluate_polylines(problem, W, backend="numpy")
    assert ref.feasible.any() and (~ref.feasible).any()
    assert_terms_equal(ref, evaluate_polylines(problem, W), "angles on their limits")


def test_nearest_chord_needs_a_chord_and_an_obstacle():
    """(test_cost_reference.py holds the pair and clearance to the dense argmin, both backends.)"""
    with pytest.raises(ValueError, match="need points"):
        nearest_chord_obstacle(load_map("small"), np.zeros((1, 3)), 0.0)
    with pytest.raises(ValueError, match="need points"):
        nearest_chord_obstacle(load_map("empty"), np.zeros((3, 3)), 0.0)


def test_backend_choice_and_errors():
    problem = load_map("small")
    assert BACKENDS == ("compiled", "numpy")
    with pytest.raises(ValueError, match="valid backends: compiled, numpy"):
        PathCost(problem, backend="fortran")
    cost = PathCost(problem, backend=" NumPy ")
    assert cost.backend == "numpy"
    for backend in BACKENDS:
        obj = PathCost(problem, backend=backend)
        with pytest.raises(ValueError, match="columns"):
            obj.evaluate(np.zeros((3, obj.dim + 1)))
        assert obj.evaluate(np.zeros((0, obj.dim))).shape == (0,)
        # a single vector and a non-contiguous batch are accepted
        X = np.asfortranarray(np.tile(obj.encoding.straight_line(), (4, 1)))
        assert obj.evaluate(X[0]).shape == (1,) and np.all(obj.evaluate(X) == obj.evaluate(X[0]))
    with pytest.raises(ValueError, match="waypoints must have shape"):
        PathCost(problem).terms(np.zeros((4, 2)))


def test_warm_up_compiles_once():
    first = warm_up()
    assert 0.0 <= warm_up() <= max(first, 1.0)


_COMPILED_VS_INTERPRETED = r'''
import sys
import numpy as np
from quad_planner.cost import PathCost, nearest_chord_obstacle
from quad_planner.problem import available_maps, load_map
rows = []
for name in available_maps():
    problem = load_map(name)
    cost = PathCost(problem)
    rng = np.random.default_rng(len(name))
    X = cost.lower + rng.random((6, cost.dim)) * (cost.upper - cost.lower)
    X[0] = cost.encoding.straight_line()
    X[1] = np.clip(X[0] + 0.01 * rng.standard_normal(cost.dim) * (cost.upper - cost.lower), cost.lower, cost.upper)
    terms = cost.terms(cost.decode(X))
    rows.append(np.column_stack([cost.evaluate(X), terms.length, terms.threat, terms.violation,
                                 terms.min_clearance, terms.feasible]))
    if problem.obstacles:
        (chord, obstacle), clear = nearest_chord_obstacle(problem, cost.decode(X[1]), problem.safety_margin)
        rows.append(np.array([[chord, obstacle, clear, 0.0, 0.0, 0.0]]))
np.save(sys.argv[1], np.concatenate(rows))
'''


def test_compiled_kernel_is_bit_identical_to_the_interpreted_one(tmp_path):
    """numba compiles without fast-math: NUMBA_DISABLE_JIT=1 runs the same code as Python, same bits."""
    from quad_sim.testing import compiled_and_interpreted

    compiled, interpreted = compiled_and_interpreted(_COMPILED_VS_INTERPRETED, tmp_path)
    assert compiled.shape[0] >= 6 * len(available_maps())
    assert np.array_equal(compiled, interpreted)
