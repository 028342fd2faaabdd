"""The lockstep of a world: one step counter for N vehicles and the barrier each step waits on.

Pure Python (no ROS): the plant and world nodes hold one ``WorldClock`` and ask it what to do
with each command they read.

A world of N independent vehicles shares one simulated clock. Step k (simulated time k*T,
T = ``period_ns``) is complete when every *waited-for* vehicle has its command for step k;
then every vehicle is integrated for that step and the clock moves to k + 1. The vehicles
waited for are the ones that have not crashed (a crashed vehicle falls and rests under its
own physics, its motors stopped, and its controller can no longer hold the others back),
except when every vehicle has crashed: then all are waited for, so the world never runs
without a partner (a lone plant keeps the lockstep with its controller after a crash, as it
always did).

Because a step integrates only once the barrier is complete, and each vehicle's integration
depends on nothing but its own state and its own command, the order in which the commands of
one step arrive cannot change any state: runs are bit-identical however the N controllers
are scheduled.
"""
from __future__ import annotations

import enum


class Verdict(enum.Enum):
    """What a command for (vehicle, step, stamp) is to the world."""

    ACCEPT = 'accept'               # the vehicle's command for the pending step
    REPEAT = 'repeat'               # a second answer for the pending step (to re-sent odometry)
    STALE = 'stale'                 # for a step already taken
    BEFORE_RESET = 'before_reset'   # answering odometry published before the latest rewind
    AHEAD = 'ahead'                 # for a step not yet published
    BAD_STAMP = 'bad_stamp'         # stamp is not step x period: another control rate
    IGNORED = 'ignored'             # a vehicle not waited for (crashed) answering a past step


class WorldClock:
    """Step counter and per-step barrier of a world of ``vehicles`` vehicles.

    Args:
        vehicles: number of vehicles (indices 0 .. vehicles - 1).
        period_ns: the control period T in ns; odometry of step k is stamped k*T.
    """

    def __init__(self, vehicles: int, period_ns: int):
        if vehicles < 1:
            raise ValueError(f'a world needs at least one vehicle, got {vehicles}')
        if period_ns <= 0:
            raise ValueError(f'period_ns must be positive, got {period_ns}')
        self.vehicles = vehicles
        self.period_ns = period_ns
        self.step = 0
        self.steps_before_rewind = -1      # the last step of the run before the latest rewind
        self._arrived = [False] * vehicles
        self._crashed = [False] * vehicles

    @property
    def stamp_ns(self) -> int:
        """ns of simulated time of the pending step."""
        return self.step * self.period_ns

    def set_crashed(self, vehicle: int, crashed: bool) -> None:
        self._crashed[vehicle] = bool(crashed)

    def waited_for(self, vehicle: int) -> bool:
        """Whether step completion waits for this vehicle's command."""
        return not self._crashed[vehicle] or all(self._crashed)

    def has_command(self, vehicle: int) -> bool:
        return self._arrived[vehicle]

    def missing(self) -> list[int]:
        """Vehicles the pending step still waits for."""
        return [v for v in range(self.vehicles) if self.waited_for(v) and not self._arrived[v]]

    def classify(self, vehicle: int, step: int, stamp_ns: int) -> Verdict:
        """What a lockstep command of ``vehicle`` answering ``step`` at ``stamp_ns`` is."""
        if stamp_ns != step * self.period_ns:
            return Verdict.BAD_STAMP
        if step == self.step:
            return Verdict.REPEAT if self._arrived[vehicle] else Verdict.ACCEPT
        if step > self.step:
            # After a rewind, the answer to odometry published before it may still be in flight.
            return Verdict.BEFORE_RESET if step <= self.steps_before_rewind else Verdict.AHEAD
        return Verdict.STALE if self.waited_for(vehicle) else Verdict.IGNORED

    def arrive(self, vehicle: int) -> bool:
        """Record the vehicle's command for the pending step; True when the step is complete."""
        self._arrived[vehicle] = True
        return self.complete()

    def complete(self) -> bool:
        return not self.missing()

    def advance(self) -> None:
        """The pending step was integrated: the clock moves on and the barrier opens again."""
        self.step += 1
        self._arrived = [False] * self.vehicles

    def rewind(self) -> None:
        """Back to step 0 (a reset of a world's only vehicle: the clock goes with it)."""
        self.steps_before_rewind = max(self.steps_before_rewind, self.step)
        self.step = 0
        self._arrived = [False] * self.vehicles
