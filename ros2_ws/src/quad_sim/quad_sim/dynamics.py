"""6-DOF Newton-Euler quadrotor plant (paper Section 2.1, eqs. 1-17) with rotor lag and ground.

Frames and the paper's z-down equations
---------------------------------------
We integrate in world ENU (z up) with body FLU (z up). The paper writes Newton's law with
z-down frames (eq. 4-5): ``v_dot = g e3 - (f/m) R e3``, e3 pointing down. Mapping both frames
by a 180 deg rotation about x (y -> -y, z -> -z: FRD -> FLU, z-down world -> z-up world) turns
``e3_down`` into ``-e3_up``, keeps roll and flips the sign of pitch and yaw, so eq. 5 becomes
``v_dot = (f/m) (c_psi s_th c_phi + s_psi s_phi, s_psi s_th c_phi - c_psi s_phi, c_phi c_th)
- g e3`` = ``(f/m) R e3 - g e3`` with our R. With disturbance and drag::

    m v_dot = -m g e3 + R (f e3) + F_dist - R D R^T v          (ENU, e3 = up)

``D = diag(linear_drag)`` acts on the body-frame velocity (a lumped airframe/rotor drag; set it
to zero for the paper's assumption 4, "thrust and gravity only").

The rotational dynamics (eq. 6 and 9) are written in body FLU::

    J w_dot + w x J w = tau + tau_gyro + tau_dist - J_RP * W_dot * e3
    tau_gyro = -w x (J_RP W e3) = J_RP W (-q, p, 0)

with ``W = w1 - w2 + w3 - w4`` (``quad_sim.vehicle.net_rotor_speed``). The last term is the
reaction of the motors accelerating their rotors (zero in steady state; the paper neglects it);
it is what makes body + rotor angular momentum exactly conserved when no external torque acts.
Attitude is a unit quaternion ``[x, y, z, w]`` (body -> world) with ``q_dot = 0.5 q (x) (w, 0)``,
renormalised after every physics step. ``PlantConfig.small_angle=True`` instead integrates the
paper's eq. 15 (Euler angle rates equal the body rates), a deliberately approximate option.

Rotor speeds follow a first-order lag toward the mixed, saturated setpoint
(``w_i_dot = (w_i_set - w_i) / true_motor_time_constant``) inside the same RK4 step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .disturbance import DisturbanceSchedule, Pulse
from .state import QuadState, WrenchCommand
from .vehicle import Mixer, VehicleParams, _true_allocation


@dataclass(frozen=True)
class PlantConfig:
    """Integration and safety settings of the plant.

    Attributes:
        physics_rate_hz: Hz, fixed RK4 step rate; commands are held over a whole number of steps.
        small_angle: use the paper's eq. 15 (Euler rates = body rates) for attitude kinematics
            instead of exact quaternion kinematics. Off by default.
        motor_lag: first-order rotor speed lag; False makes rotors reach their setpoint at once.
        ground: ground plane z = 0 (the vehicle rests on it, hard impacts crash).
        max_tilt: rad, tilt of body +z from world +z beyond which the vehicle counts as crashed.
        max_body_rate: rad/s, norm of the body rates beyond which it counts as crashed.
        max_impact_speed: m/s, downward speed at ground contact beyond which it crashed.
    """

    physics_rate_hz: float = 1000.0
    small_angle: bool = False
    motor_lag: bool = True
    ground: bool = True
    max_tilt: float = math.radians(80.0)
    max_body_rate: float = 25.0
    max_impact_speed: float = 2.0

    def __post_init__(self) -> None:
        for name in ("physics_rate_hz", "max_tilt", "max_body_rate", "max_impact_speed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
                raise ValueError(f"{name}: expected a number, got {value!r}")
            if value <= 0.0:
                raise ValueError(f"{name}: must be > 0, got {value!r}")
        if not math.isfinite(self.physics_rate_hz):
            raise ValueError(f"physics_rate_hz: must be finite, got {self.physics_rate_hz!r}")

    @property
    def dt(self) -> float:
        """s, physics step."""
        return 1.0 / self.physics_rate_hz


@dataclass(frozen=True)
class StepInfo:
    """What happened during one ``Simulator.step``.

    Attributes:
        time: s, simulated time at the end of the step.
        physics_steps: number of RK4 steps taken.
        disturbance_force: (3,) N world ENU, disturbance force averaged over the step.
        disturbance_torque: (3,) N*m body FLU, disturbance torque averaged over the step.
        saturated: the command did not fit the rotor limits and was reduced by the mixer.
        rotor_setpoints: (4,) rad/s, setpoints the rotors were driven toward.
        applied_thrust: N, thrust the setpoints produce on the true plant in steady state (after
            saturation; the true k_f).
        applied_torque: (3,) N*m body FLU, torque the setpoints produce in steady state about the
            true centre of mass.
        on_ground: resting on the ground plane at the end of the step.
        crashed: latched crash flag at the end of the step.
        crash_reason: empty unless crashed.
    """

    time: float
    physics_steps: int
    disturbance_force: np.ndarray
    disturbance_torque: np.ndarray
    saturated: bool
    rotor_setpoints: np.ndarray
    applied_thrust: float
    applied_torque: np.ndarray
    on_ground: bool
    crashed: bool
    crash_reason: str = ""


# Packed constants of the jitted kernel (``_kernel_constants``): one float64 array, indices below.
(_INV_M, _INV_IXX, _INV_IYY, _INV_IZZ, _C_YZ, _C_ZX, _C_XY, _DXB, _DYB, _DZB, _KF,
 _A10, _A11, _A12, _A13, _A20, _A21, _A22, _A23, _A30, _A31, _A32, _A33,
 _JR, _INV_TAU, _K_REACT, _H, _SMALL_ANGLE, _COM_X, _COM_Y, _COM_Z, _N_CONSTANTS) = range(32)
# Per-step inputs (``_kernel_inputs``): rotor setpoints, disturbance accelerations.
(_C1, _C2, _C3, _C4, _GX, _GY, _GZ, _EX, _EY, _EZ, _N_INPUTS) = range(11)


def _kernel_constants(params: VehicleParams, config: PlantConfig) -> np.ndarray:
    """The vehicle and integration constants the jitted RK4 step reads."""
    k = np.zeros(_N_CONSTANTS)
    ixx, iyy, izz = params.true_inertia
    k[_INV_M] = 1.0 / params.true_mass
    k[_INV_IXX], k[_INV_IYY], k[_INV_IZZ] = 1.0 / ixx, 1.0 / iyy, 1.0 / izz
    k[_C_YZ], k[_C_ZX], k[_C_XY] = iyy - izz, izz - ixx, ixx - iyy
    k[_DXB], k[_DYB], k[_DZB] = params.linear_drag
    # The plant's own rotors: true k_f, k_m and arms about the true centre of mass.
    a = _true_allocation(params)
    k[_KF] = a[0, 0]
    k[_A10:_A33 + 1] = a[1:4].reshape(-1)
    k[_JR] = params.rotor_inertia
    k[_INV_TAU] = 1.0 / params.true_motor_time_constant if config.motor_lag else 0.0
    # Rotor spin-up reaction: -J_RP * W_dot / Izz, W_dot = (W_set - W) / tau; the W part lives
    # in the derivative, the setpoint part is a per-step input (``_kernel_inputs``).
    k[_K_REACT] = k[_JR] * k[_INV_TAU] * k[_INV_IZZ]
    k[_H] = config.dt
    k[_SMALL_ANGLE] = 1.0 if config.small_angle else 0.0
    k[_COM_X], k[_COM_Y], k[_COM_Z] = params.com_offset
    return k


def _kernel_inputs(u: np.ndarray, k: np.ndarray, gravity: float, setpoints, force, torque) -> None:
    """Fill ``u`` with rotor setpoints (rad/s), disturbance force (N world), torque (N*m body)."""
    c1, c2, c3, c4 = setpoints
    u[_C1], u[_C2], u[_C3], u[_C4] = c1, c2, c3, c4
    u[_GX] = force[0] * k[_INV_M]
    u[_GY] = force[1] * k[_INV_M]
    u[_GZ] = force[2] * k[_INV_M] - gravity
    u[_EX] = torque[0] * k[_INV_IXX]
    u[_EY] = torque[1] * k[_INV_IYY]
    u[_EZ] = torque[2] * k[_INV_IZZ] - k[_K_REACT] * (c1 - c2 + c3 - c4)


# The hot path is compiled with numba (cached on disk after the first run): plain Python
# floats cost ~15 us per RK4 step, which in a lockstep loop is most of the plant's share of
# the round trip. The code is written as scalar arithmetic either way; numba adds no
# fast-math, so results are IEEE double like the interpreter's.
@njit(cache=True)
def deriv(p, u, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, o1, o2, o3, o4):
    """Derivative of the state except position (whose derivative is the velocity)."""
    inv_m = p[_INV_M]
    inv_ixx, inv_iyy, inv_izz = p[_INV_IXX], p[_INV_IYY], p[_INV_IZZ]
    c_yz, c_zx, c_xy = p[_C_YZ], p[_C_ZX], p[_C_XY]
    dxb, dyb, dzb = p[_DXB], p[_DYB], p[_DZB]
    kf, jr, inv_tau, k_react = p[_KF], p[_JR], p[_INV_TAU], p[_K_REACT]
    cx, cy, cz = p[_COM_X], p[_COM_Y], p[_COM_Z]
    a10, a11, a12, a13 = p[_A10], p[_A11], p[_A12], p[_A13]
    a20, a21, a22, a23 = p[_A20], p[_A21], p[_A22], p[_A23]
    a30, a31, a32, a33 = p[_A30], p[_A31], p[_A32], p[_A33]
    small_angle = p[_SMALL_ANGLE] != 0.0
    c1, c2, c3, c4 = u[_C1], u[_C2], u[_C3], u[_C4]
    gx, gy, gz, ex, ey, ez = u[_GX], u[_GY], u[_GZ], u[_EX], u[_EY], u[_EZ]
    s1 = o1 * o1
    s2 = o2 * o2
    s3 = o3 * o3
    s4 = o4 * o4
    thrust = kf * (s1 + s2 + s3 + s4)
    tx = a10 * s1 + a11 * s2 + a12 * s3 + a13 * s4
    ty = a20 * s1 + a21 * s2 + a22 * s3 + a23 * s4
    tz = a30 * s1 + a31 * s2 + a32 * s3 + a33 * s4
    jw = jr * (o1 - o2 + o3 - o4)
    x2 = qx + qx
    y2 = qy + qy
    z2 = qz + qz
    xx = qx * x2
    yy = qy * y2
    zz = qz * z2
    xy = qx * y2
    xz = qx * z2
    yz = qy * z2
    wxq = qw * x2
    wyq = qw * y2
    wzq = qw * z2
    r00 = 1.0 - yy - zz
    r01 = xy - wzq
    r02 = xz + wyq
    r10 = xy + wzq
    r11 = 1.0 - xx - zz
    r12 = yz - wxq
    r20 = xz - wyq
    r21 = yz + wxq
    r22 = 1.0 - xx - yy
    # Body-frame forces: drag on the body-axis velocity, thrust along body +z.
    dragx = -dxb * (r00 * vx + r10 * vy + r20 * vz)
    dragy = -dyb * (r01 * vx + r11 * vy + r21 * vz)
    dragz = -dzb * (r02 * vx + r12 * vy + r22 * vz)
    fbz = thrust + dragz
    dvx = (r00 * dragx + r01 * dragy + r02 * fbz) * inv_m + gx
    dvy = (r10 * dragx + r11 * dragy + r12 * fbz) * inv_m + gy
    dvz = (r20 * dragx + r21 * dragy + r22 * fbz) * inv_m + gz
    # The drag acts at the geometric centre, -com_offset from the CoM: its moment about the CoM
    # is (-c) x drag (zero without an offset). The thrust's moment is in the allocation rows.
    mdx = cz * dragy - cy * dragz
    mdy = cx * dragz - cz * dragx
    mdz = cy * dragx - cx * dragy
    dwx = (tx + mdx + c_yz * wy * wz - jw * wy) * inv_ixx + ex
    dwy = (ty + mdy + c_zx * wz * wx + jw * wx) * inv_iyy + ey
    dwz = (tz + mdz + c_xy * wx * wy) * inv_izz + k_react * (o1 - o2 + o3 - o4) + ez
    if small_angle:
        # Paper eq. 15: Euler rates equal (p, q, r); map them back to the body rate that
        # produces those Euler rates, then use exact quaternion kinematics with it.
        roll = math.atan2(wxq + yz, 1.0 - xx - yy)
        sp = wyq - xz
        pitch = math.asin(-1.0 if sp < -1.0 else (1.0 if sp > 1.0 else sp))
        cr, sr = math.cos(roll), math.sin(roll)
        cp, spt = math.cos(pitch), math.sin(pitch)
        ux = wx - spt * wz
        uy = cr * wy + sr * cp * wz
        uz = -sr * wy + cr * cp * wz
    else:
        ux, uy, uz = wx, wy, wz
    ux *= 0.5
    uy *= 0.5
    uz *= 0.5
    dqx = qw * ux + qy * uz - qz * uy
    dqy = qw * uy + qz * ux - qx * uz
    dqz = qw * uz + qx * uy - qy * ux
    dqw = -(qx * ux + qy * uy + qz * uz)
    return (dvx, dvy, dvz, dqx, dqy, dqz, dqw, dwx, dwy, dwz,
            (c1 - o1) * inv_tau, (c2 - o2) * inv_tau, (c3 - o3) * inv_tau, (c4 - o4) * inv_tau)


@njit(cache=True)
def _rk4(p, u, s):
    """One classical RK4 step of the 17-state model (a tuple of floats in and out)."""
    h = p[_H]
    hh = 0.5 * h
    h6 = h / 6.0
    px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, o1, o2, o3, o4 = s
    (av, bv, cv, aq, bq, cq, dq, aw, bw, cw, r1, r2, r3, r4) = deriv(
        p, u, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, o1, o2, o3, o4)
    v2x = vx + hh * av
    v2y = vy + hh * bv
    v2z = vz + hh * cv
    (av2, bv2, cv2, aq2, bq2, cq2, dq2, aw2, bw2, cw2, r12, r22, r32, r42) = deriv(
        p, u, v2x, v2y, v2z, qx + hh * aq, qy + hh * bq, qz + hh * cq, qw + hh * dq,
        wx + hh * aw, wy + hh * bw, wz + hh * cw,
        o1 + hh * r1, o2 + hh * r2, o3 + hh * r3, o4 + hh * r4)
    v3x = vx + hh * av2
    v3y = vy + hh * bv2
    v3z = vz + hh * cv2
    (av3, bv3, cv3, aq3, bq3, cq3, dq3, aw3, bw3, cw3, r13, r23, r33, r43) = deriv(
        p, u, v3x, v3y, v3z, qx + hh * aq2, qy + hh * bq2, qz + hh * cq2, qw + hh * dq2,
        wx + hh * aw2, wy + hh * bw2, wz + hh * cw2,
        o1 + hh * r12, o2 + hh * r22, o3 + hh * r32, o4 + hh * r42)
    v4x = vx + h * av3
    v4y = vy + h * bv3
    v4z = vz + h * cv3
    (av4, bv4, cv4, aq4, bq4, cq4, dq4, aw4, bw4, cw4, r14, r24, r34, r44) = deriv(
        p, u, v4x, v4y, v4z, qx + h * aq3, qy + h * bq3, qz + h * cq3, qw + h * dq3,
        wx + h * aw3, wy + h * bw3, wz + h * cw3,
        o1 + h * r13, o2 + h * r23, o3 + h * r33, o4 + h * r43)
    qx += h6 * (aq + 2.0 * (aq2 + aq3) + aq4)
    qy += h6 * (bq + 2.0 * (bq2 + bq3) + bq4)
    qz += h6 * (cq + 2.0 * (cq2 + cq3) + cq4)
    qw += h6 * (dq + 2.0 * (dq2 + dq3) + dq4)
    n = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    return (px + h6 * (vx + 2.0 * (v2x + v3x) + v4x),
            py + h6 * (vy + 2.0 * (v2y + v3y) + v4y),
            pz + h6 * (vz + 2.0 * (v2z + v3z) + v4z),
            vx + h6 * (av + 2.0 * (av2 + av3) + av4),
            vy + h6 * (bv + 2.0 * (bv2 + bv3) + bv4),
            vz + h6 * (cv + 2.0 * (cv2 + cv3) + cv4),
            qx * n, qy * n, qz * n, qw * n,
            wx + h6 * (aw + 2.0 * (aw2 + aw3) + aw4),
            wy + h6 * (bw + 2.0 * (bw2 + bw3) + bw4),
            wz + h6 * (cw + 2.0 * (cw2 + cw3) + cw4),
            o1 + h6 * (r1 + 2.0 * (r12 + r13) + r14),
            o2 + h6 * (r2 + 2.0 * (r22 + r23) + r24),
            o3 + h6 * (r3 + 2.0 * (r32 + r33) + r34),
            o4 + h6 * (r4 + 2.0 * (r42 + r43) + r44))


@njit(cache=True)
def _integrate(p, u, s, n, ground, on_ground, watch_crash, cos_max_tilt, max_rate_sq):
    """Up to ``n`` RK4 steps with the inputs held; returns (state, steps taken).

    Stops early after the first step that needs the caller: below the ground plane, lifting
    off it, or (``watch_crash``) beyond the tilt or body-rate limit.
    """
    for k in range(n):
        s = _rk4(p, u, s)
        if ground and s[2] < 0.0:
            return s, k + 1
        if on_ground and s[2] > 0.0:
            return s, k + 1
        if watch_crash:
            qx, qy = s[6], s[7]
            wx, wy, wz = s[10], s[11], s[12]
            if (1.0 - 2.0 * (qx * qx + qy * qy) < cos_max_tilt
                    or wx * wx + wy * wy + wz * wz > max_rate_sq):
                return s, k + 1
    return s, n


def state_derivative(params: VehicleParams, state: QuadState, rotor_setpoints,
                     force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0),
                     config: PlantConfig = PlantConfig()) -> np.ndarray:
    """Time derivative (17,) of ``state.as_vector()`` under the plant model (no ground contact).

    Args:
        params: vehicle; the true mass/inertia (with scales) are used.
        state: current state.
        rotor_setpoints: (4,) rad/s the rotors are driven toward (their speeds are the state's
            unless ``config.motor_lag`` is False, in which case rotors are taken at setpoint).
        force: (3,) N world ENU disturbance force; torque: (3,) N*m body FLU disturbance torque.

    Useful for linearisation (e.g. LQR design) and for checking the model's signs.
    """
    k = _kernel_constants(params, config)
    u = np.zeros(_N_INPUTS)
    c = tuple(float(v) for v in np.asarray(rotor_setpoints, dtype=float).reshape(4))
    _kernel_inputs(u, k, params.gravity, c, tuple(float(v) for v in force), tuple(float(v) for v in torque))
    x = state.as_vector()
    rotors = x[13:17] if config.motor_lag else np.array(c)
    d = deriv(k, u, *(float(v) for v in x[3:13]), *(float(v) for v in rotors))
    out = np.empty(17)
    out[0:3] = x[3:6]
    out[3:17] = d
    if not config.motor_lag:
        out[13:17] = 0.0
    return out


def check_pulse_duration(pulse: Pulse, physics_rate_hz: float) -> None:
    """ValueError if ``pulse`` is shorter than one physics step: pulses are sampled once per
    step (at its midpoint), so a shorter one could fall between two samples and never act, or
    act for a whole step, by where it starts."""
    dt = 1.0 / float(physics_rate_hz)
    if pulse.duration < dt * (1.0 - 1e-9):
        raise ValueError(f"duration: {pulse.duration:.6g} s is shorter than one physics step ({dt:g} s at "
                         f"{physics_rate_hz:g} Hz): the plant samples pulses once per step and could miss it")


class Simulator:
    """Fixed-step RK4 quadrotor plant; deterministic (same inputs -> bit-identical outputs).

    Args:
        params: vehicle parameters; the plant uses ``true_mass`` / ``true_inertia``.
        config: integration and crash settings.
        disturbances: scheduled pulses (``DisturbanceSchedule``), applied by simulated time.
        initial_state: state used by ``reset()`` without argument; default at rest at the origin.

    Use: ``info = sim.step(WrenchCommand(thrust, (tx, ty, tz)), 0.004)`` holds the command for
    4 ms (4 physics steps at 1 kHz). Once crashed (latched until ``reset``), the motors stop
    and the airframe falls and comes to rest on the ground.
    """

    def __init__(self, params: VehicleParams, config: PlantConfig = PlantConfig(),
                 disturbances: DisturbanceSchedule | None = None,
                 initial_state: QuadState | None = None) -> None:
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params: expected VehicleParams, got {type(params).__name__}")
        if not isinstance(config, PlantConfig):
            raise ValueError(f"config: expected PlantConfig, got {type(config).__name__}")
        self.params = params
        self.config = config
        self.dt = config.dt
        self.disturbances = disturbances if disturbances is not None else DisturbanceSchedule()
        for pulse in self.disturbances.pulses:
            check_pulse_duration(pulse, config.physics_rate_hz)
        self.injected = DisturbanceSchedule()
        self._initial_state = (initial_state.copy() if initial_state is not None
                               else QuadState.at_rest())
        self._k = _kernel_constants(params, config)
        self._u = np.zeros(_N_INPUTS)
        self._mixer = Mixer(params)
        self._cos_max_tilt = math.cos(config.max_tilt)
        self._max_rate_sq = config.max_body_rate ** 2
        self.reset()

    # --- state ------------------------------------------------------------------------------
    def reset(self, state: QuadState | None = None, clear_injected: bool = False,
              keep_time: bool = False) -> None:
        """Restart at ``state`` (default: the constructor's initial state) at time 0.

        Clears the crash flag. Pulses added with ``add_pulse`` are kept unless
        ``clear_injected`` (they fire again at their simulated times). ``keep_time``: the
        simulated time runs on instead (a vehicle re-placed in a world whose clock it shares
        with others); the pulses then act at their times on that clock.
        """
        x = self.checked_state(self._initial_state if state is None else state)
        self._s = tuple(float(v) for v in x)
        if not keep_time:
            self._steps = 0
        self._crashed = False
        self._crash_reason = ""
        self._on_ground = self.config.ground and x[2] == 0.0
        if clear_injected:
            self.injected.clear()

    def checked_state(self, state: QuadState) -> np.ndarray:
        """``state`` as the (17,) vector ``reset`` starts from (quaternion normalised);
        ValueError if it cannot start a run (non-finite, zero quaternion, negative rotor
        speeds, below the ground plane)."""
        x = state.as_vector()
        if not np.all(np.isfinite(x)):
            raise ValueError("reset: state must be finite")
        if np.linalg.norm(x[6:10]) == 0.0:
            raise ValueError("reset: quaternion must be non-zero")
        if np.any(x[13:17] < 0.0):
            raise ValueError(f"reset: rotor_speeds must be >= 0, got {x[13:17]}")
        if self.config.ground and x[2] < 0.0:
            raise ValueError(f"reset: position z = {x[2]} m is below the ground plane z = 0")
        x[6:10] /= np.linalg.norm(x[6:10])
        return x

    @property
    def time(self) -> float:
        """s, simulated time since reset (an integer number of physics steps)."""
        return self._steps * self.dt

    @property
    def physics_steps(self) -> int:
        return self._steps

    @property
    def state(self) -> QuadState:
        """A copy of the current state."""
        return QuadState.from_vector(self._s)

    def state_vector(self) -> np.ndarray:
        """(17,) copy of the state as ``QuadState.as_vector``."""
        return np.array(self._s)

    def state_tuple(self) -> tuple:
        """The state as 17 floats in ``QuadState.as_vector`` order (immutable, no copy)."""
        return self._s

    @property
    def crashed(self) -> bool:
        return self._crashed

    @property
    def crash_reason(self) -> str:
        return self._crash_reason

    @property
    def on_ground(self) -> bool:
        return self._on_ground

    # --- disturbances -----------------------------------------------------------------------
    def add_pulse(self, start, duration: float | None = None, force=(0.0, 0.0, 0.0),
                  torque=(0.0, 0.0, 0.0)) -> Pulse:
        """Inject a pulse at run time: ``add_pulse(Pulse(...))`` or ``add_pulse(start, duration,
        force, torque)`` (s, s, N world ENU, N*m body FLU). A negative start means "now".

        Returns the pulse as scheduled.
        """
        if isinstance(start, Pulse):
            pulse = start
        else:
            if duration is None:
                raise ValueError("add_pulse: duration is required")
            pulse = Pulse(float(start), duration, force, torque)
        check_pulse_duration(pulse, self.config.physics_rate_hz)
        if pulse.start < 0.0:
            pulse = Pulse(self.time, pulse.duration, pulse.force, pulse.torque)
        self.injected.add(pulse)
        return pulse

    def disturbance_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Total (force (3,) N world, torque (3,) N*m body) of scheduled and injected pulses."""
        f1, t1 = self.disturbances.wrench_at(t)
        f2, t2 = self.injected.wrench_at(t)
        return f1 + f2, t1 + t2

    # --- stepping ---------------------------------------------------------------------------
    def _count_steps(self, duration: float) -> int:
        duration = float(duration)
        n = int(round(duration / self.dt))
        if not math.isfinite(duration) or n < 1 or abs(n * self.dt - duration) > 1e-9 * max(1.0, duration):
            raise ValueError(f"duration {duration!r} s must be a positive multiple of the physics "
                             f"step {self.dt!r} s (physics_rate_hz={self.config.physics_rate_hz})")
        return n

    def step(self, command: WrenchCommand, duration: float) -> StepInfo:
        """Hold ``command`` (thrust N body +z, torque N*m body FLU) for ``duration`` s.

        The command goes through ``quad_sim.vehicle.mix`` (rotor limits, roll/pitch first,
        then thrust, yaw last); ``StepInfo.saturated`` tells whether it was reduced.
        Non-finite commands raise ValueError.
        """
        if not isinstance(command, WrenchCommand):
            raise ValueError(f"command: expected WrenchCommand, got {type(command).__name__}")
        if not command.is_finite():
            raise ValueError(f"command must be finite, got {command!r}")
        n = self._count_steps(duration)
        if self._crashed:
            setpoints, saturated = (0.0, 0.0, 0.0, 0.0), False
        else:
            setpoints, saturated = self._mixer.speeds(command.thrust, command.torque)
        return self._advance(setpoints, n, saturated)

    def step_rotors(self, rotor_setpoints, duration: float) -> StepInfo:
        """Drive the rotors toward ``rotor_setpoints`` (4,) rad/s for ``duration`` s.

        Setpoints are clipped to [rotor_speed_min, rotor_speed_max] (``saturated`` if clipped).
        """
        c = np.asarray(rotor_setpoints, dtype=float).reshape(-1)
        if c.shape != (4,) or not np.all(np.isfinite(c)):
            raise ValueError(f"rotor_setpoints must be 4 finite values, got {rotor_setpoints!r}")
        n = self._count_steps(duration)
        if self._crashed:
            return self._advance((0.0, 0.0, 0.0, 0.0), n, False)
        clipped = np.clip(c, self.params.rotor_speed_min, self.params.rotor_speed_max)
        return self._advance(tuple(float(v) for v in clipped), n, bool(np.any(clipped != c)))

    def _advance(self, setpoints: tuple, n: int, saturated: bool) -> StepInfo:
        cfg = self.config
        dt = self.dt
        k, u, gravity = self._k, self._u, self.params.gravity
        t0 = self._steps
        zero = (0.0, 0.0, 0.0)
        span0, span1 = t0 * dt, (t0 + n) * dt
        varying = (self.disturbances.overlaps(span0, span1) or self.injected.overlaps(span0, span1))
        if not cfg.motor_lag:
            s = self._s
            self._s = s[:13] + setpoints
        if not varying:
            _kernel_inputs(u, k, gravity, setpoints, zero, zero)
        fsum = [0.0, 0.0, 0.0]
        tsum = [0.0, 0.0, 0.0]
        ground = cfg.ground
        cos_max_tilt = self._cos_max_tilt
        max_rate_sq = self._max_rate_sq
        s_start = s = self._s
        done = 0
        while done < n:
            if varying:
                # One physics step at a time, sampling the pulses at its midpoint: pulses on
                # the physics grid are exact and immune to rounding of start times like 16.2.
                f, tq = self.disturbance_at((t0 + done + 0.5) * dt)
                f = (float(f[0]), float(f[1]), float(f[2]))
                tq = (float(tq[0]), float(tq[1]), float(tq[2]))
                _kernel_inputs(u, k, gravity, setpoints, f, tq)
                fsum[0] += f[0]
                fsum[1] += f[1]
                fsum[2] += f[2]
                tsum[0] += tq[0]
                tsum[1] += tq[1]
                tsum[2] += tq[2]
                chunk = 1
            else:
                chunk = n - done
            # The kernel returns after `chunk` steps or after the first step that needs the
            # checks below; the steps before it needed none.
            s, taken = _integrate(k, u, s, chunk, ground, self._on_ground, not self._crashed,
                                  cos_max_tilt, max_rate_sq)
            done += taken
            self._steps = t0 + done - 1
            if s[2] < 0.0 and ground:
                s = self._touch_ground(s)
            elif s[2] > 0.0 and self._on_ground:
                self._on_ground = False
            if not self._crashed:
                qx, qy = s[6], s[7]
                wx, wy, wz = s[10], s[11], s[12]
                cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
                rate_sq = wx * wx + wy * wy + wz * wz
                if cos_tilt < cos_max_tilt or rate_sq > max_rate_sq:
                    if cos_tilt < cos_max_tilt:
                        self._crash(f"tilt {math.degrees(math.acos(max(-1.0, cos_tilt))):.1f} deg "
                                    f"exceeds {math.degrees(cfg.max_tilt):.1f} deg", t0 + done)
                    else:
                        self._crash(f"body rate {math.sqrt(rate_sq):.1f} rad/s exceeds "
                                    f"{cfg.max_body_rate:.1f} rad/s", t0 + done)
                    setpoints = (0.0, 0.0, 0.0, 0.0)
                    if not cfg.motor_lag:
                        s = s[:13] + setpoints
                    if not varying:
                        _kernel_inputs(u, k, gravity, setpoints, zero, zero)
        self._steps = t0 + n
        if not math.isfinite(sum(s)):
            # Keep the last finite state rather than hand NaNs to every consumer.
            s = s_start
            self._crash("non-finite state (numerical blow-up)", t0 + n)
        self._s = s
        inv_n = 1.0 / n
        thrust, torque = self._mixer.true_wrench(setpoints)
        return StepInfo(
            time=self.time, physics_steps=n,
            disturbance_force=np.array(fsum) * inv_n, disturbance_torque=np.array(tsum) * inv_n,
            saturated=saturated, rotor_setpoints=np.array(setpoints),
            applied_thrust=thrust, applied_torque=np.array(torque),
            on_ground=self._on_ground, crashed=self._crashed, crash_reason=self._crash_reason)

    def _crash(self, reason: str, step: int) -> None:
        if not self._crashed:
            self._crashed = True
            self._crash_reason = f"{reason} at t={step * self.dt:.3f} s"

    def _touch_ground(self, s: tuple) -> tuple:
        """Contact with z = 0: a hard impact crashes; the vehicle then rests level (keeping yaw)."""
        impact = -s[5]
        if not self._crashed and impact > self.config.max_impact_speed:
            self._crash(f"ground impact at {impact:.2f} m/s exceeds "
                        f"{self.config.max_impact_speed:.2f} m/s", self._steps + 1)
        qx, qy, qz, qw = s[6], s[7], s[8], s[9]
        half_yaw = 0.5 * math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        self._on_ground = True
        # Inelastic contact with friction: no bounce, no sliding, no rotation while resting.
        return (s[0], s[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.sin(half_yaw), math.cos(half_yaw),
                0.0, 0.0, 0.0) + s[13:17]
