"""Seeded random maps: :class:`MapGenConfig` and :func:`generate`.

World frame ENU, metres; angles in degrees where a name ends in ``_deg``.

A map is drawn in three steps from one ``numpy.random.Generator``:

1. **Start and goal**: uniformly in their horizontal regions and altitude
   ranges, re-drawn until they are ``min_start_goal_distance`` apart
   horizontally.
2. **Obstacles**, each standing on the ground (z = 0):

   * ``line_obstacles`` dome-cylinders placed *across the straight start-goal
     line*: centre within ``line_offset`` of its radius from the line
     (horizontally), at evenly spread fractions of the way, with a body of
     ``tall_height`` (above the flight ceiling by default), so the straight
     line is blocked and cannot be flown over there;
   * the rest: a dome-cylinder with probability ``cylinder_fraction``, else a
     hemisphere, with radius and body height drawn uniformly from their ranges;
     a cylinder is tall (body ``tall_height``) with probability
     ``tall_fraction``.  With probability ``clutter_density`` the centre is
     drawn inside the band of half-width ``clutter_band`` about the straight
     line, else anywhere in the box (``placement_margin`` inside its edges).

   A draw is kept only if its footprint is ``min_gap`` from every other
   footprint and ``min_endpoint_distance`` from the start and the goal
   (horizontally); ``placement_tries`` draws per obstacle.
3. **Check**: the problem passes :func:`~quad_planner.problem.validate` and
   :func:`~quad_planner.free_space.route_exists` finds a route that clears
   every obstacle, treated as a full-height column, by the safety margin,
   inside the box and within the climb limit.  So every generated map is
   solvable with the planner's safety margin.

A failed step re-draws the whole map from the continuing random stream, at most
``max_attempts`` times, then :class:`MapGenerationError` says what failed how
often.  The same seed gives the same map.
"""
from __future__ import annotations

import dataclasses
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .free_space import route_exists
from .problem import Obstacle, PlanningError, PlanningProblem, validate

__all__ = ["MapGenConfig", "MapGenerationError", "generate", "config_from_dict"]


class MapGenerationError(ValueError):
    """No map satisfying the configuration was found within the attempt budget."""


def _pair(value: Any, name: str) -> tuple[float, float]:
    arr = tuple(float(v) for v in value)
    if len(arr) != 2 or not all(math.isfinite(v) for v in arr) or arr[0] > arr[1]:
        raise ValueError(f"MapGenConfig.{name} must be a finite range (low, high) with low <= high, got {value!r}")
    return arr


def _region(value: Any, name: str) -> tuple[tuple[float, float], tuple[float, float]]:
    try:
        lo, hi = (tuple(float(v) for v in corner) for corner in value)
    except (TypeError, ValueError):
        raise ValueError(f"MapGenConfig.{name} must be ((xmin, ymin), (xmax, ymax)), got {value!r}") from None
    if len(lo) != 2 or len(hi) != 2 or lo[0] > hi[0] or lo[1] > hi[1]:
        raise ValueError(f"MapGenConfig.{name} must be ((xmin, ymin), (xmax, ymax)) with min <= max, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class MapGenConfig:
    """Parameters of a generated map (m unless stated).  Defaults resemble the default map.

    bounds_min, bounds_max: map box (x, y, z).
    z_min, z_max: flight floor and ceiling.
    start_region, goal_region: ((xmin, ymin), (xmax, ymax)) where start / goal are drawn.
    start_altitude, goal_altitude: (low, high) altitude ranges of start / goal.
    min_start_goal_distance: horizontal start-goal distance at least this.
    n_obstacles: total obstacle count, line obstacles included.
    cylinder_fraction: probability that a (non-line) obstacle is a dome-cylinder
        rather than a hemisphere (the kinds mix), in [0, 1].
    cylinder_radius, cylinder_height: (low, high) radius and body height of cylinders.
    hemisphere_radius: (low, high) radius of hemispheres.
    tall_fraction: probability that a (non-line) cylinder gets body height
        ``tall_height`` instead, in [0, 1].
    tall_height: body height of tall cylinders; None = ``z_max + 10``, i.e.
        the full radius reaches above the ceiling and the column cannot be
        flown over.
    line_obstacles: cylinders placed across the straight start-goal line
        (always tall, see the module docstring).
    line_offset: horizontal distance of a line obstacle's axis from the line,
        at most this fraction of its radius, in [0, 1).
    clutter_density: probability that a (non-line) obstacle is drawn inside
        the band about the straight line rather than anywhere, in [0, 1].
    clutter_band: half-width of that band.
    min_gap: horizontal gap between any two obstacle footprints.
    min_endpoint_distance: horizontal gap from any footprint to the start and
        the goal (>= safety_margin, so start and goal validate).
    placement_margin: obstacle centres at least this far inside the box edges.
    safety_margin, n_waypoints, max_turn_angle_deg, max_climb_angle_deg,
        max_initial_heading_deg: the :class:`PlanningProblem` settings.
    max_attempts: whole-map draws before :class:`MapGenerationError`.
    placement_tries: draws per obstacle before the attempt is abandoned.
    """

    bounds_min: tuple = (0.0, 0.0, 0.0)
    bounds_max: tuple = (1000.0, 1000.0, 200.0)
    z_min: float = 10.0
    z_max: float = 180.0
    start_region: tuple = ((60.0, 60.0), (220.0, 220.0))
    goal_region: tuple = ((700.0, 700.0), (940.0, 940.0))
    start_altitude: tuple = (15.0, 40.0)
    goal_altitude: tuple = (15.0, 60.0)
    min_start_goal_distance: float = 750.0
    n_obstacles: int = 24
    cylinder_fraction: float = 0.7
    cylinder_radius: tuple = (40.0, 80.0)
    cylinder_height: tuple = (55.0, 110.0)
    hemisphere_radius: tuple = (55.0, 115.0)
    tall_fraction: float = 0.0
    tall_height: float | None = None
    line_obstacles: int = 0
    line_offset: float = 0.2
    clutter_density: float = 0.0
    clutter_band: float = 200.0
    min_gap: float = 25.0
    min_endpoint_distance: float = 60.0
    placement_margin: float = 20.0
    safety_margin: float = 10.0
    n_waypoints: int = 12
    max_turn_angle_deg: float = 45.0
    max_climb_angle_deg: float = 30.0
    max_initial_heading_deg: float = 90.0
    max_attempts: int = 200
    placement_tries: int = 400

    def __post_init__(self):
        for name in ("bounds_min", "bounds_max"):
            v = tuple(float(c) for c in getattr(self, name))
            if len(v) != 3:
                raise ValueError(f"MapGenConfig.{name} must have 3 components, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        for name in ("start_region", "goal_region"):
            object.__setattr__(self, name, _region(getattr(self, name), name))
        for name in ("start_altitude", "goal_altitude", "cylinder_radius", "cylinder_height", "hemisphere_radius"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))
        if not all(hi > lo for lo, hi in zip(self.bounds_min, self.bounds_max)):
            raise ValueError(f"MapGenConfig: bounds_max {self.bounds_max} must exceed bounds_min {self.bounds_min}")
        if not self.bounds_min[2] <= self.z_min < self.z_max <= self.bounds_max[2]:
            raise ValueError(f"MapGenConfig: need bounds_min.z <= z_min < z_max <= bounds_max.z, got "
                             f"z_min={self.z_min}, z_max={self.z_max}")
        for name in ("start_altitude", "goal_altitude"):
            lo, hi = getattr(self, name)
            if lo < self.z_min or hi > self.z_max:
                raise ValueError(f"MapGenConfig.{name} {getattr(self, name)} must lie in [z_min, z_max] = "
                                 f"[{self.z_min}, {self.z_max}]")
        for name in ("cylinder_radius", "hemisphere_radius"):
            if getattr(self, name)[0] <= 0.0:
                raise ValueError(f"MapGenConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.cylinder_height[0] < 0.0:
            raise ValueError(f"MapGenConfig.cylinder_height must be >= 0, got {self.cylinder_height}")
        for name in ("cylinder_fraction", "tall_fraction", "clutter_density"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"MapGenConfig.{name} must be in [0, 1], got {getattr(self, name)}")
        if not 0.0 <= self.line_offset < 1.0:
            raise ValueError(f"MapGenConfig.line_offset must be in [0, 1), got {self.line_offset}")
        if not 0 <= self.line_obstacles <= self.n_obstacles:
            raise ValueError(f"MapGenConfig: need 0 <= line_obstacles <= n_obstacles, got "
                             f"{self.line_obstacles} and {self.n_obstacles}")
        if self.tall_height is not None and self.tall_height < 0.0:
            raise ValueError(f"MapGenConfig.tall_height must be >= 0, got {self.tall_height}")
        for name in ("min_gap", "placement_margin", "clutter_band", "safety_margin", "min_start_goal_distance"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"MapGenConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.min_endpoint_distance < self.safety_margin:
            raise ValueError(f"MapGenConfig.min_endpoint_distance ({self.min_endpoint_distance}) must be at least "
                             f"the safety_margin ({self.safety_margin}), or start / goal would be occupied")
        if self.max_attempts < 1 or self.placement_tries < 1:
            raise ValueError("MapGenConfig.max_attempts and placement_tries must be >= 1")

    @property
    def body_height_tall(self) -> float:
        """Body height of tall cylinders, m (``tall_height`` or ``z_max + 10``)."""
        return self.z_max + 10.0 if self.tall_height is None else float(self.tall_height)


def config_from_dict(data: Mapping | None) -> MapGenConfig:
    """A :class:`MapGenConfig` from a mapping of field overrides (lists for tuples).

    Unknown fields raise ``ValueError`` listing the valid ones.
    """
    data = dict(data or {})
    valid = {f.name for f in dataclasses.fields(MapGenConfig)}
    unknown = sorted(set(data) - valid)
    if unknown:
        raise ValueError(f"unknown map generator field {unknown[0]!r}; valid fields: {', '.join(sorted(valid))}")
    return MapGenConfig(**data)


class _Attempt(Exception):
    """One whole-map draw failed; the reason is counted and the map re-drawn."""


def _draw_endpoints(cfg: MapGenConfig, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    for _ in range(cfg.placement_tries):
        start_xy = rng.uniform(*cfg.start_region)
        goal_xy = rng.uniform(*cfg.goal_region)
        if np.linalg.norm(goal_xy - start_xy) >= cfg.min_start_goal_distance:
            start = np.append(start_xy, rng.uniform(*cfg.start_altitude))
            goal = np.append(goal_xy, rng.uniform(*cfg.goal_altitude))
            return start, goal
    raise _Attempt("start and goal regions rarely give the minimum start-goal distance")


def _footprint_ok(xy, radius, placed, endpoints, cfg: MapGenConfig) -> bool:
    lo = np.array(cfg.bounds_min[:2]) + cfg.placement_margin
    hi = np.array(cfg.bounds_max[:2]) - cfg.placement_margin
    if np.any(xy < lo) or np.any(xy > hi):
        return False
    for e in endpoints:
        if np.linalg.norm(xy - e[:2]) < radius + cfg.min_endpoint_distance:
            return False
    for other_xy, other_radius in placed:
        if np.linalg.norm(xy - other_xy) < radius + other_radius + cfg.min_gap:
            return False
    return True


def _draw_obstacles(cfg: MapGenConfig, rng: np.random.Generator, start, goal) -> list[Obstacle]:
    s, g = start[:2], goal[:2]
    along = g - s
    length = float(np.linalg.norm(along))
    direction = along / length
    normal = np.array([-direction[1], direction[0]])
    placed: list[tuple[np.ndarray, float]] = []
    obstacles: list[Obstacle] = []
    n_line = cfg.line_obstacles
    for k in range(cfg.n_obstacles):
        on_line = k < n_line
        for _ in range(cfg.placement_tries):
            if on_line:
                kind, radius, height = "cylinder", rng.uniform(*cfg.cylinder_radius), cfg.body_height_tall
                # Evenly spread over the middle of the line, jittered, so line
                # obstacles rarely fight each other for the same stretch.
                centre_fraction = 0.2 + 0.6 * (k + 0.5) / n_line
                fraction = centre_fraction + rng.uniform(-0.3, 0.3) / n_line
                offset = rng.uniform(-cfg.line_offset, cfg.line_offset) * radius
                xy = s + fraction * along + offset * normal
            else:
                if rng.random() < cfg.cylinder_fraction:
                    kind, radius = "cylinder", rng.uniform(*cfg.cylinder_radius)
                    height = cfg.body_height_tall if rng.random() < cfg.tall_fraction \
                        else rng.uniform(*cfg.cylinder_height)
                else:
                    kind, radius, height = "hemisphere", rng.uniform(*cfg.hemisphere_radius), 0.0
                if rng.random() < cfg.clutter_density:
                    xy = s + rng.uniform(0.0, 1.0) * along + rng.uniform(-1.0, 1.0) * cfg.clutter_band * normal
                else:
                    xy = rng.uniform(cfg.bounds_min[:2], cfg.bounds_max[:2])
            if _footprint_ok(xy, radius, placed, (start, goal), cfg):
                placed.append((xy, radius))
                obstacles.append(Obstacle(kind, [xy[0], xy[1], 0.0], radius, height))
                break
        else:
            raise _Attempt(("line" if on_line else "other") + " obstacle found no free place")
    return obstacles


def generate(config: MapGenConfig | None = None, rng_or_seed: np.random.Generator | int | None = None,
             name: str | None = None) -> PlanningProblem:
    """Draw a solvable map (see the module docstring).

    Parameters
    ----------
    config : MapGenConfig, default ``MapGenConfig()``.
    rng_or_seed : a ``numpy.random.Generator`` (advanced by the draw) or an int
        seed; None means seed 0.  The same seed gives the same map.
    name : the problem's name; default ``gen:<seed>`` (``generated`` for an rng).

    Raises :class:`MapGenerationError` when ``config.max_attempts`` draws all
    fail, with the count of each reason.
    """
    cfg = config if config is not None else MapGenConfig()
    if isinstance(rng_or_seed, np.random.Generator):
        rng, label = rng_or_seed, "generated"
    else:
        seed = 0 if rng_or_seed is None else int(rng_or_seed)
        rng, label = np.random.default_rng(seed), f"gen:{seed}"
    reasons: Counter = Counter()
    for _ in range(cfg.max_attempts):
        try:
            start, goal = _draw_endpoints(cfg, rng)
            obstacles = _draw_obstacles(cfg, rng, start, goal)
        except _Attempt as why:
            reasons[str(why)] += 1
            continue
        problem = PlanningProblem(
            start=start, goal=goal, bounds_min=cfg.bounds_min, bounds_max=cfg.bounds_max,
            obstacles=tuple(obstacles), n_waypoints=cfg.n_waypoints, z_min=cfg.z_min, z_max=cfg.z_max,
            safety_margin=cfg.safety_margin, max_turn_angle=math.radians(cfg.max_turn_angle_deg),
            max_climb_angle=math.radians(cfg.max_climb_angle_deg),
            max_initial_heading=math.radians(cfg.max_initial_heading_deg), name=name or label,
        )
        try:
            validate(problem)
        except PlanningError as err:
            reasons[f"invalid ({err.code.name})"] += 1
            continue
        if route_exists(problem) is None:
            reasons["no route clearing the columns by the safety margin"] += 1
            continue
        return problem
    summary = "; ".join(f"{why}: {n}" for why, n in reasons.most_common())
    raise MapGenerationError(f"no solvable map in {cfg.max_attempts} attempts ({summary}); "
                             "loosen the configuration (fewer or smaller obstacles, smaller min_gap, "
                             "larger regions) or raise max_attempts")
