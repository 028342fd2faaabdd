"""Rectangular pulse disturbances (the paper's pulse torques on the attitude channels).

A pulse adds a constant force (world ENU, N, applied at the centre of mass) and a constant
torque (body FLU, N*m) while it is active, on the half-open interval [start, start + duration).
Overlapping pulses add up.
"""
from __future__ import annotations

import bisect
import math
import os
from dataclasses import dataclass, fields

import numpy as np
import yaml

from quad_util.config import Checked, setting

from .paths import config_path


def _triple(value, where: str) -> tuple[float, float, float]:
    try:
        t = tuple(float(v) for v in np.asarray(value, dtype=float).reshape(-1))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: expected 3 numbers, got {value!r}") from exc
    if len(t) != 3:
        raise ValueError(f"{where}: expected 3 numbers, got {len(t)} ({value!r})")
    if not all(math.isfinite(v) for v in t):
        raise ValueError(f"{where}: entries must be finite, got {value!r}")
    return t


@dataclass(frozen=True)
class Pulse:
    """One rectangular disturbance pulse.

    Attributes:
        start: s, simulated time at which the pulse switches on.
        duration: s, > 0; the pulse is active on [start, start + duration).
        force: (3,) N in the world frame (ENU), through the centre of mass.
        torque: (3,) N*m about the body axes (FLU).
    """

    start: float
    duration: float
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("start", "duration"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name}: expected a number, got {value!r}")
            if not math.isfinite(float(value)):
                raise ValueError(f"{name}: must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.duration <= 0.0:
            raise ValueError(f"duration: must be > 0, got {self.duration!r}")
        object.__setattr__(self, "force", _triple(self.force, "force"))
        object.__setattr__(self, "torque", _triple(self.torque, "torque"))

    @property
    def end(self) -> float:
        """s, first instant at which the pulse is no longer active."""
        return self.start + self.duration

    def active(self, t: float) -> bool:
        return self.start <= t < self.end


@dataclass(frozen=True)
class PulseLimits(Checked):
    """How large a pulse injected at run time may be, relative to the vehicle (see
    :meth:`check`); a bound of 0 allows no force (or torque) at all."""

    force_weights: float = setting(2.0, "largest |force| of an injected pulse, in multiples of the "
                                   "vehicle's true weight", "weights", ge=0.0, le=100.0)
    torque_authority: float = setting(2.0, "largest injected torque, in multiples of the rotors' torque "
                                      "authority at hover (roll/pitch: the norm of x and y against the "
                                      "roll authority; yaw: |z| against the yaw authority)", "1",
                                      ge=0.0, le=100.0)

    def check(self, pulse: Pulse, weight: float, authority) -> str:
        """Raise ValueError if ``pulse`` is larger than allowed for a vehicle of ``weight`` N and
        torque ``authority`` (3,) N*m (``quad_sim.vehicle.torque_authority``); otherwise return
        the pulse's size in those units, for the caller's message."""
        force = math.sqrt(sum(f * f for f in pulse.force))
        roll_pitch = math.hypot(pulse.torque[0], pulse.torque[1])
        yaw = abs(pulse.torque[2])
        for what, size, unit, limit in (
                ('|force|', force, weight, self.force_weights),
                ('roll/pitch torque', roll_pitch, authority[0], self.torque_authority),
                ('yaw torque', yaw, authority[2], self.torque_authority)):
            if size > limit * unit:
                raise ValueError(f'{what} {size:.4g} exceeds the limit {limit:g} x {unit:.4g} = '
                                 f'{limit * unit:.4g} (disturbance_limits)')
        return (f'|force| {force / weight:.3g} x weight, roll/pitch torque {roll_pitch / authority[0]:.3g} x '
                f'and yaw torque {yaw / authority[2]:.3g} x the authority at hover')


class DisturbanceSchedule:
    """An ordered set of pulses; ``wrench_at(t)`` sums the ones active at ``t``."""

    def __init__(self, pulses=()) -> None:
        self._pulses: list[Pulse] = []
        self._starts: list[float] = []
        for p in pulses:
            self.add(p)

    def add(self, pulse: Pulse) -> None:
        """Insert a pulse, keeping the schedule sorted by start time."""
        if not isinstance(pulse, Pulse):
            raise ValueError(f"expected a Pulse, got {type(pulse).__name__}")
        i = bisect.bisect_right(self._starts, pulse.start)
        self._starts.insert(i, pulse.start)
        self._pulses.insert(i, pulse)

    def clear(self) -> None:
        self._pulses.clear()
        self._starts.clear()

    @property
    def pulses(self) -> tuple[Pulse, ...]:
        return tuple(self._pulses)

    def __len__(self) -> int:
        return len(self._pulses)

    def __iter__(self):
        return iter(self._pulses)

    def overlaps(self, t0: float, t1: float) -> bool:
        """True if any pulse is active somewhere in [t0, t1)."""
        for p in self._pulses:
            if p.start >= t1:
                break
            if p.end > t0:
                return True
        return False

    def wrench_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Summed (force (3,) N world ENU, torque (3,) N*m body FLU) of the pulses active at t."""
        force = np.zeros(3)
        torque = np.zeros(3)
        for p in self._pulses:
            if p.start > t:
                break
            if t < p.end:
                force += p.force
                torque += p.torque
        return force, torque

    def __repr__(self) -> str:
        return f"DisturbanceSchedule({self._pulses!r})"


_PULSE_KEYS = [f.name for f in fields(Pulse)]


def schedule_from_dict(data, source: str = "schedule") -> DisturbanceSchedule:
    """Build a schedule from ``{"pulses": [{start, duration, force?, torque?}, ...]}``.

    Errors name the entry and field, e.g. ``pulses[2].duration: must be > 0``.
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a mapping with key 'pulses', got {type(data).__name__}")
    unknown = sorted(set(data) - {"pulses"})
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {unknown}; valid: ['pulses']")
    entries = data.get("pulses") or []
    if not isinstance(entries, list):
        raise ValueError(f"{source}: pulses: expected a list, got {type(entries).__name__}")
    schedule = DisturbanceSchedule()
    for i, entry in enumerate(entries):
        where = f"{source}: pulses[{i}]"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: expected a mapping, got {type(entry).__name__}")
        bad = sorted(set(entry) - set(_PULSE_KEYS))
        if bad:
            raise ValueError(f"{where}: unknown field(s) {bad}; valid: {_PULSE_KEYS}")
        for required in ("start", "duration"):
            if required not in entry:
                raise ValueError(f"{where}.{required}: missing (required)")
        try:
            schedule.add(Pulse(**entry))
        except ValueError as exc:
            raise ValueError(f"{where}.{exc}") from None
    return schedule


def load_schedule(path: str | os.PathLike) -> DisturbanceSchedule:
    """Read a pulse schedule from YAML::

        pulses:
          - {start: 5.0, duration: 0.2, torque: [0.3, 0, 0], force: [0, 0, 0]}
    """
    path = os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    return schedule_from_dict(data, source=path)


#: File name of the packaged paper scenario (four torque pulses during the 40 s spiral).
PAPER_SCHEDULE_FILE = "disturbances_paper.yaml"


def load_paper_schedule() -> DisturbanceSchedule:
    """The packaged ``config/disturbances_paper.yaml``."""
    return load_schedule(config_path(PAPER_SCHEDULE_FILE))
