"""Tracking scenarios (vehicle + spiral + control rate + pulses) from one YAML file.

Format (documented at the top of quad_bringup's ``scenarios/tracking/paper_spiral.yaml``, found
with ``quad_bringup.paths.tracking_scenario('paper_spiral')``)::

    vehicle: {file: optional vehicle YAML, <VehicleParams field>: value, ...}
    spiral: {<SpiralConfig field>: value, ...}
    control_rate_hz: 250.0
    disturbances: {pulses: [{start, duration, torque: [..], force: [..]}, ...]}
    odometry: {noise: none | mocap | gps_imu | {position, velocity, attitude, angular_velocity},
               latency_steps: 0, seed: 0}     # optional; the plant's odometry model
"""
from __future__ import annotations

import os
from dataclasses import dataclass, fields

import yaml

from quad_sim.disturbance import DisturbanceSchedule, schedule_from_dict
from quad_sim.dynamics import PlantConfig, Simulator
from quad_sim.odometry import OdometryModel, OdometryNoise
from quad_sim.state import QuadState
from quad_sim.vehicle import VehicleParams, hover_rotor_speeds, load_vehicle

from .base import DEFAULT_RATE_HZ
from .closed_loop import FlightLog, SensorNoise, fly
from .references import Spiral, SpiralConfig

SCENARIO_KEYS = ("vehicle", "spiral", "control_rate_hz", "disturbances", "odometry")
ODOMETRY_KEYS = ("noise", "latency_steps", "seed")


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario.

    Attributes:
        vehicle: true plant parameters (nominal values plus the uncertainty scales).
        spiral: reference configuration.
        control_rate_hz: Hz.
        schedule: the disturbance pulses.
        source: file it came from ("" if built in code).
        odometry: the plant's odometry model (``quad_sim.odometry.OdometryModel``: noise,
            latency in control steps, seed); exact by default.
    """

    vehicle: VehicleParams
    spiral: SpiralConfig
    control_rate_hz: float = DEFAULT_RATE_HZ
    schedule: DisturbanceSchedule = None
    source: str = ""
    odometry: OdometryModel = OdometryModel()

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
        state = QuadState.at_rest(start.position, start.yaw, hover_rotor_speeds(self.vehicle))
        return Simulator(self.vehicle, plant_config, disturbances=self.schedule,
                         initial_state=state)

    def fly(self, controller, reference=None, duration: float | None = None,
            noise: SensorNoise | None = None, rng=None) -> FlightLog:
        """Fly ``controller`` through the scenario (from a fresh plant); returns the log.

        The controller sees the scenario's odometry (``odometry``: a fresh odometer with its
        seed, as the plant node publishes it), unless ``noise`` / ``rng`` replace it (odometry
        noise without latency, see :func:`quad_control.closed_loop.fly`).
        """
        reference = reference if reference is not None else self.reference()
        sim = self.simulator(reference)
        controller.reset()
        odometer = None if noise is not None else self.odometry.odometer()
        return fly(sim, controller, reference, reference.duration if duration is None else duration,
                   self.control_rate_hz, noise=noise, rng=rng, odometer=odometer)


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
    odometry = odometry_from_dict(data.get("odometry"), rate, f"{source}: odometry")
    return Scenario(vehicle=vehicle, spiral=spiral, control_rate_hz=rate, schedule=schedule,
                    source=source, odometry=odometry)


def odometry_from_dict(data, rate_hz: float, source: str = "odometry") -> OdometryModel:
    """The :class:`quad_sim.odometry.OdometryModel` of a scenario's ``odometry`` mapping
    (module docstring); None or missing keys mean exact, no latency, seed 0."""
    if data is None:
        return OdometryModel()
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a mapping of {', '.join(ODOMETRY_KEYS)}, got {data!r}")
    unknown = sorted(set(data) - set(ODOMETRY_KEYS))
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {unknown}; valid: {list(ODOMETRY_KEYS)}")
    noise = data.get("noise", "none")
    try:
        if isinstance(noise, str):
            noise = OdometryNoise.level(noise, rate_hz)
        elif isinstance(noise, dict):
            noise = OdometryNoise(**noise)
        else:
            raise ValueError(f"noise: expected a level name or a mapping of sigmas, got {noise!r}")
        return OdometryModel(noise, data.get("latency_steps", 0), data.get("seed", 0))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: {exc}") from None


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a scenario YAML file (relative ``vehicle.file`` paths are relative to it)."""
    path = os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    return scenario_from_dict(data, source=path, base_dir=os.path.dirname(os.path.abspath(path)))
