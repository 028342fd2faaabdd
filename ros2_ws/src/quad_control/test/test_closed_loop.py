"""fly() and the Table-4 metrics."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from quad_control.closed_loop import FlightLog, RecoveryBand, SensorNoise, error_metrics, fly, tracking_metrics
from quad_control.references import Hover
from quad_control.registry import make_controller
from quad_sim.disturbance import DisturbanceSchedule, Pulse
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import hover_rotor_speed, load_vehicle


def synthetic_log(t, error):
    n = t.size
    z = np.zeros((n, 3))
    return FlightLog(t=t, position=error.copy(), reference_position=z, error=error, velocity=z,
                     reference_velocity=z, euler=z, command=np.zeros((n, 4)),
                     disturbance_force=z, disturbance_torque=z, saturated=np.zeros(n, bool))


def test_mae_rmse_max_per_axis():
    t = np.arange(4) * 0.1
    err = np.array([[1.0, 0.0, -2.0], [-1.0, 0.0, 2.0], [3.0, 0.5, 0.0], [-3.0, 0.5, 0.0]])
    m = tracking_metrics(synthetic_log(t, err))
    np.testing.assert_allclose(m.mae, [2.0, 0.25, 1.0])
    np.testing.assert_allclose(m.rmse, [math.sqrt(5.0), math.sqrt(0.125), math.sqrt(2.0)])
    np.testing.assert_allclose(m.max_error, [3.0, 0.5, 2.0])
    assert m.samples == 4 and m.pulses == ()



def test_itae_weights_late_errors_by_their_time():
    # A constant 1 cm error for 10 s sampled at 100 Hz: ITAE = 0.01 * integral of t dt ~ 0.5;
    # the same error only in the last second weighs ~19x more than only in the first.
    t = np.arange(1000) * 0.01
    err = np.zeros((1000, 3))
    err[:, 0] = 0.01
    m = tracking_metrics(synthetic_log(t, err))
    assert m.itae[0] == pytest.approx(0.01 * 0.5 * 10.0 ** 2, rel=0.01)
    assert m.itae[1] == 0.0 and m.itae[2] == 0.0
    early, late = np.zeros((1000, 3)), np.zeros((1000, 3))
    early[:100, 1] = 0.01
    late[900:, 1] = 0.01
    ratio = tracking_metrics(synthetic_log(t, late)).itae[1] / tracking_metrics(synthetic_log(t, early)).itae[1]
    assert ratio == pytest.approx(9.495 / 0.495, rel=0.01)

def test_recovery_time_and_pulse_window():
    dt = 0.01
    t = np.arange(0, 12, dt)
    norm = np.full(t.size, 0.01)
    bump = (t >= 2.0) & (t < 3.5)
    norm[bump] = 0.01 + 0.2 * np.sin(np.pi * (t[bump] - 2.0) / 1.5)
    norm[(t >= 6.0)] = 0.5                               # second pulse: never recovers
    err = np.column_stack([norm, np.zeros_like(t), np.zeros_like(t)])
    pulses = [SimpleNamespace(start=6.0, duration=0.2), SimpleNamespace(start=2.0, duration=0.2)]
    band = RecoveryBand(factor=3.0, baseline_window=1.0, horizon=2.0)
    m = tracking_metrics(synthetic_log(t, err), pulses, band)
    first, second = m.pulses
    # Window: pulse start to its end + the 2 s horizon (the next pulse is later).
    assert first.start == 2.0 and first.window_end == pytest.approx(4.2)
    assert second.window_end == pytest.approx(8.2)
    assert first.baseline == pytest.approx(0.01) and first.band == pytest.approx(0.03)
    assert first.max_error == pytest.approx(0.21, abs=1e-3)
    # Back inside 3 x 0.01 once 0.2 sin(pi s / 1.5) < 0.02  ->  s = 1.5 - 1.5 asin(0.1) / pi.
    expected = 1.5 - 1.5 * math.asin(0.1) / math.pi
    assert first.recovery_time == pytest.approx(expected, abs=2 * dt)
    assert math.isnan(second.recovery_time)
    np.testing.assert_allclose(first.max_error_axis, [first.max_error, 0.0, 0.0])
    # In-window MAE: the mean of |e| over [2, 4.2): the bump's mean plus the flat tail.
    window = (t >= 2.0) & (t < 4.2)
    assert first.mae[0] == pytest.approx(norm[window].mean()) and first.samples == window.sum()
    assert first.mae[1] == 0.0 and first.mean_error == pytest.approx(norm[window].mean())
    both = window | ((t >= 6.0) & (t < 8.2))
    assert m.pulse_mae[0] == pytest.approx(norm[both].mean())
    assert m.quiet_mae[0] == pytest.approx(norm[~both].mean())


def test_the_next_pulse_cuts_the_window():
    t = np.arange(0, 10, 0.01)
    err = np.zeros((t.size, 3))
    m = tracking_metrics(synthetic_log(t, err), [SimpleNamespace(start=2.0, duration=0.5),
                                                 SimpleNamespace(start=3.0, duration=0.5)])
    assert m.pulses[0].window_end == 3.0
    assert m.pulses[1].window_end == pytest.approx(5.5)


def test_pre_pulse_band_is_the_95th_percentile_with_a_1_mm_floor():
    t = np.arange(0, 6, 0.01)
    rng = np.random.default_rng(3)
    norm = np.abs(rng.normal(0.0, 0.004, t.size))
    norm[(t >= 2.5) & (t < 2.52)] = 0.05                  # one outlier before the pulse
    err = np.column_stack([norm, np.zeros_like(t), np.zeros_like(t)])
    m = tracking_metrics(synthetic_log(t, err), [SimpleNamespace(start=3.0, duration=0.2)])
    before = (t >= 2.0) & (t < 3.0)
    assert m.pulses[0].baseline == pytest.approx(np.percentile(norm[before], 95.0))
    assert m.pulses[0].baseline < 0.02          # the outlier does not set the band
    assert m.pulses[0].band == pytest.approx(2.0 * m.pulses[0].baseline)
    quiet = tracking_metrics(synthetic_log(t, np.full((t.size, 3), 1e-5)), [SimpleNamespace(start=3.0, duration=0.2)])
    assert quiet.pulses[0].baseline == 0.001 and quiet.pulses[0].band == 0.002


def test_recovery_zero_when_error_never_leaves_band():
    t = np.arange(0, 5, 0.01)
    err = np.full((t.size, 3), 0.001)
    m = tracking_metrics(synthetic_log(t, err), [SimpleNamespace(start=2.0, duration=0.5)])
    assert m.pulses[0].recovery_time == 0.0


def test_error_metrics_refuses_mismatched_shapes():
    with pytest.raises(ValueError, match="error"):
        error_metrics(np.arange(3), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="t:"):
        error_metrics(np.arange(4), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        RecoveryBand(percentile=120.0)


def hover_flight(name, seed_pulse):
    vehicle = load_vehicle(mass_scale=1.05)
    schedule = DisturbanceSchedule([seed_pulse])
    start = QuadState.at_rest((0.0, 0.0, 2.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, disturbances=schedule, initial_state=start)
    return fly(sim, make_controller(name, vehicle), Hover((0.0, 0.0, 2.0)), 3.0)


def test_fly_logs_every_period_and_is_deterministic():
    pulse = Pulse(start=1.0, duration=0.2, torque=(0.3, 0.0, 0.0))
    a = hover_flight("pid", pulse)
    b = hover_flight("pid", pulse)
    assert len(a) == 750
    np.testing.assert_allclose(np.diff(a.t), 0.004, atol=1e-12)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.command, b.command)
    on = (a.t >= 1.0) & (a.t < 1.2)
    np.testing.assert_allclose(a.disturbance_torque[on], [[0.3, 0.0, 0.0]] * on.sum())
    np.testing.assert_allclose(a.disturbance_torque[~on], 0.0)
    np.testing.assert_allclose(a.error, a.position - a.reference_position)
    assert a.controller == "pid" and not a.crashed


def test_fly_stops_at_a_crash():
    class Flip:
        name = "flip"
        rate_hz = 250.0

        def reset(self):
            pass

        def update(self, t, state, reference):
            from quad_sim.state import WrenchCommand
            return WrenchCommand(thrust=15.0, torque=(1.5, 0.0, 0.0))

    vehicle = load_vehicle()
    start = QuadState.at_rest((0.0, 0.0, 5.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    log = fly(Simulator(vehicle, initial_state=start), Flip(), Hover((0, 0, 5)), 5.0)
    assert log.crashed and len(log) < 1250 and log.crash_reason


def test_fly_rejects_bad_arguments():
    vehicle = load_vehicle()
    sim = Simulator(vehicle)
    with pytest.raises(ValueError):
        fly(sim, make_controller("pid", vehicle), Hover((0, 0, 1)), 0.0)
    with pytest.raises(ValueError):
        fly(sim, make_controller("pid", vehicle), Hover((0, 0, 1)), 1.0, rate_hz=-1.0)


def noisy_flight(seed, noise):
    vehicle = load_vehicle()
    start = QuadState.at_rest((0.0, 0.0, 2.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, initial_state=start)
    return fly(sim, make_controller("ladrc", vehicle), Hover((0.0, 0.0, 2.0)), 1.0,
               noise=noise, rng=np.random.default_rng(seed))


def test_sensor_noise_same_seed_same_flight():
    noise = SensorNoise.from_density(250.0)
    a, b, c = noisy_flight(5, noise), noisy_flight(5, noise), noisy_flight(6, noise)
    np.testing.assert_array_equal(a.command, b.command)
    assert not np.array_equal(a.command, c.command)
    # The log holds the true state: noise moves the vehicle only through the controller.
    assert np.abs(a.error).max() < 0.02


def test_sensor_noise_is_the_plants_odometry_noise():
    """One noise model: closed_loop.SensorNoise is quad_sim.odometry.OdometryNoise (its
    statistics are tested there), and fly(noise=...) draws what an Odometer draws."""
    from quad_sim.odometry import Odometer, OdometryNoise

    assert SensorNoise is OdometryNoise
    assert SensorNoise.from_density(250.0).position == pytest.approx(0.0005 * math.sqrt(125.0))
    noise = SensorNoise.from_density(250.0)
    a = noisy_flight(5, noise)
    vehicle = load_vehicle()
    start = QuadState.at_rest((0.0, 0.0, 2.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    b = fly(Simulator(vehicle, initial_state=start), make_controller("ladrc", vehicle), Hover((0.0, 0.0, 2.0)),
            1.0, odometer=Odometer(noise, 0, np.random.default_rng(5)))
    np.testing.assert_array_equal(a.command, b.command)
    np.testing.assert_array_equal(a.measured_position, b.measured_position)
    assert np.abs(a.measured_position - a.position).max() > 1e-3


def test_noise_without_generator_is_refused():
    vehicle = load_vehicle()
    with pytest.raises(ValueError):
        fly(Simulator(vehicle), make_controller("pid", vehicle), Hover((0, 0, 1)), 1.0,
            noise=SensorNoise(position=0.01))
    with pytest.raises(ValueError):
        SensorNoise(position=-1.0)
