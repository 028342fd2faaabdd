"""Checks every controller passes by construction, with and without reference feed-forward:
it stays within a bound on a spiral (with feed-forward a few centimetres; without it the lag
its own linear position loop predicts) and brings a pulse back into its band within a time
bound. Convergence from 1 m offsets to hover is test_hover.py's (hover and step references have
no derivatives to feed forward, so both forms fly them alike).
No test here compares controllers: orderings are the campaigns' business (paper_table4,
tracking_robustness), measured over seeds and conditions.

The spiral is neither the benchmark's nor a training flight: R 4 m, 1.5 turns, 2 -> 4 m in
16 s (2.9 m/s, 2.1 m/s^2), on a plant 5 % heavier / 10 % more inertia than the model.
"""
import math

import numpy as np
import pytest

from quad_control.base import Reference
from quad_control.closed_loop import RecoveryBand, fly, tracking_metrics
from quad_control.references import Spiral, SpiralConfig
from quad_control.registry import CONTROLLERS, make_controller
from quad_sim.disturbance import DisturbanceSchedule, Pulse
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import hover_rotor_speeds, load_vehicle

VEHICLE = load_vehicle(mass_scale=1.05, inertia_scale=1.1)
SPIRAL = Spiral(SpiralConfig(radius=4.0, turns=1.5, z_start=2.0, z_end=4.0, duration=16.0, ramp_time=3.0))
PULSE = Pulse(start=8.0, duration=0.2, torque=(1.2, 0.0, 0.0))
#: The pulse's window reaches 4.5 s past its end, so a slow recovery is timed rather than cut.
BAND = RecoveryBand(horizon=4.5)


def position_loop(controller):
    """(kp, kd, ki) of the horizontal position law a = kp e + ki int(e) - kd v (+ feed-forward),
    in its own units (1/s^2, 1/s, 1/s^3)."""
    c = controller.config
    if controller.name == "pid":
        return c.kp_xy, c.kd_xy, c.ki_xy
    if controller.name == "lqr":
        kp, kv, ki = controller.position_gains[0]
        return kp, kv, ki
    # LADRC: u0 = w^2 (r - z1) + 2 w (r' - z2), with z3 cancelling the rest of the channel.
    return c.omega_c_xy ** 2, 2.0 * c.omega_c_xy, 0.0


def circle_lag(controller, radius: float, omega: float) -> float:
    """Steady lag (m) of the position loop without feed-forward on a circle of ``radius`` flown
    at ``omega`` rad/s: R |1 - G(j omega)|, G = (kp s + ki) / (s^3 + kd s^2 + kp s + ki), the
    double integrator closed by the law on the measured velocity alone."""
    kp, kd, ki = position_loop(controller)
    s = 1j * omega
    g = (kp * s + ki) / (s ** 3 + kd * s ** 2 + kp * s + ki)
    return radius * abs(1.0 - g)


@pytest.fixture(scope="module")
def flights():
    out = {}
    for name in sorted(CONTROLLERS):
        for feedforward in (True, False):
            controller = make_controller(name, VEHICLE, 250.0, {"feedforward": feedforward})
            start = QuadState.at_rest(SPIRAL.start, 0.0, hover_rotor_speeds(VEHICLE))
            sim = Simulator(VEHICLE, disturbances=DisturbanceSchedule([PULSE]), initial_state=start)
            log = fly(sim, controller, SPIRAL, SPIRAL.duration)
            out[name, feedforward] = (controller, log, tracking_metrics(log, [PULSE], BAND))
    return out


CASES = [(name, ff) for name in sorted(CONTROLLERS) for ff in (True, False)]


@pytest.mark.parametrize("name, feedforward", CASES)
def test_the_spiral_is_flown_within_the_loop_bound(flights, name, feedforward):
    controller, log, m = flights[name, feedforward]
    assert not log.crashed, log.crash_reason
    horizontal = np.linalg.norm(log.error[:, :2], axis=1)
    if feedforward:
        # Reference velocity and acceleration fed forward: no steady lag, only what the model
        # error and the motor lag leave, a few centimetres at most; the pulse adds a transient.
        response = m.pulses[0]
        quiet = (log.t < response.start) | (log.t >= response.window_end)
        assert horizontal[quiet].max() < 0.03, horizontal[quiet].max()
        assert horizontal.max() < 0.15, horizontal.max()
        assert np.abs(log.error[:, 2]).max() < 0.03
    else:
        # The paper's eq. 38 form: the loop lags the circle by R |1 - G(j omega)| in steady state
        # (omega = the spiral's phase rate between the ramps); the flight shows that lag, within
        # what the attitude loop, motor lag and drag add.
        omega = 2.0 * math.pi * SPIRAL.config.turns / (SPIRAL.duration - SPIRAL.config.ramp_time)
        lag = circle_lag(controller, SPIRAL.config.radius, omega)
        cruise = (log.t > 6.0) & (log.t < 12.0)
        assert horizontal[cruise].max() < 1.25 * lag + 0.02, (horizontal[cruise].max(), lag)
        assert horizontal[cruise].mean() > 0.6 * lag, (horizontal[cruise].mean(), lag)
    assert log.t[-1] == pytest.approx(SPIRAL.duration - 0.004)


@pytest.mark.parametrize("name, feedforward", CASES)
def test_a_pulse_is_brought_back_into_its_band_within_4_s(flights, name, feedforward):
    _, log, m = flights[name, feedforward]
    response = m.pulses[0]
    # The pulse is felt: the roll it forces shows in the attitude ...
    window = (log.t >= PULSE.start) & (log.t < PULSE.end + 0.3)
    before = (log.t >= PULSE.start - 1.0) & (log.t < PULSE.start)
    assert np.abs(log.euler[window, 0]).max() > np.abs(log.euler[before, 0]).max() + 0.01
    # ... and the position error is back within twice its pre-pulse band within 4 s (the
    # slowest position loops here have time constants well under a second).
    assert math.isfinite(response.recovery_time), response
    assert response.recovery_time < 4.0, response


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_without_feedforward_the_law_ignores_the_reference_derivatives(name):
    """feedforward: false commands exactly what a reference of the same position and yaw
    without velocity, acceleration and yaw rate gets with feed-forward on."""
    state = QuadState.at_rest((0.1, -0.2, 3.05), 0.1, hover_rotor_speeds(VEHICLE))
    moving = Reference((0.0, 0.0, 3.0), velocity=(1.0, 0.5, 0.2), acceleration=(0.3, -0.4, 0.1),
                       yaw=0.2, yaw_rate=0.3)
    still = Reference((0.0, 0.0, 3.0), yaw=0.2)
    paper = make_controller(name, VEHICLE, 250.0, {"feedforward": False})
    ours = make_controller(name, VEHICLE, 250.0)
    for k in range(5):
        t = 0.004 * k
        a, b = paper.update(t, state, moving), ours.update(t, state, still)
        np.testing.assert_array_equal(a.as_array(), b.as_array())
    assert not np.array_equal(make_controller(name, VEHICLE).update(0.0, state, moving).as_array(),
                              make_controller(name, VEHICLE).update(0.0, state, still).as_array())
