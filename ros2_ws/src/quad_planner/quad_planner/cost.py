"""Vectorised path cost (paper eqs. 18-20): the optimisers' :class:`Objective`.

For a polyline ``P_0 .. P_{n-1}`` (decoded by :mod:`quad_planner.encoding`)

    f = a * L / D  +  b * C                                   (eq. 18)

* ``L`` is the polyline length (eq. 19) and ``D = |goal - start|``, so the
  length term is 1 for the straight line and dimensionless, which is how the
  two objectives are "balanced by normalisation".
* ``C`` is the obstacle threat.  Eq. 20 as printed sums the distances ``L_k``
  from each obstacle to the path when the path is outside every obstacle, and
  is infinite otherwise; taken literally, a larger sum is a *worse* cost, which
  would reward flying close to obstacles.  We keep its structure -- per
  obstacle ``k`` the smallest distance ``L_k`` over *all* segments, exact
  point-segment / segment-segment distances rather than waypoints only, 3D to
  the centre of a hemisphere, horizontal to the axis of a cylinder below its
  top plus the dome above -- but use it as a threat that grows as the path
  enters the safety margin ``m``:  with clearance ``c_k = L_k - r_k``,

      threat_k = ((m - c_k) / m)^2   for 0 <= c_k < m,   0 for c_k >= m,

  and replace the infinity by a *finite dominating penalty* so that swarm
  comparisons and arithmetic stay defined.  The terrain, if any, is one more
  obstacle with vertical clearance ``z - h(x, y)`` sampled along the segments.

Infeasible paths -- any segment inside an obstacle or the terrain, a waypoint
outside the map box or the altitude limits, or a closing segment (the last one,
into the goal) whose turn or climb angle exceeds the limits -- cost

    f_feasible + P * (1 + V)

where ``V > 0`` sums the normalised violations (penetration depth over radius
for every segment and obstacle, excess angle in rad, excess distance over
``D``), so the optimiser still has a gradient towards feasibility, and ``P`` is
ten times an upper bound of every feasible cost, so every infeasible path costs
more than every feasible one.

Two backends compute the same numbers (``PathCost(problem, backend=...)``):

* ``"compiled"`` (the default): one numba-compiled call per swarm.  Each
  decision vector is decoded and scored in scalar loops -- bounding-box
  pruning per (segment, obstacle) pair, the exact distance only for the pairs
  it keeps -- with the same IEEE operations in the same order as the numpy
  code, sums included (numpy's pairwise summation is replicated).  The only
  differences left are the last bit of ``arctan2`` and ``exp`` where numpy
  uses its own SIMD versions instead of the C library's (in the violation of
  infeasible paths and on terrain maps): costs agree to about 5e-16, relative.
* ``"numpy"``: the vectorised reference, array operations over the whole
  batch, kept so that tests and ``bench/bench_planner.py`` compare the two in
  one process.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .encoding import SphericalEncoding, decode_into, wrap_angle
from .problem import _PRUNE_SLACK, ObstacleCores, PlanningProblem
from .reductions import pairwise_sum as _pairwise_sum

__all__ = ["PathCost", "CostTerms", "evaluate_polylines", "nearest_chord_obstacle", "BACKENDS", "DEFAULT_BACKEND",
           "warm_up"]

#: Cost backends (see the module docstring); both give the same costs.
BACKENDS = ("compiled", "numpy")
DEFAULT_BACKEND = "compiled"


@dataclass
class CostTerms:
    """Cost components of a batch of polylines (each an array ``(N,)``).

    length: m; length_ratio: L / D; threat: C (dimensionless); violation: V
    (dimensionless, 0 when feasible); min_clearance: m, smallest clearance to
    any obstacle or the terrain (inf on an empty map); feasible: bool;
    cost: the total f.
    """

    length: np.ndarray
    length_ratio: np.ndarray
    threat: np.ndarray
    violation: np.ndarray
    min_clearance: np.ndarray
    feasible: np.ndarray
    cost: np.ndarray


# Angles recomputed from decoded coordinates differ from the encoded bounds by
# rounding; without a tolerance a path on a limit would be called infeasible.
_ANGLE_TOL = 1e-9  # rad


def _threat(clearance: np.ndarray, margin: float) -> np.ndarray:
    if margin <= 0.0:
        return np.zeros_like(clearance)
    inside = np.clip((margin - clearance) / margin, 0.0, 1.0)
    return inside**2


# ---------------------------------------------------------------------------
# Compiled backend.  Scalar loops, numba without fast-math: every value below is
# the same IEEE arithmetic as the numpy reference in PathCost._numpy_terms, in
# the same order (NUMBA_DISABLE_JIT=1 runs this very code as Python).
# ---------------------------------------------------------------------------

# Slots of the parameter vector the kernels take (one float array, built once per PathCost).
(_P_DISTANCE, _P_MARGIN, _P_REACH, _P_WEIGHT_LENGTH, _P_WEIGHT_THREAT, _P_PENALTY, _P_MAX_CLIMB,
 _P_MAX_TURN, _P_TAN_CLIMB, _P_COS_TURN, _P_HAS_TERRAIN, _P_TERRAIN_SCALE, _P_X_LO, _P_Y_LO, _P_Z_LO, _P_X_HI,
 _P_Y_HI, _P_Z_HI) = range(18)
_N_PARAMS = 18
# Rows of the obstacle table: core axis, core bottom and top, radius, and the
# bounding box grown by radius + threat reach (+ the pruning slack).
_CX, _CY, _Z0, _Z1, _RADIUS, _BOX_X_LO, _BOX_X_HI, _BOX_Y_LO, _BOX_Y_HI, _BOX_Z_LO, _BOX_Z_HI, _HALF_WIDTH_SQ = range(12)
# Columns of the terms table.
_T_LENGTH, _T_THREAT, _T_VIOLATION, _T_MIN_CLEARANCE, _T_COST = range(5)


@njit(cache=True)
def _unit_clip(x):
    """``np.clip(x, 0.0, 1.0)`` for a number that is not NaN."""
    x = x if x > 0.0 else 0.0
    return x if x < 1.0 else 1.0


@njit(cache=True)
def _projection(num, den):
    """The scalar :func:`quad_planner.problem._clip_projection`: clip(-num / den, 0, 1), 0 if den <= 0."""
    if den > 0.0:
        return _unit_clip(-(num / den))
    return 0.0


@njit(cache=True)
def _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1):
    qx = s * dx + ex
    qy = s * dy + ey
    qz = s * dz + zz0
    over = max(z0 - qz, qz - z1)
    over = over if over > 0.0 else 0.0
    return (qx * qx + qy * qy) + over * over


@njit(cache=True)
def _vertical_distance_sq(ex, ey, zz0, dx, dy, dz, z0, z1):
    """Scalar :func:`quad_planner.problem._vertical_distance_sq`: the seven candidates, the smallest."""
    h2 = dx * dx + dy * dy
    l2 = h2 + dz * dz
    axis_num = ex * dx + ey * dy
    best = _distance_sq_at(0.0, ex, ey, zz0, dx, dy, dz, z0, z1)
    best = min(best, _distance_sq_at(1.0, ex, ey, zz0, dx, dy, dz, z0, z1))
    s = _projection(axis_num, h2)
    best = min(best, _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1))
    s = _projection(axis_num + (zz0 - z0) * dz, l2)
    best = min(best, _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1))
    s = _projection(axis_num + (zz0 - z1) * dz, l2)
    best = min(best, _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1))
    if abs(dz) > 0.0:
        s = _unit_clip((z0 - zz0) / dz)
        best = min(best, _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1))
        s = _unit_clip((z1 - zz0) / dz)
        best = min(best, _distance_sq_at(s, ex, ey, zz0, dx, dy, dz, z0, z1))
    # (level segments: the two crossing candidates are s = 0, already counted)
    return best


@njit(cache=True)
def _pair_clearance(obstacles, k, ax, ay, az, dx, dy, dz):
    """Exact clearance (m) of the segment from ``(ax, ay, az)`` along ``(dx, dy, dz)`` to obstacle ``k``."""
    d2 = _vertical_distance_sq(ax - obstacles[_CX, k], ay - obstacles[_CY, k], az, dx, dy, dz,
                               obstacles[_Z0, k], obstacles[_Z1, k])
    return math.sqrt(d2) - obstacles[_RADIUS, k]


@njit(cache=True)
def _terrain_height(hills, x, y):
    """:meth:`quad_planner.problem.Terrain.height` at one point; ``hills`` rows are (x, y, height, -2 sigma^2)."""
    h = 0.0
    for j in range(hills.shape[0]):
        ex = x - hills[j, 0]
        ey = y - hills[j, 1]
        r2 = ex * ex + ey * ey
        h += math.exp(r2 / hills[j, 3]) * hills[j, 2]
    return h


@njit(cache=True)
def _threat_term(clearance, margin):
    if margin <= 0.0:
        return 0.0
    inside = _unit_clip((margin - clearance) / margin)
    return inside * inside


@njit(cache=True)
def _near_obstacles(obstacles, ax, ay, az, bx, by, bz, keep):
    """``keep[k]``: may the segment a -> b come within reach of obstacle k?

    Branch-free over the obstacles (vectorised by LLVM).  The box test keeps every pair
    numpy's ObstacleCores.near_pairs keeps.  The second test drops more of the pairs
    beyond reach: the obstacle axis at a horizontal distance of at least the box
    half-width (radius + reach + slack) from the segment's line puts the whole obstacle
    that far; cross^2 >= width^2 h2 is that test without a division, its rounding far
    below the slack.
    """
    lo_x, hi_x = min(ax, bx), max(ax, bx)
    lo_y, hi_y = min(ay, by), max(ay, by)
    lo_z, hi_z = min(az, bz), max(az, bz)
    dx, dy = bx - ax, by - ay
    h2 = dx * dx + dy * dy
    sloped = h2 > 0.0
    box_x_lo, box_x_hi = obstacles[_BOX_X_LO], obstacles[_BOX_X_HI]
    box_y_lo, box_y_hi = obstacles[_BOX_Y_LO], obstacles[_BOX_Y_HI]
    box_z_lo, box_z_hi = obstacles[_BOX_Z_LO], obstacles[_BOX_Z_HI]
    axis_x, axis_y, half_width_sq = obstacles[_CX], obstacles[_CY], obstacles[_HALF_WIDTH_SQ]
    for k in range(obstacles.shape[1]):
        cross = dx * (axis_y[k] - ay) - dy * (axis_x[k] - ax)
        keep[k] = ((lo_x <= box_x_hi[k]) & (hi_x >= box_x_lo[k]) & (lo_y <= box_y_hi[k])
                   & (hi_y >= box_y_lo[k]) & (lo_z <= box_z_hi[k]) & (hi_z >= box_z_lo[k])
                   & ~(sloped & (cross * cross >= half_width_sq[k] * h2)))


@njit(cache=True)
def _longer_than_1e9(horiz_sq, dx, dy):
    """``hypot(dx, dy) > 1e-9`` (numpy's test of a defined heading), decided from
    horiz_sq = dx^2 + dy^2 away from the threshold and by hypot only near it."""
    if horiz_sq > 4e-18:
        return True
    if horiz_sq < 2.5e-19:
        return False
    return math.hypot(dx, dy) > 1e-9


@njit(cache=True)
def _scratch_size(n_points, n_obstacles):
    n_seg = n_points - 1
    return 3 * n_seg + n_obstacles + n_seg * n_obstacles + 3 * n_points


@njit(cache=True)
def _polyline_terms(W, n_points, p, obstacles, hills, samples, exact_min_clearance, out, scratch, keep):
    """Cost terms of the polyline ``W[:n_points]`` (m, world ENU) into ``out`` (the ``_T_*`` slots).

    ``scratch`` is a work array of :func:`_scratch_size` floats, ``keep`` one of ``g``
    booleans.  Returns whether the polyline is feasible.
    """
    n_seg = n_points - 1
    g = obstacles.shape[1]
    seg_len = scratch[0:n_seg]
    horiz_sq = scratch[n_seg:2 * n_seg]  # dx^2 + dy^2 (the horizontal length only where needed)
    terms = scratch[2 * n_seg:3 * n_seg]
    per_obstacle = scratch[3 * n_seg:3 * n_seg + g]
    depth = scratch[3 * n_seg + g:3 * n_seg + g + n_seg * g]
    excess = scratch[3 * n_seg + g + n_seg * g:3 * n_seg + g + n_seg * g + 3 * n_points]
    for i in range(n_seg):
        dx = W[i + 1, 0] - W[i, 0]
        dy = W[i + 1, 1] - W[i, 1]
        dz = W[i + 1, 2] - W[i, 2]
        seg_len[i] = math.sqrt((dx * dx + dy * dy) + dz * dz)
        horiz_sq[i] = dx * dx + dy * dy
    length = _pairwise_sum(seg_len, n_seg)
    threat = 0.0
    violation = 0.0
    min_clearance = math.inf
    margin = p[_P_MARGIN]

    if g > 0:
        reach = p[_P_REACH]
        any_inside = False
        for k in range(g):
            per_obstacle[k] = math.inf
        for i in range(n_seg):
            ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
            bx, by, bz = W[i + 1, 0], W[i + 1, 1], W[i + 1, 2]
            dx, dy, dz = bx - ax, by - ay, bz - az
            # Pairs beyond reach add neither threat nor violation.
            _near_obstacles(obstacles, ax, ay, az, bx, by, bz, keep)
            for k in range(g):
                if not keep[k]:
                    continue
                clear = _pair_clearance(obstacles, k, ax, ay, az, dx, dy, dz)
                if clear < per_obstacle[k]:
                    per_obstacle[k] = clear
                if clear < 0.0:
                    if not any_inside:
                        any_inside = True
                        for j in range(n_seg * g):
                            depth[j] = 0.0
                    depth[i * g + k] = -clear / obstacles[_RADIUS, k]
        nearest = math.inf
        for k in range(g):
            nearest = min(nearest, per_obstacle[k])
            # Clearances at or beyond the margin give exactly 0 (and inf does too).
            per_obstacle[k] = _threat_term(per_obstacle[k], margin) if per_obstacle[k] < margin else 0.0
        threat += _pairwise_sum(per_obstacle, g)
        if any_inside:
            violation += _pairwise_sum(depth, n_seg * g)
        if exact_min_clearance and not nearest < reach:
            # Nothing within reach: the pruned pairs hold the minimum, computed exactly.
            for i in range(n_seg):
                ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
                dx, dy, dz = W[i + 1, 0] - ax, W[i + 1, 1] - ay, W[i + 1, 2] - az
                for k in range(g):
                    nearest = min(nearest, _pair_clearance(obstacles, k, ax, ay, az, dx, dy, dz))
        min_clearance = min(min_clearance, nearest)

    if p[_P_HAS_TERRAIN] != 0.0:
        gap_min = math.inf
        for i in range(n_seg):
            ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
            dx, dy, dz = W[i + 1, 0] - ax, W[i + 1, 1] - ay, W[i + 1, 2] - az
            for s in samples:
                gap = (az + s * dz) - _terrain_height(hills, ax + s * dx, ay + s * dy)
                gap_min = min(gap_min, gap)
        threat += _threat_term(gap_min, margin)
        violation += max(-gap_min, 0.0) / p[_P_TERRAIN_SCALE]
        min_clearance = min(min_clearance, gap_min)

    # Box and altitude limits, decided by the waypoints (see _numpy_terms).
    out_of_box = False
    for i in range(n_points):
        for j in range(3):
            if W[i, j] < p[_P_X_LO + j] or W[i, j] > p[_P_X_HI + j]:
                out_of_box = True
    if out_of_box:
        for i in range(n_points):
            for j in range(3):
                excess[3 * i + j] = max(p[_P_X_LO + j] - W[i, j], 0.0) + max(W[i, j] - p[_P_X_HI + j], 0.0)
        violation += _pairwise_sum(excess, 3 * n_points) / p[_P_DISTANCE]

    # Climb and turn limits.  Where a cheap test proves the angle at least tol / 2 inside
    # its limit, the term is exactly 0 (atan2's error is ~1e-16 rad), so atan2 is skipped,
    # and so is hypot where it decides nothing.
    tan_climb_sq = p[_P_TAN_CLIMB] * p[_P_TAN_CLIMB]
    for i in range(n_seg):
        dz = W[i + 1, 2] - W[i, 2]
        if dz * dz <= horiz_sq[i] * tan_climb_sq:
            terms[i] = 0.0
        else:
            horiz = math.hypot(W[i + 1, 0] - W[i, 0], W[i + 1, 1] - W[i, 1])
            terms[i] = max((abs(math.atan2(dz, horiz)) - p[_P_MAX_CLIMB]) - _ANGLE_TOL, 0.0)
    violation += _pairwise_sum(terms, n_seg)
    if n_points > 2:
        cos_turn = p[_P_COS_TURN]
        known = -1  # the segment whose heading is in known_heading
        known_heading = 0.0
        for i in range(n_seg - 1):
            terms[i] = 0.0
            ux, uy = W[i + 1, 0] - W[i, 0], W[i + 1, 1] - W[i, 1]
            vx, vy = W[i + 2, 0] - W[i + 1, 0], W[i + 2, 1] - W[i + 1, 1]
            if not (_longer_than_1e9(horiz_sq[i + 1], vx, vy) and _longer_than_1e9(horiz_sq[i], ux, uy)):
                continue
            if ux * vx + uy * vy >= (math.sqrt(horiz_sq[i]) * math.sqrt(horiz_sq[i + 1])) * cos_turn:
                continue
            before = known_heading if known == i else math.atan2(uy, ux)
            after = math.atan2(vy, vx)
            known, known_heading = i + 1, after
            turn = abs(((after - before) + math.pi) % (2.0 * math.pi) - math.pi)
            terms[i] = max((turn - p[_P_MAX_TURN]) - _ANGLE_TOL, 0.0)
        violation += _pairwise_sum(terms, n_seg - 1)

    feasible = violation <= 0.0
    ratio = length / p[_P_DISTANCE]
    cost = p[_P_WEIGHT_LENGTH] * ratio + p[_P_WEIGHT_THREAT] * threat
    if not feasible:
        cost = cost + p[_P_PENALTY] * (1.0 + violation)
    out[_T_LENGTH] = length
    out[_T_THREAT] = threat
    out[_T_VIOLATION] = violation
    out[_T_MIN_CLEARANCE] = min_clearance
    out[_T_COST] = cost
    return feasible


@njit(cache=True)
def _swarm_costs(X, start, goal, reference_heading, p, obstacles, hills, samples, costs):
    """Costs of the decision vectors ``X`` ``(N, dim)`` into ``costs`` ``(N,)``: decode and score each row."""
    n_points = X.shape[1] // 3 + 2
    W = np.empty((n_points, 3))
    out = np.empty(5)
    scratch = np.empty(_scratch_size(n_points, obstacles.shape[1]))
    keep = np.empty(obstacles.shape[1], dtype=np.bool_)
    for r in range(X.shape[0]):
        decode_into(X[r], start, goal, reference_heading, W)
        _polyline_terms(W, n_points, p, obstacles, hills, samples, False, out, scratch, keep)
        costs[r] = out[_T_COST]


@njit(cache=True)
def _batch_terms(W, p, obstacles, hills, samples, exact_min_clearance, table, feasible):
    """Terms of the polylines ``W`` ``(N, n, 3)`` into ``table`` ``(N, 5)`` and ``feasible`` ``(N,)``."""
    n_points = W.shape[1]
    scratch = np.empty(_scratch_size(n_points, obstacles.shape[1]))
    keep = np.empty(obstacles.shape[1], dtype=np.bool_)
    for r in range(W.shape[0]):
        feasible[r] = _polyline_terms(W[r], n_points, p, obstacles, hills, samples, exact_min_clearance,
                                      table[r], scratch, keep)


def _obstacle_table(cores: ObstacleCores, limit: float) -> np.ndarray:
    """The obstacle rows (``_CX`` .. ``_HALF_WIDTH_SQ``) of the kernels for pruning at ``limit`` (m).

    The box is :meth:`ObstacleCores.near_pairs`' for the same limit, built by the same
    operations, so the compiled pruning keeps every pair numpy keeps.
    """
    c = cores
    reach = np.maximum(c.radius + float(limit), 0.0) + _PRUNE_SLACK
    return np.ascontiguousarray(np.array([c.cx, c.cy, c.z0, c.z1, c.radius, c.cx - reach, c.cx + reach,
                                          c.cy - reach, c.cy + reach, c.z0 - reach, c.z1 + reach, reach * reach],
                                         dtype=float).reshape(12, c.count))


@njit(cache=True)
def _nearest_pair(P, obstacles, limit):
    """``(chord, obstacle, clearance)`` of the chords ``P[j] -> P[j + 1]`` nearest to an obstacle.

    Ties go to the first pair in (chord, obstacle) order, as an argmin over the dense
    clearances would.  Pairs pruned at ``limit`` are skipped; when nothing comes closer
    than ``limit``, every pair is considered, those that cannot beat the best so far
    skipped by a lower bound.
    """
    g = obstacles.shape[1]
    keep = np.ones(g, dtype=np.bool_)
    best, best_chord, best_obstacle = math.inf, -1, -1
    for everything in (False, True):
        for j in range(P.shape[0] - 1):
            ax, ay, az = P[j, 0], P[j, 1], P[j, 2]
            bx, by, bz = P[j + 1, 0], P[j + 1, 1], P[j + 1, 2]
            if not everything:
                _near_obstacles(obstacles, ax, ay, az, bx, by, bz, keep)
            for k in range(g):
                if not keep[k]:
                    continue
                if everything:
                    # The distance between the chord's box and the core's (a vertical segment)
                    # bounds the clearance from below; a pair whose bound exceeds the best
                    # clearance so far (with a micrometre for the bound's rounding) can be
                    # neither the minimum nor tie with it.
                    gx = max(min(ax, bx) - obstacles[_CX, k], obstacles[_CX, k] - max(ax, bx), 0.0)
                    gy = max(min(ay, by) - obstacles[_CY, k], obstacles[_CY, k] - max(ay, by), 0.0)
                    gz = max(min(az, bz) - obstacles[_Z1, k], obstacles[_Z0, k] - max(az, bz), 0.0)
                    if math.sqrt(gx * gx + gy * gy + gz * gz) - obstacles[_RADIUS, k] > best + _PRUNE_SLACK:
                        continue
                clear = _pair_clearance(obstacles, k, ax, ay, az, bx - ax, by - ay, bz - az)
                if clear < best:
                    best, best_chord, best_obstacle = clear, j, k
        if best < limit:
            break
        keep[:] = True
    return best_chord, best_obstacle, best


def nearest_chord_obstacle(problem: PlanningProblem, points: np.ndarray, limit: float) -> tuple[tuple, float]:
    """``((chord, obstacle), clearance)``: the chord ``points[j] -> points[j + 1]`` and the obstacle
    closest to each other, and their exact clearance (m; negative inside).

    ``points``: ``(m, 3)``, m >= 2, world ENU.  The same pair and value as the argmin of
    :func:`quad_planner.problem.obstacle_clearance` over all chords; ``limit`` (m) only
    sets how far the pruning reaches (the pair is found fastest when it is closer than
    that).  Needs at least one obstacle.
    """
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2 or not problem.obstacles:
        raise ValueError(f"need points (m >= 2, 3) and a map with obstacles, got shape {pts.shape} and "
                         f"{len(problem.obstacles)} obstacles")
    limit = float(limit)
    chord, obstacle, clear = _nearest_pair(pts, _obstacle_table(ObstacleCores(problem), limit), limit)
    return (int(chord), int(obstacle)), float(clear)


def warm_up() -> float:
    """Compile (or load from numba's on-disk cache) the compiled cost kernels; returns the seconds it took.

    Call it at start-up (the planner node does) so that the first plan is not slowed by
    the compilation.  Later calls return almost at once.
    """
    import time

    from .problem import Hill, Obstacle, Terrain

    t0 = time.perf_counter()
    problem = PlanningProblem(start=[10.0, 10.0, 20.0], goal=[90.0, 90.0, 30.0], bounds_max=[100.0, 100.0, 100.0],
                              obstacles=(Obstacle("cylinder", [50.0, 50.0, 0.0], 5.0, 10.0),),
                              terrain=Terrain((Hill(50.0, 20.0, 5.0, 10.0),)), n_waypoints=4, name="warm-up")
    cost = PathCost(problem)
    x = cost.encoding.straight_line()
    cost.evaluate(x[None])
    cost.terms(cost.decode(x))
    nearest_chord_obstacle(problem, cost.decode(x), problem.safety_margin)
    return time.perf_counter() - t0


class PathCost:
    """The planning :class:`~quad_planner.optimizers.base.Objective`.

    Parameters
    ----------
    problem : PlanningProblem
    encoding : SphericalEncoding, optional
        Defaults to ``SphericalEncoding(problem)``.
    terrain_samples : int
        Points per segment (endpoints included) at which the terrain clearance
        is sampled; obstacle distances are exact and need no samples.
    backend : str
        ``"compiled"`` (default) or ``"numpy"`` (the reference); see the
        module docstring.  Both give the same costs (to about 1e-16).

    Attributes
    ----------
    dim, lower, upper : the box of the decision vector (see the encoding).
    nfev : int, single-path evaluations so far (``evaluate`` on ``(N, dim)``
        adds ``N``).
    penalty : float, the dominating penalty ``P``.
    backend : str
    """

    def __init__(self, problem: PlanningProblem, encoding: SphericalEncoding | None = None,
                 terrain_samples: int = 32, backend: str = DEFAULT_BACKEND):
        name = str(backend).strip().lower()
        if name not in BACKENDS:
            raise ValueError(f"unknown cost backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
        self.backend = name
        self.problem = problem
        self.encoding = encoding if encoding is not None else SphericalEncoding(problem)
        self.dim = self.encoding.dim
        self.lower = self.encoding.lower.copy()
        self.upper = self.encoding.upper.copy()
        self.nfev = 0
        self.terrain_samples = int(max(terrain_samples, 2))
        self.distance = self.encoding.distance
        self._cores = ObstacleCores(problem)
        self._radius = self._cores.radius
        # Clearances at or beyond the margin add neither threat nor penalty, so
        # the swarm evaluation skips pairs a bounding-box test puts that far.
        self._threat_reach = max(problem.safety_margin, 0.0)
        diag = float(np.linalg.norm(problem.bounds_max - problem.bounds_min))
        longest = self.encoding.n_free * self.encoding.rho_max + diag
        n_threats = len(problem.obstacles) + (problem.terrain is not None)
        feasible_bound = problem.weight_length * longest / self.distance + problem.weight_threat * n_threats
        self.penalty = 10.0 * feasible_bound
        self._samples = np.linspace(0.0, 1.0, self.terrain_samples)
        self._kernel_data = self._compiled_tables()

    def _compiled_tables(self):
        """Arrays the compiled kernels read: parameters, obstacle table, hills, terrain samples."""
        p = self.problem
        params = np.empty(_N_PARAMS)
        params[_P_DISTANCE] = self.distance
        params[_P_MARGIN] = p.safety_margin
        params[_P_REACH] = self._threat_reach
        params[_P_WEIGHT_LENGTH] = p.weight_length
        params[_P_WEIGHT_THREAT] = p.weight_threat
        params[_P_PENALTY] = self.penalty
        params[_P_MAX_CLIMB] = p.max_climb_angle
        params[_P_MAX_TURN] = p.max_turn_angle
        # Thresholds of the atan2-free angle tests in _polyline_terms.  dz^2 <= horiz^2 *
        # tan(max_climb)^2 puts the climb within rounding (~1e-15 rad) of the limit; the dot
        # product test u.v >= |u||v| cos(max_turn + tol / 2) bounds the turn by the limit +
        # tol / 2 + (1e-15 / sin of that angle) -- taken only where that sine is >= 1e-3, so
        # its rounding stays far below tol / 2 (NaN fails every test; -inf passes every one:
        # no turn exceeds pi).
        params[_P_TAN_CLIMB] = math.tan(p.max_climb_angle)
        turn_limit = p.max_turn_angle + 0.5 * _ANGLE_TOL
        if turn_limit >= math.pi:
            params[_P_COS_TURN] = -math.inf
        elif 1e-3 <= turn_limit <= math.pi - 1e-3:
            params[_P_COS_TURN] = math.cos(turn_limit)
        else:
            params[_P_COS_TURN] = math.nan
        params[_P_HAS_TERRAIN] = 0.0 if p.terrain is None else 1.0
        params[_P_TERRAIN_SCALE] = max(p.safety_margin, 1.0)
        params[_P_X_LO:_P_Z_LO + 1] = p.bounds_min[0], p.bounds_min[1], p.z_min
        params[_P_X_HI:_P_Z_HI + 1] = p.bounds_max[0], p.bounds_max[1], p.z_max
        obstacles = _obstacle_table(self._cores, self._threat_reach)
        hills = np.zeros((0, 4))
        if p.terrain is not None:
            # The divisor -(2 sigma^2) as Terrain.height computes it.
            hills = np.array([[h.x, h.y, h.height, -(2.0 * h.sigma**2)] for h in p.terrain.hills],
                             dtype=float).reshape(-1, 4)
        return params, obstacles, hills

    # ------------------------------------------------------------------
    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Costs ``(N,)`` of decision vectors ``X`` ``(N, dim)``; finite; counts ``nfev``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.ndim != 2 or X.shape[1] != self.dim:
            raise ValueError(f"X must have {self.dim} columns, got shape {X.shape}")
        self.nfev += X.shape[0]
        if self.backend == "numpy":
            return self._numpy_terms(self.encoding.decode(X), exact_min_clearance=False).cost
        costs = np.empty(X.shape[0])
        params, obstacles, hills = self._kernel_data
        enc = self.encoding
        _swarm_costs(np.ascontiguousarray(X), enc.start, enc.goal, enc.reference_heading, params, obstacles, hills,
                     self._samples, costs)
        return costs

    __call__ = evaluate

    def decode(self, x: np.ndarray) -> np.ndarray:
        """Waypoints of a decision vector (see :meth:`SphericalEncoding.decode`)."""
        return self.encoding.decode(x)

    def terms(self, waypoints: np.ndarray) -> CostTerms:
        """All cost components of polylines ``(N, n, 3)`` (or one ``(n, 3)``).

        Works for any number of points per polyline, so it also scores
        polylines that did not come from the encoding.  Does not count nfev.
        """
        return self._terms(waypoints, exact_min_clearance=True)

    def _terms(self, waypoints: np.ndarray, exact_min_clearance: bool) -> CostTerms:
        if self.backend == "numpy":
            return self._numpy_terms(waypoints, exact_min_clearance)
        W = np.asarray(waypoints, dtype=float)
        if W.ndim == 2:
            W = W[None]
        if W.ndim != 3 or W.shape[2] != 3 or W.shape[1] < 2:
            raise ValueError(f"waypoints must have shape (N, n >= 2, 3) or (n, 3), got {np.shape(waypoints)}")
        table = np.empty((W.shape[0], 5))
        feasible = np.empty(W.shape[0], dtype=np.bool_)
        params, obstacles, hills = self._kernel_data
        _batch_terms(np.ascontiguousarray(W), params, obstacles, hills, self._samples, bool(exact_min_clearance),
                     table, feasible)
        length = table[:, _T_LENGTH].copy()
        return CostTerms(length=length, length_ratio=length / self.distance, threat=table[:, _T_THREAT].copy(),
                         violation=table[:, _T_VIOLATION].copy(), min_clearance=table[:, _T_MIN_CLEARANCE].copy(),
                         feasible=feasible, cost=table[:, _T_COST].copy())

    def _numpy_terms(self, waypoints: np.ndarray, exact_min_clearance: bool) -> CostTerms:
        # The reference backend.  One code path for evaluate() and terms(), so they cannot disagree.
        # Obstacle clearances come from ObstacleCores.near_pairs, exact below
        # the safety margin -- all that threat and violation need.  Without
        # exact_min_clearance, min_clearance is only exact where it is below
        # the margin (+inf or some value >= the margin elsewhere).
        W = np.asarray(waypoints, dtype=float)
        if W.ndim == 2:
            W = W[None]
        p = self.problem
        a, b = W[:, :-1], W[:, 1:]
        seg = b - a
        seg_len = np.linalg.norm(seg, axis=-1)
        length = seg_len.sum(axis=1)
        ratio = length / self.distance
        n = W.shape[0]
        threat = np.zeros(n)
        violation = np.zeros(n)
        min_clear = np.full(n, np.inf)

        if p.obstacles:
            # Sparse clearances, exact for every (segment, obstacle) pair closer
            # than the margin; the others add neither threat nor penalty.
            g = self._cores.count
            n_seg = a.shape[1]
            pair_seg, pair_ob, clear = self._cores.near_pairs(a.reshape(-1, 3), b.reshape(-1, 3), self._threat_reach)
            per_obstacle = np.full((n, g), np.inf)  # eq. 20's L_k - r_k (inf: beyond the margin)
            np.minimum.at(per_obstacle.reshape(-1), (pair_seg // n_seg) * g + pair_ob, clear)
            threat += _threat(per_obstacle, p.safety_margin).sum(axis=1)
            inside = clear < 0.0
            if np.any(inside):
                # Same dense (N, S, g) array and reduction as a dense
                # computation would sum, so the result is bit-for-bit equal.
                depth = np.zeros((n, n_seg, g))
                ob_in = pair_ob[inside]
                depth.reshape(-1)[pair_seg[inside] * g + ob_in] = -clear[inside] / self._radius[ob_in]
                violation += depth.sum(axis=(1, 2))
            nearest = per_obstacle.min(axis=1)
            if exact_min_clearance:
                far = ~(nearest < self._threat_reach)
                if np.any(far):
                    nearest[far] = self._cores.clearance(a[far], b[far]).min(axis=(1, 2))
            min_clear = np.minimum(min_clear, nearest)

        if p.terrain is not None:
            s = np.linspace(0.0, 1.0, self.terrain_samples)
            # (N, S, samples) per coordinate; only z - h(x, y) is needed.
            px, py, pz = (a[:, :, None, j] + s * seg[:, :, None, j] for j in range(3))
            gap = pz - p.terrain.height(px, py)
            gap_min = gap.min(axis=(1, 2))
            threat += _threat(gap_min, p.safety_margin)
            violation += np.maximum(-gap_min, 0.0) / max(p.safety_margin, 1.0)
            min_clear = np.minimum(min_clear, gap_min)

        # Straight segments between in-box waypoints stay in the box, so the
        # waypoints alone decide the box and altitude limits exactly.
        lo = np.array([p.bounds_min[0], p.bounds_min[1], p.z_min])
        hi = np.array([p.bounds_max[0], p.bounds_max[1], p.z_max])
        out = np.any(W < lo, axis=(1, 2)) | np.any(W > hi, axis=(1, 2))
        if np.any(out):
            # Rows inside the box add exactly 0; the others get the full sum.
            Wo = W[out]
            excess = np.maximum(lo - Wo, 0.0) + np.maximum(Wo - hi, 0.0)
            violation[out] += excess.sum(axis=(1, 2)) / self.distance

        # Flyability of every junction.  Free segments respect the limits by
        # construction; checking all of them also covers arbitrary polylines.
        horiz = np.hypot(seg[..., 0], seg[..., 1])
        climb = np.arctan2(seg[..., 2], horiz)
        violation += np.maximum(np.abs(climb) - p.max_climb_angle - _ANGLE_TOL, 0.0).sum(axis=1)
        if W.shape[1] > 2:
            heading = np.arctan2(seg[..., 1], seg[..., 0])
            turn = np.abs(wrap_angle(np.diff(heading, axis=1)))
            # A junction where either segment is (nearly) vertical has no
            # defined heading change; the climb limit already rules it out.
            defined = (horiz[:, 1:] > 1e-9) & (horiz[:, :-1] > 1e-9)
            violation += np.where(defined, np.maximum(turn - p.max_turn_angle - _ANGLE_TOL, 0.0), 0.0).sum(axis=1)

        feasible = violation <= 0.0
        cost = p.weight_length * ratio + p.weight_threat * threat
        cost = np.where(feasible, cost, cost + self.penalty * (1.0 + violation))
        return CostTerms(length=length, length_ratio=ratio, threat=threat, violation=violation,
                         min_clearance=min_clear, feasible=feasible, cost=cost)


def evaluate_polylines(problem: PlanningProblem, waypoints: np.ndarray, backend: str = DEFAULT_BACKEND) -> CostTerms:
    """Convenience: :meth:`PathCost.terms` for a problem and polylines ``(N, n, 3)``."""
    return PathCost(problem, backend=backend).terms(waypoints)
