"""The controller interface and the cascade shared by every controller.

Conventions (REP-103, same as ``quad_sim.state``):
  * world frame "world": ENU, z up, gravity along -z;
  * body frame "base_link": FLU (x forward, y left, z up);
  * quaternions [x, y, z, w]; attitude angles are Z-Y-X Euler angles (roll, pitch, yaw),
    R = Rz(yaw) Ry(pitch) Rx(roll), rad.

The paper writes its model in a z-down frame (eq. 5: ``z'' = g - U1 cos(phi) cos(theta) / m``).
In ENU/FLU the same physics reads ``z'' = U1 cos(phi) cos(theta) / m - g`` and, for small angles,
``x'' = g * pitch`` and ``y'' = -g * roll`` (a positive FLU roll lifts the left side and pushes
the vehicle towards -y). The cascade below inverts the full (not linearised) thrust direction.

Shared cascade (only the loop laws differ between PID, LQR and LADRC):

1. position law (per controller, 3 channels x, y, z)  -> desired acceleration a (world, m/s^2);
2. :class:`ThrustAttitudeCascade.attitude_setpoint`: thrust vector F = m0 (a + g e_z) with tilt
   and thrust limits; collective thrust = F projected on the current body z axis; desired roll
   and pitch are the exact Z-Y-X angles whose body z axis is parallel to F at the measured
   yaw (the yaw set-point is the reference yaw);
3. attitude law (per controller, 3 channels roll, pitch, yaw) -> desired angular acceleration
   alpha (body, rad/s^2);
4. :class:`ThrustAttitudeCascade.torque`: tau = J0 alpha + omega x J0 omega (nominal inertia J0,
   gyroscopic term fed forward), clipped per axis.

Each law is told the *realised* value of its output after the cascade's limits (``commit``),
so integrators stop winding up and observers see what was really commanded.

The attitude laws treat body rates (p, q, r) as the Euler angle rates (the paper's small-angle
kinematics, eq. 15); the yaw angle is unwrapped so that every channel sees a continuous signal.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

from quad_sim.state import QuadState, WrenchCommand, attitude_of
from quad_util.config import check_settings, setting

DEFAULT_RATE_HZ = 250.0
_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


def _vec3(value, name: str) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (3,):
        raise ValueError(f"{name} must have 3 elements, got shape {np.shape(value)}")
    arr.setflags(write=False)
    return arr


def wrap_angle(angle: float) -> float:
    """Wrap an angle (rad) into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Reference:
    """Desired flat outputs at one instant, world ENU.

    Attributes:
        position: (3,) m.
        velocity: (3,) m/s, time derivative of ``position`` (feed-forward).
        acceleration: (3,) m/s^2, second derivative of ``position`` (feed-forward).
        yaw: rad, heading about world +z (0 faces east / world +x).
        yaw_rate: rad/s.
    """

    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0
    yaw_rate: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3(self.position, "position"))
        object.__setattr__(self, "velocity", _vec3(self.velocity, "velocity"))
        object.__setattr__(self, "acceleration", _vec3(self.acceleration, "acceleration"))
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "yaw_rate", float(self.yaw_rate))

    def is_finite(self) -> bool:
        # One sum is finite iff every term is (a NaN or inf anywhere propagates).
        return math.isfinite(sum(self.position.tolist()) + sum(self.velocity.tolist())
                             + sum(self.acceleration.tolist()) + self.yaw + self.yaw_rate)


@runtime_checkable
class Controller(Protocol):
    """What every controller offers (and all a node needs).

    ``update`` is called once per control period (``1 / rate_hz`` s, default 250 Hz) with the
    latest state; the command is held by the plant until the next call (zero-order hold).
    A state or reference with a non-finite entry never yields a non-finite command: the
    controller returns its safe command (nominal hover thrust, zero torque; see
    :meth:`CascadeController.safe_command`), leaves its internal state untouched and counts the
    event in ``invalid_inputs``.
    """

    rate_hz: float

    def reset(self) -> None:
        """Forget all internal state (integrators, filters, observers, yaw unwrapping)."""

    def update(self, t: float, state: QuadState, reference: Reference) -> WrenchCommand:
        """Command for time ``t`` (s) from the measured ``state`` and the ``reference``."""


def _f(default, unit: str, doc: str, **bounds):
    """A config field carrying its unit, description and allowed values (``quad_util.config``):
    the core checks them in ``__post_init__`` and the controller node declares its ROS
    parameters, ranges included, from the same metadata. Every gain is live."""
    return setting(default, doc, unit, **bounds)


@dataclass(frozen=True)
class CascadeConfig:
    """Limits of the shared cascade, identical in meaning for every controller."""

    max_tilt: float = _f(0.6, "rad", "largest angle between the thrust vector and world +z",
                         gt=0.0, lt=math.pi / 2)
    max_acceleration_xy: float = _f(6.0, "m/s^2", "horizontal desired-acceleration limit", gt=0.0)
    max_acceleration_z: float = _f(6.0, "m/s^2", "vertical desired-acceleration limit (both signs)",
                                   gt=0.0)
    min_thrust_fraction: float = _f(0.05, "1", "lowest collective thrust, fraction of max_thrust",
                                    ge=0.0, lt=1.0)
    max_thrust_fraction: float = _f(0.95, "1", "highest collective thrust, fraction of max_thrust",
                                    gt=0.0, le=1.0)
    max_angular_acceleration_rp: float = _f(80.0, "rad/s^2",
                                            "roll/pitch angular-acceleration limit", gt=0.0)
    max_angular_acceleration_yaw: float = _f(4.0, "rad/s^2", "yaw angular-acceleration limit", gt=0.0)
    feedforward: bool = _f(True, "-", "use the reference's velocity, acceleration and yaw rate; false: "
                           "the paper's eq. 38 form, the law sees the reference position and yaw only")

    def __post_init__(self) -> None:
        # Every field against its own metadata (finite, range, choices): the same check and
        # message the controller node applies to a parameter set.
        check_settings(self)
        if not self.min_thrust_fraction < self.max_thrust_fraction:
            raise ValueError("thrust fractions: need min_thrust_fraction < max_thrust_fraction, got "
                             f"{self.min_thrust_fraction!r} and {self.max_thrust_fraction!r}")


@dataclass(frozen=True)
class AttitudeSetpoint:
    """Output of the thrust-direction mapping.

    Attributes:
        thrust: N, collective thrust command (limited).
        attitude: (3,) rad, desired roll, pitch, yaw (Z-Y-X).
        acceleration: (3,) m/s^2, world acceleration the limited thrust vector stands for
            (what the position law obtained after the limits; used for anti-windup).
        thrust_vector: (3,) N, limited desired thrust vector, world ENU.
        thrust_acceleration: (3,) m/s^2, acceleration the commanded thrust produces along the
            *current* body z axis under the nominal model, (thrust / m0) R e_z - g e_z. Unlike
            ``acceleration`` it does not assume the attitude loop has already reached its
            set-point, so an observer fed with it does not mistake attitude lag for disturbance.
    """

    thrust: float
    attitude: np.ndarray
    acceleration: np.ndarray
    thrust_vector: np.ndarray
    thrust_acceleration: np.ndarray


class ThrustAttitudeCascade:
    """Nominal-model mappings between the loop laws and the wrench (see the module docstring).

    Args:
        vehicle: nominal vehicle parameters (``mass``, ``inertia``, ``gravity``, ``max_thrust``).
        limits: :class:`CascadeConfig`.
    """

    def __init__(self, vehicle, limits: CascadeConfig) -> None:
        self.mass = float(vehicle.mass)
        self.gravity = float(vehicle.gravity)
        self.inertia = np.array(vehicle.inertia, dtype=float)
        self.max_thrust = float(vehicle.max_thrust)
        self.limits = limits
        self.thrust_range = (limits.min_thrust_fraction * self.max_thrust,
                             limits.max_thrust_fraction * self.max_thrust)
        self.alpha_limit = np.array([limits.max_angular_acceleration_rp,
                                     limits.max_angular_acceleration_rp,
                                     limits.max_angular_acceleration_yaw])
        self.accel_limit = np.array([limits.max_acceleration_xy, limits.max_acceleration_xy,
                                     limits.max_acceleration_z])
        # Everything the compiled per-step arithmetic reads (indices _MASS ... _INERTIA).
        self.constants = np.array([
            self.mass, self.gravity, *self.thrust_range,
            max(self.thrust_range[0] * math.cos(limits.max_tilt), 1e-3 * self.hover_thrust),
            math.tan(limits.max_tilt), *self.accel_limit, *self.alpha_limit, *self.inertia])

    @property
    def hover_thrust(self) -> float:
        return self.mass * self.gravity

    def attitude_setpoint(self, acceleration, yaw: float, rotation: np.ndarray) -> AttitudeSetpoint:
        """Thrust and roll/pitch set-point realising ``acceleration`` (world, m/s^2).

        ``yaw`` (rad) is the heading at which the tilt is solved; the controllers pass the
        *measured* yaw, so the thrust direction is right even while the yaw channel still
        lags its reference (the yaw set-point itself is handled by the attitude law).
        ``rotation`` is the current body->world rotation; the collective thrust is the desired
        thrust vector projected on the current body z axis, so a vehicle that is still turning
        does not push hard in the wrong direction.
        """
        bx, by, bz = (float(v) for v in np.asarray(rotation, dtype=float)[:, 2])
        return self._setpoint(*(float(v) for v in np.asarray(acceleration, dtype=float).reshape(3)),
                              float(yaw), bx, by, bz)

    def _setpoint(self, ax: float, ay: float, az: float, yaw: float,
                  bx: float, by: float, bz: float) -> AttitudeSetpoint:
        """``attitude_setpoint`` on plain floats, (bx, by, bz) the body z axis in world."""
        (thrust, roll, pitch, rx, ry, rz, fx, fy, fz, tx, ty, tz) = _thrust_setpoint(
            self.constants, ax, ay, az, yaw, bx, by, bz)
        return AttitudeSetpoint(thrust=thrust, attitude=np.array([roll, pitch, yaw]),
                                acceleration=np.array([rx, ry, rz]), thrust_vector=np.array([fx, fy, fz]),
                                thrust_acceleration=np.array([tx, ty, tz]))

    def torque(self, angular_acceleration, angular_velocity) -> tuple[np.ndarray, np.ndarray]:
        """Body torque (3,) N*m for a desired body angular acceleration (rad/s^2).

        Returns ``(torque, realised_angular_acceleration)`` after the per-axis limits.
        """
        ax, ay, az = (float(v) for v in np.asarray(angular_acceleration, dtype=float).reshape(3))
        wx, wy, wz = (float(v) for v in np.asarray(angular_velocity, dtype=float).reshape(3))
        tx, ty, tz, ax, ay, az = _body_torque(self.constants, ax, ay, az, wx, wy, wz)
        return np.array([tx, ty, tz]), np.array([ax, ay, az])


# Indices into ThrustAttitudeCascade.constants.
(_MASS, _GRAVITY, _THRUST_MIN, _THRUST_MAX, _FZ_FLOOR, _TAN_TILT) = range(6)
_ACCEL_LIMIT, _ALPHA_LIMIT, _INERTIA = 6, 9, 12


# The cascade's per-step arithmetic, compiled (numba, no fast-math): on a handful of floats
# the interpreter's overhead is most of the cost, and the controller's step sits on the
# lockstep loop's critical path. Each controller calls these through the methods above; the
# LADRC fast path (quad_control.ladrc) calls them from its own compiled step.
@njit(cache=True)
def _thrust_setpoint(k, ax, ay, az, yaw, bx, by, bz):
    """(thrust, roll, pitch, realised acceleration (3), thrust vector (3), thrust acceleration (3))."""
    lx, ly, lz = k[_ACCEL_LIMIT], k[_ACCEL_LIMIT + 1], k[_ACCEL_LIMIT + 2]
    ax = min(max(ax, -lx), lx)
    ay = min(max(ay, -ly), ly)
    az = min(max(az, -lz), lz)
    m, g = k[_MASS], k[_GRAVITY]
    lo, hi = k[_THRUST_MIN], k[_THRUST_MAX]
    # Altitude keeps priority: the vertical component is limited first, the horizontal
    # one then shrinks to respect the tilt limit and the thrust ceiling.
    fz = min(max(m * (az + g), k[_FZ_FLOOR]), hi)
    fx, fy = m * ax, m * ay
    # sqrt rather than hypot: CPython's hypot rounds differently from libm's, and the
    # interpreted kernel (NUMBA_DISABLE_JIT=1) must give the same bits as the compiled one.
    nxy = math.sqrt(fx * fx + fy * fy)
    max_xy = min(fz * k[_TAN_TILT], math.sqrt(max(hi * hi - fz * fz, 0.0)))
    if nxy > max_xy:
        scale = max_xy / nxy
        fx, fy = fx * scale, fy * scale
    # Exact Z-Y-X angles with R e_z parallel to the force: in the yaw-aligned frame
    # n = Rz(-yaw) F / |F| = [cos(roll) sin(pitch), -sin(roll), cos(roll) cos(pitch)].
    c, s = math.cos(yaw), math.sin(yaw)
    nx, ny, nz = c * fx + s * fy, -s * fx + c * fy, fz
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    roll = math.atan2(-ny, math.sqrt(nx * nx + nz * nz))
    pitch = math.atan2(nx, nz)
    thrust = min(max(fx * bx + fy * by + fz * bz, lo), hi)
    q = thrust / m
    return (thrust, roll, pitch, fx / m, fy / m, fz / m - g, fx, fy, fz, q * bx, q * by, q * bz - g)


@njit(cache=True)
def _body_torque(k, ax, ay, az, wx, wy, wz):
    """(torque (3), realised angular acceleration (3)): tau = J alpha + omega x J omega."""
    lx, ly, lz = k[_ALPHA_LIMIT], k[_ALPHA_LIMIT + 1], k[_ALPHA_LIMIT + 2]
    ax = min(max(ax, -lx), lx)
    ay = min(max(ay, -ly), ly)
    az = min(max(az, -lz), lz)
    jx, jy, jz = k[_INERTIA], k[_INERTIA + 1], k[_INERTIA + 2]
    jwx, jwy, jwz = jx * wx, jy * wy, jz * wz
    return (jx * ax + (wy * jwz - wz * jwy), jy * ay + (wz * jwx - wx * jwz),
            jz * az + (wx * jwy - wy * jwx), ax, ay, az)


class CascadeController:
    """Base class: runs the shared cascade; subclasses supply the position and attitude laws.

    Subclasses set ``config_class`` (their config dataclass) and implement

    * ``_position_law(position, velocity, reference) -> (3,)`` desired world acceleration and
      ``_position_commit(setpoint)`` (the :class:`AttitudeSetpoint` it turned into);
    * ``_attitude_law(attitude, rates, attitude_ref, rate_ref) -> (3,)`` desired body angular
      acceleration and ``_attitude_commit(realised)``;
    * ``_reset_laws()``.

    Angles passed to the attitude law are [roll, pitch, unwrapped yaw] (rad); the reference yaw
    is shifted by whole turns to lie within pi of the measured one.
    """

    name = "cascade"
    #: The config dataclass of the subclass; ``config=None`` means its defaults.
    config_class = CascadeConfig

    def __init__(self, vehicle, config=None, rate_hz: float = DEFAULT_RATE_HZ) -> None:
        rate_hz = float(rate_hz)
        if not (math.isfinite(rate_hz) and rate_hz > 0.0):
            raise ValueError(f"rate_hz: must be > 0, got {rate_hz!r}")
        self.rate_hz = rate_hz
        self.dt = 1.0 / rate_hz
        self.config = config if config is not None else self.config_class()
        self.invalid_inputs = 0
        self._yaw_prev = None
        self._yaw_turns = 0.0
        self.set_vehicle(vehicle)

    # --- vehicle -------------------------------------------------------------------------
    def set_vehicle(self, vehicle) -> None:
        """Use new nominal vehicle parameters (the model uncertainty scales are ignored)."""
        nominal = vehicle.nominal() if hasattr(vehicle, "nominal") else vehicle
        self.vehicle = nominal
        self.cascade = ThrustAttitudeCascade(nominal, self.config)
        self._configure()
        self.reset()

    def _configure(self) -> None:
        """Derive gains and discretisations from ``self.vehicle``, ``self.config``, ``self.dt``."""

    # --- interface -----------------------------------------------------------------------
    def reset(self) -> None:
        self._yaw_prev = None
        self._yaw_turns = 0.0
        self.invalid_inputs = 0
        self._reset_laws()

    def safe_command(self) -> WrenchCommand:
        """Nominal hover thrust and zero torque: what is sent when the inputs are unusable."""
        return WrenchCommand(thrust=self.cascade.hover_thrust, torque=(0.0, 0.0, 0.0))

    def update(self, t: float, state: QuadState, reference: Reference) -> WrenchCommand:
        """Wrench command (thrust N along body +z, torque N*m body FLU) for this period."""
        reference = self._law_reference(reference)
        position = np.asarray(state.position, dtype=float)
        velocity = np.asarray(state.velocity, dtype=float)
        rates = np.asarray(state.angular_velocity, dtype=float)
        qx, qy, qz, qw = np.asarray(state.quaternion, dtype=float).tolist()
        # One sum is finite iff every term is (a NaN or inf anywhere propagates).
        total = sum(position.tolist()) + sum(velocity.tolist()) + sum(rates.tolist()) + qx + qy + qz + qw
        finite = (math.isfinite(total) and qx * qx + qy * qy + qz * qz + qw * qw > 0.0
                  and reference.is_finite() and math.isfinite(float(t)))
        if not finite:
            self.invalid_inputs += 1
            return self.safe_command()
        (roll, pitch, yaw), body_z = attitude_of(qx, qy, qz, qw)
        yaw_c = self._unwrap_yaw(yaw)
        heading_error = wrap_angle(reference.yaw - yaw)
        attitude = np.array([roll, pitch, yaw_c])
        command = self._step(reference, position, velocity, rates, attitude, yaw, body_z,
                             yaw_c + heading_error)
        if not command.is_finite():  # defensive: a law blew up despite finite inputs
            self.invalid_inputs += 1
            self._reset_laws()
            return self.safe_command()
        return command

    def initialize(self, t: float, state: QuadState, reference: Reference,
                   command: WrenchCommand) -> None:
        """Take over a flight from another controller without a jump (bumpless transfer).

        Resets, then sets the laws' integrators, filters and observers from the measured
        ``state`` and the ``command`` applied until now, so that ``update(t, state, reference)``
        at this same sample returns that command again (exactly, unless a limit of the cascade
        or of an integrator clips it) and the law takes over from there. The command stands for
        a world acceleration (its thrust along the current body z axis, ``thrust_acceleration``)
        and a body angular acceleration (J^-1 (tau - omega x J omega)); each family absorbs the
        difference between those and what its feedback alone would command in its own states
        (PID and LQR integrators, LADRC's total-disturbance estimates). Non-finite inputs leave
        a plain reset.
        """
        self.reset()
        reference = self._law_reference(reference)
        position = np.asarray(state.position, dtype=float)
        velocity = np.asarray(state.velocity, dtype=float)
        rates = np.asarray(state.angular_velocity, dtype=float)
        qx, qy, qz, qw = np.asarray(state.quaternion, dtype=float).tolist()
        values = np.concatenate([position, velocity, rates, [qx, qy, qz, qw, command.thrust],
                                 command.torque, [t]])
        if not (np.all(np.isfinite(values)) and reference.is_finite()
                and qx * qx + qy * qy + qz * qz + qw * qw > 0.0):
            return
        (roll, pitch, yaw), body_z = attitude_of(qx, qy, qz, qw)
        attitude = np.array([roll, pitch, yaw])   # update() starts its yaw unwrapping here too
        yaw_ref = yaw + wrap_angle(reference.yaw - yaw)
        cas = self.cascade
        acceleration = command.thrust / cas.mass * np.asarray(body_z) - np.array([0.0, 0.0, cas.gravity])
        omega = rates
        gyroscopic = np.cross(omega, cas.inertia * omega)
        alpha = (np.asarray(command.torque, dtype=float) - gyroscopic) / cas.inertia
        self._initialize_laws(reference, position, velocity, rates, attitude, yaw, body_z, yaw_ref,
                              command, acceleration, alpha)

    def _law_reference(self, reference: Reference) -> Reference:
        """What the loop laws are given: the reference itself, or with ``feedforward`` off its
        position and yaw only (velocity, acceleration and yaw rate zero). Every law then has
        the paper's eq. 38 form: u0 = kp (r - z1) - kd z2 acts on the measured (or estimated)
        rate alone, e.g. LADRC's u0 = w_c^2 (r - z1) - 2 w_c z2, PID's a = kp e + ki int(e) - kd v,
        LQR's a = -k_p (p - r) - k_v v - k_i xi."""
        if self.config.feedforward:
            return reference
        return Reference(reference.position, _ZERO3, _ZERO3, reference.yaw, 0.0)

    def _attitude_reference(self, acceleration, yaw: float, body_z, yaw_ref: float) -> np.ndarray:
        """[roll, pitch, yaw] set-point the cascade derives from a desired acceleration."""
        sp = self.cascade._setpoint(*(float(v) for v in acceleration), yaw, *body_z)
        return np.array([float(sp.attitude[0]), float(sp.attitude[1]), yaw_ref])

    def _step(self, reference: Reference, position, velocity, rates, attitude, yaw: float,
              body_z, yaw_ref: float) -> WrenchCommand:
        """The cascade on validated inputs: ``attitude`` is [roll, pitch, unwrapped yaw],
        ``yaw`` the measured (wrapped) yaw, ``body_z`` the body z axis in world and
        ``yaw_ref`` the reference yaw within pi of the unwrapped one."""
        ax, ay, az = self._position_law(position, velocity, reference).tolist()
        setpoint = self.cascade._setpoint(ax, ay, az, yaw, *body_z)
        self._position_commit(setpoint)
        attitude_ref = np.array([float(setpoint.attitude[0]), float(setpoint.attitude[1]), yaw_ref])
        rate_ref = np.array([0.0, 0.0, reference.yaw_rate])
        alpha = self._attitude_law(attitude, rates, attitude_ref, rate_ref)
        torque, realised = self.cascade.torque(alpha, rates)
        self._attitude_commit(realised)
        return WrenchCommand(thrust=setpoint.thrust, torque=torque)

    def _unwrap_yaw(self, yaw: float) -> float:
        if self._yaw_prev is not None:
            jump = yaw - self._yaw_prev
            if jump > math.pi:
                self._yaw_turns -= 2.0 * math.pi
            elif jump < -math.pi:
                self._yaw_turns += 2.0 * math.pi
        self._yaw_prev = yaw
        return yaw + self._yaw_turns

    # --- to be provided by subclasses -----------------------------------------------------
    def _reset_laws(self) -> None:
        raise NotImplementedError

    def _position_law(self, position, velocity, reference: Reference) -> np.ndarray:
        raise NotImplementedError

    def _position_commit(self, setpoint: AttitudeSetpoint) -> None:
        raise NotImplementedError

    def _attitude_law(self, attitude, rates, attitude_ref, rate_ref) -> np.ndarray:
        raise NotImplementedError

    def _attitude_commit(self, realised: np.ndarray) -> None:
        raise NotImplementedError

    def _initialize_laws(self, reference: Reference, position, velocity, rates, attitude, yaw: float,
                         body_z, yaw_ref: float, command: WrenchCommand, acceleration, alpha) -> None:
        """Set the laws' states (see :meth:`initialize`): ``acceleration`` (world, m/s^2) and
        ``alpha`` (body, rad/s^2) are what the position and attitude laws must output."""
        raise NotImplementedError


def exact_discrete_lowpass(cutoff_hz: float, dt: float) -> float:
    """Smoothing factor of a first-order low-pass y += k (x - y), exact for a step-held input.

    ``cutoff_hz <= 0`` means no filtering (k = 1).
    """
    if cutoff_hz <= 0.0:
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def config_from(config_cls, config=None):
    """A ``config_cls`` instance from None (defaults), an instance, or a dict of overrides.

    Unknown keys raise ValueError listing the valid field names.
    """
    if config is None:
        return config_cls()
    if isinstance(config, config_cls):
        return config
    if isinstance(config, dict):
        valid = [f.name for f in dataclasses.fields(config_cls)]
        unknown = sorted(set(config) - set(valid))
        if unknown:
            raise ValueError(f"unknown {config_cls.__name__} field(s) {unknown}; valid: {valid}")
        return dataclasses.replace(config_cls(), **config)
    raise ValueError(f"config must be None, a {config_cls.__name__} or a dict of overrides, "
                     f"got {type(config).__name__}")
