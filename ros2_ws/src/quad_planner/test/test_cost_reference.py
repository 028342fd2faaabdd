"""The swarm-vectorised cost against a straightforward per-segment reference.

The cost prunes (segment, obstacle) pairs that a bounding-box test puts beyond
the safety margin and evaluates the rest with a fused distance kernel.  The
reference below does none of that: for each polyline and each segment it takes
the general segment-segment distance to every obstacle core, and spells out
eqs. 18-20 and the penalties of :mod:`quad_planner.cost` term by term.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quad_planner.cost import PathCost
from quad_planner.encoding import SphericalEncoding
from quad_planner.planning import _nearest_chord
from quad_planner.problem import (
    Hill,
    Obstacle,
    ObstacleCores,
    PlanningProblem,
    Terrain,
    load_map,
    obstacle_clearance,
    segment_segment_distance,
    segment_vertical_distance,
)

RTOL = 1e-9
ATOL = 1e-9  # for terms that are exactly 0 on one side and ~1e-15 on the other


def reference_terms(problem: PlanningProblem, W: np.ndarray, penalty: float, terrain_samples: int = 32):
    """Per-polyline, per-segment cost terms: (cost, threat, violation, min_clearance, feasible)."""
    D = float(np.linalg.norm(problem.goal - problem.start))
    m = problem.safety_margin
    lo = [problem.bounds_min[0], problem.bounds_min[1], problem.z_min]
    hi = [problem.bounds_max[0], problem.bounds_max[1], problem.z_max]
    cores = [(ob.center, ob.center + np.array([0.0, 0.0, ob.height]), ob.radius) for ob in problem.obstacles]
    out = []
    for w in W:
        segs = [(w[i], w[i + 1]) for i in range(len(w) - 1)]
        length = sum(float(np.linalg.norm(q - p)) for p, q in segs)
        threat = violation = 0.0
        min_clear = math.inf
        for c0, c1, r in cores:
            clears = [float(segment_segment_distance(p, q, c0, c1)) - r for p, q in segs]
            ck = min(clears)
            if m > 0:
                threat += min(max((m - ck) / m, 0.0), 1.0) ** 2
            violation += sum(max(-c, 0.0) / r for c in clears)
            min_clear = min(min_clear, ck)
        if problem.terrain is not None:
            gaps = []
            for p, q in segs:
                for s in np.linspace(0.0, 1.0, terrain_samples):
                    x, y, z = p + s * (q - p)
                    h = sum(hl.height * math.exp(-((x - hl.x) ** 2 + (y - hl.y) ** 2) / (2 * hl.sigma ** 2))
                            for hl in problem.terrain.hills)
                    gaps.append(z - h)
            gap = min(gaps)
            if m > 0:
                threat += min(max((m - gap) / m, 0.0), 1.0) ** 2
            violation += max(-gap, 0.0) / max(m, 1.0)
            min_clear = min(min_clear, gap)
        for point in w:
            for j in range(3):
                violation += (max(lo[j] - point[j], 0.0) + max(point[j] - hi[j], 0.0)) / D
        headings, horizs = [], []
        for p, q in segs:
            d = q - p
            horiz = math.hypot(d[0], d[1])
            violation += max(abs(math.atan2(d[2], horiz)) - problem.max_climb_angle - 1e-9, 0.0)
            headings.append(math.atan2(d[1], d[0]))
            horizs.append(horiz)
        for i in range(1, len(segs)):
            if horizs[i] > 1e-9 and horizs[i - 1] > 1e-9:
                turn = abs((headings[i] - headings[i - 1] + math.pi) % (2 * math.pi) - math.pi)
                violation += max(turn - problem.max_turn_angle - 1e-9, 0.0)
        feasible = violation <= 0.0
        cost = problem.weight_length * length / D + problem.weight_threat * threat
        if not feasible:
            cost += penalty * (1.0 + violation)
        out.append((cost, threat, violation, min_clear, feasible))
    return [np.array(col) for col in zip(*out)]


def mixed_hemisphere_cylinder_problem(margin=15.0):
    """Both obstacle kinds, overlapping footprints, a tall thin cylinder, a flat dome."""
    obstacles = (
        Obstacle("cylinder", [100.0, 0.0, 0.0], 20.0, 40.0),
        Obstacle("hemisphere", [60.0, 30.0, 0.0], 35.0),
        Obstacle("cylinder", [150.0, -25.0, 0.0], 6.0, 80.0),
        Obstacle("hemisphere", [130.0, 40.0, 0.0], 12.0),
        Obstacle("cylinder", [40.0, -35.0, 5.0], 15.0, 10.0),
    )
    return PlanningProblem(start=[0.0, 0.0, 20.0], goal=[200.0, 0.0, 25.0], bounds_min=[-100.0, -150.0, 0.0],
                           bounds_max=[300.0, 150.0, 100.0], obstacles=obstacles, n_waypoints=7,
                           safety_margin=margin, name="mixed")


def hills_with_cylinders():
    p = mixed_hemisphere_cylinder_problem(margin=8.0)
    return p.replace(terrain=Terrain((Hill(100.0, 20.0, 30.0, 25.0), Hill(40.0, -40.0, 15.0, 15.0))), name="mixed-hills")


def swarm(obj, n, seed):
    """Random rows, rows near the straight line (through obstacles) and rows near a
    short PSO run's optimum (skirting obstacles, inside and outside the margins)."""
    from quad_planner.optimizers import pso

    rng = np.random.default_rng(seed)
    span = obj.upper - obj.lower
    detour = pso.minimize(PathCost(obj.problem), pso.Config(max_iterations=20, population_size=40),
                          np.random.default_rng(seed)).x
    rows = [obj.lower + rng.random((n, obj.dim)) * span, detour[None]]
    for centre, scales in ((obj.encoding.straight_line(), (0.003, 0.03)), (detour, (0.001, 0.005, 0.02))):
        for scale in scales:
            rows.append(np.clip(centre + scale * rng.standard_normal((n, obj.dim)) * span, obj.lower, obj.upper))
    return np.concatenate(rows)


PROBLEMS = {
    "default": lambda: load_map("default"),
    "small": lambda: load_map("small"),
    "hills": lambda: load_map("hills"),
    "mixed": mixed_hemisphere_cylinder_problem,
    "mixed-no-margin": lambda: mixed_hemisphere_cylinder_problem(margin=0.0),
    "mixed-wide-margin": lambda: mixed_hemisphere_cylinder_problem(margin=60.0),
    "mixed-hills": hills_with_cylinders,
}


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_vectorised_cost_matches_the_per_segment_reference(name):
    problem = PROBLEMS[name]()
    obj = PathCost(problem)
    X = swarm(obj, 12 if problem.terrain is not None else 25, seed=len(name))
    W = obj.decode(X)
    cost, threat, violation, min_clear, feasible = reference_terms(problem, W, obj.penalty)
    terms = obj.terms(W)
    # the swarm really exercises every branch: collisions, margins and clear paths
    assert (~feasible).sum() >= 3 and feasible.sum() >= 3, (name, feasible.sum())
    if problem.safety_margin > 0:
        assert np.sum((threat > 0) & feasible) >= 1, name
    assert np.any(min_clear < 0)
    np.testing.assert_array_equal(terms.feasible, feasible)
    np.testing.assert_allclose(terms.cost, cost, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(terms.threat, threat, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(terms.violation, violation, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(terms.min_clearance, min_clear, rtol=RTOL, atol=ATOL)
    # evaluate() takes the same path and counts the rows
    before = obj.nfev
    np.testing.assert_array_equal(obj.evaluate(X), terms.cost)
    assert obj.nfev == before + len(X)


def test_arbitrary_polylines_with_vertical_and_degenerate_segments():
    problem = mixed_hemisphere_cylinder_problem()
    obj = PathCost(problem)
    rng = np.random.default_rng(7)
    W = np.concatenate([rng.uniform([-20, -60, 0], [220, 60, 90], (40, 9, 3))])
    W[:10, 3] = W[:10, 2]  # zero-length segments
    W[10:20, 4, :2] = W[10:20, 3, :2]  # vertical segments
    W[20:30, 5, 2] = W[20:30, 4, 2]  # horizontal segments
    W[30:, 2] = [100.0, 0.0, 30.0]  # a waypoint on a cylinder axis
    cost, threat, violation, min_clear, feasible = reference_terms(problem, W, obj.penalty)
    terms = obj.terms(W)
    np.testing.assert_array_equal(terms.feasible, feasible)
    np.testing.assert_allclose(terms.cost, cost, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(terms.violation, violation, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(terms.min_clearance, min_clear, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("name", ["default", "small", "mixed"])
@pytest.mark.parametrize("limit", [0.0, 3.0, 10.0, 40.0])
def test_pruned_clearances_are_exact_below_the_limit(name, limit):
    problem = PROBLEMS[name]()
    obj = PathCost(problem)
    W = obj.decode(swarm(obj, 20, seed=3))
    a, b = W[:, :-1], W[:, 1:]
    cores = ObstacleCores(problem)
    dense = obstacle_clearance(problem, a, b)
    pruned = cores.clearance_within(a, b, limit)
    kept = np.isfinite(pruned)
    assert kept[dense < limit].all()  # nothing below the limit is skipped
    assert np.all(dense[~kept] >= limit)
    np.testing.assert_array_equal(pruned[kept], dense[kept])  # the same kernel, bit for bit
    assert kept.mean() < 0.5 or name == "mixed"  # the point of it: most pairs are skipped
    np.testing.assert_array_equal(cores.clearance(a, b), dense)


def test_fused_kernel_matches_the_general_segment_distance():
    rng = np.random.default_rng(11)
    n = 3000
    p0, p1 = rng.uniform(-50, 50, (n, 3)), rng.uniform(-50, 50, (n, 3))
    p1[:100] = p0[:100]
    p1[100:200, :2] = p0[100:200, :2]
    p1[200:300, 2] = p0[200:300, 2]
    cx, cy = rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
    z0 = rng.uniform(-20, 0, n)
    z1 = z0 + rng.uniform(0, 40, n)
    z1[:400:3] = z0[:400:3]
    fast = segment_vertical_distance(p0, p1, cx, cy, z0, z1)
    general = segment_segment_distance(p0, p1, np.c_[cx, cy, z0], np.c_[cx, cy, z1])
    np.testing.assert_allclose(fast, general, rtol=RTOL, atol=1e-9)
    # broadcasting: one segment against many cores, and a scalar core
    one = segment_vertical_distance(p0[0], p1[0], cx, cy, z0, z1)
    np.testing.assert_allclose(one, segment_segment_distance(p0[0], p1[0], np.c_[cx, cy, z0], np.c_[cx, cy, z1]),
                               rtol=RTOL, atol=1e-9)
    scalar = segment_vertical_distance(p0[0], p1[0], 1.0, 2.0, 0.0, 5.0)
    assert np.shape(scalar) == () and scalar == pytest.approx(
        float(segment_segment_distance(p0[0], p1[0], np.array([1.0, 2.0, 0.0]), np.array([1.0, 2.0, 5.0]))),
        rel=RTOL)


@pytest.mark.parametrize("name", ["default", "small"])
def test_path_check_nearest_pair_is_the_dense_argmin(name):
    problem = PROBLEMS[name]()
    enc = SphericalEncoding(problem)
    rng = np.random.default_rng(5)
    for scale in (0.0, 0.02, 0.2):
        x = np.clip(enc.straight_line() + scale * rng.standard_normal(enc.dim) * (enc.upper - enc.lower),
                    enc.lower, enc.upper)
        W = enc.decode(x)
        pts = np.concatenate([np.linspace(W[i], W[i + 1], 40, endpoint=False) for i in range(len(W) - 1)] + [W[-1:]])
        dense = obstacle_clearance(problem, pts[:-1], pts[1:])
        k = np.unravel_index(int(np.argmin(dense)), dense.shape)
        for required in (0.0, 10.0, 50.0):
            for backend in ("compiled", "numpy"):
                got_k, got = _nearest_chord(problem, pts, required, backend)
                assert tuple(got_k) == tuple(k) and got == dense[k], backend
    # far from everything: the dense fallback
    far = np.array([[500.0, 950.0, 170.0], [520.0, 960.0, 170.0], [540.0, 970.0, 170.0]])
    if name == "default":
        dense = obstacle_clearance(problem, far[:-1], far[1:])
        k = np.unravel_index(int(np.argmin(dense)), dense.shape)
        assert dense[k] > problem.safety_margin
        for backend in ("compiled", "numpy"):
            got_k, got = _nearest_chord(problem, far, 0.0, backend)
            assert tuple(got_k) == tuple(k) and got == dense[k], backend
