"""Plant state and wrench command, the values exchanged between plant and controllers.

Conventions (REP-103):
  * world frame "world": ENU, z up, gravity along -z;
  * body frame "base_link": FLU (x forward, y left, z up), origin at the centre of mass;
  * quaternions are [x, y, z, w] (ROS / scipy order) and rotate body vectors into world:
    v_world = R(q) @ v_body.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _vec(value, size: int, name: str) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have {size} elements, got shape {np.shape(value)}")
    return arr


def quaternion_to_rotation_matrix(q) -> np.ndarray:
    """Rotation matrix (3, 3) body->world of a unit quaternion [x, y, z, w].

    The quaternion is normalised first, so slightly drifted inputs are accepted.
    """
    x, y, z, w = (float(c) for c in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0 or not math.isfinite(n):
        raise ValueError(f"quaternion must be finite and non-zero, got {q!r}")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion [x, y, z, w] of intrinsic Z-Y-X (yaw, then pitch, then roll) Euler angles, rad.

    R = Rz(yaw) @ Ry(pitch) @ Rx(roll), the aerospace convention written for ENU/FLU.
    """
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])


def rotate(q, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R(q) (x, y, z) for a *unit* quaternion q = (qx, qy, qz, qw): a body vector in world axes.

    Plain floats (v + w t + u x t with u = q_xyz, t = 2 u x v); the nodes call it per step.
    """
    return _rotate(q[0], q[1], q[2], q[3], x, y, z)


def rotate_inverse(q, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R(q)^T (x, y, z) for a *unit* quaternion q: a world vector in body axes."""
    return _rotate(-q[0], -q[1], -q[2], q[3], x, y, z)


def _rotate(ux, uy, uz, w, x, y, z):
    tx = 2.0 * (uy * z - uz * y)
    ty = 2.0 * (uz * x - ux * z)
    tz = 2.0 * (ux * y - uy * x)
    return (x + w * tx + uy * tz - uz * ty,
            y + w * ty + uz * tx - ux * tz,
            z + w * tz + ux * ty - uy * tx)


def euler_from_quaternion(q) -> np.ndarray:
    """Roll, pitch, yaw (rad) of a quaternion [x, y, z, w], Z-Y-X convention.

    Pitch is clamped to [-pi/2, pi/2] (gimbal lock gives an arbitrary roll/yaw split).
    """
    return np.array(attitude_of(*(float(c) for c in q))[0])


def attitude_of(x: float, y: float, z: float, w: float) -> tuple[tuple[float, float, float],
                                                                  tuple[float, float, float]]:
    """((roll, pitch, yaw), body z axis in world) of a quaternion, normalised first; floats.

    What a controller needs from the attitude every step, without building the matrix.
    """
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(max(-1.0, min(1.0, s)))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    body_z = (2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y))
    return (roll, pitch, yaw), body_z


@dataclass
class QuadState:
    """Full plant state.

    Attributes:
        position: (3,) m, centre of mass in world ENU.
        velocity: (3,) m/s, world ENU.
        quaternion: (4,) [x, y, z, w], rotates body FLU vectors into world ENU.
        angular_velocity: (3,) rad/s, body FLU rates (p, q, r) = (roll, pitch, yaw rate).
        rotor_speeds: (4,) rad/s, actual (motor-lagged) rotor speeds, always >= 0; the
            numbering and spin directions are documented in ``quad_sim.vehicle``.
    """

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotor_speeds: np.ndarray = field(default_factory=lambda: np.zeros(4))

    def __post_init__(self) -> None:
        self.position = _vec(self.position, 3, "position")
        self.velocity = _vec(self.velocity, 3, "velocity")
        self.quaternion = _vec(self.quaternion, 4, "quaternion")
        self.angular_velocity = _vec(self.angular_velocity, 3, "angular_velocity")
        self.rotor_speeds = _vec(self.rotor_speeds, 4, "rotor_speeds")

    def rotation_matrix(self) -> np.ndarray:
        """(3, 3) rotation body FLU -> world ENU."""
        return quaternion_to_rotation_matrix(self.quaternion)

    def euler(self) -> np.ndarray:
        """(3,) roll, pitch, yaw in rad, Z-Y-X convention (see ``euler_from_quaternion``)."""
        return euler_from_quaternion(self.quaternion)

    def tilt(self) -> float:
        """Angle (rad) between body +z and world +z, 0 when level, pi when upside down."""
        r = self.rotation_matrix()
        return math.acos(max(-1.0, min(1.0, float(r[2, 2]))))

    def copy(self) -> "QuadState":
        return QuadState(self.position.copy(), self.velocity.copy(), self.quaternion.copy(),
                         self.angular_velocity.copy(), self.rotor_speeds.copy())

    def as_vector(self) -> np.ndarray:
        """(17,) [position, velocity, quaternion, angular_velocity, rotor_speeds]."""
        return np.concatenate([self.position, self.velocity, self.quaternion,
                               self.angular_velocity, self.rotor_speeds])

    @classmethod
    def from_vector(cls, x) -> "QuadState":
        """Inverse of ``as_vector``."""
        x = _vec(x, 17, "state vector")
        # Skips __post_init__: the slices of a fresh array already have the right shapes, and
        # this runs once per control step in the plant loop.
        obj = cls.__new__(cls)
        obj.position = x[0:3]
        obj.velocity = x[3:6]
        obj.quaternion = x[6:10]
        obj.angular_velocity = x[10:13]
        obj.rotor_speeds = x[13:17]
        return obj

    @classmethod
    def at_rest(cls, position=(0.0, 0.0, 0.0), yaw: float = 0.0,
                rotor_speeds=(0.0, 0.0, 0.0, 0.0)) -> "QuadState":
        """Level, motionless state at ``position`` (m, ENU) facing ``yaw`` (rad about world +z).

        ``rotor_speeds`` defaults to stopped rotors (vehicle on the ground); pass the hover
        speeds (``quad_sim.vehicle.hover_rotor_speed``) to start in hover in the air.
        """
        half = 0.5 * float(yaw)
        return cls(position=position, velocity=np.zeros(3),
                   quaternion=np.array([0.0, 0.0, math.sin(half), math.cos(half)]),
                   angular_velocity=np.zeros(3), rotor_speeds=rotor_speeds)


@dataclass(frozen=True)
class WrenchCommand:
    """Collective thrust and body torques: the paper's U1..U4 (eq. 16).

    Attributes:
        thrust: N, collective rotor thrust along body +z (up); U1 = f.
        torque: (tau_x, tau_y, tau_z) N*m about body FLU x (roll), y (pitch), z (yaw);
            U2..U4. A positive tau_x is a right-hand rotation about body +x (the +y / left
            side goes up).
    """

    thrust: float
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "thrust", float(self.thrust))
        t = self.torque
        if type(t) is tuple and len(t) == 3:  # the per-step case, without a round trip via numpy
            t = (float(t[0]), float(t[1]), float(t[2]))
        else:
            t = tuple(float(c) for c in np.asarray(t, dtype=float).reshape(-1))
        if len(t) != 3:
            raise ValueError(f"torque must have 3 elements, got {self.torque!r}")
        object.__setattr__(self, "torque", t)

    def is_finite(self) -> bool:
        return math.isfinite(self.thrust) and all(math.isfinite(c) for c in self.torque)

    def as_array(self) -> np.ndarray:
        """(4,) [thrust, tau_x, tau_y, tau_z]."""
        return np.array([self.thrust, *self.torque])
