"""Reference trajectories: the paper's spiral, hover/step and the time-parametrised path."""
import math

import numpy as np
import pytest

from quad_control.references import Hover, PathReference, Spiral, Step


def finite_difference(ref, times, h=1e-5):
    p = lambda t: ref(t).position  # noqa: E731
    v = np.array([(p(t + h) - p(t - h)) / (2 * h) for t in times])
    a = np.array([(p(t + h) - 2 * p(t) + p(t - h)) / (h * h) for t in times])
    return v, a


def test_spiral_geometry_matches_the_paper():
    s = Spiral(duration=40.0)
    np.testing.assert_allclose(s(0.0).position, [5.0, 0.0, 3.0])
    np.testing.assert_allclose(s(s.duration).position, [5.0, 0.0, 10.0], atol=1e-9)
    ts = np.linspace(0, 40, 2001)
    pos = np.array([s(t).position for t in ts])
    np.testing.assert_allclose(np.hypot(pos[:, 0], pos[:, 1]), 5.0, rtol=1e-12)
    turns = np.unwrap(np.arctan2(pos[:, 1], pos[:, 0]))[-1] / (2 * math.pi)
    assert turns == pytest.approx(3.0, abs=1e-9)
    assert np.all(np.diff(pos[:, 2]) >= -1e-12)
    # Altitude is linear in the turned angle (a helix of constant pitch).
    phase = np.unwrap(np.arctan2(pos[:, 1], pos[:, 0]))
    np.testing.assert_allclose(pos[:, 2], 3.0 + 7.0 * phase / (6 * math.pi), atol=1e-9)


def test_spiral_starts_and_ends_at_rest_with_continuous_feed_forward():
    s = Spiral(duration=30.0, ramp_time=3.0)
    for t in (0.0, 30.0, -1.0, 31.0):
        np.testing.assert_allclose(s(t).velocity, 0.0, atol=1e-12)
        np.testing.assert_allclose(s(t).acceleration, 0.0, atol=1e-12)
    for tb in (3.0, 27.0):   # ramp boundaries
        for field in ("position", "velocity", "acceleration"):
            np.testing.assert_allclose(getattr(s(tb - 1e-7), field), getattr(s(tb + 1e-7), field),
                                       atol=1e-5)


def test_spiral_feed_forward_is_the_derivative_of_position():
    s = Spiral(duration=25.0, ramp_time=4.0)
    times = np.linspace(0.3, 24.7, 37)
    v, a = finite_difference(s, times)
    np.testing.assert_allclose([s(t).velocity for t in times], v, atol=1e-6)
    np.testing.assert_allclose([s(t).acceleration for t in times], a, atol=2e-3)


def test_spiral_rejects_bad_configuration():
    with pytest.raises(ValueError):
        Spiral(duration=-1.0)
    with pytest.raises(ValueError):
        Spiral(duration=10.0, ramp_time=6.0)
    with pytest.raises(ValueError) as exc:
        Spiral(radius_m=3.0)
    assert "radius" in str(exc.value)


def test_hover_and_step():
    h = Hover([1, 2, 3], yaw=0.5, duration=4.0)
    r = h(2.0)
    np.testing.assert_allclose(r.position, [1, 2, 3])
    assert r.yaw == 0.5 and h.duration == 4.0
    np.testing.assert_allclose(r.velocity, 0.0)
    st = Step([0, 0, 1], [1, 0, 1], step_time=2.0, final_yaw=1.0)
    np.testing.assert_allclose(st(1.999).position, [0, 0, 1])
    np.testing.assert_allclose(st(2.0).position, [1, 0, 1])
    assert st(2.5).yaw == 1.0
    with pytest.raises(ValueError):
        Hover([1, 2])


def test_straight_path_has_the_trapezoidal_profile():
    length, vmax, amax = 20.0, 4.0, 2.0
    path = PathReference([[0, 0, 1], [length, 0, 1]], max_speed=vmax, max_acceleration=amax)
    a_t = amax / math.sqrt(2.0)
    # The switch points fall between grid nodes: a few microseconds of discretisation.
    assert path.duration == pytest.approx(length / vmax + vmax / a_t, rel=1e-5)
    np.testing.assert_allclose(path(path.duration / 2).velocity, [vmax, 0, 0], atol=1e-9)
    np.testing.assert_allclose(path(0.5).acceleration, [a_t, 0, 0], atol=1e-9)
    np.testing.assert_allclose(path(path.duration).position, [length, 0, 1], atol=1e-9)


def sampled_path(rng, n=200):
    """A smooth random 3-D path of roughly 1 km through n samples (like the planner's)."""
    u = np.linspace(0.0, 1.0, n)
    pts = np.column_stack([800 * u + 40 * np.sin(6 * u + rng.uniform(0, 6)),
                           300 * np.sin(3 * u) + 30 * np.cos(11 * u + rng.uniform(0, 6)),
                           10 + 20 * u * (1 - u)])
    return pts


def test_long_sampled_path_respects_speed_and_acceleration_limits():
    rng = np.random.default_rng(7)
    pts = sampled_path(rng)
    vmax, amax = 6.0, 3.0
    path = PathReference(pts, max_speed=vmax, max_acceleration=amax)
    assert 900.0 < path.length < 1400.0
    assert path.duration >= path.length / vmax
    ts = np.linspace(0.0, path.duration, 4001)
    refs = [path(t) for t in ts]
    speed = np.array([np.linalg.norm(r.velocity) for r in refs])
    acc = np.array([np.linalg.norm(r.acceleration) for r in refs])
    assert speed.max() <= vmax * (1 + 1e-6)
    assert acc.max() <= amax * 1.02
    np.testing.assert_allclose(refs[0].position, pts[0])
    np.testing.assert_allclose(refs[-1].position, pts[-1], atol=1e-9)
    assert speed[0] == 0.0 and speed[-1] == 0.0
    # Passes (close to) every sample.
    dense = np.array([path(t).position for t in np.linspace(0, path.duration, 8001)])
    nearest = np.min(np.linalg.norm(dense[None, :, :] - pts[::10, None, :], axis=2), axis=1)
    assert nearest.max() < 0.2


def test_path_feed_forward_is_the_derivative_of_position():
    rng = np.random.default_rng(3)
    path = PathReference(sampled_path(rng, 50) * 0.05, max_speed=2.0, max_acceleration=2.0)
    times = np.linspace(0.5, path.duration - 0.5, 41)
    v, a = finite_difference(path, times, h=1e-4)
    np.testing.assert_allclose([path(t).velocity for t in times], v, atol=2e-3)
    np.testing.assert_allclose([path(t).acceleration for t in times], a, atol=0.1)


def test_curvature_limits_speed_on_a_tight_turn():
    theta = np.linspace(0, math.pi, 60)
    arc = np.column_stack([2 * np.cos(theta), 2 * np.sin(theta), np.ones_like(theta)])
    path = PathReference(arc, max_speed=10.0, max_acceleration=2.0)
    v_turn = math.sqrt(2.0 / math.sqrt(2.0) * 2.0)        # sqrt(a_n R), a_n = a_max / sqrt 2
    mid = path(path.duration / 2)
    assert np.linalg.norm(mid.velocity) == pytest.approx(v_turn, rel=0.03)


def test_path_rejects_bad_input():
    with pytest.raises(ValueError):
        PathReference([[0, 0, 0]], 1.0, 1.0)
    with pytest.raises(ValueError):
        PathReference([[0, 0, 0], [0, 0, 0]], 1.0, 1.0)
    with pytest.raises(ValueError):
        PathReference([[0, 0, 0], [1, 0, 0]], 0.0, 1.0)
    with pytest.raises(ValueError):
        PathReference([[0, 0, np.nan], [1, 0, 0]], 1.0, 1.0)
