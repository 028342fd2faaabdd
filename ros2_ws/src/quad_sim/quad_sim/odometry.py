"""The plant's odometry: what a controller is told about the state, delayed and noisy.

The plant node publishes on ``odom`` what :class:`Odometer` measures; the core closed loop
(``quad_control.closed_loop.fly``) asks the same class, so the ROS graph and the core fly the
same sensor. The true state stays in the simulator (the node's ``pose`` and ``/tf`` show it).

Measurement at control step k (one call of :meth:`Odometer.measure` per step, in step order):

* **latency** ``latency_steps`` = d whole control steps: the true state of step k - d. Before
  the run has d steps, the state of step 0 (the vehicle at rest before it started) is repeated.
  In lockstep the odometry of step k still carries the stamp k*T (T = 1/control_rate_hz): the
  stamp is the handshake ("answer step k"), the content is the measurement of k - d, as a real
  estimator's output stamped on arrival would be;
* **noise** :class:`OdometryNoise`: white Gaussian noise, independent per sample and axis, on
  the position (world ENU, m), the velocity (world ENU, m/s), the attitude (a small rotation
  about each body FLU axis, rad) and the body rates (rad/s), drawn from a
  ``numpy.random.Generator`` (12 draws per step in a fixed order: position, velocity, body rates,
  attitude), so the same seed gives the same measurements, bit for bit, in the core and in the
  plant node.

Pure numpy; never imports ROS.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from quad_util.config import Checked, setting

from .state import QuadState

#: Named noise levels of :meth:`OdometryNoise.level`.
NOISE_LEVELS = ("none", "mocap", "gps_imu")


@dataclass(frozen=True)
class OdometryNoise(Checked):
    """White Gaussian noise on the odometry: per-sample standard deviations, SI units."""

    position: float = setting(0.0, 'odometry noise: std. deviation on each world position axis, per sample',
                              'm', ge=0.0, le=100.0)
    velocity: float = setting(0.0, 'odometry noise: std. deviation on each world velocity axis, per sample',
                              'm/s', ge=0.0, le=100.0)
    attitude: float = setting(0.0, 'odometry noise: std. deviation of a small rotation about each body axis, '
                              'per sample', 'rad', ge=0.0, le=1.0)
    angular_velocity: float = setting(0.0, 'odometry noise: std. deviation on each body rate, per sample',
                                      'rad/s', ge=0.0, le=100.0)

    @property
    def exact(self) -> bool:
        """No noise at all (the measurement is the state itself)."""
        return not (self.position or self.velocity or self.attitude or self.angular_velocity)

    @classmethod
    def from_density(cls, rate_hz: float, position: float = 0.0005, velocity: float = 0.005,
                     attitude: float = 0.0005, angular_velocity: float = 0.0005) -> "OdometryNoise":
        """Per-sample deviations sigma = density * sqrt(rate_hz / 2) of white noise densities.

        The defaults (m, m/s, rad, rad/s per sqrt(Hz)) are the motion-capture noise densities
        rotorpy's ExternalMocap uses by default; at 250 Hz they give 5.6 mm, 5.6 cm/s, 0.32 deg
        and 0.0056 rad/s.
        """
        k = math.sqrt(float(rate_hz) / 2.0)
        return cls(position * k, velocity * k, attitude * k, angular_velocity * k)

    @classmethod
    def level(cls, name: str, rate_hz: float) -> "OdometryNoise":
        """A named noise level at control rate ``rate_hz``:

        * ``none``: exact odometry (the paper's "ideal sensors");
        * ``mocap``: motion capture, rotorpy's ExternalMocap default densities
          (:meth:`from_density`): at 250 Hz 5.6 mm, 5.6 cm/s, 0.32 deg, 0.0056 rad/s;
        * ``gps_imu``: an RTK-GNSS + MEMS-IMU state estimate: position 2 cm (u-blox ZED-F9P RTK
          datasheet: 0.01 m + 1 ppm CEP horizontal, about twice that vertical), velocity 5 cm/s
          (the same receiver's 0.05 m/s), attitude 0.5 deg (a MEMS AHRS's pitch/roll accuracy,
          e.g. VectorNav VN-100's 0.5 deg static), body rate 0.005 rad/s (a MEMS gyro at 250 Hz
          with vibration; ICM-42688-P's density 0.0028 deg/s/sqrt(Hz) alone gives 0.0006 rad/s).
          White noise at every sample is harsher than a real estimator's coloured error of the
          same sigma.
        """
        if name == "none":
            return cls()
        if name == "mocap":
            return cls.from_density(rate_hz)
        if name == "gps_imu":
            return cls(position=0.02, velocity=0.05, attitude=math.radians(0.5), angular_velocity=0.005)
        raise ValueError(f"unknown noise level {name!r}; valid: {', '.join(NOISE_LEVELS)}")

    def corrupt(self, state: QuadState, rng: np.random.Generator) -> QuadState:
        """A noisy copy of ``state``, drawn from ``rng`` (12 draws: position, velocity, body
        rates, attitude)."""
        noisy = state.copy()
        noisy.position = noisy.position + rng.normal(0.0, self.position, 3)
        noisy.velocity = noisy.velocity + rng.normal(0.0, self.velocity, 3)
        noisy.angular_velocity = noisy.angular_velocity + rng.normal(0.0, self.angular_velocity, 3)
        half = 0.5 * rng.normal(0.0, self.attitude, 3)
        x, y, z, w = noisy.quaternion
        a, b, c = half
        d = math.sqrt(max(1.0 - a * a - b * b - c * c, 0.0))
        # q (x) dq with dq = (a, b, c, d): a body-frame perturbation.
        noisy.quaternion = np.array([w * a + x * d + y * c - z * b,
                                     w * b - x * c + y * d + z * a,
                                     w * c + x * b - y * a + z * d,
                                     w * d - x * a - y * b - z * c])
        return noisy


@dataclass(frozen=True)
class OdometryModel:
    """Everything that makes the odometry differ from the true state (module docstring).

    Attributes:
        noise: :class:`OdometryNoise`.
        latency_steps: whole control steps between the state and its measurement (>= 0).
        seed: seed of the noise generator (``numpy.random.default_rng(seed)``); a plant reset
            starts the same stream again.
    """

    noise: OdometryNoise = field(default_factory=OdometryNoise)
    latency_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.noise, OdometryNoise):
            raise ValueError(f"noise: expected OdometryNoise, got {type(self.noise).__name__}")
        for name in ("latency_steps", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"{name}: expected a whole number >= 0, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.latency_steps > MAX_LATENCY_STEPS:
            raise ValueError(f"latency_steps: at most {MAX_LATENCY_STEPS}, got {self.latency_steps}")

    @property
    def exact(self) -> bool:
        """The odometry is the true state of the same step."""
        return self.noise.exact and self.latency_steps == 0

    def odometer(self) -> "Odometer":
        """A fresh :class:`Odometer` with this model and its seeded generator."""
        return Odometer(self.noise, self.latency_steps, np.random.default_rng(self.seed))


#: Longest latency accepted (4 s at 250 Hz): beyond it a closed loop is meaningless anyway.
MAX_LATENCY_STEPS = 1000


class Odometer:
    """The odometry of one run: call :meth:`measure` once per control step, in step order.

    Args:
        noise: :class:`OdometryNoise` or None (exact).
        latency_steps: whole control steps of delay.
        rng: ``numpy.random.Generator`` the noise is drawn from (required with noise).
    """

    def __init__(self, noise: OdometryNoise | None = None, latency_steps: int = 0,
                 rng: np.random.Generator | None = None) -> None:
        if isinstance(latency_steps, bool) or not isinstance(latency_steps, (int, np.integer)) \
                or not 0 <= latency_steps <= MAX_LATENCY_STEPS:
            raise ValueError(f"latency_steps: expected a whole number in [0, {MAX_LATENCY_STEPS}], "
                             f"got {latency_steps!r}")
        self.latency_steps = int(latency_steps)
        self.rng = rng
        self.noise = noise
        self._history: deque = deque(maxlen=self.latency_steps + 1)

    @property
    def noise(self) -> OdometryNoise | None:
        return self._noise

    @noise.setter
    def noise(self, value: OdometryNoise | None) -> None:
        """Change the noise (applies from the next measurement on)."""
        if value is not None and not isinstance(value, OdometryNoise):
            raise ValueError(f"noise: expected OdometryNoise or None, got {type(value).__name__}")
        if value is not None and not value.exact and not isinstance(self.rng, np.random.Generator):
            raise ValueError("odometry noise needs rng, a numpy.random.Generator")
        self._noise = None if value is None or value.exact else value

    @property
    def exact(self) -> bool:
        return self._noise is None and self.latency_steps == 0

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the delay line (the next measurement starts a run); ``rng`` replaces the
        generator (a plant reset starts the seeded stream again)."""
        self._history.clear()
        if rng is not None:
            self.rng = rng

    def measure(self, state: QuadState) -> QuadState:
        """The odometry of this step, given the true ``state`` of this step (not modified)."""
        history = self._history
        state = state.copy()
        if not history:
            history.extend([state] * self.latency_steps)
        history.append(state)
        delayed = history[0]
        if self._noise is None:
            return delayed.copy()
        return self._noise.corrupt(delayed, self.rng)
