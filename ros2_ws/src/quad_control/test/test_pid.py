"""PID channel bank: derivative on the measurement, filtering, clamping anti-windup."""
import math

import numpy as np
import pytest

from quad_control.base import exact_discrete_lowpass
from quad_control.pid import PIDBank

DT = 0.004


def bank(**kw):
    args = dict(kp=[2.0], ki=[1.0], kd=[0.5], dt=DT, integral_limit=[10.0], output_limit=[100.0],
                derivative_smoothing=1.0)
    args.update(kw)
    return PIDBank(**args)


def test_reference_step_gives_no_derivative_kick():
    pid = bank()
    u0 = pid.output([0.0], [0.0], [0.0])
    pid.commit(u0)
    u1 = pid.output([1.0], [0.0], [0.0])      # set-point jumps by 1
    assert (u1 - u0)[0] == pytest.approx(2.0)  # kp * 1 only, no kd * 1 / dt


def test_derivative_acts_on_filtered_measured_rate():
    k = exact_discrete_lowpass(20.0, DT)
    pid = bank(kp=[0.0], ki=[0.0], kd=[1.0], derivative_smoothing=k)
    pid.output([0.0], [0.0], [0.0])
    outs = [pid.output([0.0], [0.0], [1.0])[0] for _ in range(200)]
    # First-order step response of the filtered rate: -(1 - (1 - k)^n).
    n = np.arange(1, 201)
    np.testing.assert_allclose(outs, -(1.0 - (1.0 - k) ** n), rtol=1e-12)
    assert k == pytest.approx(1 - math.exp(-2 * math.pi * 20 * DT))


def test_integrator_accumulates_error():
    pid = bank()
    for _ in range(250):
        u = pid.output([0.5], [0.0], [0.0])
        pid.commit(u)
    assert pid.integral[0] == pytest.approx(0.5 * 250 * DT)


def test_integrator_holds_while_saturated_in_the_error_direction():
    pid = bank(output_limit=[1.5])
    for _ in range(500):
        u = pid.output([1.0], [0.0], [0.0])
        pid.commit(u)
    assert u[0] == pytest.approx(1.5)
    # kp e = 2 already exceeds the limit: nothing may accumulate.
    assert pid.integral[0] == 0.0
    # Error reverses: the integrator is free to move (towards unwinding) at once.
    u = pid.output([-0.2], [0.0], [0.0])
    pid.commit(u)
    assert pid.integral[0] == pytest.approx(-0.2 * DT)


def test_external_saturation_also_stops_windup():
    """Limits applied downstream (the cascade's tilt limit) count as saturation too."""
    pid = bank()
    for _ in range(100):
        u = pid.output([1.0], [0.0], [0.0])
        pid.commit(u * 0.5)
    assert pid.integral[0] == 0.0


def test_integral_contribution_is_bounded():
    pid = bank(ki=[4.0], integral_limit=[0.8], kp=[1e-3], output_limit=[100.0])
    for _ in range(5000):
        pid.commit(pid.output([1.0], [0.0], [0.0]))
    assert pid.ki[0] * pid.integral[0] == pytest.approx(0.8)


def test_channels_are_independent():
    pid = bank(kp=[1.0, 3.0], ki=[0.0, 0.0], kd=[0.0, 0.0], integral_limit=[1.0, 1.0],
               output_limit=[10.0, 10.0])
    np.testing.assert_allclose(pid.output([1.0, 1.0], [0.0, 0.0], [0.0, 0.0]), [1.0, 3.0])
