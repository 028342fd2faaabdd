"""Planning problem: map, obstacles, terrain, scenario files, validation, error codes.

Frames and units
----------------
All coordinates are in the world frame "world" (REP-103 ENU: x east, y north,
z up), in metres; angles in radians unless a name ends in ``_deg``.

Obstacles (paper Section 2.3)
-----------------------------
* ``hemisphere``: a dome of ``radius`` whose flat base is the horizontal disc at
  ``center`` (``center[2]`` is the base height, usually the ground).
* ``cylinder`` (a "dome-cylinder"): a vertical cylinder of ``radius`` from
  ``center[2]`` up to ``center[2] + height``, capped by a hemispherical dome of
  the same radius, so its highest point is ``center[2] + height + radius``.

Above its base, each obstacle is exactly the set of points within ``radius`` of
its vertical *core segment* from ``center`` to ``center + (0, 0, height)``
(``height = 0`` for a hemisphere).  Distances are computed to that core, which
makes them exact for every point above the base; below the base the core model
adds a lower dome, which only makes the planner more conservative (obstacles
stand on the ground and flight is limited to ``z >= z_min``).

Terrain
-------
Optional smooth ground: a sum of Gaussian hills ``h(x, y)``.  It is treated as
one more obstacle whose clearance is the vertical gap ``z - h(x, y)``.

Error codes
-----------
:class:`ErrorCode` matches the constants of ``quad_msgs/srv/PlanPath``.
"""
from __future__ import annotations

import enum
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import yaml

__all__ = [
    "ErrorCode",
    "PlanningError",
    "ScenarioError",
    "OBSTACLE_KINDS",
    "Obstacle",
    "Hill",
    "Terrain",
    "BestKnown",
    "PlanningProblem",
    "validate",
    "load_scenario",
    "problem_from_dict",
    "load_map",
    "available_maps",
    "default_problem",
    "maps_dir",
    "obstacle_clearance",
    "point_clearance",
    "segment_segment_distance",
    "segment_vertical_distance",
    "ObstacleCores",
]


class ErrorCode(enum.IntEnum):
    """Planner outcome codes; values equal the ``quad_msgs/srv/PlanPath`` constants."""

    SUCCESS = 0
    INVALID_REQUEST = 1  # NaN/inf coordinates, start equal to goal, bad bounds or parameters
    START_OCCUPIED = 2  # start inside an obstacle, the terrain, or their safety margin
    GOAL_OCCUPIED = 3
    START_OUT_OF_BOUNDS = 4  # outside the map box or the altitude limits
    GOAL_OUT_OF_BOUNDS = 5
    UNKNOWN_ALGORITHM = 6
    BUDGET_EXCEEDED = 7  # requested budget beyond the planner's cap
    NO_VALID_PATH = 8  # no collision-free smoothed path found
    EMPTY_MAP = 9  # a user map override without obstacles
    INTERNAL_ERROR = 10


class PlanningError(Exception):
    """A planning request that cannot be served; carries an :class:`ErrorCode`."""

    def __init__(self, code: ErrorCode | int, message: str):
        self.code = ErrorCode(code)
        self.message = str(message)
        super().__init__(f"{self.code.name}: {self.message}")


class ScenarioError(ValueError):
    """A scenario file or dictionary that does not match the schema; names the field."""


#: Obstacle kinds; the index is the ``quad_msgs/msg/Obstacle.type`` constant.
OBSTACLE_KINDS = ("hemisphere", "cylinder")


def _vec3(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,):
        raise PlanningError(ErrorCode.INVALID_REQUEST, f"{name} must have 3 components, got {np.shape(value)}")
    arr = arr.copy()
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A static obstacle (see the module docstring for the geometry).

    Attributes
    ----------
    kind : str
        ``"hemisphere"`` or ``"cylinder"`` (dome-cylinder).
    center : np.ndarray, shape (3,)
        Centre of the base disc, m, world frame.
    radius : float
        m, > 0.
    height : float
        m, cylinder body height (>= 0); forced to 0 for a hemisphere.
    """

    kind: str
    center: np.ndarray
    radius: float
    height: float = 0.0

    def __post_init__(self):
        kind = str(self.kind).strip().lower()
        if kind not in OBSTACLE_KINDS:
            raise ValueError(f"unknown obstacle kind {self.kind!r}; valid kinds: {', '.join(OBSTACLE_KINDS)}")
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "center", _vec3(self.center, "obstacle center"))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "height", 0.0 if kind == "hemisphere" else float(self.height))

    @classmethod
    def from_type_code(cls, type_code: int, center: Sequence[float], radius: float, height: float = 0.0) -> "Obstacle":
        """Build from a ``quad_msgs/msg/Obstacle.type`` value (0 hemisphere, 1 cylinder)."""
        code = int(type_code)
        if not 0 <= code < len(OBSTACLE_KINDS):
            raise ValueError(
                f"unknown obstacle type code {type_code}; valid codes: "
                + ", ".join(f"{i} ({k})" for i, k in enumerate(OBSTACLE_KINDS))
            )
        return cls(OBSTACLE_KINDS[code], center, radius, height)

    @property
    def type_code(self) -> int:
        """The ``quad_msgs/msg/Obstacle.type`` value of this obstacle."""
        return OBSTACLE_KINDS.index(self.kind)

    @property
    def top(self) -> float:
        """Highest point of the obstacle, m."""
        return float(self.center[2] + self.height + self.radius)

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "center": [float(v) for v in self.center], "radius": self.radius}
        if self.kind == "cylinder":
            d["height"] = self.height
        return d


@dataclass(frozen=True)
class Hill:
    """One Gaussian hill of the terrain: ``height * exp(-r^2 / (2 sigma^2))``.

    ``x``, ``y`` (m) locate the peak, ``height`` (m) is the peak height above
    z = 0 and ``sigma`` (m, > 0) the horizontal spread.
    """

    x: float
    y: float
    height: float
    sigma: float


@dataclass(frozen=True)
class Terrain:
    """Smooth ground height field ``h(x, y) = sum of Gaussian hills`` (m above z = 0)."""

    hills: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "hills", tuple(h if isinstance(h, Hill) else Hill(**h) for h in self.hills))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height at ``(x, y)`` (any broadcastable shapes), m."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        shape = np.broadcast(x, y).shape
        h = np.zeros(shape)
        for hill in self.hills:
            # In place (explicit out= so 0-d inputs stay arrays), but the same
            # IEEE operations as h + height * exp(-((x - hx)**2 + (y - hy)**2) / (2 sigma^2)).
            r2 = np.subtract(x, hill.x, out=np.empty(x.shape))
            r2 *= r2
            dy = np.subtract(y, hill.y, out=np.empty(y.shape))
            dy *= dy
            r2 = np.add(r2, dy, out=np.empty(shape))
            r2 /= -(2.0 * hill.sigma**2)
            np.exp(r2, out=r2)
            r2 *= hill.height
            h += r2
        return h


@dataclass(frozen=True)
class BestKnown:
    """The best solution known for a map, as recorded in its file (informational).

    cost: eq. 18 cost of the best plan (dimensionless, 1.0 = the straight
    line's length, see :mod:`quad_planner.cost`); length: m, its smoothed path
    length; how: the command (or search) that found it, so it can be re-run.
    """

    cost: float
    length: float
    how: str = ""


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """A 3D path-planning request (paper Sections 2.2-2.3).

    Attributes
    ----------
    start, goal : np.ndarray, shape (3,)
        m, world frame.
    bounds_min, bounds_max : np.ndarray, shape (3,)
        Axis-aligned map box, m.  Every waypoint must lie inside it.
    obstacles : tuple of Obstacle
    n_waypoints : int
        The paper's ``n`` = 12: total number of path points, start and goal
        included, i.e. ``n - 1`` segments and ``n - 2`` free waypoints.  These
        are also the points the cubic B-spline interpolates.
    z_min, z_max : float
        Altitude limits, m (absolute z).  ``None`` means the box's z range.
    safety_margin : float
        m.  Start and goal must be at least this far from every obstacle and
        the terrain; the path cost grows as the path enters this margin.
    weight_length, weight_threat : float
        The weights ``a`` and ``b`` of eq. 18, applied to the normalised length
        and the obstacle threat (see :mod:`quad_planner.cost`).
    max_turn_angle : float
        rad, largest heading change between consecutive segments.
    max_climb_angle : float
        rad, largest |climb (elevation) angle| of any segment.
    max_initial_heading : float
        rad, largest angle of the first segment's heading from the bearing of
        the goal (the vehicle starts at rest, so no turn limit applies there).
    terrain : Terrain or None
    name : str
        Label for logs and results.
    best_known : BestKnown or None
        The best solution known for exactly this problem (from its map file).
        :meth:`replace` drops it when anything but ``name`` changes, since it
        then no longer describes the problem.
    """

    start: np.ndarray
    goal: np.ndarray
    bounds_min: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0]))
    bounds_max: np.ndarray = field(default_factory=lambda: np.array([1000.0, 1000.0, 200.0]))
    obstacles: tuple = ()
    n_waypoints: int = 12
    z_min: float | None = None
    z_max: float | None = None
    safety_margin: float = 10.0
    weight_length: float = 1.0
    weight_threat: float = 1.0
    max_turn_angle: float = math.radians(45.0)
    max_climb_angle: float = math.radians(30.0)
    max_initial_heading: float = math.radians(90.0)
    terrain: Terrain | None = None
    name: str = "custom"
    best_known: BestKnown | None = None

    def __post_init__(self):
        for key in ("start", "goal", "bounds_min", "bounds_max"):
            object.__setattr__(self, key, _vec3(getattr(self, key), key))
        obstacles = tuple(self.obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, Obstacle):
                raise PlanningError(ErrorCode.INVALID_REQUEST, f"obstacles[{i}] is not an Obstacle")
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "n_waypoints", int(self.n_waypoints))
        z_min = self.bounds_min[2] if self.z_min is None else self.z_min
        z_max = self.bounds_max[2] if self.z_max is None else self.z_max
        object.__setattr__(self, "z_min", float(z_min))
        object.__setattr__(self, "z_max", float(z_max))
        for key in ("safety_margin", "weight_length", "weight_threat", "max_turn_angle",
                    "max_climb_angle", "max_initial_heading"):
            object.__setattr__(self, key, float(getattr(self, key)))
        if isinstance(self.best_known, Mapping):
            object.__setattr__(self, "best_known", BestKnown(**self.best_known))
        elif self.best_known is not None and not isinstance(self.best_known, BestKnown):
            raise PlanningError(ErrorCode.INVALID_REQUEST,
                                f"best_known must be a BestKnown or a mapping, got {type(self.best_known).__name__}")

    # -- convenience -----------------------------------------------------
    def replace(self, **changes) -> "PlanningProblem":
        """A copy with some fields changed (``dataclasses.replace``).

        ``best_known`` is dropped unless only ``name`` changes or it is given.
        """
        if "best_known" not in changes and set(changes) - {"name"}:
            changes["best_known"] = None
        return replace(self, **changes)

    @property
    def straight_distance(self) -> float:
        """|goal - start|, m; the length normaliser of the cost."""
        return float(np.linalg.norm(self.goal - self.start))

    def obstacle_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Obstacle cores as arrays: ``(bottom (g,3), top (g,3), radius (g,))``.

        The core of an obstacle is the vertical segment from ``center`` to
        ``center + (0, 0, height)``; the solid is every point within ``radius``
        of it (above the base).
        """
        if not self.obstacles:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        bottom = np.array([ob.center for ob in self.obstacles], dtype=float)
        top = bottom.copy()
        top[:, 2] += np.array([ob.height for ob in self.obstacles])
        radius = np.array([ob.radius for ob in self.obstacles], dtype=float)
        return bottom, top, radius

    def to_dict(self) -> dict:
        """Scenario dictionary in the YAML schema of :func:`problem_from_dict`."""
        d = {
            "name": self.name,
            "bounds_min": self.bounds_min.tolist(),
            "bounds_max": self.bounds_max.tolist(),
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "n_waypoints": self.n_waypoints,
            "z_min": self.z_min,
            "z_max": self.z_max,
            "safety_margin": self.safety_margin,
            "weight_length": self.weight_length,
            "weight_threat": self.weight_threat,
            "max_turn_angle_deg": math.degrees(self.max_turn_angle),
            "max_climb_angle_deg": math.degrees(self.max_climb_angle),
            "max_initial_heading_deg": math.degrees(self.max_initial_heading),
            "obstacles": [ob.to_dict() for ob in self.obstacles],
        }
        if self.terrain is not None:
            d["terrain"] = {"hills": [vars(h).copy() for h in self.terrain.hills]}
        if self.best_known is not None:
            d["best_known"] = vars(self.best_known).copy()
        return d


# ---------------------------------------------------------------------------
# geometry shared by validation, cost and collision checks
# ---------------------------------------------------------------------------

def _point_segment_distance(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``x`` to segments ``[a, b]`` (broadcast over leading axes)."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", x - a, ab) / np.where(denom > 0.0, denom, 1.0)
    t = np.clip(np.where(denom > 0.0, t, 0.0), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(x - closest, axis=-1)


def segment_segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Exact shortest distance between segments ``[p0, p1]`` and ``[q0, q1]``.

    Inputs broadcast over leading axes (last axis = xyz).  The squared distance
    is a convex quadratic on the unit square of segment parameters, so its
    minimum is either the unconstrained stationary point (if it lies inside) or
    on an edge of the square, i.e. an endpoint of one segment against the other
    segment.  Taking the minimum over those five candidates is exact and
    branch-free, which keeps it vectorised.
    """
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, r)
    f = np.einsum("...i,...i->...", d2, r)
    denom = a * e - b * b
    # Parallel or degenerate segments have no unique stationary point; their
    # minimum is on the boundary, which the endpoint candidates cover.
    ok = denom > 1e-12 * np.maximum(a * e, 1e-300)
    safe = np.where(ok, denom, 1.0)
    s = (b * f - c * e) / safe
    t = (a * f - b * c) / safe
    inside = ok & (s >= 0.0) & (s <= 1.0) & (t >= 0.0) & (t <= 1.0)
    gap = r + s[..., None] * d1 - t[..., None] * d2
    best = np.where(inside, np.linalg.norm(gap, axis=-1), np.inf)
    best = np.minimum(best, _point_segment_distance(p0, q0, q1))
    best = np.minimum(best, _point_segment_distance(p1, q0, q1))
    best = np.minimum(best, _point_segment_distance(q0, p0, p1))
    best = np.minimum(best, _point_segment_distance(q1, p0, p1))
    return best


def _clip_projection(num: np.ndarray, den: np.ndarray, out: np.ndarray) -> None:
    """``out[...] = clip(-num / den, 0, 1)``, and 0 where ``den <= 0`` (den broadcasts)."""
    pos = den > 0.0
    np.divide(num, np.where(pos, den, 1.0), out=out)
    # -(a / b) == (-a) / b exactly in IEEE arithmetic.
    np.negative(out, out=out)
    np.copyto(out, 0.0, where=~pos)
    np.clip(out, 0.0, 1.0, out=out)


def _vertical_distance_sq(ex, ey, zz0, dx, dy, dz, z0, z1) -> np.ndarray:
    """Squared distance from segments to vertical segments (the kernel of :func:`segment_vertical_distance`).

    The first segment starts at ``(cx + ex, cy + ey, zz0)`` and has direction
    ``(dx, dy, dz)``; the vertical one is ``{(cx, cy, z): z0 <= z <= z1}``.
    All inputs broadcast.  The seven candidate parameters are stacked on a
    leading axis so that each step is one array operation; every element goes
    through the same IEEE operations as the scalar formula, so batching and
    pruning do not change any value.
    """
    shape = np.broadcast_shapes(np.shape(ex), np.shape(ey), np.shape(zz0), np.shape(dx), np.shape(dy),
                                np.shape(dz), np.shape(z0), np.shape(z1))
    h2 = dx * dx
    h2 += dy * dy
    l2 = h2 + dz * dz
    axis_num = ex * dx
    axis_num += ey * dy
    s = np.empty((7,) + shape)
    s[0] = 0.0
    s[1] = 1.0
    _clip_projection(axis_num, h2, s[2, ...])
    _clip_projection(axis_num + (zz0 - z0) * dz, l2, s[3, ...])
    _clip_projection(axis_num + (zz0 - z1) * dz, l2, s[4, ...])
    flat = np.abs(dz) > 0.0
    safe_dz = np.where(flat, dz, 1.0)
    for row, zc in ((5, z0), (6, z1)):
        cross = s[row, ...]
        np.divide(zc - zz0, safe_dz, out=cross)
        np.copyto(cross, 0.0, where=~flat)
        np.clip(cross, 0.0, 1.0, out=cross)
    qx = s * dx
    qx += ex
    qy = s * dy
    qy += ey
    qz = s
    qz *= dz
    qz += zz0
    over = z0 - qz
    qz -= z1
    np.maximum(over, qz, out=over)
    np.maximum(over, 0.0, out=over)
    qx *= qx
    qy *= qy
    qx += qy
    over *= over
    qx += over
    return qx.min(axis=0)


def segment_vertical_distance(p0: np.ndarray, p1: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                              z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
    """Exact distance from segments ``[p0, p1]`` to vertical segments ``{(cx, cy, z): z0 <= z <= z1}``.

    ``p0``, ``p1``: ``(..., 3)``; ``cx, cy, z0, z1`` broadcast against
    ``p0[..., 0]``.  Same result as :func:`segment_segment_distance` for a
    vertical second segment, several times faster.  Along the first
    segment the squared distance is convex and, on each of the three intervals
    where the point is below ``z0``, within ``[z0, z1]`` or above ``z1``, a
    quadratic (3D distance to the bottom end, horizontal distance to the axis,
    3D distance to the top end).  Its minimum is therefore at one of these
    quadratics' minimisers or at an interval end, and the true distance is
    evaluated at all seven candidates.
    """
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    x0, y0, zz0 = p0[..., 0], p0[..., 1], p0[..., 2]
    dx, dy, dz = p1[..., 0] - x0, p1[..., 1] - y0, p1[..., 2] - zz0
    return np.sqrt(_vertical_distance_sq(x0 - cx, y0 - cy, zz0, dx, dy, dz, z0, z1))


#: Absolute slack (m) of the bounding-box test in :meth:`ObstacleCores.near_pairs`:
#: far above the rounding of the test and of the exact distance for map
#: coordinates up to ~1e6 m (so a skipped pair would also have *computed* to
#: at least the limit), far below anything physical.
_PRUNE_SLACK = 1e-6
#: Pairs per block of the dense clearance (the kernel's temporaries are 7x that).
_DENSE_CHUNK = 4096


class ObstacleCores:
    """The obstacles of a problem as flat arrays, for repeated clearance queries.

    ``cx, cy`` (m): core axis; ``z0, z1`` (m): core bottom and top; ``radius``
    (m).  Built once per problem by the cost; :func:`obstacle_clearance` is the
    one-shot equivalent.
    """

    def __init__(self, problem: PlanningProblem):
        bottom, top, radius = problem.obstacle_arrays()
        self.cx = np.ascontiguousarray(bottom[:, 0])
        self.cy = np.ascontiguousarray(bottom[:, 1])
        self.z0 = np.ascontiguousarray(bottom[:, 2])
        self.z1 = np.ascontiguousarray(top[:, 2])
        self.radius = np.ascontiguousarray(radius)
        self.count = int(radius.size)

    def clearance(self, seg_start: np.ndarray, seg_end: np.ndarray) -> np.ndarray:
        """Exact clearances ``(..., g)``, as :func:`obstacle_clearance`."""
        a, b, lead = self._flat_segments(seg_start, seg_end)
        g = self.count
        out = np.empty((a.shape[0], g))
        d = b - a
        # Obstacles on the first axis, so numpy's inner loops run over the many
        # segments rather than the few obstacles; chunks keep the kernel's
        # temporaries in cache.
        col = (slice(None), None)
        step = max(_DENSE_CHUNK // max(g, 1), 1)
        for lo in range(0, a.shape[0], step):
            sl = slice(lo, lo + step)
            best = _vertical_distance_sq(a[sl, 0] - self.cx[col], a[sl, 1] - self.cy[col], a[sl, 2], d[sl, 0],
                                         d[sl, 1], d[sl, 2], self.z0[col], self.z1[col])
            clear = np.sqrt(best)
            clear -= self.radius[col]
            out[sl] = clear.T
        return out.reshape(lead + (g,))

    def clearance_within(self, seg_start: np.ndarray, seg_end: np.ndarray, limit: float) -> np.ndarray:
        """Clearances ``(..., g)`` that are exact wherever the clearance is below ``limit``.

        Pairs (segment, obstacle) whose axis-aligned bounding boxes are more
        than ``radius + limit`` apart along some axis (plus a micrometre of
        slack for rounding) cannot come closer, so their clearance is reported
        as ``+inf`` instead of being computed; every other pair gets exactly
        the value :meth:`clearance` gives.  Anything that only depends on
        ``min(clearance, limit)`` -- the threat inside a safety margin of
        ``limit`` and the penetration penalty -- is therefore unchanged, at a
        fraction of the cost on maps where each segment is near few obstacles.
        """
        a, b, lead = self._flat_segments(seg_start, seg_end)
        out = np.full((a.shape[0], self.count), np.inf)
        seg, ob, clear = self.near_pairs(a, b, limit)
        out.reshape(-1)[seg * self.count + ob] = clear
        return out.reshape(lead + (self.count,))

    def near_pairs(self, a: np.ndarray, b: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sparse form of :meth:`clearance_within` for flat segments ``a, b`` ``(m, 3)``.

        Returns ``(seg, ob, clear)``: the pairs not ruled out by the bounding
        box test, in increasing ``(ob, seg)`` order, and their exact
        clearances.  Every pair with a clearance below ``limit`` is included.
        """
        m, g = a.shape[0], self.count
        if g == 0 or m == 0:
            empty = np.zeros(0, dtype=np.intp)
            return empty, empty, np.zeros(0)
        reach = np.maximum(self.radius + float(limit), 0.0) + _PRUNE_SLACK
        col = (slice(None), None)
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        # (g, m) boolean tests: cheap, and inner loops over the many segments.
        keep = lo[:, 0] <= (self.cx + reach)[col]
        keep &= hi[:, 0] >= (self.cx - reach)[col]
        keep &= lo[:, 1] <= (self.cy + reach)[col]
        keep &= hi[:, 1] >= (self.cy - reach)[col]
        keep &= lo[:, 2] <= (self.z1 + reach)[col]
        keep &= hi[:, 2] >= (self.z0 - reach)[col]
        ob, seg = np.divmod(np.flatnonzero(keep), m)
        if seg.size == 0:
            return seg, ob, np.zeros(0)
        a0 = a[seg]
        d = b[seg]
        d -= a0
        best = _vertical_distance_sq(a0[:, 0] - self.cx[ob], a0[:, 1] - self.cy[ob], a0[:, 2], d[:, 0], d[:, 1],
                                     d[:, 2], self.z0[ob], self.z1[ob])
        clear = np.sqrt(best)
        clear -= self.radius[ob]
        return seg, ob, clear

    @staticmethod
    def _flat_segments(seg_start, seg_end):
        a, b = np.broadcast_arrays(np.asarray(seg_start, dtype=float), np.asarray(seg_end, dtype=float))
        if a.shape[-1:] != (3,):
            raise ValueError(f"segment end points must have 3 components, got shape {a.shape}")
        return a.reshape(-1, 3), b.reshape(-1, 3), a.shape[:-1]


def obstacle_clearance(problem: PlanningProblem, seg_start: np.ndarray, seg_end: np.ndarray) -> np.ndarray:
    """Clearance of straight segments to each obstacle surface, m.

    ``seg_start``, ``seg_end``: arrays ``(..., 3)``.  Returns ``(..., g)``: the
    smallest distance from each segment to each obstacle's surface (negative
    inside: minus the penetration depth of the core model).  Exact, not sampled.
    """
    return ObstacleCores(problem).clearance(seg_start, seg_end)


def point_clearance(problem: PlanningProblem, points: np.ndarray) -> np.ndarray:
    """Smallest clearance of each point to any obstacle or the terrain, m (``(...,)``).

    ``+inf`` when the map has neither obstacles nor terrain.
    """
    pts = np.asarray(points, dtype=float)
    clearance = np.full(pts.shape[:-1], np.inf)
    if problem.obstacles:
        clearance = np.minimum(clearance, obstacle_clearance(problem, pts, pts).min(axis=-1))
    if problem.terrain is not None:
        clearance = np.minimum(clearance, pts[..., 2] - problem.terrain.height(pts[..., 0], pts[..., 1]))
    return clearance


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

def validate(problem: PlanningProblem, require_obstacles: bool = False) -> None:
    """Check a problem; raise :class:`PlanningError` with the matching code.

    Checks, in this order: finite numbers and sane parameters
    (INVALID_REQUEST), start == goal (INVALID_REQUEST), empty map when
    ``require_obstacles`` (EMPTY_MAP; a node sets it for a user map override,
    while the core itself plans on empty maps), start / goal outside the box or
    the altitude limits (START/GOAL_OUT_OF_BOUNDS), start / goal closer than
    ``safety_margin`` to an obstacle or the terrain (START/GOAL_OCCUPIED).
    """
    inv = ErrorCode.INVALID_REQUEST
    for key in ("start", "goal", "bounds_min", "bounds_max"):
        if not np.all(np.isfinite(getattr(problem, key))):
            raise PlanningError(inv, f"{key} has NaN or infinite components: {getattr(problem, key).tolist()}")
    if not np.all(problem.bounds_max > problem.bounds_min):
        raise PlanningError(inv, f"bounds_max {problem.bounds_max.tolist()} must exceed bounds_min "
                                 f"{problem.bounds_min.tolist()} on every axis")
    scalars = {
        "z_min": problem.z_min, "z_max": problem.z_max, "safety_margin": problem.safety_margin,
        "weight_length": problem.weight_length, "weight_threat": problem.weight_threat,
        "max_turn_angle": problem.max_turn_angle, "max_climb_angle": problem.max_climb_angle,
        "max_initial_heading": problem.max_initial_heading,
    }
    for key, value in scalars.items():
        if not math.isfinite(value):
            raise PlanningError(inv, f"{key} is not finite: {value}")
    if not (problem.bounds_min[2] <= problem.z_min < problem.z_max <= problem.bounds_max[2]):
        raise PlanningError(inv, f"altitude limits need bounds_min.z <= z_min < z_max <= bounds_max.z, got "
                                 f"z_min={problem.z_min}, z_max={problem.z_max}, box z "
                                 f"[{problem.bounds_min[2]}, {problem.bounds_max[2]}]")
    if problem.safety_margin < 0.0:
        raise PlanningError(inv, f"safety_margin must be >= 0, got {problem.safety_margin}")
    if problem.weight_length <= 0.0 or problem.weight_threat < 0.0:
        raise PlanningError(inv, "weights need weight_length > 0 and weight_threat >= 0")
    if not 0.0 < problem.max_turn_angle <= math.pi:
        raise PlanningError(inv, f"max_turn_angle must be in (0, pi], got {problem.max_turn_angle}")
    if not 0.0 < problem.max_climb_angle < math.pi / 2:
        raise PlanningError(inv, f"max_climb_angle must be in (0, pi/2), got {problem.max_climb_angle}")
    if not 0.0 <= problem.max_initial_heading <= math.pi:
        raise PlanningError(inv, f"max_initial_heading must be in [0, pi], got {problem.max_initial_heading}")
    if problem.n_waypoints < 3:
        raise PlanningError(inv, f"n_waypoints must be >= 3 (start, goal and a free point), got {problem.n_waypoints}")
    for i, ob in enumerate(problem.obstacles):
        if not (np.all(np.isfinite(ob.center)) and math.isfinite(ob.radius) and math.isfinite(ob.height)):
            raise PlanningError(inv, f"obstacles[{i}] has NaN or infinite values")
        if ob.radius <= 0.0 or ob.height < 0.0:
            raise PlanningError(inv, f"obstacles[{i}] needs radius > 0 and height >= 0, got "
                                     f"radius={ob.radius}, height={ob.height}")
    if problem.terrain is not None:
        for i, hill in enumerate(problem.terrain.hills):
            vals = (hill.x, hill.y, hill.height, hill.sigma)
            if not all(math.isfinite(v) for v in vals) or hill.sigma <= 0.0:
                raise PlanningError(inv, f"terrain.hills[{i}] needs finite values and sigma > 0")
    if np.linalg.norm(problem.goal - problem.start) < 1e-6:
        raise PlanningError(inv, f"start equals goal: {problem.start.tolist()}")
    if require_obstacles and not problem.obstacles:
        raise PlanningError(ErrorCode.EMPTY_MAP, "map override has no obstacles: nothing to plan around")
    for label, point, out_code, occ_code in (
        ("start", problem.start, ErrorCode.START_OUT_OF_BOUNDS, ErrorCode.START_OCCUPIED),
        ("goal", problem.goal, ErrorCode.GOAL_OUT_OF_BOUNDS, ErrorCode.GOAL_OCCUPIED),
    ):
        if np.any(point < problem.bounds_min) or np.any(point > problem.bounds_max):
            raise PlanningError(out_code, f"{label} {point.tolist()} is outside the map box "
                                          f"{problem.bounds_min.tolist()} .. {problem.bounds_max.tolist()}")
        if not problem.z_min <= point[2] <= problem.z_max:
            raise PlanningError(out_code, f"{label} altitude {point[2]} m is outside "
                                          f"[z_min, z_max] = [{problem.z_min}, {problem.z_max}] m")
        if problem.obstacles:
            clear = obstacle_clearance(problem, point, point)
            k = int(np.argmin(clear))
            if clear[k] < problem.safety_margin:
                where = "inside" if clear[k] < 0 else "within the safety margin of"
                raise PlanningError(occ_code, f"{label} {point.tolist()} is {where} obstacles[{k}] "
                                              f"(clearance {clear[k]:.2f} m, margin {problem.safety_margin} m)")
        if problem.terrain is not None:
            gap = float(point[2] - problem.terrain.height(point[0], point[1]))
            if gap < problem.safety_margin:
                raise PlanningError(occ_code, f"{label} {point.tolist()} is {gap:.2f} m above the terrain, "
                                              f"less than the safety margin {problem.safety_margin} m")


# ---------------------------------------------------------------------------
# scenario files
# ---------------------------------------------------------------------------

_DEG_KEYS = {"max_turn_angle_deg": "max_turn_angle", "max_climb_angle_deg": "max_climb_angle",
             "max_initial_heading_deg": "max_initial_heading"}
_PLAIN_KEYS = {"name", "bounds_min", "bounds_max", "start", "goal", "n_waypoints", "z_min", "z_max",
               "safety_margin", "weight_length", "weight_threat"}
_SCENARIO_KEYS = _PLAIN_KEYS | set(_DEG_KEYS) | {"obstacles", "terrain", "description", "best_known"}


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"field '{where}': expected a number, got {value!r}")
    return float(value)


def _triple(value: Any, where: str) -> list:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f"field '{where}': expected a list of 3 numbers, got {value!r}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(value)]


def _check_keys(mapping: Mapping, allowed: Iterable[str], where: str) -> None:
    unknown = sorted(set(mapping) - set(allowed))
    if unknown:
        raise ScenarioError(f"field '{where}{unknown[0]}': unknown key; valid keys: {', '.join(sorted(allowed))}")


def problem_from_dict(data: Mapping, source: str = "<dict>") -> PlanningProblem:
    """Build a :class:`PlanningProblem` from a scenario mapping (the YAML schema).

    Keys: ``name``, ``description`` (ignored), ``bounds_min``, ``bounds_max``,
    ``start``, ``goal`` (required, lists of 3 numbers, m), ``n_waypoints``,
    ``z_min``, ``z_max``, ``safety_margin``, ``weight_length``,
    ``weight_threat``, ``max_turn_angle_deg``, ``max_climb_angle_deg``,
    ``max_initial_heading_deg`` (degrees here, radians in the dataclass),
    ``obstacles`` (list of ``{kind, center, radius[, height]}``),
    ``terrain`` (``{hills: [{x, y, height, sigma}, ...]}``) and
    ``best_known`` (``{cost, length[, how]}``, see :class:`BestKnown`).

    Raises :class:`ScenarioError` naming the offending field.  Semantic checks
    (occupied start, ...) are :func:`validate`'s job.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: top level must be a mapping, got {type(data).__name__}")
    _check_keys(data, _SCENARIO_KEYS, "")
    for key in ("start", "goal"):
        if key not in data:
            raise ScenarioError(f"field '{key}': required")
    kwargs: dict[str, Any] = {}
    for key in ("bounds_min", "bounds_max", "start", "goal"):
        if key in data:
            kwargs[key] = _triple(data[key], key)
    for key in ("z_min", "z_max", "safety_margin", "weight_length", "weight_threat"):
        if key in data and data[key] is not None:
            kwargs[key] = _number(data[key], key)
    for key, target in _DEG_KEYS.items():
        if key in data:
            kwargs[target] = math.radians(_number(data[key], key))
    if "n_waypoints" in data:
        n = data["n_waypoints"]
        if isinstance(n, bool) or not isinstance(n, int):
            raise ScenarioError(f"field 'n_waypoints': expected an integer, got {n!r}")
        kwargs["n_waypoints"] = n
    kwargs["name"] = str(data.get("name", Path(source).stem))
    obstacles = []
    raw_obs = data.get("obstacles") or []
    if not isinstance(raw_obs, list):
        raise ScenarioError("field 'obstacles': expected a list")
    for i, ob in enumerate(raw_obs):
        where = f"obstacles[{i}]"
        if not isinstance(ob, Mapping):
            raise ScenarioError(f"field '{where}': expected a mapping")
        _check_keys(ob, ("kind", "center", "radius", "height"), where + ".")
        for key in ("kind", "center", "radius"):
            if key not in ob:
                raise ScenarioError(f"field '{where}.{key}': required")
        kind = str(ob["kind"]).lower()
        if kind not in OBSTACLE_KINDS:
            raise ScenarioError(f"field '{where}.kind': unknown kind {ob['kind']!r}; "
                                f"valid kinds: {', '.join(OBSTACLE_KINDS)}")
        if kind == "cylinder" and "height" not in ob:
            raise ScenarioError(f"field '{where}.height': required for a cylinder")
        radius = _number(ob["radius"], where + ".radius")
        height = _number(ob.get("height", 0.0), where + ".height")
        if radius <= 0:
            raise ScenarioError(f"field '{where}.radius': must be > 0, got {radius}")
        if height < 0:
            raise ScenarioError(f"field '{where}.height': must be >= 0, got {height}")
        obstacles.append(Obstacle(kind, _triple(ob["center"], where + ".center"), radius, height))
    kwargs["obstacles"] = tuple(obstacles)
    if data.get("terrain") is not None:
        terrain = data["terrain"]
        if not isinstance(terrain, Mapping):
            raise ScenarioError("field 'terrain': expected a mapping with 'hills'")
        _check_keys(terrain, ("hills",), "terrain.")
        hills = []
        for i, hill in enumerate(terrain.get("hills") or []):
            where = f"terrain.hills[{i}]"
            if not isinstance(hill, Mapping):
                raise ScenarioError(f"field '{where}': expected a mapping")
            _check_keys(hill, ("x", "y", "height", "sigma"), where + ".")
            vals = {}
            for key in ("x", "y", "height", "sigma"):
                if key not in hill:
                    raise ScenarioError(f"field '{where}.{key}': required")
                vals[key] = _number(hill[key], f"{where}.{key}")
            if vals["sigma"] <= 0:
                raise ScenarioError(f"field '{where}.sigma': must be > 0")
            hills.append(Hill(**vals))
        kwargs["terrain"] = Terrain(tuple(hills))
    if data.get("best_known") is not None:
        best = data["best_known"]
        if not isinstance(best, Mapping):
            raise ScenarioError("field 'best_known': expected a mapping with 'cost', 'length' and 'how'")
        _check_keys(best, ("cost", "length", "how"), "best_known.")
        vals = {}
        for key in ("cost", "length"):
            if key not in best:
                raise ScenarioError(f"field 'best_known.{key}': required")
            vals[key] = _number(best[key], f"best_known.{key}")
            if not (math.isfinite(vals[key]) and vals[key] > 0.0):
                raise ScenarioError(f"field 'best_known.{key}': must be a finite number > 0, got {best[key]!r}")
        kwargs["best_known"] = BestKnown(vals["cost"], vals["length"], str(best.get("how", "")))
    return PlanningProblem(**kwargs)


def load_scenario(path: str | os.PathLike, validate_problem: bool = True) -> PlanningProblem:
    """Read a scenario YAML file into a :class:`PlanningProblem`.

    Raises :class:`ScenarioError` for schema errors (naming the field) and,
    when ``validate_problem``, :class:`PlanningError` from :func:`validate`.
    """
    path = Path(path)
    with path.open("r", encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    problem = problem_from_dict(data, source=str(path))
    if validate_problem:
        validate(problem)
    return problem


def maps_dir() -> Path:
    """Directory holding the bundled ``*.yaml`` maps.

    Looked up in this order: the source tree (``<package root>/config/maps``)
    and an installed ``share/quad_planner/config/maps`` next to the Python
    install prefix.  A node would rather pass the directory from
    ``ament_index_python`` to :func:`load_map`.
    """
    here = Path(__file__).resolve()
    candidates = [here.parents[1] / "config" / "maps"]
    for parent in here.parents:
        candidates.append(parent / "share" / "quad_planner" / "config" / "maps")
    for cand in candidates:
        if cand.is_dir():
            return cand
    raise FileNotFoundError("quad_planner maps directory not found; searched: " + ", ".join(map(str, candidates)))


def available_maps(directory: str | os.PathLike | None = None) -> tuple[str, ...]:
    """Names (file stems) of the maps in ``directory`` (default :func:`maps_dir`)."""
    d = Path(directory) if directory is not None else maps_dir()
    return tuple(sorted(p.stem for p in d.glob("*.yaml")))


def load_map(name: str, directory: str | os.PathLike | None = None, validate_problem: bool = True) -> PlanningProblem:
    """Load a bundled map by name (``"default"``, ``"empty"``, ``"small"``, ...).

    Unknown names raise ``ValueError`` listing the available ones.
    """
    d = Path(directory) if directory is not None else maps_dir()
    names = available_maps(d)
    if name not in names:
        raise ValueError(f"unknown map {name!r}; valid maps: {', '.join(names)}")
    return load_scenario(d / f"{name}.yaml", validate_problem=validate_problem)


def default_problem() -> PlanningProblem:
    """The paper-scale cluttered map ``config/maps/default.yaml``."""
    return load_map("default")
