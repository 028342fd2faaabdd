"""Vehicle parameters, rotor geometry, control allocation and the saturating mixer.

Rotor numbering and spin (paper assumption 5: rotors 1 and 3 counter-clockwise)
---------------------------------------------------------------------------------
Body frame FLU, seen from above (+z towards the viewer). Rotor i sits at azimuth
``theta_i = theta_0 + (i - 1) * 90 deg`` from body +x, counter-clockwise, at ``arm_length``
from the centre:

* layout ``"x"`` (default, theta_0 = 45 deg)::

        front (+x)
      1 (CCW)   4 (CW)          1: (+l, +l)   front-left
          \\   /                2: (-l, +l)   rear-left
           \\ /                 3: (-l, -l)   rear-right
           / \\                 4: (+l, -l)   front-right
          /   \\                with l = arm_length / sqrt(2)
      2 (CW)    3 (CCW)

* layout ``"+"`` (theta_0 = 0): 1 front, 2 left, 3 rear, 4 right.

Rotors 1 and 3 turn counter-clockwise seen from above, so their angular velocity points along
body +z; rotors 2 and 4 turn clockwise (along -z). Each rotor produces thrust
``k_f * w_i**2`` along body +z and a reaction (drag) torque ``k_m * w_i**2`` opposite to its
spin. Hence (FLU)::

    thrust = k_f * (w1^2 + w2^2 + w3^2 + w4^2)
    tau_x  = k_f * sum(y_i * w_i^2)          # a right-hand roll lifts the +y (left) side
    tau_y  = -k_f * sum(x_i * w_i^2)
    tau_z  = k_m * (-w1^2 + w2^2 - w3^2 + w4^2)

Gyroscopic term
---------------
The rotors' angular momentum in the body is ``h_r = J_RP * W * e_z`` with the signed speed sum
along body +z (FLU)::

    W = w1 - w2 + w3 - w4      (``net_rotor_speed``)

and the gyroscopic torque on the airframe is ``-omega x h_r = J_RP * W * (-q, p, 0)``, which is
exactly the form of the paper's eq. 9 (``-q W J_RP`` in p-dot, ``+p W J_RP`` in q-dot). In the
paper's z-down body frame the same physics reads ``W_down = -w1 + w2 - w3 + w4 = -W``; eq. 9
keeps its form there because q, r and W all flip sign with the y and z axes while p does not. The paper prints
``W = -w1 - w2 + w3 + w4``; that pairing (1, 2 against 3, 4) cannot hold for any numbering
in which rotors 1 and 3 share a spin direction (its assumption 5), so we use the sum that
follows from the stated spin directions.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import yaml
from numba import njit

from .paths import config_path

#: Valid values of ``VehicleParams.rotor_layout`` and their first-rotor azimuth (rad).
ROTOR_LAYOUTS = {"x": math.pi / 4.0, "+": 0.0}

#: Spin sign of each rotor along body +z (FLU): rotors 1, 3 CCW from above, 2, 4 CW.
ROTOR_SPIN = (1.0, -1.0, 1.0, -1.0)

#: File name of the packaged default vehicle (resolved by ``quad_sim.paths.config_path``).
DEFAULT_VEHICLE_FILE = "vehicle_default.yaml"

#: The true plant's departures from the nominal model that are ratios (1 = nominal); with
#: ``com_offset`` they are the model uncertainty the controllers do not know.
MODEL_SCALES = ("mass_scale", "inertia_scale", "motor_time_constant_scale", "thrust_coefficient_scale",
                "drag_coefficient_scale")


def _finite_tuple(value, size: int, name: str) -> tuple:
    try:
        t = tuple(float(v) for v in np.asarray(value, dtype=float).reshape(-1))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected {size} numbers, got {value!r}") from exc
    if len(t) != size:
        raise ValueError(f"{name}: expected {size} numbers, got {len(t)} ({value!r})")
    if not all(math.isfinite(v) for v in t):
        raise ValueError(f"{name}: all entries must be finite, got {value!r}")
    return t


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of the quadrotor, all SI.

    The defaults describe a medium-size 450 mm-class quadrotor (about 1.5 kg, 10-inch
    propellers, thrust-to-weight about 2.4, hover near 550 rad/s). The values are
    representative of that class, not a measured airframe.

    ``mass``, ``inertia``, ``motor_time_constant``, ``thrust_coefficient``, ``drag_coefficient``
    and the rotor geometry are the *nominal* values that controllers (and the plant's mixer, the
    flight stack's own allocation) use. The true plant uses

    * ``true_mass = mass * mass_scale``, ``true_inertia = inertia * inertia_scale`` (principal
      moments about the true centre of mass);
    * ``true_motor_time_constant = motor_time_constant * motor_time_constant_scale`` (1.5: motors
      slower than the controllers' model);
    * ``true_thrust_coefficient = thrust_coefficient * thrust_coefficient_scale`` and
      ``true_drag_coefficient = drag_coefficient * drag_coefficient_scale`` (k_f, the rotor
      thrust, and k_m, the rotor reaction torque: a commanded thrust or yaw torque is realised
      scaled by them, e.g. worn propellers or a different battery voltage);
    * ``com_offset``: the centre of mass relative to the geometric centre (the centre of the
      rotor plane, where the allocation puts the thrust and torques), body FLU, m. The body
      frame's origin, and the odometry's position, is the true centre of mass; the rotor hubs
      sit at ``rotor_positions - com_offset`` from it (``true_rotor_positions``).

    so model uncertainty is expressed without the controller seeing it (``nominal()`` drops it).
    """

    mass: float = 1.5                                   # kg, nominal
    inertia: tuple[float, float, float] = (0.0185, 0.0185, 0.0320)  # kg*m^2, Ixx Iyy Izz (FLU)
    arm_length: float = 0.225                           # m, centre to rotor axis
    thrust_coefficient: float = 1.2e-5                  # N/(rad/s)^2, k_f
    drag_coefficient: float = 1.9e-7                    # N*m/(rad/s)^2, k_m (rotor reaction torque)
    rotor_inertia: float = 6.0e-5                       # kg*m^2, J_RP of one rotor+propeller
    rotor_speed_min: float = 100.0                      # rad/s, idle speed when armed
    rotor_speed_max: float = 850.0                      # rad/s
    motor_time_constant: float = 0.03                   # s, first-order rotor speed lag
    linear_drag: tuple[float, float, float] = (0.10, 0.10, 0.15)  # N/(m/s), BODY-frame axes
    gravity: float = 9.81                               # m/s^2
    rotor_layout: str = "x"                             # "x" or "+", see module docstring
    mass_scale: float = 1.0                             # true mass / nominal mass
    inertia_scale: float = 1.0                          # true inertia / nominal inertia
    motor_time_constant_scale: float = 1.0              # true rotor lag / nominal rotor lag
    thrust_coefficient_scale: float = 1.0               # true k_f / nominal k_f
    drag_coefficient_scale: float = 1.0                 # true k_m / nominal k_m
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, CoM - geometric centre, body FLU

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", _finite_tuple(self.inertia, 3, "inertia"))
        object.__setattr__(self, "linear_drag", _finite_tuple(self.linear_drag, 3, "linear_drag"))
        object.__setattr__(self, "com_offset", _finite_tuple(self.com_offset, 3, "com_offset"))
        for f in dataclasses.fields(self):
            if f.name in _VECTOR_FIELDS + ("rotor_layout",):
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"{f.name}: expected a number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{f.name}: must be finite, got {value!r}")
            object.__setattr__(self, f.name, value)

        positive = ("mass", "arm_length", "thrust_coefficient", "drag_coefficient",
                    "rotor_speed_max", "motor_time_constant", "mass_scale", "inertia_scale",
                    "motor_time_constant_scale", "thrust_coefficient_scale", "drag_coefficient_scale")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        for name in ("rotor_inertia", "rotor_speed_min", "gravity"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)!r}")
        ixx, iyy, izz = self.inertia
        if min(self.inertia) <= 0.0:
            raise ValueError(f"inertia: all entries must be > 0, got {self.inertia!r}")
        # A rigid body's principal moments obey the triangle inequality; violating it means a typo.
        if ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
            raise ValueError(f"inertia: principal moments must satisfy the triangle inequality "
                             f"(e.g. Ixx + Iyy >= Izz), got {self.inertia!r}")
        if min(self.linear_drag) < 0.0:
            raise ValueError(f"linear_drag: entries must be >= 0, got {self.linear_drag!r}")
        if self.rotor_speed_min >= self.rotor_speed_max:
            raise ValueError(f"rotor_speed_min: must be < rotor_speed_max "
                             f"({self.rotor_speed_max!r}), got {self.rotor_speed_min!r}")
        if self.rotor_layout not in ROTOR_LAYOUTS:
            raise ValueError(f"rotor_layout: unknown layout {self.rotor_layout!r}; "
                             f"valid: {sorted(ROTOR_LAYOUTS)}")
        if self.true_max_thrust <= self.true_mass * self.gravity:
            raise ValueError(
                f"thrust_coefficient/rotor_speed_max: max thrust {self.true_max_thrust:.3g} N cannot "
                f"lift the true weight {self.true_mass * self.gravity:.3g} N")
        offset_xy = math.hypot(self.com_offset[0], self.com_offset[1])
        if offset_xy >= 0.5 * self.arm_length or abs(self.com_offset[2]) >= self.arm_length:
            raise ValueError(f"com_offset: {list(self.com_offset)} m is implausibly far from the geometric "
                             f"centre: need |(x, y)| < arm_length / 2 = {0.5 * self.arm_length:g} m and "
                             f"|z| < arm_length = {self.arm_length:g} m")
        if self.mass_scale != 1.0 or any(self.com_offset) or self.thrust_coefficient_scale != 1.0:
            low, high = self.rotor_speed_min ** 2, self.rotor_speed_max ** 2
            squares = _hover_squares(self)
            if squares.min() < low or squares.max() > high:
                raise ValueError(f"com_offset / thrust_coefficient_scale: hovering the true plant needs rotor "
                                 f"speeds {np.sqrt(np.maximum(squares, 0.0)).round(1).tolist()} rad/s, outside "
                                 f"[{self.rotor_speed_min:g}, {self.rotor_speed_max:g}]")

    # --- derived quantities -------------------------------------------------------------
    @property
    def true_mass(self) -> float:
        """kg, mass used by the simulated plant."""
        return self.mass * self.mass_scale

    @property
    def true_inertia(self) -> tuple[float, float, float]:
        """kg*m^2, (Ixx, Iyy, Izz) used by the simulated plant."""
        return tuple(i * self.inertia_scale for i in self.inertia)

    @property
    def true_motor_time_constant(self) -> float:
        """s, first-order rotor speed lag of the simulated plant."""
        return self.motor_time_constant * self.motor_time_constant_scale

    @property
    def true_thrust_coefficient(self) -> float:
        """N/(rad/s)^2, rotor thrust coefficient k_f of the simulated plant."""
        return self.thrust_coefficient * self.thrust_coefficient_scale

    @property
    def true_drag_coefficient(self) -> float:
        """N*m/(rad/s)^2, rotor reaction-torque coefficient k_m of the simulated plant."""
        return self.drag_coefficient * self.drag_coefficient_scale

    @property
    def hover_thrust(self) -> float:
        """N, nominal hover thrust m*g (what a controller believes)."""
        return self.mass * self.gravity

    @property
    def true_hover_thrust(self) -> float:
        """N, thrust that actually holds the simulated plant in hover."""
        return self.true_mass * self.gravity

    @property
    def max_thrust(self) -> float:
        """N, collective thrust with every rotor at rotor_speed_max (nominal model)."""
        return 4.0 * self.thrust_coefficient * self.rotor_speed_max ** 2

    @property
    def true_max_thrust(self) -> float:
        """N, collective thrust of the simulated plant with every rotor at rotor_speed_max."""
        return 4.0 * self.true_thrust_coefficient * self.rotor_speed_max ** 2

    @property
    def min_thrust(self) -> float:
        """N, collective thrust with every rotor at rotor_speed_min (armed idle)."""
        return 4.0 * self.thrust_coefficient * self.rotor_speed_min ** 2

    def nominal(self) -> "VehicleParams":
        """The same vehicle without model uncertainty (every ``*_scale`` = 1)."""
        return dataclasses.replace(self, **dict.fromkeys(MODEL_SCALES, 1.0), com_offset=(0.0, 0.0, 0.0))

    @property
    def uncertain(self) -> bool:
        """The true plant differs from the nominal model (some scale != 1 or a CoM offset)."""
        return self != self.nominal()

    def replace(self, **changes) -> "VehicleParams":
        """Copy with some fields changed (validated like the constructor)."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain mapping (lists for vectors), the YAML format of ``load_vehicle``."""
        d = dataclasses.asdict(self)
        for name in _VECTOR_FIELDS:
            d[name] = list(getattr(self, name))
        return d


#: Fields holding 3-vectors (lists in YAML, tuples here).
_VECTOR_FIELDS = ("inertia", "linear_drag", "com_offset")


def _field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(VehicleParams)]


def _check_names(mapping: dict) -> None:
    unknown = sorted(set(mapping) - set(_field_names()))
    if unknown:
        raise ValueError(f"unknown vehicle parameter(s) {unknown}; valid: {_field_names()}")


def load_vehicle(path: str | None = None, **overrides) -> VehicleParams:
    """Load vehicle parameters from a flat YAML mapping (``mass: 1.5  # kg`` ...).

    Args:
        path: YAML file; None loads the packaged ``config/vehicle_default.yaml``.
        **overrides: field values that replace the file's (e.g. ``mass_scale=1.2``).

    Keys missing from the file take the ``VehicleParams`` defaults. Unknown keys and
    out-of-range values raise ValueError naming the field (and the file).
    """
    path = config_path(DEFAULT_VEHICLE_FILE) if path is None else os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of vehicle parameters, "
                         f"got {type(data).__name__}")
    data = dict(data)
    data.update(overrides)
    try:
        _check_names(data)
        return VehicleParams(**data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# --- geometry and allocation -----------------------------------------------------------
def rotor_positions(params: VehicleParams) -> np.ndarray:
    """(4, 3) rotor hub positions in the body FLU frame, m (rotor i in row i-1)."""
    theta0 = ROTOR_LAYOUTS[params.rotor_layout]
    out = np.zeros((4, 3))
    for i in range(4):
        th = theta0 + i * math.pi / 2.0
        out[i, 0] = params.arm_length * math.cos(th)
        out[i, 1] = params.arm_length * math.sin(th)
    return out


def true_rotor_positions(params: VehicleParams) -> np.ndarray:
    """(4, 3) rotor hub positions relative to the true centre of mass, body FLU, m: the nominal
    geometry shifted by ``-com_offset``."""
    return rotor_positions(params) - np.asarray(params.com_offset, dtype=float)


def allocation_matrix(params: VehicleParams) -> np.ndarray:
    """(4, 4) matrix A with [thrust, tau_x, tau_y, tau_z] = A @ rotor_speeds**2 of the *nominal*
    model (what the mixer inverts).

    Units: N and N*m per (rad/s)^2; body FLU axes; rows as in the module docstring.
    """
    return _allocation(params).copy()


def true_allocation_matrix(params: VehicleParams) -> np.ndarray:
    """(4, 4) allocation of the simulated plant: the true k_f and k_m, torques about the true
    centre of mass (hubs at ``true_rotor_positions``). Equal to ``allocation_matrix`` without
    model uncertainty."""
    return _true_allocation(params).copy()


def _allocation_of(positions: np.ndarray, kf: float, km: float) -> np.ndarray:
    a = np.zeros((4, 4))
    for i in range(4):
        a[0, i] = kf
        a[1, i] = kf * positions[i, 1]
        a[2, i] = -kf * positions[i, 0]
        a[3, i] = -km * ROTOR_SPIN[i]
    # Rounded geometry (cos 90 deg = 6e-17) would leak tiny cross-coupling otherwise.
    a[np.abs(a) < 1e-15 * np.abs(a).max()] = 0.0
    return a


@lru_cache(maxsize=64)
def _allocation(params: VehicleParams) -> np.ndarray:
    return _allocation_of(rotor_positions(params), params.thrust_coefficient, params.drag_coefficient)


@lru_cache(maxsize=64)
def _true_allocation(params: VehicleParams) -> np.ndarray:
    if not any(params.com_offset) and params.thrust_coefficient_scale == 1.0 \
            and params.drag_coefficient_scale == 1.0:
        return _allocation(params)
    return _allocation_of(true_rotor_positions(params), params.true_thrust_coefficient,
                          params.true_drag_coefficient)


def _hover_squares(params: VehicleParams) -> np.ndarray:
    """(4,) squared rotor speeds (rad/s)^2 whose true wrench is the true weight along body +z and
    no torque about the true centre of mass."""
    a = _allocation_of(true_rotor_positions(params), params.true_thrust_coefficient,
                       params.true_drag_coefficient)
    return np.linalg.solve(a, np.array([params.true_hover_thrust, 0.0, 0.0, 0.0]))


@lru_cache(maxsize=64)
def _mixer_columns(params: VehicleParams) -> tuple:
    """Per-rotor thrust (N) per unit of each wrench component, as Python float tuples."""
    b = _allocation(params) / params.thrust_coefficient  # per-rotor thrust -> wrench
    inv = np.linalg.inv(b)
    inv[np.abs(inv) < 1e-12 * np.abs(inv).max()] = 0.0
    return tuple(tuple(float(v) for v in inv[:, j]) for j in range(4))


def rotor_wrench(params: VehicleParams, rotor_speeds) -> tuple[float, np.ndarray]:
    """Thrust (N, body +z) and torque (3,) N*m (body FLU) produced by ``rotor_speeds`` (rad/s)
    under the nominal model (``true_allocation_matrix`` for the simulated plant's)."""
    w = np.asarray(rotor_speeds, dtype=float)
    u = _allocation(params) @ (w * w)
    return float(u[0]), u[1:].copy()


def net_rotor_speed(rotor_speeds) -> float:
    """W = w1 - w2 + w3 - w4 (rad/s): signed rotor speed sum along body +z (gyroscopic term)."""
    w = rotor_speeds
    return float(w[0] - w[1] + w[2] - w[3])


def hover_rotor_speed(params: VehicleParams, true_plant: bool = True) -> float:
    """rad/s per rotor for hover: of the true plant (default; its true k_f) or of the nominal
    model. With a centre-of-mass offset the true plant needs unequal speeds
    (:func:`hover_rotor_speeds`); this is then their root-mean-square."""
    if not true_plant:
        return math.sqrt(params.hover_thrust / (4.0 * params.thrust_coefficient))
    return math.sqrt(params.true_hover_thrust / (4.0 * params.true_thrust_coefficient))


def hover_rotor_speeds(params: VehicleParams) -> tuple[float, float, float, float]:
    """rad/s of the four rotors that hold the true plant in hover: total true thrust equal to
    the true weight and no torque about the true centre of mass (unequal with a CoM offset:
    the rotors nearer the CoM carry more)."""
    if not any(params.com_offset):
        return (hover_rotor_speed(params),) * 4
    return tuple(float(math.sqrt(v)) for v in _hover_squares(params))


def torque_authority(params: VehicleParams) -> np.ndarray:
    """(3,) N*m: the largest torque about each body axis (x, y, z) the rotors can add while the
    collective thrust holds the true plant in hover and the other torques stay zero, each rotor
    within [rotor_speed_min, rotor_speed_max], under the nominal rotor model (k_f, k_m, geometry).
    The yardstick of disturbance sizes."""
    per_rotor = np.linalg.inv(_allocation(params) / params.thrust_coefficient)  # wrench -> rotor thrusts
    hover = params.true_hover_thrust / 4.0
    low = params.thrust_coefficient * params.rotor_speed_min ** 2
    high = params.thrust_coefficient * params.rotor_speed_max ** 2
    out = np.zeros(3)
    for axis in range(3):
        change = per_rotor[:, axis + 1]          # rotor thrust change per N*m about the axis
        room = [(high - hover) / c if c > 0 else (hover - low) / -c for c in change if abs(c) > 1e-12]
        out[axis] = min(room)
    return out


class Mixer:
    """Precomputed saturating mixer for one vehicle (see ``mix`` for the limiting rules).

    It inverts the *nominal* allocation, as a flight stack's mixer does: with model uncertainty
    (``thrust_coefficient_scale``, ``com_offset``, ...) the plant realises another wrench from the
    same rotor speeds (``true_wrench``).
    """

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self._columns = np.array(_mixer_columns(params))   # (component, rotor)
        self._kf = params.thrust_coefficient
        self._fmin = self._kf * params.rotor_speed_min ** 2
        self._fmax = self._kf * params.rotor_speed_max ** 2
        a = _allocation(params)
        self._rows = tuple(tuple(float(v) for v in a[r]) for r in range(4))
        true = _true_allocation(params)
        self._true_rows = (self._rows if true is a
                           else tuple(tuple(float(v) for v in true[r]) for r in range(4)))

    def true_wrench(self, speeds) -> tuple[float, tuple[float, float, float]]:
        """(thrust N, torque N*m about the true centre of mass) the simulated plant's rotors
        produce at ``speeds`` (rad/s) in steady state; ``wrench`` is the nominal model's."""
        return _wrench(self._true_rows, speeds)

    def __call__(self, thrust: float, torque) -> tuple[np.ndarray, bool]:
        speeds, saturated = self.speeds(thrust, torque)
        return np.array(speeds), saturated

    def wrench(self, speeds) -> tuple[float, tuple[float, float, float]]:
        """(thrust N, (tau_x, tau_y, tau_z) N*m) of rotor speeds (rad/s) under the nominal
        model, plain floats."""
        return _wrench(self._rows, speeds)

    def speeds(self, thrust: float, torque) -> tuple[tuple[float, float, float, float], bool]:
        """Like ``__call__`` but returns the speeds as a tuple of floats (cheaper in loops)."""
        tx, ty, tz = torque
        thrust = float(thrust)
        tx, ty, tz = float(tx), float(ty), float(tz)
        if not (math.isfinite(thrust) and math.isfinite(tx) and math.isfinite(ty) and math.isfinite(tz)):
            raise ValueError(f"mix: non-finite command thrust={thrust!r} torque={torque!r}")
        w1, w2, w3, w4, saturated = _mix(self._columns, self._fmin, self._fmax, self._kf,
                                         thrust, tx, ty, tz)
        return (w1, w2, w3, w4), saturated


def _wrench(rows, speeds) -> tuple[float, tuple[float, float, float]]:
    s1, s2, s3, s4 = (w * w for w in speeds)
    r0, r1, r2, r3 = rows
    return (r0[0] * s1 + r0[1] * s2 + r0[2] * s3 + r0[3] * s4,
            (r1[0] * s1 + r1[1] * s2 + r1[2] * s3 + r1[3] * s4,
             r2[0] * s1 + r2[1] * s2 + r2[2] * s3 + r2[3] * s4,
             r3[0] * s1 + r3[1] * s2 + r3[2] * s3 + r3[3] * s4))


# Compiled (numba, no fast-math) because the plant mixes every control step.
@njit(cache=True)
def _mix(columns, fmin, fmax, kf, thrust, tx, ty, tz):
    """The limiting rules of ``mix`` on per-rotor thrusts; ``columns`` (4, 4) holds, per rotor
    i, the thrust per unit of (thrust, tau_x, tau_y, tau_z) in ``columns[:, i]``."""
    tol = 1e-9 * fmax
    saturated = False
    rp = np.empty(4)
    for i in range(4):
        rp[i] = columns[1, i] * tx + columns[2, i] * ty
    lo, hi = rp.min(), rp.max()
    if hi - lo > fmax - fmin:
        scale = (fmax - fmin) / (hi - lo)
        for i in range(4):
            rp[i] = rp[i] * scale
        saturated = True
    # Both supported layouts spread thrust evenly; the thrust column is kept general below.
    base = np.empty(4)
    for i in range(4):
        base[i] = columns[0, i] * thrust + rp[i]
    shift_lo = (fmin - base).max()
    shift_hi = (fmax - base).min()
    if shift_lo > shift_hi:  # only by rounding, when roll/pitch was scaled to the full range
        shift = 0.5 * (shift_lo + shift_hi)
    else:
        shift = min(max(0.0, shift_lo), shift_hi)
    if abs(shift) > tol:
        saturated = True
    f = base + shift
    yaw = np.empty(4)
    for i in range(4):
        yaw[i] = columns[3, i] * tz
    alpha = 1.0
    for i in range(4):
        if yaw[i] > 0.0:
            alpha = min(alpha, max(0.0, (fmax - f[i]) / yaw[i]))
        elif yaw[i] < 0.0:
            alpha = min(alpha, max(0.0, (fmin - f[i]) / yaw[i]))
    if alpha < 1.0:
        for i in range(4):
            if abs(yaw[i]) * (1.0 - alpha) > tol:
                saturated = True
    w = np.empty(4)
    for i in range(4):
        w[i] = math.sqrt(min(max(f[i] + alpha * yaw[i], fmin), fmax) / kf)
    return w[0], w[1], w[2], w[3], saturated


@lru_cache(maxsize=64)
def _mixer(params: VehicleParams) -> Mixer:
    return Mixer(params)


def mix(params: VehicleParams, thrust: float, torque) -> tuple[np.ndarray, bool]:
    """Rotor speed setpoints (4,) rad/s realising (thrust N, torque N*m body FLU) within limits.

    Works on per-rotor thrusts f_i in [k_f w_min^2, k_f w_max^2] and limits the way flight
    stacks do when the request does not fit:

    1. roll/pitch torque first: if its differential spread alone exceeds the rotor range it is
       scaled down (direction kept) and thrust is centred in the range;
    2. collective thrust next: shifted (clipped) just enough that the roll/pitch differential
       fits; a thrust above ``max_thrust`` therefore never gets through;
    3. yaw torque last: scaled by the largest factor in [0, 1] that keeps every rotor in range.

    Returns ``(rotor_speeds, saturated)``; ``saturated`` is True when any component was reduced.
    Non-finite inputs raise ValueError. For repeated calls, ``Mixer(params)`` skips the lookup.
    """
    return _mixer(params)(thrust, torque)
