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

from quad_sim.odometry import Odometer, OdometryNoise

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
        measured_position: (n, 3) m, world ENU, the position the controller was told (the
            odometry: delayed and noisy with an odometer; None in logs built elsewhere).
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
    measured_position: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])


#: White Gaussian odometry noise: the plant's own model (``quad_sim.odometry.OdometryNoise``),
#: under the name this module has always used. ``fly(noise=...)`` routes it through the plant's
#: :class:`quad_sim.odometry.Odometer`, the same code the plant node publishes ``odom`` with.
SensorNoise = OdometryNoise


def fly(simulator, controller, reference, duration: float, rate_hz: float = DEFAULT_RATE_HZ,
        noise: SensorNoise | None = None, rng: np.random.Generator | None = None,
        odometer: Odometer | None = None) -> FlightLog:
    """Fly ``controller`` on ``simulator`` along ``reference`` for ``duration`` s.

    The simulator is used from its current time and state (reset it first). The time passed to
    ``controller.update`` and ``reference`` is the simulator's time. Stops early if the plant
    crashes. ``1 / rate_hz`` must be a whole number of physics steps.

    What the controller sees each step is the plant's odometry: ``odometer``
    (``quad_sim.odometry.Odometer``: latency in whole steps and seeded noise, measured once per
    step, the plant node's model), or, shorthand, ``noise`` drawn from ``rng`` (a
    ``numpy.random.Generator``, then required) without latency; neither: the exact state. The
    same seed gives the same flight. The log always records the true state.
    """
    rate_hz = float(rate_hz)
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f"rate_hz: must be > 0, got {rate_hz!r}")
    if noise is not None and not isinstance(rng, np.random.Generator):
        raise ValueError("fly: noise needs rng, a numpy.random.Generator")
    if noise is not None and odometer is not None:
        raise ValueError("fly: give noise (with rng) or an odometer, not both")
    if odometer is None and noise is not None:
        odometer = Odometer(noise, 0, rng)
    if odometer is not None and odometer.exact:
        odometer = None
    dt = 1.0 / rate_hz
    n = int(round(float(duration) * rate_hz))
    if n < 1:
        raise ValueError(f"duration: must cover at least one control period, got {duration!r}")
    cols = {k: np.full((n, 3), np.nan) for k in ("position", "reference_position", "velocity",
                                                 "reference_velocity", "euler",
                                                 "disturbance_force", "disturbance_torque",
                                                 "measured_position")}
    t_log = np.full(n, np.nan)
    command = np.full((n, 4), np.nan)
    saturated = np.zeros(n, dtype=bool)
    crashed = False
    count = 0
    for k in range(n):
        t = simulator.time
        state = simulator.state
        ref = reference(t)
        seen = state if odometer is None else odometer.measure(state)
        cmd = controller.update(t, seen, ref)
        info = simulator.step(cmd, dt)
        t_log[k] = t
        cols["position"][k] = state.position
        cols["measured_position"][k] = seen.position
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
                     controller=str(getattr(controller, "name", type(controller).__name__)),
                     measured_position=cols["measured_position"][sl])


@dataclass(frozen=True)
class RecoveryBand:
    """How a pulse's window, its pre-pulse band and "recovered" are defined.

    * **pre-pulse band** b: the ``percentile`` (95th) of the position-error norm over the
      ``baseline_window`` (1 s) before the pulse starts, at least ``floor`` (1 mm). The 95th
      percentile is the level the error stays under while nothing disturbs it: the mean would
      call ordinary excursions of a noisy flight "not recovered", the maximum lets one outlier
      set the band. The floor keeps "recovered" physical where exact odometry tracks within
      tenths of a millimetre (2x that band would ask for a return to numerical noise);
    * **recovered**: the error norm back within ``factor`` x b (2x) for good;
    * **window**: from the pulse start to its end plus ``horizon`` (2 s: the slowest position
      loops here settle within about 1.5 s), cut at the next pulse's start and at the end of
      the log. Peak deviation, recovery and the in-pulse MAE are taken in it.
    """

    factor: float = 2.0           # recovered within factor x the pre-pulse band
    percentile: float = 95.0      # % of the pre-pulse error norms below the band
    floor: float = 0.001          # m, smallest band
    baseline_window: float = 1.0  # s before the pulse
    horizon: float = 2.0          # s after the pulse ends

    def __post_init__(self) -> None:
        for name in ("factor", "floor", "baseline_window", "horizon"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        if not 0.0 <= self.percentile <= 100.0:
            raise ValueError(f"percentile: must be in [0, 100], got {self.percentile!r}")


@dataclass(frozen=True)
class PulseResponse:
    """Effect of one pulse (windows and band: :class:`RecoveryBand`). Times in s, errors in m.

    Attributes:
        start, end: pulse interval [start, end).
        window_end: end of the analysis window [start, window_end).
        baseline: the pre-pulse band b (error norm).
        band: the recovery threshold, factor x b.
        max_error: peak deviation, the largest error norm within the window.
        max_error_axis: (3,) largest |error| per axis within the window.
        recovery_time: time from the pulse start until the error norm is back within ``band``
            for good (the sample after the last one above it, relative to ``start``); 0 if it
            never left the band; NaN if it is still outside at ``window_end``.
        mae: (3,) mean |error| per axis within the window (the in-pulse MAE).
        mean_error: mean error norm within the window.
        samples: samples within the window.
    """

    start: float
    end: float
    window_end: float
    baseline: float
    band: float
    max_error: float
    max_error_axis: np.ndarray
    recovery_time: float
    mae: np.ndarray = field(default_factory=lambda: np.full(3, math.nan))
    mean_error: float = math.nan
    samples: int = 0


@dataclass(frozen=True)
class TrackingMetrics:
    """Table-4 metrics of one flight, over the whole flight and inside the pulse windows.

    Attributes:
        mae: (3,) m, mean absolute error per axis (x, y, z) over the whole log.
        rmse: (3,) m, root-mean-square error per axis.
        max_error: (3,) m, largest |error| per axis.
        itae: (3,) m*s^2, integral of time-weighted absolute error per axis,
            sum(t_k |e_k|) * dt with t measured from the first sample (late errors weigh more,
            so a slow recovery or a drift shows more than in the MAE).
        pulses: one :class:`PulseResponse` per pulse, in time order.
        pulse_mae: (3,) m, MAE per axis over the samples inside any pulse window (NaN without
            pulses): what Table 4 would read if only the disturbed parts counted.
        quiet_mae: (3,) m, MAE per axis over the samples outside every pulse window.
        crashed: the flight ended in a crash (metrics cover the flown part).
        samples: number of samples.
    """

    mae: np.ndarray
    rmse: np.ndarray
    max_error: np.ndarray
    itae: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pulses: tuple = field(default_factory=tuple)
    pulse_mae: np.ndarray = field(default_factory=lambda: np.full(3, math.nan))
    quiet_mae: np.ndarray = field(default_factory=lambda: np.full(3, math.nan))
    crashed: bool = False
    samples: int = 0


def tracking_metrics(log: FlightLog, pulses=(),
                     band: RecoveryBand = RecoveryBand()) -> TrackingMetrics:
    """:func:`error_metrics` of a :class:`FlightLog` (error = position - reference)."""
    return error_metrics(log.t, log.error, pulses, band, crashed=bool(log.crashed))


def error_metrics(t, error, pulses=(), band: RecoveryBand = RecoveryBand(),
                  crashed: bool = False) -> TrackingMetrics:
    """Per-axis MAE/RMSE/max error/ITAE of position errors ``error`` (n, 3) m sampled at ``t``
    (n,) s, and, for each pulse (objects with ``start`` and ``duration``, s), the peak
    deviation, recovery time and in-window MAE (:class:`PulseResponse`, windows and band as
    :class:`RecoveryBand` defines them). The one implementation behind the benchmark, the
    campaigns' ``track`` trials and a mission's metrics.json."""
    err = np.asarray(error, dtype=float)
    t = np.asarray(t, dtype=float)
    if err.ndim != 2 or err.shape[1] != 3 or err.shape[0] == 0:
        raise ValueError(f"error: expected (n, 3) position errors with n >= 1, got shape {err.shape}")
    if t.shape != (err.shape[0],):
        raise ValueError(f"t: expected {err.shape[0]} sample times, got shape {t.shape}")
    abs_err = np.abs(err)
    norm = np.linalg.norm(err, axis=1)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    ordered = sorted(pulses, key=lambda p: float(p.start))
    responses = []
    in_windows = np.zeros(t.size, dtype=bool)
    for i, p in enumerate(ordered):
        start = float(p.start)
        end = start + float(p.duration)
        window_end = min(end + band.horizon, float(t[-1]) + dt)
        if i + 1 < len(ordered):
            window_end = min(window_end, float(ordered[i + 1].start))
        before = (t >= start - band.baseline_window) & (t < start)
        quiet = float(np.percentile(norm[before], band.percentile)) if before.any() else 0.0
        baseline = max(quiet, band.floor)
        limit = band.factor * baseline
        inside = (t >= start) & (t < window_end)
        in_windows |= inside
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
                                       abs_err[inside].max(axis=0), recovery,
                                       mae=abs_err[inside].mean(axis=0), mean_error=float(nw.mean()),
                                       samples=int(inside.sum())))
    elapsed = t - t[0]
    nan3 = np.full(3, math.nan)
    return TrackingMetrics(mae=abs_err.mean(axis=0), rmse=np.sqrt((err ** 2).mean(axis=0)),
                           max_error=abs_err.max(axis=0),
                           itae=(elapsed[:, None] * abs_err).sum(axis=0) * dt,
                           pulses=tuple(responses),
                           pulse_mae=abs_err[in_windows].mean(axis=0) if in_windows.any() else nan3,
                           quiet_mae=abs_err[~in_windows].mean(axis=0) if (~in_windows).any() else nan3,
                           crashed=bool(crashed), samples=int(err.shape[0]))
