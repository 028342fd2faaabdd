"""Cubic B-spline path smoothing (paper Section 3.3, eqs. 26-28).

The optimised waypoints ``P_0 .. P_{n-1}`` are given uniform parameters
``u_i = i / (n - 1)`` on ``[0, 1]`` and interpolated by a cubic (k = 3)
parametric B-spline with zero smoothing factor (s = 0), so the curve passes
through every waypoint exactly and is C^2 continuous.  The reference path is
the spline sampled at 200 uniformly spaced parameter values (not uniformly in
arc length).  Curvature follows eq. 28 and is invariant to the
parameterisation, so it is computed from the derivatives with respect to ``u``.
Fewer than four waypoints lower the degree to ``n - 1`` (a straight segment for
two points).

Uniform parameters assume evenly spaced waypoints: between waypoints spaced
1 : 2 : 1 : 2 along a line the interpolating spline already runs backwards in
places (cusps, curvature spikes, extra length).  The spherical encoding does
not space waypoints evenly -- free segments range over a factor of eight in
length and the closing segment into the goal takes whatever remains -- so
:func:`equalize_spacing` first inserts points *on* the polyline so that all
pieces are about as long as its shortest segment.  The spline then still
interpolates every optimised waypoint (they are kept) with uniform knots
over the enlarged point set; ``smooth_path(..., equalize=False)`` gives the
literal n-point construction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import splev, splprep

__all__ = ["SmoothPath", "fit_spline", "smooth_path", "equalize_spacing", "curvature", "polyline_length",
           "N_SAMPLES"]

#: Samples of the published reference path (paper Section 3.3).
N_SAMPLES = 200


def polyline_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` ``(m, 3)``, m."""
    pts = np.asarray(points, dtype=float)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def equalize_spacing(points: np.ndarray, max_points: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Insert points on a polyline so that its pieces have nearly equal length.

    Each segment of length ``l`` is split into ``max(1, round(l / h))`` equal
    pieces, with ``h`` the shortest segment length (raised to
    ``total / (max_points - 1)`` if that would exceed ``max_points`` points),
    so piece lengths stay within a factor of about two of each other.
    Consecutive duplicates (closer than 1e-9 of the total length) are merged.

    Returns ``(new_points (m, 3), index (n',))`` where ``new_points[index]``
    are the kept original points in order.
    """
    P = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    total = float(seg.sum())
    if len(P) < 2 or total <= 0.0:
        return P.copy(), np.arange(len(P))
    keep = np.concatenate([[True], seg > 1e-9 * total])
    if not keep[-1]:
        # Keep the exact final point (the goal) rather than its near-duplicate.
        last_kept = np.flatnonzero(keep)[-1]
        keep[last_kept], keep[-1] = False, True
    P = P[keep]
    if len(P) < 2:
        return P.copy(), np.arange(len(P))
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    h = max(float(seg.min()), total / (max(int(max_points), 3) - 1))
    pieces = np.maximum(1, np.rint(seg / h)).astype(int)
    out = [P[0][None]]
    index = [0]
    for i, m in enumerate(pieces):
        frac = (np.arange(1, m + 1) / m)[:, None]
        out.append(P[i] + frac * (P[i + 1] - P[i]))
        index.append(index[-1] + m)
    return np.concatenate(out), np.asarray(index)


def fit_spline(waypoints: np.ndarray):
    """Interpolating cubic B-spline through ``waypoints`` ``(n, 3)``.

    Returns ``(tck, u)``: the scipy spline representation (knots,
    coefficients, degree) and the waypoint parameters ``u_i = i / (n - 1)``.
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 2:
        raise ValueError(f"waypoints must have shape (n >= 2, 3), got {W.shape}")
    if not np.all(np.isfinite(W)):
        raise ValueError("waypoints contain NaN or infinite values")
    n = W.shape[0]
    u = np.linspace(0.0, 1.0, n)
    k = min(3, n - 1)
    tck, _ = splprep(W.T, u=u, k=k, s=0)
    return tck, u


def curvature(tck, u: np.ndarray) -> np.ndarray:
    """Curvature ``|r' x r''| / |r'|^3`` (eq. 28) of a spline at parameters ``u``, 1/m."""
    u = np.asarray(u, dtype=float)
    d1 = np.asarray(splev(u, tck, der=1)).T
    k = tck[2]
    if k < 2:
        return np.zeros(len(u))
    d2 = np.asarray(splev(u, tck, der=2)).T
    speed = np.linalg.norm(d1, axis=1)
    cross = np.linalg.norm(np.cross(d1, d2), axis=1)
    # A vanishing speed (coincident waypoints) has no defined curvature; report
    # it as infinite rather than dividing by zero silently.
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(speed > 1e-12, cross / speed**3, np.inf)
    return kappa


@dataclass
class SmoothPath:
    """A smoothed path.

    Attributes
    ----------
    waypoints : (n, 3) the interpolated points (m, world frame).
    u_waypoints : (n,) their parameters ``i / (n - 1)``.
    tck : scipy spline representation (for :meth:`evaluate`).
    u : (m,) parameters of the samples (uniform on [0, 1]).
    points : (m, 3) samples, m.
    curvature : (m,) eq. 28 at the samples, 1/m.
    length : float, length of the sampled polyline, m.
    """

    waypoints: np.ndarray
    u_waypoints: np.ndarray
    tck: tuple
    u: np.ndarray
    points: np.ndarray
    curvature: np.ndarray
    length: float

    @property
    def max_curvature(self) -> float:
        """Largest curvature over the samples, 1/m."""
        return float(np.max(self.curvature)) if len(self.curvature) else 0.0

    def evaluate(self, u: np.ndarray, der: int = 0) -> np.ndarray:
        """Spline (or its ``der``-th derivative w.r.t. ``u``) at parameters ``u``, ``(len(u), 3)``."""
        return np.asarray(splev(np.asarray(u, dtype=float), self.tck, der=der)).T

    def resample(self, n: int) -> np.ndarray:
        """``n`` points at uniform parameters, ``(n, 3)``."""
        return self.evaluate(np.linspace(0.0, 1.0, int(n)))


def smooth_path(waypoints: np.ndarray, n_samples: int = N_SAMPLES, equalize: bool = True,
                max_points: int = 400) -> SmoothPath:
    """Fit the interpolating cubic B-spline and sample it at ``n_samples`` points.

    With ``equalize`` the spline runs through :func:`equalize_spacing` of the
    waypoints (all original waypoints included, at most ``max_points``
    points); ``SmoothPath.waypoints`` are then the points actually interpolated.
    """
    W = np.asarray(waypoints, dtype=float)
    if equalize:
        W, _ = equalize_spacing(W, max_points=max_points)
    tck, u_w = fit_spline(W)
    u = np.linspace(0.0, 1.0, int(n_samples))
    pts = np.asarray(splev(u, tck)).T
    return SmoothPath(
        waypoints=W.copy(), u_waypoints=u_w, tck=tck, u=u,
        points=pts, curvature=curvature(tck, u), length=polyline_length(pts),
    )
