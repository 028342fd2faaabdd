"""Reference trajectories: ``reference(t) -> Reference`` (world ENU, SI) and ``duration`` (s).

Before t = 0 every reference holds its first point, after ``duration`` its last one, both at
rest, so a caller may sample outside the nominal interval.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from .base import Reference, _vec3


class Hover:
    """Hold ``position`` (m, world ENU) at ``yaw`` (rad) for ``duration`` s."""

    def __init__(self, position, yaw: float = 0.0, duration: float = 10.0) -> None:
        self.position = _vec3(position, "position")
        self.yaw = float(yaw)
        self.duration = _positive(duration, "duration")

    @property
    def start(self) -> np.ndarray:
        return self.position.copy()

    def __call__(self, t: float) -> Reference:
        return Reference(self.position, yaw=self.yaw)


class Step:
    """Hold ``initial`` until ``step_time``, then ``final`` (a set-point step, no feed-forward).

    Args:
        initial, final: (3,) m, world ENU.
        step_time: s at which the set-point switches.
        duration: s, total length.
        yaw, final_yaw: rad before / after the step (``final_yaw`` defaults to ``yaw``).
    """

    def __init__(self, initial, final, step_time: float = 1.0, duration: float = 10.0,
                 yaw: float = 0.0, final_yaw: float | None = None) -> None:
        self.initial = _vec3(initial, "initial")
        self.final = _vec3(final, "final")
        self.step_time = float(step_time)
        self.duration = _positive(duration, "duration")
        self.yaw = float(yaw)
        self.final_yaw = self.yaw if final_yaw is None else float(final_yaw)

    @property
    def start(self) -> np.ndarray:
        return self.initial.copy()

    def __call__(self, t: float) -> Reference:
        if t < self.step_time:
            return Reference(self.initial, yaw=self.yaw)
        return Reference(self.final, yaw=self.final_yaw)


@dataclass(frozen=True)
class SpiralConfig:
    """The paper's 3-D spiral (Section 5.3): turns of ``radius`` climbing linearly in phase.

    Attributes:
        radius: m (paper: 5).
        turns: number of revolutions (paper: 3).
        z_start, z_end: m, altitude at the first and last point (paper: 3 -> 10).
        duration: s, total time including the lead-in and lead-out ramps.
        ramp_time: s, length of each smooth speed ramp at the start and the end.
        center: (x, y) m of the spiral axis in world ENU.
        yaw: rad, constant heading.
    """

    radius: float = 5.0
    turns: float = 3.0
    z_start: float = 3.0
    z_end: float = 10.0
    duration: float = 40.0
    ramp_time: float = 4.0
    center: tuple = (0.0, 0.0)
    yaw: float = 0.0


class Spiral:
    """The paper's spiral with analytic velocity and acceleration feed-forward.

    Position at phase ``phi`` (rad)::

        p(phi) = (cx + R cos(phi), cy + R sin(phi), z_start + (z_end - z_start) phi / (2 pi turns))

    so it starts at ``(cx + R, cy, z_start)`` and the altitude grows linearly along the curve.
    The phase rate rises from 0 to its cruise value over ``ramp_time`` with a smoothstep
    profile (3 s^2 - 2 s^3) and falls back to 0 the same way at the end; position, velocity and
    acceleration are therefore continuous and start and end at rest. The vehicle is meant to
    start hovering on the first point (``start``), so no separate approach segment is needed.

    Args:
        config: :class:`SpiralConfig`, or None for the paper's values with a 40 s duration.
        **overrides: fields of :class:`SpiralConfig` (e.g. ``duration=20.0``).
    """

    def __init__(self, config: SpiralConfig | None = None, **overrides) -> None:
        config = config if config is not None else SpiralConfig()
        if overrides:
            valid = list(SpiralConfig.__dataclass_fields__)
            unknown = sorted(set(overrides) - set(valid))
            if unknown:
                raise ValueError(f"unknown SpiralConfig field(s) {unknown}; valid: {valid}")
            config = SpiralConfig(**{**config.__dict__, **overrides})
        self.config = config
        c = config
        _positive(c.radius, "radius")
        _positive(c.turns, "turns")
        self.duration = _positive(c.duration, "duration")
        if not 0.0 <= c.ramp_time <= 0.5 * c.duration:
            raise ValueError(f"ramp_time: must be in [0, duration / 2], got {c.ramp_time!r}")
        self.total_phase = 2.0 * math.pi * float(c.turns)
        # Each ramp covers half of what the cruise rate would in the same time.
        self.phase_rate = self.total_phase / (c.duration - c.ramp_time)
        self._climb = (float(c.z_end) - float(c.z_start)) / self.total_phase
        self._center = np.array([float(c.center[0]), float(c.center[1])])

    @property
    def start(self) -> np.ndarray:
        """(3,) m, the first point (where the vehicle should hover at t = 0)."""
        return self.position_at_phase(0.0)

    def position_at_phase(self, phi: float) -> np.ndarray:
        c = self.config
        return np.array([self._center[0] + c.radius * math.cos(phi),
                         self._center[1] + c.radius * math.sin(phi),
                         c.z_start + self._climb * phi])

    def phase(self, t: float) -> tuple[float, float, float]:
        """(phi, phi', phi'') at time t: rad, rad/s, rad/s^2."""
        c = self.config
        w, tr, T = self.phase_rate, c.ramp_time, c.duration
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return self.total_phase, 0.0, 0.0
        if tr > 0.0 and t < tr:
            s = t / tr
            return (w * tr * (s ** 3 - 0.5 * s ** 4), w * (3 * s ** 2 - 2 * s ** 3),
                    w * (6 * s - 6 * s ** 2) / tr)
        if tr > 0.0 and t > T - tr:
            s = (T - t) / tr
            return (self.total_phase - w * tr * (s ** 3 - 0.5 * s ** 4),
                    w * (3 * s ** 2 - 2 * s ** 3), -w * (6 * s - 6 * s ** 2) / tr)
        return w * (0.5 * tr + (t - tr)), w, 0.0

    def __call__(self, t: float) -> Reference:
        phi, dphi, ddphi = self.phase(float(t))
        r = self.config.radius
        cp, sp = math.cos(phi), math.sin(phi)
        d1 = np.array([-r * sp, r * cp, self._climb])       # dp/dphi
        d2 = np.array([-r * cp, -r * sp, 0.0])              # d2p/dphi2
        return Reference(position=self.position_at_phase(phi), velocity=d1 * dphi,
                         acceleration=d2 * dphi * dphi + d1 * ddphi, yaw=self.config.yaw)


class PathReference:
    """Time parametrisation of a sampled path under speed and acceleration limits.

    The points are joined by a C2 cubic spline in cumulative chord length (it passes through
    every point; two points give a straight line), sampled on a fine grid (``resolution`` m).
    The speed profile along arc length s is the largest one that

    * never exceeds ``max_speed``;
    * keeps the centripetal acceleration v^2 kappa within a_n = max_acceleration / sqrt(2)
      (curvature kappa from eq. 28 on the spline): v <= sqrt(a_n / kappa);
    * changes speed with |dv/dt| <= a_t = max_acceleration / sqrt(2) (constant tangential
      acceleration between grid points, from forward and backward passes);
    * starts and ends at rest.

    Splitting the budget equally keeps the total acceleration |a| <= max_acceleration.
    ``reference(t)`` returns the position on the spline, velocity r'(s) s' and acceleration
    r''(s) s'^2 + r'(s) s'' (world ENU).

    Args:
        points: (N, 3) m, world ENU (e.g. the planner's 200 B-spline samples); consecutive
            duplicates are dropped.
        max_speed: m/s.
        max_acceleration: m/s^2.
        yaw: rad, constant heading.
        resolution: m, grid spacing of the speed profile.
    """

    def __init__(self, points, max_speed: float, max_acceleration: float, yaw: float = 0.0,
                 resolution: float = 0.25) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
            raise ValueError(f"points must have shape (N >= 2, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        self.max_speed = _positive(max_speed, "max_speed")
        self.max_acceleration = _positive(max_acceleration, "max_acceleration")
        resolution = _positive(resolution, "resolution")
        self.yaw = float(yaw)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
        pts = pts[keep]
        if pts.shape[0] < 2:
            raise ValueError("points must contain at least two distinct positions")
        self.points = pts
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if pts.shape[0] == 2:
            self._spline = CubicSpline(chord, pts, bc_type=((1, (pts[1] - pts[0]) / chord[-1]),
                                                            (1, (pts[1] - pts[0]) / chord[-1])))
        else:
            self._spline = CubicSpline(chord, pts, bc_type="natural")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

        n_grid = max(int(math.ceil(chord[-1] / resolution)), 1) * 4 + 1
        u = np.linspace(0.0, chord[-1], n_grid)
        d1 = self._d1(u)
        d2 = self._d2(u)
        speed_u = np.linalg.norm(d1, axis=1)
        mid = 0.5 * (speed_u[1:] + speed_u[:-1])
        ds = mid * np.diff(u)                               # trapezoidal arc length
        s = np.concatenate([[0.0], np.cumsum(ds)])
        kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / np.maximum(speed_u, 1e-12) ** 3
        a_n = a_t = self.max_acceleration / math.sqrt(2.0)
        with np.errstate(divide="ignore"):
            v_curv = np.where(kappa > 1e-12, np.sqrt(a_n / np.maximum(kappa, 1e-300)), np.inf)
        v = np.minimum(self.max_speed, v_curv)
        v[0] = v[-1] = 0.0
        for i in range(1, v.size):
            v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * a_t * ds[i - 1]))
        for i in range(v.size - 2, -1, -1):
            v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * a_t * ds[i]))
        # Segment times of a constant-acceleration speed change; a segment whose ends are both
        # at rest only occurs for a degenerate one-segment path and would never be traversed.
        with np.errstate(divide="ignore", invalid="ignore"):
            dt_seg = np.where(v[1:] + v[:-1] > 0.0, 2.0 * ds / (v[1:] + v[:-1]), 0.0)
        self._u = u
        self._s = s
        self._v = v
        self._ds = ds
        safe_ds = np.where(ds > 0.0, ds, 1.0)
        self._acc = np.where(ds > 0.0, (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * safe_ds), 0.0)
        self._t = np.concatenate([[0.0], np.cumsum(dt_seg)])
        self.duration = float(self._t[-1])
        self.length = float(s[-1])
        self.curvature = kappa

    @property
    def start(self) -> np.ndarray:
        return self.points[0].copy()

    def speed_profile(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, s, v) on the internal grid: s, m, arc length; v, m/s, planned speed."""
        return self._t.copy(), self._s.copy(), self._v.copy()

    def __call__(self, t: float) -> Reference:
        t = float(t)
        if t <= 0.0:
            return Reference(self.points[0], yaw=self.yaw)
        if t >= self.duration:
            return Reference(self._spline(self._u[-1]), yaw=self.yaw)
        i = int(np.searchsorted(self._t, t, side="right")) - 1
        i = min(max(i, 0), self._ds.size - 1)
        tau = t - self._t[i]
        acc = self._acc[i]
        sdot = self._v[i] + acc * tau
        s_local = min(self._v[i] * tau + 0.5 * acc * tau * tau, self._ds[i])
        du = self._u[i + 1] - self._u[i]
        scale = du / self._ds[i] if self._ds[i] > 0.0 else 0.0    # du/ds within the segment
        u = self._u[i] + s_local * scale
        udot = sdot * scale
        uddot = acc * scale
        d1 = self._d1(u)
        return Reference(position=self._spline(u), velocity=d1 * udot,
                         acceleration=self._d2(u) * udot * udot + d1 * uddot, yaw=self.yaw)


def _positive(value, name: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return value


#: Reference classes by name (for scenario files).
REFERENCES = {"hover": Hover, "step": Step, "spiral": Spiral, "path": PathReference}
