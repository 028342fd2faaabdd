"""Tracking scenarios (vehicle + spiral + control rate + pulses) from one YAML file.

Format (documented at the top of quad_bringup's ``scenarios/tracking/paper_spiral.yaml``, found
with ``quad_bringup.paths.tracking_scenario('paper_spiral')``)::

    vehicle: {file: optional vehicle YAML, <VehicleParams field>: value, ...}
    spiral: {<SpiralConfig field>: value, ...}
    control_rate_hz: 250.0
    disturbances: {pulses: [{start, duration, torque: [..], force: [..]}, ...]}
"""
from __future__ import annotations

import os
from dataclasses import dataclass, fields

import yaml

from quad_sim.disturbance import DisturbanceSchedule, schedule_from_dict
from quad_sim.dynamics import PlantConfig, Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import VehicleParams, hover_rotor_speed, load_vehicle

from .base import DEFAULT_RATE_HZ
from .closed_loop import FlightLog, SensorNoise, fly
from .references import Spiral, SpiralConfig

SCENARIO_KEYS = ("vehicle", "spiral", "control_rate_hz", "disturbances")


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario.

    Attributes:
        vehicle: true plant parameters (nominal values plus the uncertainty scales).
        spiral: reference configuration.
        control_rate_hz: Hz.
        schedule: the disturbance pulses.
        source: file it came from ("" if built in code).
    """

    vehicle: VehicleParams
    spiral: SpiralConfig
    control_rate_hz: float = DEFAULT_RATE_HZ
    schedule: DisturbanceSchedule = None
    source: str = ""

    @property
    def pulses(self) -> tuple:
        return self.schedule.pulses if self.schedule is not None else ()

    def reference(self, **overrides) -> Spiral:
        """The spiral (``overrides``: SpiralConfig fields, e.g. ``duration=20.0``)."""
        return Spiral(self.spiral, **overrides)

    def simulator(self, reference=None, plant_config: PlantConfig = PlantConfig()) -> Simulator:
        """Plant with the scenario's pulses, hovering (true hover rotor speed) on the reference's
        first point at its yaw."""
        reference = reference if reference is not None else self.reference()
        start = reference(0.0)
        state = QuadState.at_rest(start.position, start.yaw,
                                  [hover_rotor_speed(self.vehicle)] * 4)
        return Simulator(self.vehicle, plant_config, disturbances=self.schedule,
                         initial_state=state)

    def fly(self, controller, reference=None, duration: float | None = None,
            noise: SensorNoise | None = None, rng=None) -> FlightLog:
        """Fly ``controller`` through the scenario (from a fresh plant); returns the log.

        ``noise`` / ``rng``: optional odometry noise, see :func:`quad_control.closed_loop.fly`.
        """
        reference = reference if reference is not None else self.reference()
        sim = self.simulator(reference)
        controller.reset()
        return fly(sim, controller, reference, reference.duration if duration is None else duration,
                   self.control_rate_hz, noise=noise, rng=rng)


def scenario_from_dict(data: dict, source: str = "scenario",
                       base_dir: str | None = None) -> Scenario:
    """Build a :class:`Scenario` from the mapping described in the module docstring."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - set(SCENARIO_KEYS))
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {unknown}; valid: {list(SCENARIO_KEYS)}")
    vehicle_data = dict(data.get("vehicle") or {})
    vehicle_file = vehicle_data.pop("file", None)
    if vehicle_file is not None and base_dir is not None and not os.path.isabs(vehicle_file):
        vehicle_file = os.path.join(base_dir, vehicle_file)
    try:
        vehicle = load_vehicle(vehicle_file, **vehicle_data)
    except ValueError as exc:
        raise ValueError(f"{source}: vehicle: {exc}") from None
    spiral_data = dict(data.get("spiral") or {})
    valid = [f.name for f in fields(SpiralConfig)]
    bad = sorted(set(spiral_data) - set(valid))
    if bad:
        raise ValueError(f"{source}: spiral: unknown field(s) {bad}; valid: {valid}")
    if "center" in spiral_data:
        spiral_data["center"] = tuple(float(v) for v in spiral_data["center"])
    spiral = SpiralConfig(**spiral_data)
    Spiral(spiral)  # validates
    rate = float(data.get("control_rate_hz", DEFAULT_RATE_HZ))
    if not rate > 0.0:
        raise ValueError(f"{source}: control_rate_hz: must be > 0, got {rate!r}")
    schedule = schedule_from_dict(data.get("disturbances"), source=f"{source}: disturbances")
    return Scenario(vehicle=vehicle, spiral=spiral, control_rate_hz=rate, schedule=schedule,
                    source=source)


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a scenario YAML file (relative ``vehicle.file`` paths are relative to it)."""
    path = os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    return scenario_from_dict(data, source=path, base_dir=os.path.dirname(os.path.abspath(path)))
