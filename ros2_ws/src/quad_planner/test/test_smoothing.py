"""Cubic B-spline smoothing (Section 3.3): interpolation, C^2 continuity, curvature, spacing."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import splev

from quad_planner.smoothing import (
    N_SAMPLES,
    curvature,
    equalize_spacing,
    fit_spline,
    polyline_length,
    smooth_path,
)


def zigzag(n=12, seed=0):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(40.0, 120.0, n)) - 40.0
    return np.c_[x, rng.uniform(-60.0, 60.0, n), rng.uniform(10.0, 80.0, n)]


def test_uniform_parameters_and_interpolation():
    W = zigzag()
    tck, u = fit_spline(W)
    np.testing.assert_allclose(u, np.arange(len(W)) / (len(W) - 1))
    assert tck[2] == 3
    np.testing.assert_allclose(np.asarray(splev(u, tck)).T, W, atol=1e-8)


def test_spline_is_c2_at_every_knot_and_not_c3_everywhere():
    W = zigzag(seed=3)
    tck, _ = fit_spline(W)
    knots = np.unique(tck[0][4:-4])
    assert len(knots) >= 4
    eps = 1e-7
    jumps = []
    for der in (0, 1, 2, 3):
        left = np.asarray(splev(knots - eps, tck, der=der)).T
        right = np.asarray(splev(knots + eps, tck, der=der)).T
        scale = np.abs(np.asarray(splev(knots, tck, der=der))).max() + 1.0
        jumps.append(np.abs(left - right).max() / scale)
    assert max(jumps[:3]) < 1e-4  # position, first and second derivative continuous
    assert jumps[3] > 1e-2  # the third derivative jumps: a genuine cubic spline, not a polynomial


def test_smooth_path_samples_and_keeps_every_waypoint():
    W = zigzag(seed=1)
    sp = smooth_path(W)
    assert sp.points.shape == (N_SAMPLES, 3) == (200, 3)
    np.testing.assert_allclose(sp.u, np.linspace(0.0, 1.0, 200))
    np.testing.assert_allclose(sp.points[0], W[0])
    np.testing.assert_allclose(sp.points[-1], W[-1])
    # every optimised waypoint is interpolated (with the inserted points)
    _, index = equalize_spacing(W)
    np.testing.assert_allclose(sp.evaluate(sp.u_waypoints[index]), W, atol=1e-7)
    assert sp.length == pytest.approx(polyline_length(sp.points))


def test_literal_construction_interpolates_exactly_n_points():
    W = zigzag(seed=2)
    sp = smooth_path(W, equalize=False)
    assert len(sp.waypoints) == len(W)
    np.testing.assert_allclose(sp.evaluate(sp.u_waypoints), W, atol=1e-8)


def test_curvature_of_circle_and_line():
    R = 50.0
    t = np.linspace(0.0, 1.5 * np.pi, 40)
    circle = np.c_[R * np.cos(t), R * np.sin(t), np.full_like(t, 10.0)]
    sp = smooth_path(circle, n_samples=400, equalize=False)
    inner = sp.curvature[40:-40]  # away from the free ends
    np.testing.assert_allclose(inner, 1.0 / R, rtol=2e-3)
    line = np.c_[np.linspace(0, 100, 8), np.linspace(0, 50, 8), np.linspace(5, 20, 8)]
    sl = smooth_path(line)
    assert sl.max_curvature < 1e-9
    assert sl.length == pytest.approx(np.linalg.norm(line[-1] - line[0]))


def test_curvature_matches_finite_differences_of_the_samples():
    sp = smooth_path(zigzag(seed=4), n_samples=4000)
    p = sp.points
    d1 = np.gradient(p, axis=0)
    d2 = np.gradient(d1, axis=0)
    fd = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    np.testing.assert_allclose(fd[50:-50], sp.curvature[50:-50], rtol=2e-2, atol=1e-5)
    direct = curvature(sp.tck, sp.u)
    np.testing.assert_allclose(direct, sp.curvature)


def test_equalize_spacing_keeps_points_and_evens_pieces():
    W = np.array([[0, 0, 0], [10, 0, 0], [800, 0, 0], [820, 15, 0], [820, 15, 0], [900, 40, 5]], float)
    P, index = equalize_spacing(W)
    kept = np.delete(W, 4, axis=0)  # the duplicate is merged
    np.testing.assert_allclose(P[index], kept)
    pieces = np.linalg.norm(np.diff(P, axis=0), axis=1)
    assert pieces.max() / pieces.min() <= 2.0 + 1e-9
    assert polyline_length(P) == pytest.approx(polyline_length(kept))


def test_equalized_spline_does_not_backtrack_on_uneven_spacing():
    # 1 : 4 alternating spacing on a line: with uniform parameters the literal
    # spline runs backwards between waypoints; the equalised one stays on the line.
    x = np.concatenate([[0.0], np.cumsum(np.where(np.arange(11) % 2 == 0, 10.0, 40.0))])
    W = np.c_[x, np.zeros_like(x), np.full_like(x, 5.0)]
    literal = smooth_path(W, n_samples=2000, equalize=False)
    fixed = smooth_path(W, n_samples=2000)
    assert np.any(np.diff(literal.points[:, 0]) < 0)
    assert np.all(np.diff(fixed.points[:, 0]) > 0)
    assert fixed.length == pytest.approx(x[-1], rel=1e-9)


@pytest.mark.parametrize("n", [2, 3])
def test_few_waypoints_lower_the_degree(n):
    W = zigzag(n=n)
    sp = smooth_path(W, equalize=False)
    assert sp.tck[2] == n - 1
    np.testing.assert_allclose(sp.evaluate(sp.u_waypoints), W, atol=1e-8)


def test_bad_input_raises():
    with pytest.raises(ValueError):
        fit_spline(np.zeros((1, 3)))
    with pytest.raises(ValueError):
        fit_spline(np.array([[0, 0, 0], [np.nan, 1, 1], [2, 2, 2]], float))
