"""The plant's odometry model: latency in whole control steps and seeded white noise."""
import math

import numpy as np
import pytest

from quad_sim.odometry import NOISE_LEVELS, Odometer, OdometryModel, OdometryNoise
from quad_sim.state import QuadState


def states(n):
    """n distinct states: position x = step index, yaw = step / 100."""
    return [QuadState.at_rest((float(k), 0.0, 3.0), 0.01 * k) for k in range(n)]


def test_exact_odometry_is_the_state_itself():
    odometer = Odometer()
    assert odometer.exact
    for s in states(5):
        m = odometer.measure(s)
        np.testing.assert_array_equal(m.as_vector(), s.as_vector())
        assert m is not s


@pytest.mark.parametrize("latency", [1, 3])
def test_latency_returns_the_state_of_k_minus_d_and_holds_the_first_before(latency):
    odometer = Odometer(latency_steps=latency)
    seen = [odometer.measure(s).position[0] for s in states(8)]
    assert seen == [max(0, k - latency) for k in range(8)]
    odometer.reset()
    assert odometer.measure(QuadState.at_rest((42.0, 0.0, 0.0))).position[0] == 42.0


def test_same_seed_same_measurements_other_seed_other_ones():
    noise = OdometryNoise.from_density(250.0)

    def run(seed, latency=2):
        odometer = OdometryModel(noise, latency, seed).odometer()
        return np.array([odometer.measure(s).as_vector() for s in states(50)])

    np.testing.assert_array_equal(run(7), run(7))
    assert not np.array_equal(run(7), run(8))
    # The noise stream does not depend on the latency: the same draws on a shifted state.
    truth = np.array([s.as_vector() for s in states(50)])
    lag0, lag2 = run(7, 0), run(7, 2)
    np.testing.assert_allclose((lag0 - truth)[2:, :3], (lag2[2:, :3] - truth[:-2, :3]), atol=1e-12)


def test_noise_statistics_and_unit_quaternions():
    noise = OdometryNoise(position=0.01, velocity=0.1, attitude=0.02, angular_velocity=0.05)
    odometer = Odometer(noise, 0, np.random.default_rng(0))
    state = QuadState.at_rest((1.0, 2.0, 3.0), 0.7)
    samples = [odometer.measure(state) for _ in range(4000)]
    pos = np.array([s.position for s in samples]) - state.position
    vel = np.array([s.velocity for s in samples])
    rates = np.array([s.angular_velocity for s in samples])
    att = np.array([s.euler() for s in samples]) - state.euler()
    np.testing.assert_allclose(pos.std(axis=0), 0.01, rtol=0.05)
    np.testing.assert_allclose(vel.std(axis=0), 0.1, rtol=0.05)
    np.testing.assert_allclose(rates.std(axis=0), 0.05, rtol=0.05)
    np.testing.assert_allclose(att.std(axis=0), 0.02, rtol=0.08)
    np.testing.assert_allclose([np.linalg.norm(s.quaternion) for s in samples[:50]], 1.0, atol=1e-12)


def test_named_levels():
    assert NOISE_LEVELS == ("none", "mocap", "gps_imu")
    assert OdometryNoise.level("none", 250.0).exact
    mocap = OdometryNoise.level("mocap", 250.0)
    assert mocap.position == pytest.approx(0.0005 * math.sqrt(125.0))
    assert OdometryNoise.level("gps_imu", 250.0).position == 0.02
    with pytest.raises(ValueError, match="mocap"):
        OdometryNoise.level("lidar", 250.0)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="position"):
        OdometryNoise(position=-0.1)
    with pytest.raises(ValueError, match="latency_steps"):
        Odometer(latency_steps=-1)
    with pytest.raises(ValueError, match="latency_steps"):
        OdometryModel(latency_steps=2.5)
    with pytest.raises(ValueError, match="rng"):
        Odometer(OdometryNoise(position=0.01))
