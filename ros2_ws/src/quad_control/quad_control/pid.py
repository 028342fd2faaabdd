"""Cascaded PID controller (the paper's baseline, Section 4.1).

Laws (vectorised over the three channels of each loop, e = reference - measurement):

* position (x, y, z), output a desired world acceleration (m/s^2)::

      a = a_ref + kp e + ki integral(e) + kd (v_ref - lowpass(v))

* attitude (roll, pitch, yaw), output a desired body angular acceleration (rad/s^2)::

      alpha = kp e + ki integral(e) + kd (rate_ref - lowpass(omega))

The derivative acts on the *measured* rate (odometry velocity / gyro rates), never on the
error, so a step in the reference gives no derivative kick; the rate is low-pass filtered
(first order, cutoff ``d_cutoff_*_hz``) because a differentiated measurement is where noise
enters a real PID. Velocity and acceleration feed-forward come from the reference.

Discretisation at the control rate (default 250 Hz, dt = 4 ms): proportional and derivative
paths are evaluated at the sample instants; the integrator is forward Euler
(I[k+1] = I[k] + e[k] dt); the rate filter is the exact ZOH discretisation of the first-order
low-pass (k = 1 - exp(-2 pi f_c dt)).

Anti-windup: clamping. The integral contribution ki*I is bounded by ``i_limit_*`` and the
integrator holds whenever the output was limited (by this law or by the shared cascade's tilt,
thrust and angular-acceleration limits) and the error would push it further into the limit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import CascadeConfig, CascadeController, _f, exact_discrete_lowpass


@dataclass(frozen=True)
class PIDConfig(CascadeConfig):
    """PID gains (SI). Position gains act on metres, attitude gains on radians."""

    kp_xy: float = _f(33.16, "1/s^2", "horizontal position proportional gain", gt=0.0)
    ki_xy: float = _f(0.3906, "1/s^3", "horizontal position integral gain", ge=0.0)
    kd_xy: float = _f(11.66, "1/s", "horizontal velocity (derivative) gain", ge=0.0)
    kp_z: float = _f(62.91, "1/s^2", "altitude proportional gain", gt=0.0)
    ki_z: float = _f(80.53, "1/s^3", "altitude integral gain", ge=0.0)
    kd_z: float = _f(18.43, "1/s", "vertical velocity (derivative) gain", ge=0.0)
    kp_rp: float = _f(320.0, "1/s^2", "roll/pitch angle proportional gain", gt=0.0)
    ki_rp: float = _f(50.0, "1/s^3", "roll/pitch angle integral gain", ge=0.0)
    kd_rp: float = _f(38.4, "1/s", "roll/pitch rate (derivative) gain", ge=0.0)
    kp_yaw: float = _f(40.0, "1/s^2", "yaw angle proportional gain", gt=0.0)
    ki_yaw: float = _f(5.0, "1/s^3", "yaw angle integral gain", ge=0.0)
    kd_yaw: float = _f(10.0, "1/s", "yaw rate (derivative) gain", ge=0.0)
    i_limit_xy: float = _f(3.0, "m/s^2", "bound of the horizontal integral contribution", ge=0.0)
    i_limit_z: float = _f(4.0, "m/s^2", "bound of the vertical integral contribution", ge=0.0)
    i_limit_rp: float = _f(40.0, "rad/s^2", "bound of the roll/pitch integral contribution", ge=0.0)
    i_limit_yaw: float = _f(3.0, "rad/s^2", "bound of the yaw integral contribution", ge=0.0)
    d_cutoff_pos_hz: float = _f(30.0, "Hz", "derivative-term velocity filter cutoff (<= 0: off)")
    d_cutoff_att_hz: float = _f(96.0, "Hz", "derivative-term gyro-rate filter cutoff (<= 0: off)")


class PIDBank:
    """Independent PID channels evaluated together (arrays of gains, one entry per channel).

    Call :meth:`output` once per period, then :meth:`commit` with the value actually applied.
    """

    def __init__(self, kp, ki, kd, dt: float, integral_limit, output_limit,
                 derivative_smoothing: float) -> None:
        self.kp = np.asarray(kp, dtype=float)
        self.ki = np.asarray(ki, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.dt = float(dt)
        self.integral_limit = np.asarray(integral_limit, dtype=float)
        self.output_limit = np.asarray(output_limit, dtype=float)
        self.smoothing = float(derivative_smoothing)
        n = self.kp.shape[0]
        self.integral = np.zeros(n)
        self.rate_filtered = np.zeros(n)
        self._primed = False
        self._error = np.zeros(n)
        self._unsaturated = np.zeros(n)

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.rate_filtered[:] = 0.0
        self._primed = False
        self._error[:] = 0.0
        self._unsaturated[:] = 0.0

    def output(self, error, rate_ref, rate_meas, feedforward=0.0) -> np.ndarray:
        """Limited law output; ``error`` = reference - measurement, rates in channel units/s."""
        rate_meas = np.asarray(rate_meas, dtype=float)
        if self._primed:
            self.rate_filtered += self.smoothing * (rate_meas - self.rate_filtered)
        else:
            self.rate_filtered[:] = rate_meas
            self._primed = True
        self._error = np.asarray(error, dtype=float)
        u = (feedforward + self.kp * self._error + self.ki * self.integral
             + self.kd * (np.asarray(rate_ref, dtype=float) - self.rate_filtered))
        self._unsaturated = u
        return np.clip(u, -self.output_limit, self.output_limit)

    def initialize(self, output, error, rate_ref, rate_meas, feedforward=0.0) -> None:
        """Prime the rate filter with ``rate_meas`` and set the integrators so that
        :meth:`output` with these arguments returns ``output`` (as far as the integral bound
        allows): the bumpless start of a controller taking over."""
        self.reset()
        self.rate_filtered[:] = np.asarray(rate_meas, dtype=float)
        self._primed = True
        without = (feedforward + self.kp * np.asarray(error, dtype=float)
                   + self.kd * (np.asarray(rate_ref, dtype=float) - self.rate_filtered))
        with np.errstate(divide="ignore", invalid="ignore"):
            integral = np.where(self.ki > 0.0, (np.asarray(output, dtype=float) - without) / self.ki, 0.0)
            bound = np.where(self.ki > 0.0, self.integral_limit / self.ki, 0.0)
        self.integral = np.clip(integral, -bound, bound)

    def commit(self, applied) -> None:
        """Advance the integrators given the output actually applied (after every limit)."""
        excess = self._unsaturated - np.asarray(applied, dtype=float)
        saturated = np.abs(excess) > 1e-9 * (1.0 + np.abs(self._unsaturated))
        winding = saturated & (self._error * excess > 0.0)
        step = np.where(winding, 0.0, self._error * self.dt)
        self.integral += step
        # The bound applies to ki * I (an acceleration), the quantity that must not run away.
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(self.ki > 0.0, self.integral_limit / self.ki, 0.0)
        self.integral = np.clip(self.integral, -bound, bound)


class PIDController(CascadeController):
    """Cascaded PID; see the module docstring for the laws and their discretisation.

    Args:
        vehicle: ``quad_sim.vehicle.VehicleParams`` (its nominal values are used).
        config: :class:`PIDConfig`.
        rate_hz: control rate, Hz (default 250).
    """

    name = "pid"
    config_class = PIDConfig

    def _configure(self) -> None:
        c = self.config
        cas = self.cascade
        self.position_pid = PIDBank(
            kp=[c.kp_xy, c.kp_xy, c.kp_z], ki=[c.ki_xy, c.ki_xy, c.ki_z],
            kd=[c.kd_xy, c.kd_xy, c.kd_z], dt=self.dt,
            integral_limit=[c.i_limit_xy, c.i_limit_xy, c.i_limit_z],
            output_limit=cas.accel_limit,
            derivative_smoothing=exact_discrete_lowpass(c.d_cutoff_pos_hz, self.dt))
        self.attitude_pid = PIDBank(
            kp=[c.kp_rp, c.kp_rp, c.kp_yaw], ki=[c.ki_rp, c.ki_rp, c.ki_yaw],
            kd=[c.kd_rp, c.kd_rp, c.kd_yaw], dt=self.dt,
            integral_limit=[c.i_limit_rp, c.i_limit_rp, c.i_limit_yaw],
            output_limit=cas.alpha_limit,
            derivative_smoothing=exact_discrete_lowpass(c.d_cutoff_att_hz, self.dt))

    def _reset_laws(self) -> None:
        self.position_pid.reset()
        self.attitude_pid.reset()

    def _position_law(self, position, velocity, reference):
        return self.position_pid.output(reference.position - position, reference.velocity,
                                        velocity, reference.acceleration)

    def _position_commit(self, setpoint):
        self.position_pid.commit(setpoint.acceleration)

    def _attitude_law(self, attitude, rates, attitude_ref, rate_ref):
        return self.attitude_pid.output(attitude_ref - attitude, rate_ref, rates)

    def _attitude_commit(self, realised):
        self.attitude_pid.commit(realised)

    def _initialize_laws(self, reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref,
                         command, acceleration, alpha):
        self.position_pid.initialize(acceleration, reference.position - position, reference.velocity,
                                     velocity, reference.acceleration)
        attitude_ref = self._attitude_reference(acceleration, yaw, body_z, yaw_ref)
        self.attitude_pid.initialize(alpha, attitude_ref - attitude, [0.0, 0.0, reference.yaw_rate], rates)
