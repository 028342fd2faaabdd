"""Closed-loop flights without ROS and the tracking metrics of the paper's Table 4.

``fly`` runs a controller against a plant object with the ``quad_sim.dynamics.Simulator``
interface (``time``, ``state``, ``crashed``, ``step(command, duration) -> info`` with
``info.disturbance_force``, ``info.disturbance_torque``, ``info.saturated``), sampling the state,
computing a command and holding it for one control period, as the ROS graph does in lockstep.
Any plant with that interface works.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .base import DEFAULT_RATE_HZ


@dataclass(frozen=True)
class FlightLog:
    """Samples of one flight, one row per control period (at the start of the period).

    Attributes:
        t: (n,) s, simulated time.
        position, reference_position: (n, 3) m, world ENU.
        error: (n, 3) m, position - reference_position.
        velocity, reference_velocity: (n, 3) m/s, world ENU.
        euler: (n, 3) rad, roll, pitch, yaw (Z-Y-X).
        command: (n, 4) [thrust N, tau_x, tau_y, tau_z N*m] held over the period.
        disturbance_force: (n, 3) N world, mean disturbance force over the period.
        disturbance_torque: (n, 3) N*m body, mean disturbance torque over the period.
        saturated: (n,) bool, the plant's mixer reduced the command.
        crashed: the plant reported a crash (the log ends there).
        crash_reason: plant's text, empty unless crashed.
        controller: name of the controller (``controller.name`` if present).
    """

    t: np.ndarray
    position: np.ndarray
    reference_position: np.ndarray
    error: np.ndarray
    velocity: np.ndarray
    reference_velocity: np.ndarray
    euler: np.ndarray
    command: np.ndarray
    disturbance_force: np.ndarray
    disturbance_torque: np.ndarray
    saturated: np.ndarray
    crashed: bool = False
    crash_reason: str = ""
    controller: str = ""

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass(frozen=True)
class SensorNoise:
    """White Gaussian noise on the odometry the controller sees (the plant is untouched).

    Standard deviations per sample: ``position`` m, ``velocity`` m/s, ``attitude`` rad (a
    small body-frame rotation, each axis independent), ``angular_velocity`` rad/s.
    """

    position: float = 0.0
    velocity: float = 0.0
    attitude: float = 0.0
    angular_velocity: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "angular_velocity"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: noise must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, value)

    @classmethod
    def from_density(cls, rate_hz: float, position: float = 0.0005, velocity: float = 0.005,
                     attitude: float = 0.0005, angular_velocity: float = 0.0005) -> "SensorNoise":
        """Per-sample deviations sigma = density * sqrt(rate_hz / 2) of white noise densities.

        The defaults (m, m/s, rad, rad/s per sqrt(Hz)) are the motion-capture noise densities
        rotorpy's ExternalMocap uses by default; at 250 Hz they give 5.6 mm, 5.6 cm/s, 0.32 deg
        and 0.0056 rad/s.
        """
        k = math.sqrt(float(rate_hz) / 2.0)
        return cls(position * k, velocity * k, attitude * k, angular_velocity * k)

    def corrupt(self, state, rng: np.random.Generator):
        """A noisy copy of ``state`` (``quad_sim.state.QuadState``), drawn from ``rng``."""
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


def fly(simulator, controller, reference, duration: float, rate_hz: float = DEFAULT_RATE_HZ,
        noise: SensorNoise | None = None, rng: np.random.Generator | None = None) -> FlightLog:
    """Fly ``controller`` on ``simulator`` along ``reference`` for ``duration`` s.

    The simulator is used from its current time and state (reset it first). The time passed to
    ``controller.update`` and ``reference`` is the simulator's time. Stops early if the plant
    crashes. ``1 / rate_hz`` must be a whole number of physics steps.

    With ``noise`` the controller sees ``noise.corrupt(state, rng)``; ``rng`` (a
    ``numpy.random.Generator``) is then required, and the same seed gives the same flight.
    The log always records the true state.
    """
    rate_hz = float(rate_hz)
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f"rate_hz: must be > 0, got {rate_hz!r}")
    if noise is not None and not isinstance(rng, np.random.Generator):
        raise ValueError("fly: noise needs rng, a numpy.random.Generator")
    dt = 1.0 / rate_hz
    n = int(round(float(duration) * rate_hz))
    if n < 1:
        raise ValueError(f"duration: must cover at least one control period, got {duration!r}")
    cols = {k: np.full((n, 3), np.nan) for k in ("position", "reference_position", "velocity",
                                                 "reference_velocity", "euler",
                                                 "disturbance_force", "disturbance_torque")}
    t_log = np.full(n, np.nan)
    command = np.full((n, 4), np.nan)
    saturated = np.zeros(n, dtype=bool)
    crashed = False
    count = 0
    for k in range(n):
        t = simulator.time
        state = simulator.state
        ref = reference(t)
        seen = state if noise is None else noise.corrupt(state, rng)
        cmd = controller.update(t, seen, ref)
        info = simulator.step(cmd, dt)
        t_log[k] = t
        cols["position"][k] = state.position
        cols["velocity"][k] = state.velocity
        cols["reference_position"][k] = ref.position
        cols["reference_velocity"][k] = ref.velocity
        cols["euler"][k] = state.euler()
        cols["disturbance_force"][k] = info.disturbance_force
        cols["disturbance_torque"][k] = info.disturbance_torque
        command[k] = cmd.as_array()
        saturated[k] = bool(info.saturated)
        count = k + 1
        if simulator.crashed:
            crashed = True
            break
    sl = slice(0, count)
    pos = cols["position"][sl]
    refp = cols["reference_position"][sl]
    return FlightLog(t=t_log[sl], position=pos, reference_position=refp, error=pos - refp,
                     velocity=cols["velocity"][sl],
                     reference_velocity=cols["reference_velocity"][sl],
                     euler=cols["euler"][sl], command=command[sl],
                     disturbance_force=cols["disturbance_force"][sl],
                     disturbance_torque=cols["disturbance_torque"][sl], saturated=saturated[sl],
                     crashed=crashed,
                     crash_reason=getattr(simulator, "crash_reason", "") if crashed else "",
                     controller=str(getattr(controller, "name", type(controller).__name__)))


@dataclass(frozen=True)
class RecoveryBand:
    """How "recovered" is decided after a disturbance pulse.

    The band around the error norm is ``baseline + absolute``, where ``baseline`` is the mean
    position-error norm over the ``baseline_window`` s before the pulse starts: a controller
    is recovered when its error is back to what it was before the pulse (plus ``absolute`` m),
    so a steady tracking lag does not count as "never recovered".
    """

    absolute: float = 0.02        # m
    baseline_window: float = 1.0  # s


@dataclass(frozen=True)
class PulseResponse:
    """Effect of one pulse. Times in s, errors in m (norm of the 3-D position error).

    Attributes:
        start, end: pulse interval.
        window_end: end of the analysis window (next pulse start or end of the log).
        baseline: mean error norm before the pulse; band: baseline + absolute.
        max_error: largest error norm within the window.
        max_error_axis: (3,) largest |error| per axis within the window.
        recovery_time: time from the pulse start until the error norm is back inside the band
            for good (the last instant above the band, relative to ``start``); 0 if it never
            left the band; NaN if it is still outside at ``window_end``.
    """

    start: float
    end: float
    window_end: float
    baseline: float
    band: float
    max_error: float
    max_error_axis: np.ndarray
    recovery_time: float


@dataclass(frozen=True)
class TrackingMetrics:
    """Table-4 metrics of one flight.

    Attributes:
        mae: (3,) m, mean absolute error per axis (x, y, z) over the whole log.
        rmse: (3,) m, root-mean-square error per axis.
        max_error: (3,) m, largest |error| per axis.
        itae: (3,) m*s^2, integral of time-weighted absolute error per axis,
            sum(t_k |e_k|) * dt with t measured from the first sample (late errors weigh more,
            so a slow recovery or a drift shows more than in the MAE).
        pulses: one :class:`PulseResponse` per pulse, in time order.
        crashed: the flight ended in a crash (metrics cover the flown part).
        samples: number of samples.
    """

    mae: np.ndarray
    rmse: np.ndarray
    max_error: np.ndarray
    itae: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pulses: tuple = field(default_factory=tuple)
    crashed: bool = False
    samples: int = 0


def tracking_metrics(log: FlightLog, pulses=(),
                     band: RecoveryBand = RecoveryBand()) -> TrackingMetrics:
    """Per-axis MAE/RMSE/max error/ITAE and, for each pulse (objects with ``start`` and
    ``duration``), the maximum error and recovery time (see :class:`PulseResponse`)."""
    err = np.asarray(log.error, dtype=float)
    if err.shape[0] == 0:
        raise ValueError("log is empty")
    abs_err = np.abs(err)
    norm = np.linalg.norm(err, axis=1)
    t = np.asarray(log.t, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    ordered = sorted(pulses, key=lambda p: float(p.start))
    responses = []
    for i, p in enumerate(ordered):
        start = float(p.start)
        end = start + float(p.duration)
        window_end = float(ordered[i + 1].start) if i + 1 < len(ordered) else float(t[-1]) + dt
        before = (t >= start - band.baseline_window) & (t < start)
        baseline = float(norm[before].mean()) if before.any() else 0.0
        limit = baseline + band.absolute
        inside = (t >= start) & (t < window_end)
        if not inside.any():
            responses.append(PulseResponse(start, end, window_end, baseline, limit, math.nan,
                                           np.full(3, math.nan), math.nan))
            continue
        tw, nw = t[inside], norm[inside]
        above = np.nonzero(nw > limit)[0]
        if above.size == 0:
            recovery = 0.0
        elif above[-1] == nw.size - 1:
            recovery = math.nan
        else:
            recovery = float(tw[above[-1] + 1] - start)
        responses.append(PulseResponse(start, end, window_end, baseline, limit, float(nw.max()),
                                       abs_err[inside].max(axis=0), recovery))
    elapsed = t - t[0]
    return TrackingMetrics(mae=abs_err.mean(axis=0), rmse=np.sqrt((err ** 2).mean(axis=0)),
                           max_error=abs_err.max(axis=0),
                           itae=(elapsed[:, None] * abs_err).sum(axis=0) * dt,
                           pulses=tuple(responses),
                           crashed=bool(log.crashed), samples=int(err.shape[0]))
