"""LQR controller designed on the 12-state hover linearisation, realised through the cascade.

Model (nominal parameters, ENU/FLU, linearised about hover at yaw 0 with thrust m g)::

    x = [p (3), v (3), (roll, pitch, yaw), (p, q, r)]        u = [dT, tau_x, tau_y, tau_z]
    p' = v
    v' = (g pitch, -g roll, dT / m)
    (roll, pitch, yaw)' = (p, q, r)
    (p, q, r)' = J^-1 tau

With ``integral=True`` four integrator states (of the x, y, z and yaw errors) are appended.
The gain K of u = -K x comes from the continuous algebraic Riccati equation
(``scipy.linalg.solve_continuous_are``) with diagonal weights Q, R.

Because the linearisation splits into four independent blocks (x/pitch, y/roll, z, yaw), the
full-state law is exactly a cascade: for the x block
``tau_y = -(k_x e_x + k_vx e_vx + k_ix xi_x) - k_pitch pitch - k_q q`` equals an attitude law
``tau_y = -k_pitch (pitch - pitch_d) - k_q q`` around the set-point
``pitch_d = -(k_x e_x + k_vx e_vx + k_ix xi_x) / k_pitch``, i.e. a desired acceleration
``a_x = g pitch_d``. The controller therefore runs the shared cascade with position gains
``g K[tau_y, x] / K[tau_y, pitch]`` etc.; at hover it reproduces u = -K x to first order while the
cascade's exact thrust-direction mapping replaces the small-angle one away from hover.
The reference acceleration is fed forward (it is the input that keeps the linear error
dynamics unforced along the trajectory).

Discretisation at the control rate (default 250 Hz, dt = 4 ms): continuous-time design applied
with zero-order hold (valid because the closed-loop poles are far below the Nyquist rate
pi/dt = 785 rad/s); the integrator states are forward Euler with clamping anti-windup.
Optionally the measured velocity and body rates pass through first-order low-pass filters
(``rate_cutoff_*_hz``, exact ZOH discretisation, off by default) -- the same filters the PID's
derivative path has, so that both can be tuned against the same odometry noise.

``set_vehicle(params)`` recomputes the linearisation and the gains.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .base import CascadeConfig, CascadeController, _f, exact_discrete_lowpass

#: State names of the linearisation, in order (the integral states follow when enabled).
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r")
INTEGRAL_STATE_NAMES = ("int_x", "int_y", "int_z", "int_yaw")
INPUT_NAMES = ("thrust", "tau_x", "tau_y", "tau_z")


@dataclass(frozen=True)
class LQRConfig(CascadeConfig):
    """Diagonal LQR weights. Q entries weigh squared state errors, R entries squared inputs.

    Units of each weight are 1/(unit of its quantity)^2 (e.g. q_pos_xy in 1/m^2).
    """

    q_pos_xy: float = _f(410.3, "1/m^2", "weight of horizontal position error", gt=0.0)
    q_pos_z: float = _f(10.59, "1/m^2", "weight of altitude error", gt=0.0)
    q_vel_xy: float = _f(5.646, "s^2/m^2", "weight of horizontal velocity error", ge=0.0)
    q_vel_z: float = _f(1.485, "s^2/m^2", "weight of vertical velocity error", ge=0.0)
    q_att_rp: float = _f(7.153, "1/rad^2", "weight of roll/pitch angle", gt=0.0)
    q_att_yaw: float = _f(84.9, "1/rad^2", "weight of yaw error", gt=0.0)
    q_rate_rp: float = _f(1.881, "s^2/rad^2", "weight of roll/pitch rates", ge=0.0)
    q_rate_yaw: float = _f(0.05, "s^2/rad^2", "weight of yaw rate", ge=0.0)
    r_thrust: float = _f(0.05, "1/N^2", "weight of collective thrust deviation", gt=0.0)
    r_torque_rp: float = _f(4.768, "1/(N*m)^2", "weight of roll/pitch torque", gt=0.0)
    r_torque_yaw: float = _f(50.0, "1/(N*m)^2", "weight of yaw torque", gt=0.0)
    integral: bool = _f(True, "-", "append integrators of the x, y, z and yaw errors")
    q_int_xy: float = _f(1.085, "1/(m*s)^2", "weight of the horizontal error integral", ge=0.0)
    q_int_z: float = _f(27.11, "1/(m*s)^2", "weight of the altitude error integral", ge=0.0)
    q_int_yaw: float = _f(1.0, "1/(rad*s)^2", "weight of the yaw error integral", ge=0.0)
    i_limit_xy: float = _f(3.0, "m/s^2", "bound of the horizontal integral contribution", ge=0.0)
    i_limit_z: float = _f(4.0, "m/s^2", "bound of the vertical integral contribution", ge=0.0)
    i_limit_yaw: float = _f(3.0, "rad/s^2", "bound of the yaw integral contribution", ge=0.0)
    rate_cutoff_pos_hz: float = _f(11.72, "Hz", "measured-velocity low-pass cutoff (<= 0: off)")
    rate_cutoff_att_hz: float = _f(96.0, "Hz", "measured body-rate low-pass cutoff (<= 0: off)")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.integral:
            for name in ("q_int_xy", "q_int_z", "q_int_yaw"):
                if not getattr(self, name) > 0.0:
                    raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0 while integral "
                                     "is true (the integral states need a weight)")


def hover_linearisation(vehicle, integral: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the hover linearisation (see module docstring) with nominal parameters.

    Shapes (12, 12), (12, 4); with ``integral`` (16, 16), (16, 4), the integral states being
    the time integrals of the x, y, z and yaw errors.
    """
    nominal = vehicle.nominal() if hasattr(vehicle, "nominal") else vehicle
    g, m = float(nominal.gravity), float(nominal.mass)
    inertia = np.asarray(nominal.inertia, dtype=float)
    n = 16 if integral else 12
    a = np.zeros((n, n))
    b = np.zeros((n, 4))
    a[0:3, 3:6] = np.eye(3)
    a[3, 7] = g      # x'' = g pitch
    a[4, 6] = -g     # y'' = -g roll
    a[6:9, 9:12] = np.eye(3)
    b[5, 0] = 1.0 / m
    b[9:12, 1:4] = np.diag(1.0 / inertia)
    if integral:
        a[12, 0] = a[13, 1] = a[14, 2] = a[15, 8] = 1.0
    return a, b


def lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """K = R^-1 B^T P with P from the continuous algebraic Riccati equation."""
    p = scipy.linalg.solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)


class LQRController(CascadeController):
    """LQR on the hover linearisation, realised through the shared cascade.

    Attributes after construction (recomputed by :meth:`set_vehicle`):
        A, B: linearisation (see :func:`hover_linearisation`).
        K: (4, 12) or (4, 16) gain of u = -K x.
        position_gains: (3, 3) rows x, y, z; columns (position, velocity, integral) in
            acceleration units (1/s^2, 1/s, 1/s^3).
        attitude_gains: (3, 3) rows roll, pitch, yaw; columns (angle, rate, integral) in
            angular-acceleration units.
    """

    name = "lqr"
    config_class = LQRConfig

    def _configure(self) -> None:
        c = self.config
        integral = bool(c.integral)
        self.A, self.B = hover_linearisation(self.vehicle, integral)
        q = [c.q_pos_xy, c.q_pos_xy, c.q_pos_z, c.q_vel_xy, c.q_vel_xy, c.q_vel_z,
             c.q_att_rp, c.q_att_rp, c.q_att_yaw, c.q_rate_rp, c.q_rate_rp, c.q_rate_yaw]
        if integral:
            q += [c.q_int_xy, c.q_int_xy, c.q_int_z, c.q_int_yaw]
        r = [c.r_thrust, c.r_torque_rp, c.r_torque_rp, c.r_torque_yaw]
        self.K = lqr_gain(self.A, self.B, np.diag(q), np.diag(r))
        self._factor_gains(integral)

    def _factor_gains(self, integral: bool) -> None:
        k = self.K
        g, m = float(self.vehicle.gravity), float(self.vehicle.mass)
        inertia = np.asarray(self.vehicle.inertia, dtype=float)
        names = STATE_NAMES + (INTEGRAL_STATE_NAMES if integral else ())
        col = {name: i for i, name in enumerate(names)}

        def cols(*names):
            return [col[n] if n in col else None for n in names]

        def row_gains(row, names):
            return np.array([k[row, i] if i is not None else 0.0 for i in cols(*names)])

        # Blocks: (input row, attitude column, sign of d(accel)/d(angle), position names).
        kx = row_gains(2, ("x", "vx", "int_x"))
        ky = row_gains(1, ("y", "vy", "int_y"))
        kz = row_gains(0, ("z", "vz", "int_z"))
        k_pitch, k_roll = k[2, col["pitch"]], k[1, col["roll"]]
        self.position_gains = np.vstack([g * kx / k_pitch, -g * ky / k_roll, kz / m])
        self.attitude_gains = np.vstack([
            row_gains(1, ("roll", "p", "_")) / inertia[0],
            row_gains(2, ("pitch", "q", "_")) / inertia[1],
            row_gains(3, ("yaw", "r", "int_yaw")) / inertia[2],
        ])
        # The factorisation is exact only if K has the block structure of the model; diagonal
        # weights guarantee it, so a violation means the model or weights were changed.
        mask = np.zeros_like(k, dtype=bool)
        used = {0: ("z", "vz", "int_z"), 1: ("y", "vy", "int_y", "roll", "p"),
                2: ("x", "vx", "int_x", "pitch", "q"), 3: ("yaw", "r", "int_yaw")}
        for row, names in used.items():
            for i in cols(*names):
                if i is not None:
                    mask[row, i] = True
        leak = np.abs(k[~mask]).max() if (~mask).any() else 0.0
        if leak > 1e-6 * np.abs(k).max():
            raise ValueError(f"LQR gain is not block-diagonal (largest cross term {leak:.3g}); "
                             "the cascade realisation needs the decoupled hover model")
        c = self.config
        self._integral_bound = np.array([c.i_limit_xy, c.i_limit_xy, c.i_limit_z])
        self._yaw_integral_bound = float(c.i_limit_yaw)
        self._vel_smoothing = exact_discrete_lowpass(c.rate_cutoff_pos_hz, self.dt)
        self._rate_smoothing = exact_discrete_lowpass(c.rate_cutoff_att_hz, self.dt)

    def _reset_laws(self) -> None:
        self._velocity_f = None
        self._rates_f = None
        self.position_integral = np.zeros(3)
        self.yaw_integral = 0.0
        self._pos_error = np.zeros(3)
        self._pos_unsat = np.zeros(3)
        self._yaw_error = 0.0
        self._yaw_unsat = 0.0

    def _position_law(self, position, velocity, reference):
        if self._velocity_f is None:
            self._velocity_f = np.array(velocity, dtype=float)
        else:
            self._velocity_f += self._vel_smoothing * (velocity - self._velocity_f)
        e = position - reference.position
        ev = self._velocity_f - reference.velocity
        kp, kv, ki = self.position_gains.T
        u = reference.acceleration - kp * e - kv * ev - ki * self.position_integral
        self._pos_error = e
        self._pos_unsat = u
        return u

    def _position_commit(self, setpoint):
        if not self.config.integral:
            return
        excess = self._pos_unsat - setpoint.acceleration
        saturated = np.abs(excess) > 1e-9 * (1.0 + np.abs(self._pos_unsat))
        # The integral enters with a minus sign: it winds the output further into the limit
        # when the error and the excess have opposite signs.
        winding = saturated & (self._pos_error * excess < 0.0)
        self.position_integral += np.where(winding, 0.0, self._pos_error * self.dt)
        ki = self.position_gains[:, 2]
        bound = np.where(ki > 0.0, self._integral_bound / np.where(ki > 0.0, ki, 1.0), 0.0)
        self.position_integral = np.clip(self.position_integral, -bound, bound)

    def _attitude_law(self, attitude, rates, attitude_ref, rate_ref):
        if self._rates_f is None:
            self._rates_f = np.array(rates, dtype=float)
        else:
            self._rates_f = self._rates_f + self._rate_smoothing * (rates - self._rates_f)
        e = attitude - attitude_ref
        er = self._rates_f - rate_ref
        ka, kr, ki = self.attitude_gains.T
        alpha = -ka * e - kr * er
        alpha[2] -= ki[2] * self.yaw_integral
        self._yaw_error = float(e[2])
        self._yaw_unsat = float(alpha[2])
        return alpha

    def _attitude_commit(self, realised):
        if not self.config.integral:
            return
        excess = self._yaw_unsat - float(realised[2])
        saturated = abs(excess) > 1e-9 * (1.0 + abs(self._yaw_unsat))
        if not (saturated and self._yaw_error * excess < 0.0):
            self.yaw_integral += self._yaw_error * self.dt
        ki = self.attitude_gains[2, 2]
        if ki > 0.0:
            bound = self._yaw_integral_bound / ki
            self.yaw_integral = min(max(self.yaw_integral, -bound), bound)

    def _initialize_laws(self, reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref,
                         command, acceleration, alpha):
        self._velocity_f = np.array(velocity, dtype=float)
        self._rates_f = np.array(rates, dtype=float)
        ka, kr, ki = self.attitude_gains.T
        rate_error = self._rates_f - np.array([0.0, 0.0, reference.yaw_rate])
        # Roll and pitch have no integrator: the commanded angular acceleration is realised by
        # the tilt set-point, alpha = -ka (angle - set-point) - kr rate, instead ...
        roll_d, pitch_d = attitude[:2] + (alpha[:2] + kr[:2] * rate_error[:2]) / ka[:2]
        c, s = math.cos(yaw), math.sin(yaw)
        nx, ny = math.cos(roll_d) * math.sin(pitch_d), -math.sin(roll_d)
        direction = np.array([c * nx - s * ny, s * nx + c * ny, math.cos(roll_d) * math.cos(pitch_d)])
        along_body_z = float(direction @ np.asarray(body_z))
        if along_body_z > 1e-3:
            # ... by a thrust vector of that direction whose body-z projection is the
            # command's thrust, which the position integrators then have to produce.
            acceleration = (command.thrust / along_body_z * direction / self.cascade.mass
                            - np.array([0.0, 0.0, self.cascade.gravity]))
        if not self.config.integral:
            return
        kp, kv, kip = self.position_gains.T
        error = position - reference.position
        velocity_error = self._velocity_f - reference.velocity
        with np.errstate(divide="ignore", invalid="ignore"):
            integral = np.where(kip > 0.0, (reference.acceleration - kp * error - kv * velocity_error
                                            - acceleration) / kip, 0.0)
            bound = np.where(kip > 0.0, self._integral_bound / kip, 0.0)
        self.position_integral = np.clip(integral, -bound, bound)
        if ki[2] > 0.0:
            yaw_error = float(attitude[2] - yaw_ref)
            integral = (-ka[2] * yaw_error - kr[2] * rate_error[2] - alpha[2]) / ki[2]
            bound = self._yaw_integral_bound / ki[2]
            self.yaw_integral = min(max(integral, -bound), bound)
