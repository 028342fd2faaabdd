"""Linear active disturbance rejection control (paper Section 4.3, eqs. 29-38).

Every channel (x, y, z, roll, pitch, yaw) is treated as the second-order plant

    y'' = f(t) + b0 u,

with ``f`` the *total disturbance* (unmodelled coupling, parameter error, external force or
torque) and ``u`` the channel's virtual input: the world acceleration (m/s^2) for x, y, z and
the body angular acceleration (rad/s^2) for roll, pitch, yaw. The shared cascade turns those
into force and torque with the nominal mass and inertia (F = m0 u, tau = J0 u), so in physical
units b0 = 1/m0 (position) and 1/J0 (attitude), from ``params.nominal()``. In virtual units
b0 = ``b0_scale`` (1 is exactly the nominal model; the default is 0.5893).

Extended state observer (``eso_order``), both orders with every observer pole at s = -w_o
(``omega_o_*``, the bandwidth parametrisation of eq. 35):

* ``"reduced"`` (default), the paper's attitude observer (Section 4.3.4, eqs. 36-37): the gyro
  measures the angular rate best, so the observer takes the measured rate y' as its input and
  estimates (y', f); z1 is the measured y itself::

    z2' = z3 + b0 u + l1 (y'_meas - z2),  z3' = l2 (y'_meas - z2),  (l1, l2) = (2 w_o, w_o^2)

  The odometry measures the world velocity too, so the position channels use the same
  observer on it. Nothing has to be differentiated out of a position, so the estimate of f
  carries less lag and less noise.
* ``"full"``: the third-order LESO of eq. 34 on the output alone, z = (z1, z2, z3) estimating
  (y, y', f)::

    z1' = z2 - beta1 (z1 - y),  z2' = z3 - beta2 (z1 - y) + b0 u,  z3' = -beta3 (z1 - y)

  with beta = (3 w_o, 3 w_o^2, w_o^3) (eq. 35). ``FULL_ORDER_ESO`` holds its own tuned gains.

Both were tuned with the same search and budget as PID and LQR (bench/bench_tracking.py
--tune, the constrained training-set protocol, quad_control README "Tuning"). On the paper's spiral with
its four pulses and exact odometry (the paper's setting) the reduced-order LADRC has the lowest
MAE of the three controllers on every axis (1.35/1.42/0.20 mm against PID 2.92/2.97/0.56); with
the full-order LESO (6.15/6.68/0.85 mm) it loses to PID on every axis.

Linear state-error feedback (eq. 38, with the reference derivatives fed forward)::

    u0 = r'' + kp (r - z1) + kd (r' - z2),   kp = w_c^2, kd = 2 w_c  (``omega_c_*``)
    u  = (u0 - z3) / b0

Discretisation at the control rate (default 250 Hz, dt = 4 ms), ``eso_discretisation``
(the reduced-order observer is discretised as ``"zoh_current"``, the only choice it takes):

* ``"zoh_current"`` (default): the extended plant (y''' = 0 for the disturbance) is discretised
  exactly with zero-order hold, z[k|k-1] = Phi z[k-1] + Gamma u[k-1], then corrected with the
  measurement of the *same* sample, z[k] = z[k|k-1] + L (y[k] - z1[k|k-1]). L places the three
  poles of the estimation error at exp(-w_o dt), the exact image of s = -w_o, so the observer is
  stable for every w_o and its estimate carries no one-sample delay.
* ``"zoh"``: the continuous LESO with the eq. 35 gains discretised exactly (ZOH on u and y);
  same poles, but the held measurement is on average half a sample old, so the estimate lags
  by one sample and z3 is biased in proportion to the output rate (about -0.085 m/s^2 per m/s
  at w_o = 40 rad/s, 250 Hz).
* ``"euler"``: forward Euler of the continuous LESO, the textbook implementation; its poles
  1 - w_o dt leave the unit circle for w_o > 2/dt (500 rad/s at 250 Hz).

Observer inputs. ``eso_position_input = "thrust"`` (default) feeds the position observers the
acceleration the commanded thrust produces along the *current* body axis, which keeps the
attitude loop's lag out of z3; ``"setpoint"`` (the textbook cascade) feeds them the limited
acceleration set-point handed to the attitude loop, so that lag is part of the estimated total
disturbance and gets compensated. Tuned the same way (the earlier two-flight protocol), the thrust-fed observers track better
(tuning cost 0.0071 vs 0.0124 m with the reduced order, 0.0113 vs 0.0129 m with the full one).
With ``eso_actuator_lag`` (default on) every observer input also passes through the nominal
first-order motor lag (``motor_time_constant``) before entering the observer.

Options (off by default, as in the paper's linear design):

* tracking differentiator (eqs. 32-33, ``td_enabled``): Han's discrete time-optimal ``fhan``
  shapes each channel's reference and supplies its derivatives (speed factor ``td_r_*``,
  filter factor h0 = ``td_h0_steps`` * dt); r, r', r'' above are then the TD outputs.
* nonlinear error feedback (eqs. 29-30, ``nlsef_enabled``): the proportional term becomes
  kp * delta^(1-a) * fal(e, a, delta) with a = ``nlsef_alpha``; the factor delta^(1-a) keeps the
  linear gain kp for |e| <= delta (the paper's k0 absorbs it) while larger errors see the
  softer power law, which avoids saturating on large errors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from quad_sim.state import WrenchCommand

from .base import (CascadeConfig, CascadeController, _body_torque, _f,
                   _thrust_setpoint)

ESO_DISCRETISATIONS = ("zoh_current", "zoh", "euler")
ESO_ORDERS = ("full", "reduced")
ESO_POSITION_INPUTS = ("setpoint", "thrust")


@dataclass(frozen=True)
class LADRCConfig(CascadeConfig):
    """LADRC bandwidths (rad/s) and options."""

    # Defaults: the constrained training-set protocol of bench/bench_tracking.py --tune (same
    # search and budget as PID and LQR; its option steps fly td_enabled, nlsef_enabled, ...),
    # recorded in config/tuned_gains.yaml. FULL_ORDER_ESO below holds the same protocol's gains
    # for the paper's third-order LESO.
    omega_c_xy: float = _f(3.162, "rad/s", "horizontal controller bandwidth (kp = w^2, kd = 2 w)",
                           gt=0.0)
    omega_c_z: float = _f(5.725, "rad/s", "altitude controller bandwidth", gt=0.0)
    omega_c_rp: float = _f(16.7, "rad/s", "roll/pitch controller bandwidth", gt=0.0)
    omega_c_yaw: float = _f(6.0, "rad/s", "yaw controller bandwidth", gt=0.0)
    omega_o_xy: float = _f(10.0, "rad/s", "horizontal observer bandwidth (every observer pole at -w_o)",
                           gt=0.0)
    omega_o_z: float = _f(19.2, "rad/s", "altitude observer bandwidth", gt=0.0)
    omega_o_rp: float = _f(56.0, "rad/s", "roll/pitch observer bandwidth", gt=0.0)
    omega_o_yaw: float = _f(18.97, "rad/s", "yaw observer bandwidth", gt=0.0)
    b0_scale: float = _f(0.5893, "1", "input gain b0 relative to the nominal model (1 = nominal)",
                         gt=0.0)
    eso_actuator_lag: bool = _f(True, "-", "pass the observer input through the nominal motor lag")
    eso_position_input: str = _f("thrust", "-", "position observers' input: "
                                 + ", ".join(ESO_POSITION_INPUTS), choices=ESO_POSITION_INPUTS)
    eso_discretisation: str = _f("zoh_current", "-", "one of " + ", ".join(ESO_DISCRETISATIONS),
                                 choices=ESO_DISCRETISATIONS)
    eso_order: str = _f("reduced", "-", "reduced: a second-order observer of (y', f) from the measured "
                        "rate (eqs. 36-37); full: the third-order LESO on the output (eqs. 34-35)",
                        choices=ESO_ORDERS)
    td_enabled: bool = _f(False, "-",
                          "shape references with the tracking differentiator (eqs. 32-33)")
    td_r_pos: float = _f(20.0, "m/s^2", "TD speed factor r0 of the position channels", gt=0.0)
    td_r_att: float = _f(400.0, "rad/s^2", "TD speed factor r0 of the attitude channels", gt=0.0)
    td_h0_steps: float = _f(2.0, "1", "TD filter factor h0 in control periods", gt=0.0)
    nlsef_enabled: bool = _f(False, "-", "fal-based nonlinear error feedback (eqs. 29-30)")
    nlsef_alpha: float = _f(0.5, "1", "fal exponent a (paper: 0.5)", gt=0.0, le=1.0)
    nlsef_delta_pos: float = _f(0.2, "m", "fal linear-zone half width, position channels", gt=0.0)
    nlsef_delta_att: float = _f(0.1, "rad", "fal linear-zone half width, attitude channels", gt=0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.eso_order == "reduced" and self.eso_discretisation != "zoh_current":
            raise ValueError("eso_order 'reduced' needs eso_discretisation 'zoh_current', "
                             f"got {self.eso_discretisation!r} (the other discretisations are "
                             "for eso_order 'full')")


#: The paper's third-order LESO (eqs. 34-35) with its own gains from the same tuning search as
#: the defaults (bench/bench_tracking.py --tune --controllers ladrc --eso-order full):
#: ``LADRCConfig(**FULL_ORDER_ESO)``.
FULL_ORDER_ESO = {"eso_order": "full", "b0_scale": 0.7906, "omega_c_rp": 15.75,
                  "omega_c_xy": 2.812, "omega_c_yaw": 2.344, "omega_c_z": 4.268,
                  "omega_o_rp": 79.67, "omega_o_xy": 12.65, "omega_o_yaw": 16.87,
                  "omega_o_z": 13.5}


# --- building blocks ---------------------------------------------------------------------
def leso_gains(omega_o) -> np.ndarray:
    """Continuous LESO gains (beta1, beta2, beta3) = (3 w, 3 w^2, w^3), eq. 35; shape (..., 3)."""
    w = np.asarray(omega_o, dtype=float)
    return np.stack([3.0 * w, 3.0 * w ** 2, w ** 3], axis=-1)


def _extended_plant(b0: float) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    b = np.array([0.0, b0, 0.0])
    return a, b


def _zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of x' = A x + B u (B may have several columns)."""
    b = b.reshape(a.shape[0], -1)
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    e = scipy.linalg.expm(block * dt)
    return e[:n, :n], e[:n, n:]


def current_observer_gain(phi: np.ndarray, pole: float) -> np.ndarray:
    """Gain L of a current (predict-then-correct) observer with every error pole at ``pole``.

    The estimation error obeys e[k+1] = (I - L C) Phi e[k] with C = [1, 0, 0]; Ackermann's
    formula for the pair (Phi, C Phi) places its characteristic polynomial at (z - pole)^3.
    """
    n = phi.shape[0]
    c = np.zeros(n)
    c[0] = 1.0
    rows = [c @ phi]
    for _ in range(n - 1):
        rows.append(rows[-1] @ phi)
    observability = np.array(rows)
    shifted = phi - pole * np.eye(n)
    char = np.linalg.matrix_power(shifted, n)
    unit = np.zeros(n)
    unit[-1] = 1.0
    return char @ np.linalg.solve(observability, unit)


# The per-step arithmetic of the observers and the feedback, compiled (numba, no fast-math):
# on arrays of three channels numpy spends far more in call overhead than in the arithmetic,
# and the controller's compute is half of the lockstep loop's budget.
@njit(cache=True)
def _eso_step(transition, input_gain, output_gain, correction, correct, reduced, z, u, held, y, rate):
    """One observer step per channel; returns the new z (n, 3).

    Full order: z[k] = Phi z[k-1] + Gamma u + O held (+ L (y - z1[k|k-1]) when ``correct``).
    Reduced order: z1 is the measurement ``y`` itself and (z2, z3) follow the rate observer,
    (z2, z3)[k] = Phi (z2, z3)[k-1] + Gamma u + L (rate - z2[k|k-1]), stored in the lower
    right blocks of the same arrays.
    """
    out = np.empty_like(z)
    for i in range(z.shape[0]):
        if reduced:
            out[i, 0] = y[i]
            for r in range(1, 3):
                out[i, r] = (transition[i, r, 1] * z[i, 1] + transition[i, r, 2] * z[i, 2]
                             + input_gain[i, r] * u[i])
            e = rate[i] - out[i, 1]
            for r in range(1, 3):
                out[i, r] = out[i, r] + correction[i, r] * e
            continue
        for r in range(3):
            out[i, r] = ((transition[i, r, 0] * z[i, 0] + transition[i, r, 1] * z[i, 1]
                          + transition[i, r, 2] * z[i, 2])
                         + input_gain[i, r] * u[i] + output_gain[i, r] * held[i])
        if correct:
            e = y[i] - out[i, 0]
            for r in range(3):
                out[i, r] = out[i, r] + correction[i, r] * e
    return out


@njit(cache=True)
def _state_error_feedback(z, r, r_rate, r_acc, kp, kd, b0, limit, nlsef, alpha, delta):
    """u = clip((r'' + kp e1 + kd (r' - z2) - z3) / b0) per channel (eq. 38), e1 = r - z1 or,
    with ``nlsef``, delta^(1-a) fal(r - z1, a, delta) (eqs. 29-30)."""
    u = np.empty(z.shape[0])
    for i in range(z.shape[0]):
        e1 = r[i] - z[i, 0]
        if nlsef:
            d = delta[i]
            if abs(e1) <= d:
                e1 = d ** (1.0 - alpha) * (e1 / d ** (1.0 - alpha))
            else:
                e1 = d ** (1.0 - alpha) * (abs(e1) ** alpha * np.sign(e1))
        v = (r_acc[i] + kp[i] * e1 + kd[i] * (r_rate[i] - z[i, 1]) - z[i, 2]) / b0[i]
        u[i] = min(max(v, -limit[i]), limit[i])
    return u


@njit(cache=True)
def _lagged_input(actuator, applied, lag_mean, lag_step):
    """(observer input, next actuator state): the mean over the coming sample of a first-order
    actuator lag driven toward ``applied``, and where the lag ends up."""
    step = applied - actuator
    return actuator + lag_mean * step, actuator + lag_step * step


@njit(cache=True)
def _ladrc_step(cascade, correct, reduced, nlsef, nl_alpha, lag_mean, lag_step, thrust_input,
                pos, pos_z, pos_u, pos_held, pos_observed, pos_actuator,
                att, att_z, att_u, att_held, att_observed, att_actuator,
                position, velocity, r_position, r_velocity, r_acceleration, yaw, bx, by, bz,
                attitude, yaw_ref, yaw_rate, rates):
    """One LADRC cascade step from the same building blocks as the interpreted path (observer
    step, state-error feedback, thrust set-point, torque, lagged observer input), updating the
    loops' state arrays in place; returns (thrust, tau_x, tau_y, tau_z).

    ``pos``/``att`` are the loops' ``constants()``; ``*_held`` the observers' held
    measurements and ``*_observed`` the measurement their step uses (the held one, or the new
    one for Euler); ``thrust_input`` selects ``eso_position_input = "thrust"``.
    """
    p_t, p_b, p_o, p_c, p_kp, p_kd, p_b0, p_limit, p_delta = pos
    a_t, a_b, a_o, a_c, a_kp, a_kd, a_b0, a_limit, a_delta = att
    # position loop -> desired acceleration -> thrust and attitude set-point
    z = _eso_step(p_t, p_b, p_o, p_c, correct, reduced, pos_z, pos_u, pos_observed, position, velocity)
    pos_z[:, :] = z
    pos_held[:] = position
    acc = _state_error_feedback(pos_z, r_position, r_velocity, r_acceleration, p_kp, p_kd, p_b0,
                                p_limit, nlsef, nl_alpha, p_delta)
    sp = _thrust_setpoint(cascade, acc[0], acc[1], acc[2], yaw, bx, by, bz)
    applied = np.empty(3)
    if thrust_input:
        applied[0], applied[1], applied[2] = sp[9], sp[10], sp[11]
    else:
        applied[0], applied[1], applied[2] = sp[3], sp[4], sp[5]
    observed, actuator = _lagged_input(pos_actuator, applied, lag_mean, lag_step)
    pos_u[:] = observed
    pos_actuator[:] = actuator
    # attitude loop -> angular acceleration -> torque
    z = _eso_step(a_t, a_b, a_o, a_c, correct, reduced, att_z, att_u, att_observed, attitude, rates)
    att_z[:, :] = z
    att_held[:] = attitude
    r = np.empty(3)
    r[0], r[1], r[2] = sp[1], sp[2], yaw_ref
    r_rate = np.zeros(3)
    r_rate[2] = yaw_rate
    alpha = _state_error_feedback(att_z, r, r_rate, np.zeros(3), a_kp, a_kd, a_b0, a_limit,
                                  nlsef, nl_alpha, a_delta)
    tq = _body_torque(cascade, alpha[0], alpha[1], alpha[2], rates[0], rates[1], rates[2])
    applied[0], applied[1], applied[2] = tq[3], tq[4], tq[5]
    observed, actuator = _lagged_input(att_actuator, applied, lag_mean, lag_step)
    att_u[:] = observed
    att_actuator[:] = actuator
    return sp[0], tq[0], tq[1], tq[2]


class ExtendedStateObserver:
    """Extended state observers for several channels (module docstring).

    Args:
        omega_o: (n,) observer bandwidths, rad/s.
        b0: (n,) input gains (channel units of y'' per unit of u).
        dt: sample time, s.
        method: one of :data:`ESO_DISCRETISATIONS` (``"zoh_current"`` only for the reduced order).
        order: ``"full"``, the third-order LESO on y (eqs. 34-35), or ``"reduced"``, the
            second-order observer on the measured rate (eqs. 36-37).

    Per period call :meth:`observe` with the new measurement (and, for the reduced order, the
    measured rate), then :meth:`commit` with the input applied until the next sample. ``z`` is
    (n, 3): estimates of y, y' and f (for the reduced order z1 is the measured y).
    """

    def __init__(self, omega_o, b0, dt: float, method: str = "zoh_current", order: str = "full") -> None:
        if method not in ESO_DISCRETISATIONS:
            raise ValueError(f"unknown ESO discretisation {method!r}; "
                             f"valid: {list(ESO_DISCRETISATIONS)}")
        if order not in ESO_ORDERS:
            raise ValueError(f"unknown ESO order {order!r}; valid: {list(ESO_ORDERS)}")
        if order == "reduced" and method != "zoh_current":
            raise ValueError(f"the reduced-order observer is discretised as 'zoh_current' only, "
                             f"got {method!r}")
        self.order = order
        omega_o = np.atleast_1d(np.asarray(omega_o, dtype=float))
        b0 = np.broadcast_to(np.asarray(b0, dtype=float), omega_o.shape)
        self.method = method
        self.dt = float(dt)
        self.omega_o = omega_o
        self.b0 = np.array(b0)
        n = omega_o.shape[0]
        self.transition = np.zeros((n, 3, 3))
        self.input_gain = np.zeros((n, 3))
        self.output_gain = np.zeros((n, 3))     # weight of the held measurement
        self.correction = np.zeros((n, 3))      # current-measurement correction
        c = np.array([1.0, 0.0, 0.0])
        for i in range(n):
            a, b = _extended_plant(self.b0[i])
            beta = leso_gains(omega_o[i])
            pole = math.exp(-omega_o[i] * self.dt)
            if order == "reduced":
                # (y', f) from the measured rate: the lower right 2 x 2 block of the model.
                phi, gam = _zoh(a[1:, 1:], b[1:], self.dt)
                self.transition[i, 1:, 1:] = phi
                self.input_gain[i, 1:] = gam[:, 0]
                self.correction[i, 1:] = current_observer_gain(phi, pole)
            elif method == "zoh_current":
                phi, gam = _zoh(a, b, self.dt)
                self.transition[i] = phi
                self.input_gain[i] = gam[:, 0]
                self.correction[i] = current_observer_gain(phi, pole)
            elif method == "zoh":
                phi, gam = _zoh(a - np.outer(beta, c), np.column_stack([b, beta]), self.dt)
                self.transition[i] = phi
                self.input_gain[i] = gam[:, 0]
                self.output_gain[i] = gam[:, 1]
            else:
                self.transition[i] = np.eye(3) + self.dt * (a - np.outer(beta, c))
                self.input_gain[i] = self.dt * b
                self.output_gain[i] = self.dt * beta
        self.z = np.zeros((n, 3))
        self._u = np.zeros(n)
        self._y_held = np.zeros(n)
        self._primed = False

    def error_poles(self) -> np.ndarray:
        """(n, 3) eigenvalues of the discrete estimation-error dynamics ((n, 2) reduced)."""
        out = []
        c = np.array([1.0, 0.0, 0.0])
        for i in range(self.omega_o.shape[0]):
            if self.order == "reduced":
                phi = self.transition[i, 1:, 1:]
                m = (np.eye(2) - np.outer(self.correction[i, 1:], c[:2])) @ phi
            elif self.method == "zoh_current":
                m = (np.eye(3) - np.outer(self.correction[i], c)) @ self.transition[i]
            else:
                m = self.transition[i]
            out.append(np.linalg.eigvals(m))
        return np.array(out)

    def reset(self) -> None:
        self.z[:] = 0.0
        self._u[:] = 0.0
        self._y_held[:] = 0.0
        self._primed = False

    def observe(self, y, rate=None) -> np.ndarray:
        """Update with the measurement ``y`` (n,) and return the estimate z (n, 3).

        The first call after a reset initialises z = (y, rate or 0, 0) instead of filtering,
        so a controller switched on mid-flight starts without an observer transient.
        """
        y = np.asarray(y, dtype=float)
        if not self._primed:
            self.z[:, 0] = y
            self.z[:, 1] = 0.0 if rate is None else np.asarray(rate, dtype=float)
            self.z[:, 2] = 0.0
            self._y_held = y.copy()
            self._primed = True
            return self.z
        held = y if self.method == "euler" else self._y_held
        if self.order == "reduced":
            if rate is None:
                raise ValueError("a reduced-order observer needs the measured rate")
            rate = np.asarray(rate, dtype=float)
        else:
            rate = y   # unused
        self.z = _eso_step(self.transition, self.input_gain, self.output_gain, self.correction,
                           self.method == "zoh_current", self.order == "reduced", self.z, self._u,
                           held, y, rate)
        self._y_held = y.copy()
        return self.z

    def initialize(self, estimate, u, y) -> None:
        """Set the state one sample back so that :meth:`observe` of ``y`` (and, reduced, the
        rate ``estimate[:, 1]``) with the held input ``u`` lands exactly on ``estimate`` (n, 3):
        the prediction then equals the measurement, so the correction adds nothing."""
        estimate = np.asarray(estimate, dtype=float)
        u = np.asarray(u, dtype=float)
        y = np.asarray(y, dtype=float)
        previous = np.zeros_like(estimate)
        for i in range(estimate.shape[0]):
            rows = slice(1, 3) if self.order == "reduced" else slice(0, 3)
            phi = self.transition[i, rows, rows]
            target = estimate[i, rows] - self.input_gain[i, rows] * u[i] - self.output_gain[i, rows] * y[i]
            previous[i, rows] = np.linalg.solve(phi, target)
        self.z = previous
        self._u = u.copy()
        self._y_held = y.copy()
        self._primed = True

    def commit(self, u) -> None:
        """Input (n,) applied from this sample to the next (after every limit)."""
        self._u = np.asarray(u, dtype=float).copy()

    @property
    def disturbance(self) -> np.ndarray:
        """(n,) total-disturbance estimates z3 (channel units of y'')."""
        return self.z[:, 2].copy()


def fhan(x1, x2, r, h):
    """Han's time-optimal synthesis function fhan(x1, x2, r, h), eq. 33 (vectorised)."""
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    d = r * h * h
    a0 = h * x2
    y = x1 + a0
    a1 = np.sqrt(d * (d + 8.0 * np.abs(y)))
    a2 = a0 + np.sign(y) * (a1 - d) / 2.0
    sy = (np.sign(y + d) - np.sign(y - d)) / 2.0
    a = (a0 + y) * sy + a2 * (1.0 - sy)
    sa = (np.sign(a + d) - np.sign(a - d)) / 2.0
    return -r * (a / d) * sa - r * np.sign(a) * (1.0 - sa)


def fal(e, alpha, delta):
    """fal(e, a, delta), eq. 30: e / delta^(1-a) for |e| <= delta, else |e|^a sign(e)."""
    e = np.asarray(e, dtype=float)
    delta = np.asarray(delta, dtype=float)
    inside = np.abs(e) <= delta
    return np.where(inside, e / delta ** (1.0 - alpha), np.abs(e) ** alpha * np.sign(e))


class TrackingDifferentiator:
    """Discrete tracking differentiators (eq. 32) for several channels.

    v1 tracks the input as fast as the acceleration bound ``r`` allows, v2 is its derivative and
    ``fh`` its second derivative. ``h`` is the integration step (the control period), ``h0`` the
    filter factor.
    """

    def __init__(self, r, h: float, h0: float) -> None:
        self.r = np.asarray(r, dtype=float)
        self.h = float(h)
        self.h0 = float(h0)
        self.v1 = np.zeros_like(self.r)
        self.v2 = np.zeros_like(self.r)
        self._primed = False

    def reset(self) -> None:
        self.v1[:] = 0.0
        self.v2[:] = 0.0
        self._primed = False

    def update(self, signal, rate=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance one step towards ``signal``; returns (v1, v2, fh)."""
        signal = np.asarray(signal, dtype=float)
        if not self._primed:
            self.v1 = signal.copy()
            self.v2 = (np.zeros_like(signal) if rate is None
                       else np.asarray(rate, dtype=float).copy())
            self._primed = True
        fh = fhan(self.v1 - signal, self.v2, self.r, self.h0)
        self.v1 = self.v1 + self.h * self.v2
        self.v2 = self.v2 + self.h * fh
        return self.v1.copy(), self.v2.copy(), fh


class _LADRCLoop:
    """One loop of three LADRC channels: ESO + (optional TD) + state-error feedback.

    ``lag`` (s, or 0): first-order actuator lag the observer input goes through; the observer
    is given the exact mean of the lagged input over each sample interval.
    """

    def __init__(self, omega_c, omega_o, b0, dt, method, output_limit, td, nlsef,
                 lag: float = 0.0, order: str = "full") -> None:
        omega_c = np.asarray(omega_c, dtype=float)
        self.kp = omega_c ** 2
        self.kd = 2.0 * omega_c
        self.b0 = np.asarray(b0, dtype=float)
        self.eso = ExtendedStateObserver(omega_o, self.b0, dt, method, order)
        self.output_limit = np.asarray(output_limit, dtype=float)
        self.td = td
        self.nlsef = nlsef  # None or (alpha, delta array)
        # What the compiled feedback reads; without NLSEF delta is unused (any (3,) array).
        self._nl_alpha, self._nl_delta = (1.0, self.kp) if nlsef is None else nlsef
        self._nl_alpha = float(self._nl_alpha)
        self._nl_delta = np.asarray(self._nl_delta, dtype=float)
        if lag > 0.0:
            decay = math.exp(-dt / lag)
            self._lag_step = 1.0 - decay
            self._lag_mean = 1.0 - lag / dt * (1.0 - decay)
        else:
            self._lag_step = self._lag_mean = 1.0
        self._actuator = None

    def reset(self) -> None:
        self.eso.reset()
        self._actuator = None
        if self.td is not None:
            self.td.reset()

    def output(self, y, y_rate, r, r_rate, r_acc) -> np.ndarray:
        z = self.eso.observe(y, y_rate)
        if self.td is not None:
            r, r_rate, r_acc = self.td.update(r, r_rate)
        return _state_error_feedback(z, np.asarray(r, dtype=float), np.asarray(r_rate, dtype=float),
                                     np.asarray(r_acc, dtype=float), self.kp, self.kd, self.b0,
                                     self.output_limit, self.nlsef is not None, self._nl_alpha,
                                     self._nl_delta)

    def initialize(self, y, y_rate, r, r_rate, r_acc, output) -> None:
        """Prime the loop so that :meth:`output` at this sample returns ``output`` (n,): z1 and
        z2 from the measurement, z3 (the total disturbance) whatever makes the feedback give
        ``output``, the actuator model at rest on it. With the tracking differentiator the
        match is to first order (its first step moves the shaped reference by h r')."""
        self.reset()
        y, y_rate, output = (np.asarray(v, dtype=float) for v in (y, y_rate, output))
        r, r_rate, r_acc = (np.asarray(v, dtype=float) for v in (r, r_rate, r_acc))
        if self.td is not None:
            self.td.update(r, r_rate)
            self.td.v1, self.td.v2 = r.copy(), r_rate.copy()
        estimate = np.column_stack([y, y_rate, np.zeros_like(y)])
        unlimited = np.full(len(y), np.inf)
        feedback = _state_error_feedback(estimate, r, r_rate, r_acc, self.kp, self.kd, self.b0,
                                         unlimited, self.nlsef is not None, self._nl_alpha,
                                         self._nl_delta)
        # u = (u0 - z3) / b0  =>  z3 = b0 (u0 / b0 - u)
        estimate[:, 2] = self.b0 * (feedback - output)
        self._actuator = output.copy()
        self.eso.initialize(estimate, output, y)

    def commit(self, applied) -> None:
        applied = np.asarray(applied, dtype=float)
        if self._actuator is None:
            # Switched on in steady state: the actuators already deliver the first command.
            self._actuator = applied.copy()
        observed, self._actuator = _lagged_input(self._actuator, applied, self._lag_mean, self._lag_step)
        self.eso.commit(observed)

    @property
    def primed(self) -> bool:
        """Both the observer and the actuator model have seen a first sample since reset."""
        return self.eso._primed and self._actuator is not None

    def constants(self) -> tuple:
        """What the compiled LADRC step reads of this loop (fixed between reconfigurations)."""
        eso = self.eso
        return (eso.transition, eso.input_gain, eso.output_gain, eso.correction, self.kp, self.kd,
                self.b0, self.output_limit, self._nl_delta)


class LADRCController(CascadeController):
    """LADRC on all six channels through the shared cascade (see the module docstring).

    Attributes:
        position_loop, attitude_loop: the channel loops; ``<loop>.eso.z`` holds the
            estimates, ``<loop>.eso.disturbance`` the total-disturbance estimates z3.
    """

    name = "ladrc"
    config_class = LADRCConfig

    def _configure(self) -> None:
        c = self.config
        dt = self.dt
        td_pos = td_att = None
        if c.td_enabled:
            td_pos = TrackingDifferentiator(np.full(3, c.td_r_pos), dt, c.td_h0_steps * dt)
            td_att = TrackingDifferentiator(np.full(3, c.td_r_att), dt, c.td_h0_steps * dt)
        nl_pos = nl_att = None
        if c.nlsef_enabled:
            nl_pos = (c.nlsef_alpha, np.full(3, c.nlsef_delta_pos))
            nl_att = (c.nlsef_alpha, np.full(3, c.nlsef_delta_att))
        b0 = np.full(3, c.b0_scale)
        lag = float(self.vehicle.motor_time_constant) if c.eso_actuator_lag else 0.0
        self.position_loop = _LADRCLoop(
            [c.omega_c_xy, c.omega_c_xy, c.omega_c_z], [c.omega_o_xy, c.omega_o_xy, c.omega_o_z],
            b0, dt, c.eso_discretisation, self.cascade.accel_limit, td_pos, nl_pos, lag, c.eso_order)
        self.attitude_loop = _LADRCLoop(
            [c.omega_c_rp, c.omega_c_rp, c.omega_c_yaw],
            [c.omega_o_rp, c.omega_o_rp, c.omega_o_yaw],
            b0, dt, c.eso_discretisation, self.cascade.alpha_limit, td_att, nl_att, lag, c.eso_order)
        # The compiled step needs both loops primed and, without TD, nothing interpreted.
        self._compiled = None if c.td_enabled else (
            self.position_loop.constants(), self.attitude_loop.constants(),
            c.eso_discretisation == "zoh_current", c.eso_order == "reduced",
            c.eso_discretisation == "euler", c.nlsef_enabled,
            float(c.nlsef_alpha), self.position_loop._lag_mean, self.position_loop._lag_step,
            c.eso_position_input == "thrust")

    def _reset_laws(self) -> None:
        self.position_loop.reset()
        self.attitude_loop.reset()

    def _step(self, reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref):
        """After the first sample, the whole cascade in one compiled call (``_ladrc_step``);
        the interpreted path (the first sample, and the TD option) gives the same numbers."""
        pos, att = self.position_loop, self.attitude_loop
        if self._compiled is None or not (pos.primed and att.primed):
            return super()._step(reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref)
        (p_const, a_const, correct, reduced, euler, nlsef, alpha, lag_mean, lag_step,
         thrust_input) = self._compiled
        thrust, tx, ty, tz = _ladrc_step(
            self.cascade.constants, correct, reduced, nlsef, alpha, lag_mean, lag_step, thrust_input,
            p_const, pos.eso.z, pos.eso._u, pos.eso._y_held, position if euler else pos.eso._y_held,
            pos._actuator,
            a_const, att.eso.z, att.eso._u, att.eso._y_held, attitude if euler else att.eso._y_held,
            att._actuator,
            position, velocity, reference.position, reference.velocity, reference.acceleration, yaw,
            *body_z,
            attitude, yaw_ref, reference.yaw_rate, rates)
        return WrenchCommand(thrust, (tx, ty, tz))

    def _position_law(self, position, velocity, reference):
        return self.position_loop.output(position, velocity, reference.position,
                                         reference.velocity, reference.acceleration)

    def _position_commit(self, setpoint):
        if self.config.eso_position_input == "setpoint":
            self.position_loop.commit(setpoint.acceleration)
        else:
            self.position_loop.commit(setpoint.thrust_acceleration)

    def _attitude_law(self, attitude, rates, attitude_ref, rate_ref):
        return self.attitude_loop.output(attitude, rates, attitude_ref, rate_ref, np.zeros(3))

    def _attitude_commit(self, realised):
        self.attitude_loop.commit(realised)

    def _initialize_laws(self, reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref,
                         command, acceleration, alpha):
        # Both observer inputs at rest on the command: the thrust-produced acceleration (or the
        # set-point, equal to it when the attitude has reached its set-point) and the realised
        # angular acceleration.
        self.position_loop.initialize(position, velocity, reference.position, reference.velocity,
                                      reference.acceleration, acceleration)
        attitude_ref = self._attitude_reference(acceleration, yaw, body_z, yaw_ref)
        self.attitude_loop.initialize(attitude, rates, attitude_ref, [0.0, 0.0, reference.yaw_rate],
                                      np.zeros(3), alpha)

    def disturbance_torque_estimate(self) -> np.ndarray:
        """(3,) N*m body torque equivalent of the attitude observers' z3 (J0 z3 / b0_scale)."""
        inertia = np.asarray(self.vehicle.inertia, dtype=float)
        return inertia * self.attitude_loop.eso.disturbance / self.config.b0_scale

    def disturbance_force_estimate(self) -> np.ndarray:
        """(3,) N world force equivalent of the position observers' z3 (m0 z3 / b0_scale)."""
        return float(self.vehicle.mass) * self.position_loop.eso.disturbance / self.config.b0_scale
