"""Planar free-space geometry: shortest routes around discs, lower bounds, winding numbers.

This module is deliberately independent of the planner's cost, encoding and
optimisers: it is the yardstick the tests, the map generator and the
benchmarks hold the planner against, so it shares nothing with what it
measures except the obstacle description of :mod:`quad_planner.problem`.

Why a planar model is enough
----------------------------
World frame ENU, metres.  Every obstacle is the set of points within
``radius`` of a vertical core segment (see :mod:`quad_planner.problem`), so its
horizontal cross-section at altitude ``z`` is a disc about the core axis of
radius ``rho(z) = sqrt(r^2 - dz^2)`` where ``dz`` is the vertical distance of
``z`` from the core (0 along the core).  Flight is limited to
``z_min <= z <= z_max``:

* **Column discs** (conservative, for feasibility): the disc of the full
  ``radius`` contains every cross-section, so a planar route that clears every
  full disc by the safety margin, flown at any altitude profile inside the
  band, is collision-free with that margin.
* **Band discs** (optimistic, for lower bounds): ``rho`` is smallest at the band
  end farthest from the core, so the disc of radius ``min(rho(z_min),
  rho(z_max))`` lies inside the obstacle at *every* flight altitude.  The
  horizontal projection of any collision-free path avoids every band disc;
  obstacles with no such disc (one can fly over or under them) are dropped.

Shortest routes are computed on visibility graphs of regular polygons
approximating the discs, with Dijkstra (``scipy.sparse.csgraph``):

* ``kind="feasible"``: vertices on polygons *circumscribed* about the discs,
  segments that clear every disc.  Every route found clears every disc, so its
  length is an upper bound on the shortest route's.
* ``kind="lower"``: vertices on polygons *inscribed* in the discs, segments
  allowed when they clear the polygons' inscribed circles (a superset of the
  segments that avoid the polygons).  The shortest route among polygonal
  obstacles bends only at their vertices and every polygon lies inside its
  disc, so the length found is a lower bound on any route around the discs.

With ``sides`` vertices per disc the two differ by under ``1 / cos(pi / sides)
- 1`` of the arc lengths (0.2 % at 48 sides).

Homotopy classes are told apart by winding numbers: two routes with the same
ends are homotopic in the free plane only if the closed loop (one route, then
the other reversed) winds zero times around every point inside an obstacle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .problem import PlanningProblem

__all__ = [
    "PlanarRoute",
    "column_discs",
    "band_discs",
    "shortest_route",
    "path_length_lower_bound",
    "route_exists",
    "segment_point_distance",
    "winding_number",
    "loop_windings",
]

@dataclass(frozen=True)
class PlanarRoute:
    """A planar route: ``points`` (k, 2) m from start to goal, ``length`` m."""

    points: np.ndarray
    length: float


def column_discs(problem: PlanningProblem, inflate: float = 0.0) -> np.ndarray:
    """``(g, 3)`` rows ``[cx, cy, radius + inflate]`` (m) of every obstacle, as full-height columns."""
    if not problem.obstacles:
        return np.zeros((0, 3))
    return np.array([[ob.center[0], ob.center[1], ob.radius + inflate] for ob in problem.obstacles], dtype=float)


def band_discs(problem: PlanningProblem) -> tuple[np.ndarray, np.ndarray]:
    """Discs inside every obstacle cross-section over the flight band.

    Returns ``(discs, index)``: ``discs`` ``(k, 3)`` rows ``[cx, cy, rho]`` (m)
    and ``index`` ``(k,)`` the obstacle each came from; obstacles whose
    cross-section vanishes somewhere in ``[z_min, z_max]`` are left out.
    """
    rows, index = [], []
    for i, ob in enumerate(problem.obstacles):
        core_bottom = float(ob.center[2])
        core_top = core_bottom + ob.height
        rho_sq = []
        for z in (problem.z_min, problem.z_max):
            dz = max(core_bottom - z, z - core_top, 0.0)
            rho_sq.append(ob.radius**2 - dz**2)
        rho_sq_min = min(rho_sq)
        if rho_sq_min > 0.0:
            rows.append([ob.center[0], ob.center[1], math.sqrt(rho_sq_min)])
            index.append(i)
    discs = np.array(rows, dtype=float) if rows else np.zeros((0, 3))
    return discs, np.array(index, dtype=int)


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from planar segments ``[a, b]`` to points ``p`` (all ``(..., 2)``, broadcast), m."""
    ab = b - a
    ap = p - a
    denom = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum(ap * ab, axis=-1) / np.where(denom > 0.0, denom, 1.0), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1)


def _polygon_vertices(discs: np.ndarray, sides: int, scale: float) -> np.ndarray:
    """``(k * sides, 2)`` vertices at ``scale * radius`` around each disc centre."""
    angles = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return (discs[:, None, :2] + scale * discs[:, None, 2:3] * ring[None]).reshape(-1, 2)


def shortest_route(start, goal, discs: np.ndarray, kind: str = "feasible", sides: int = 48,
                   box: tuple | None = None) -> PlanarRoute | None:
    """Shortest planar route from ``start`` to ``goal`` around ``discs``.

    Parameters
    ----------
    start, goal : array-like, at least 2 components (x, y; m)
    discs : (k, 3) rows ``[cx, cy, radius]`` (m)
    kind : ``"feasible"`` (a route clearing every disc: an upper bound on the
        shortest length) or ``"lower"`` (a lower bound on it; the returned
        points may cut slightly into the discs).  See the module docstring.
    sides : vertices of the approximating polygon of each disc.
    box : ``((xmin, ymin), (xmax, ymax))`` the route must stay in
        (``"feasible"`` only; a lower bound may ignore it).

    Returns None when no route exists (``"feasible"``: the discs and the box
    separate start and goal, or start / goal lie inside a disc).
    """
    if kind not in ("feasible", "lower"):
        raise ValueError(f"unknown kind {kind!r}; valid kinds: feasible, lower")
    if sides < 3:
        raise ValueError(f"sides must be >= 3, got {sides}")
    s = np.asarray(start, dtype=float)[:2]
    g = np.asarray(goal, dtype=float)[:2]
    discs = np.asarray(discs, dtype=float).reshape(-1, 3)
    half = math.pi / sides
    if kind == "feasible":
        # Slightly outside the circumscribed polygon so that its edges, tangent
        # to the disc, pass the clearance test despite rounding.
        vertex_scale = (1.0 + 1e-9) / math.cos(half)
        clear = discs[:, 2]
    else:
        vertex_scale = 1.0
        clear = discs[:, 2] * math.cos(half) * (1.0 - 1e-9)
    verts = _polygon_vertices(discs, sides, vertex_scale)
    nodes = np.vstack([s, g, verts])
    keep = np.ones(len(nodes), dtype=bool)
    if len(discs):
        # A vertex strictly inside a clearance circle is inside that disc (or,
        # for "lower", inside its polygon), so no route can bend there.
        dist = np.linalg.norm(nodes[:, None, :] - discs[None, :, :2], axis=-1)
        keep &= np.all(dist >= clear[None, :], axis=1)
    if kind == "feasible":
        if not (keep[0] and keep[1]):
            return None
        if box is not None:
            lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
            keep &= np.all((nodes >= lo) & (nodes <= hi), axis=1)
    keep[:2] = True
    nodes = nodes[keep]
    n = len(nodes)
    i, j = np.triu_indices(n, k=1)
    ok = np.ones(i.size, dtype=bool)
    seg_lo = np.minimum(nodes[i], nodes[j])
    seg_hi = np.maximum(nodes[i], nodes[j])
    for centre, radius in zip(discs[:, :2], clear):
        # Only segments whose bounding box meets the disc's can come closer
        # than its radius; the exact distance decides for those.
        near = ok & np.all(seg_lo < centre + radius, axis=1) & np.all(seg_hi > centre - radius, axis=1)
        k = np.flatnonzero(near)
        ok[k] = segment_point_distance(nodes[i[k]], nodes[j[k]], centre) >= radius
    i, j = i[ok], j[ok]
    w = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    graph = coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    chain = [1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    return PlanarRoute(points=nodes[chain[::-1]].copy(), length=float(dist[1]))


def path_length_lower_bound(problem: PlanningProblem, sides: int = 48) -> float:
    """A lower bound (m) on the length of any collision-free path of ``problem``.

    A 3D path's length is at least ``sqrt(H^2 + dz^2)`` with ``H`` its
    horizontal length and ``dz = goal_z - start_z`` (the curve (horizontal arc
    length, z) joins (0, start_z) to (H, goal_z) in a plane), and ``H`` is at
    least the shortest planar route around the band discs (:func:`band_discs`).
    With no band discs this is the straight-line distance.
    """
    discs, _ = band_discs(problem)
    dz = float(problem.goal[2] - problem.start[2])
    if len(discs) == 0:
        return problem.straight_distance
    route = shortest_route(problem.start, problem.goal, discs, kind="lower", sides=sides)
    horizontal = route.length if route is not None else float(np.linalg.norm(problem.goal[:2] - problem.start[:2]))
    return math.hypot(horizontal, dz)


def route_exists(problem: PlanningProblem, sides: int = 16) -> PlanarRoute | None:
    """A route that proves ``problem`` solvable with its safety margin, or None.

    The route clears every obstacle's full-radius column disc by the safety
    margin and stays in the map box; flown with altitude varying linearly from
    the start's to the goal's, it stays in the altitude band and is therefore
    collision-free, provided its climb ``|dz| / length`` is within the climb
    limit (checked here too).  None means no such route was found: the map
    may still be solvable by flying over low obstacles.
    """
    discs = column_discs(problem, inflate=problem.safety_margin)
    box = (problem.bounds_min[:2], problem.bounds_max[:2])
    route = shortest_route(problem.start, problem.goal, discs, kind="feasible", sides=sides, box=box)
    if route is None:
        return None
    climb = abs(float(problem.goal[2] - problem.start[2])) / max(route.length, 1e-12)
    if climb > math.tan(problem.max_climb_angle):
        return None
    return route


def winding_number(loop: np.ndarray, point) -> int:
    """Times the closed polygon ``loop`` ((k, 2), last vertex joined to the first) winds around ``point``.

    Counter-clockwise is positive.  ``point`` must not lie on the loop.
    """
    rel = np.asarray(loop, dtype=float)[:, :2] - np.asarray(point, dtype=float)[:2]
    nxt = np.roll(rel, -1, axis=0)
    cross = rel[:, 0] * nxt[:, 1] - rel[:, 1] * nxt[:, 0]
    dot = np.sum(rel * nxt, axis=1)
    return int(round(float(np.sum(np.arctan2(cross, dot))) / (2.0 * math.pi)))


def loop_windings(route_a: np.ndarray, route_b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Winding numbers ``(m,)`` of route a followed by route b reversed around each of ``points`` (m, 2).

    Both routes run from the same start to the same goal.  A nonzero entry for
    a point inside an obstacle proves the two routes are not homotopic in the
    free space (they pass that obstacle on different sides).
    """
    a = np.asarray(route_a, dtype=float)[:, :2]
    b = np.asarray(route_b, dtype=float)[:, :2]
    loop = np.vstack([a, b[::-1][1:-1]])
    return np.array([winding_number(loop, p) for p in np.asarray(points, dtype=float).reshape(-1, 2)], dtype=int)
