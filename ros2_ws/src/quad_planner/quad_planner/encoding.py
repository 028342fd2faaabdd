"""Spherical-coordinate path encoding (paper Section 3.2.1, bottom layer).

A path has ``n = problem.n_waypoints`` points ``P_0 = start, P_1 .. P_{n-2},
P_{n-1} = goal``.  The ``n - 2`` free points are produced by ``n - 2`` *free
segments*, each encoded by three numbers, so the decision vector has
``dim = 3 (n - 2)`` entries laid out segment by segment::

    x = [rho_1, psi_1, phi_1,  rho_2, psi_2, phi_2,  ...]

* ``rho_i`` (m): segment length, in ``[min_segment_factor, max_segment_factor]
  * D / (n - 1)`` where ``D = |goal - start|``.
* ``psi_i`` (rad): heading change, counter-clockwise about world +z (ENU),
  relative to the previous segment's heading.  For the first segment it is
  relative to the horizontal bearing from start to goal and bounded by
  ``max_initial_heading``; afterwards it is bounded by ``max_turn_angle``.
* ``phi_i`` (rad): climb (elevation) angle of the segment above the horizontal
  plane, bounded by ``max_climb_angle``.

Because the bounds are the vehicle limits, every vector in the box decodes to a
polyline whose free segments respect the turn and climb limits.  The goal is
reached exactly by one *closing segment* from ``P_{n-2}`` straight to the goal;
its length is whatever remains, and its turn and climb angles are not bounded
by the encoding, so :mod:`quad_planner.cost` adds a dominating penalty when they
exceed the limits.  The straight line start -> goal is representable (all
``psi = 0``, all ``phi`` equal to the goal's elevation angle and a total free
length below ``D``), so an empty map has the straight line as its optimum.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .problem import PlanningProblem

__all__ = ["SphericalEncoding", "wrap_angle", "decode_into"]


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles to ``[-pi, pi)``."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def decode_into(x, start, goal, reference_heading, out):
    """Compiled :meth:`SphericalEncoding.decode` of one vector ``x`` ``(dim,)`` into ``out`` ``(n, 3)``.

    ``start``, ``goal``: ``(3,)`` m, world ENU; ``reference_heading``: rad, the bearing of the goal.
    The same IEEE operations in the same order as the numpy decode (cumulative sums
    accumulate left to right, the start is added to the summed steps), so the waypoints
    agree to the last bit wherever ``cos`` and ``sin`` do (numba calls the C library's,
    numpy may use its own SIMD versions).
    """
    n_free = x.shape[0] // 3
    out[0, 0], out[0, 1], out[0, 2] = start[0], start[1], start[2]
    turned = sx = sy = sz = 0.0
    for i in range(n_free):
        rho, psi, phi = x[3 * i], x[3 * i + 1], x[3 * i + 2]
        # add.accumulate copies its first element, so 0.0 + psi never happens.
        turned = psi if i == 0 else turned + psi
        heading = reference_heading + turned
        horiz = rho * math.cos(phi)
        dx, dy, dz = horiz * math.cos(heading), horiz * math.sin(heading), rho * math.sin(phi)
        if i == 0:
            sx, sy, sz = dx, dy, dz
        else:
            sx, sy, sz = sx + dx, sy + dy, sz + dz
        out[i + 1, 0] = start[0] + sx
        out[i + 1, 1] = start[1] + sy
        out[i + 1, 2] = start[2] + sz
    out[n_free + 1, 0], out[n_free + 1, 1], out[n_free + 1, 2] = goal[0], goal[1], goal[2]


class SphericalEncoding:
    """Maps decision vectors ``(N, dim)`` to waypoint arrays ``(N, n, 3)`` and back.

    Parameters
    ----------
    problem : PlanningProblem
    min_segment_factor, max_segment_factor : float
        Bounds of ``rho`` as multiples of ``D / (n - 1)`` (the segment length
        of the evenly split straight line).  The upper default of 2 lets the
        free segments sum to nearly twice ``D`` for long detours.
    """

    def __init__(self, problem: PlanningProblem, min_segment_factor: float = 0.25,
                 max_segment_factor: float = 2.0):
        if not 0.0 < min_segment_factor < max_segment_factor:
            raise ValueError("need 0 < min_segment_factor < max_segment_factor")
        self.problem = problem
        self.n_points = problem.n_waypoints
        self.n_free = self.n_points - 2
        self.dim = 3 * self.n_free
        self.start = np.asarray(problem.start, dtype=float)
        self.goal = np.asarray(problem.goal, dtype=float)
        delta = self.goal - self.start
        self.distance = float(np.linalg.norm(delta))
        self.reference_heading = float(math.atan2(delta[1], delta[0]))
        nominal = self.distance / (self.n_points - 1)
        self.rho_min = min_segment_factor * nominal
        self.rho_max = max_segment_factor * nominal
        lower = np.empty((self.n_free, 3))
        upper = np.empty((self.n_free, 3))
        lower[:, 0], upper[:, 0] = self.rho_min, self.rho_max
        lower[:, 1], upper[:, 1] = -problem.max_turn_angle, problem.max_turn_angle
        lower[0, 1], upper[0, 1] = -problem.max_initial_heading, problem.max_initial_heading
        lower[:, 2], upper[:, 2] = -problem.max_climb_angle, problem.max_climb_angle
        self.lower = lower.reshape(-1)
        self.upper = upper.reshape(-1)

    # ------------------------------------------------------------------
    def headings(self, X: np.ndarray) -> np.ndarray:
        """Absolute headings of the free segments, ``(N, n_free)`` rad (ENU, from +x)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        psi = X[:, 1::3]
        return self.reference_heading + np.cumsum(psi, axis=1)

    def decode(self, X: np.ndarray) -> np.ndarray:
        """Waypoints ``(N, n, 3)`` (start and goal included) of the rows of ``X``.

        A single vector ``(dim,)`` gives ``(n, 3)``.
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X = np.atleast_2d(X)
        rho = X[:, 0::3]
        phi = X[:, 2::3]
        heading = self.headings(X)
        horiz = rho * np.cos(phi)
        steps = np.stack([horiz * np.cos(heading), horiz * np.sin(heading), rho * np.sin(phi)], axis=-1)
        n = X.shape[0]
        W = np.empty((n, self.n_points, 3))
        W[:, 0] = self.start
        W[:, 1:-1] = self.start + np.cumsum(steps, axis=1)
        W[:, -1] = self.goal
        return W[0] if single else W

    def encode(self, waypoints: np.ndarray, clip: bool = True) -> np.ndarray:
        """Decision vector ``(dim,)`` of a polyline ``(n, 3)`` from start to goal.

        The inverse of :meth:`decode` for the free segments; with ``clip`` the
        result is projected onto the bounds (so limits violated by the given
        polyline are silently enforced).
        """
        W = np.asarray(waypoints, dtype=float)
        if W.shape != (self.n_points, 3):
            raise ValueError(f"waypoints must have shape ({self.n_points}, 3), got {W.shape}")
        d = np.diff(W[:-1], axis=0)
        rho = np.linalg.norm(d, axis=1)
        heading = np.arctan2(d[:, 1], d[:, 0])
        phi = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
        prev = np.concatenate([[self.reference_heading], heading[:-1]])
        psi = wrap_angle(heading - prev)
        x = np.stack([rho, psi, phi], axis=1).reshape(-1)
        return np.clip(x, self.lower, self.upper) if clip else x

    def straight_line(self) -> np.ndarray:
        """Decision vector of the straight line start -> goal (evenly split)."""
        fractions = np.linspace(0.0, 1.0, self.n_points)
        W = self.start + fractions[:, None] * (self.goal - self.start)
        return self.encode(W)
