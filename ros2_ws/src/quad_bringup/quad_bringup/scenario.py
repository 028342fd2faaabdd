"""Mission scenarios for the orchestrator: what to fly, with which vehicle, pulses and plan.

A scenario is a YAML file (bundled: ``share/quad_bringup/scenarios/*.yaml``) with these keys:

  description:  one line shown in --help and the summary
  controller:   pid | lqr | ladrc (default ladrc; the command line may override it or say all)
  tracking:     a spiral tracking scenario in quad_control.scenario's format (vehicle, spiral,
                control_rate_hz, disturbances), inline or as a path relative to this file
  plan:         instead of tracking: plan with the planner service, then fly the smoothed path
                  map: a map spec of quad_planner.maps.resolve_map: bundled name, generated/<split>/<i>,
                    gen:<seed> or a scenario YAML path (default: default)
                  algorithm: registry name (default: hamt_aisl_pso)
                  seed: int (default 0; the command line may override it)
                  start, goal: [x, y, z] m (default: the map's)
  path:         with plan: max_speed (m/s, default 8), max_acceleration (m/s^2, default 3),
                settle_time (s after the path's end, default 3)
  vehicle, disturbances, control_rate_hz, odometry:   with plan, as in a tracking scenario
                (odometry: the plant's odometry noise, latency in control steps and seed)
  duration:     s simulated; default: the reference's duration (+ settle_time for a path)
  switch:       controller switches in flight: [{time: s of simulated time, to: pid | lqr | ladrc}, ...]
                (times increasing); the controller node takes them as its switch_schedule
                parameter, so they happen at the same step in every run (lockstep stays
                bit-identical), each with bumpless transfer
  vehicles:     several vehicles in one world (quad_sim's ``world``, one clock, lockstep), one entry each:
                  name: its ROS namespace (uav1 -> /uav1/odom, /uav1/cmd, frame uav1/base_link)
                  controller: pid | lqr | ladrc (default: the scenario's controller)
                  vehicle: {<VehicleParams field>: value}: replaces fields of the scenario's vehicle for
                    this one (mass_scale, inertia_scale, motor_time_constant_scale: its uncertainty)
                  disturbances: {pulses: [...]}: its own pulses instead of the scenario's
                  with plan:  start, goal: [x, y, z] m (default: the plan's, else the map's);
                              seed: its planner seed (default: plan.seed + its index, 0-based);
                              departure: s of simulated time it hovers at its start before its
                              path's clock starts (default 0)
                  with tracking: offset: [x, y, z] m, the spiral shifted for this vehicle (default 0)
                The command line's --vehicles N builds such a list (uav1..uavN) for any scenario.

Errors name the file and the field. The pure parts here never import rclpy.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from quad_control.scenario import Scenario as TrackingScenario
from quad_control.scenario import scenario_from_dict
from quad_control.registry import CONTROLLERS, format_switch_schedule, parse_switch_schedule

from quad_bringup.paths import scenario_directory

TOP_KEYS = ('description', 'controller', 'tracking', 'plan', 'path', 'vehicle', 'disturbances',
            'control_rate_hz', 'duration', 'odometry', 'switch', 'vehicles')
VEHICLE_KEYS = ('name', 'controller', 'vehicle', 'disturbances', 'start', 'goal', 'seed', 'departure', 'offset')
PLAN_ONLY_KEYS = ('start', 'goal', 'seed', 'departure')
SWITCH_KEYS = ('time', 'to')
PLAN_KEYS = ('map', 'algorithm', 'seed', 'start', 'goal')
PATH_KEYS = ('max_speed', 'max_acceleration', 'settle_time')


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class PlanSpec:
    map: str = 'default'
    algorithm: str = 'hamt_aisl_pso'
    seed: int = 0
    start: tuple | None = None
    goal: tuple | None = None


@dataclass(frozen=True)
class PathSpec:
    max_speed: float = 8.0
    max_acceleration: float = 3.0
    settle_time: float = 3.0


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of a multi-vehicle mission (see the module doc, ``vehicles:``)."""

    name: str                           # ROS namespace without the leading '/'
    controller: str
    vehicle: object                     # quad_sim.vehicle.VehicleParams (the true plant's)
    schedule: object                    # quad_sim.disturbance.DisturbanceSchedule
    start: tuple | None = None          # planned missions: m, world ENU
    goal: tuple | None = None
    seed: int | None = None             # None: plan.seed + index
    departure: float = 0.0              # s of simulated time
    offset: tuple = (0.0, 0.0, 0.0)     # spiral missions: m, world ENU

    @property
    def pulses(self) -> tuple:
        return self.schedule.pulses if self.schedule is not None else ()


@dataclass(frozen=True)
class MissionScenario:
    name: str
    source: str
    description: str
    controller: str
    tracking: TrackingScenario          # vehicle, control rate and pulses (and the spiral if no plan)
    plan: PlanSpec | None = None
    path: PathSpec = field(default_factory=PathSpec)
    duration: float | None = None
    switch: tuple[tuple[float, str], ...] = ()   # (time s, controller) in flight
    vehicles: tuple[VehicleSpec, ...] = ()      # empty: one vehicle, un-namespaced (the plant)

    @property
    def kind(self) -> str:
        return 'planned path' if self.plan is not None else 'spiral'

    @property
    def switch_schedule(self) -> str:
        """The controller node's ``switch_schedule`` parameter for :attr:`switch`."""
        return format_switch_schedule(self.switch)


def available_scenarios(directory: Path | None = None) -> list[str]:
    """Names of the bundled scenarios (or of the YAML files in `directory`)."""
    directory = scenario_directory() if directory is None else Path(directory)
    return sorted(p.stem for p in directory.glob('*.yaml'))


def resolve(name_or_path: str, directory: Path | None = None) -> Path:
    """A bundled scenario name (``smoke``) or a path to a YAML file."""
    directory = scenario_directory() if directory is None else Path(directory)
    candidate = Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') or os.sep in name_or_path:
        if not candidate.is_file():
            raise ScenarioError(f'scenario file {name_or_path} does not exist')
        return candidate
    path = Path(directory) / f'{name_or_path}.yaml'
    if not path.is_file():
        raise ScenarioError(f"unknown scenario '{name_or_path}'; bundled: {', '.join(available_scenarios(directory))}"
                            ' (or give a path to a YAML file)')
    return path


def _mapping(value, where: str, keys: tuple) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f'{where}: expected a mapping, got {type(value).__name__}')
    unknown = sorted(set(value) - set(keys))
    if unknown:
        raise ScenarioError(f'{where}: unknown field(s) {unknown}; valid: {list(keys)}')
    return value


def _point(value, where: str) -> tuple | None:
    if value is None:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f'{where}: expected [x, y, z] in metres, got {value!r}')
    try:
        point = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: expected numbers, got {value!r}') from None
    if not all(math.isfinite(v) for v in point):
        raise ScenarioError(f'{where}: must be finite, got {value!r}')
    return point


def _positive(value, where: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: expected a number, got {value!r}') from None
    if not (math.isfinite(number) and number > 0.0):
        raise ScenarioError(f'{where}: must be a positive number, got {value!r}')
    return number


def _switches(value, where: str) -> tuple[tuple[float, str], ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ScenarioError(f'{where}: expected a list of {{time, to}} mappings, got {type(value).__name__}')
    entries = []
    for i, entry in enumerate(value):
        item = _mapping(entry, f'{where}[{i}]', SWITCH_KEYS)
        missing = [k for k in SWITCH_KEYS if k not in item]
        if missing:
            raise ScenarioError(f'{where}[{i}]: missing {missing} (each switch needs time, s, and to)')
        if isinstance(item['time'], bool) or not isinstance(item['time'], (int, float)):
            raise ScenarioError(f'{where}[{i}].time: expected a number of seconds, got {item["time"]!r}')
        entries.append(f'{float(item["time"])!r}:{item["to"]}')
    try:
        return parse_switch_schedule(', '.join(entries))
    except ValueError as exc:
        raise ScenarioError(f'{where}: {exc}') from None


def _seed(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2 ** 32:
        raise ScenarioError(f'{where}: expected an integer in [0, 2^32), got {value!r}')
    return value


def _vehicle_specs(value, where: str, controller: str, track: TrackingScenario, planned: bool):
    """The ``vehicles:`` list as VehicleSpecs (names checked as ROS namespaces, each once)."""
    import dataclasses

    from quad_sim.disturbance import schedule_from_dict
    from quad_sim.vehicle import VehicleParams

    if value is None:
        return ()
    if not isinstance(value, list) or not value:
        raise ScenarioError(f'{where}: expected a non-empty list of vehicles ({{name, ...}} each)')
    specs, names = [], set()
    for i, entry in enumerate(value):
        at = f'{where}[{i}]'
        item = _mapping(entry, at, VEHICLE_KEYS)
        name = str(item.get('name', '')).strip().lstrip('/')
        if not name:
            raise ScenarioError(f'{at}: name: every vehicle needs a name (its ROS namespace, e.g. uav1)')
        if not all(token.isidentifier() for token in name.split('/')):
            raise ScenarioError(f"{at}: name: {name!r} is not a ROS namespace (letters, digits and _, not "
                                "starting with a digit, tokens joined by '/')")
        if name in names:
            raise ScenarioError(f'{at}: name: {name!r} is used twice; each vehicle needs its own namespace')
        names.add(name)
        misplaced = [k for k in (PLAN_ONLY_KEYS if not planned else ('offset',)) if k in item]
        if misplaced:
            raise ScenarioError(f"{at}: {', '.join(misplaced)}: only for a "
                                + ('planned mission (plan:)' if not planned else 'spiral mission (tracking:)'))
        law = item.get('controller', controller)
        if law not in CONTROLLERS:
            raise ScenarioError(f"{at}: controller: unknown '{law}'; valid: {', '.join(sorted(CONTROLLERS))}")
        overrides = _mapping(item.get('vehicle'), f'{at}: vehicle', tuple(f.name for f in dataclasses.fields(VehicleParams)))
        try:
            vehicle = VehicleParams(**{**dataclasses.asdict(track.vehicle), **overrides})
            schedule = (schedule_from_dict(item['disturbances'], source=f'{at}: disturbances')
                        if 'disturbances' in item else track.schedule)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f'{at}: {exc}') from None
        departure = 0.0
        if 'departure' in item:
            departure = 0.0 if item['departure'] == 0 else _positive(item['departure'], f'{at}: departure')
        specs.append(VehicleSpec(
            name, law, vehicle, schedule, start=_point(item.get('start'), f'{at}: start'),
            goal=_point(item.get('goal'), f'{at}: goal'),
            seed=None if item.get('seed') is None else _seed(item['seed'], f'{at}: seed'),
            departure=departure, offset=_point(item.get('offset'), f'{at}: offset') or (0.0, 0.0, 0.0)))
    return tuple(specs)


def numbered_vehicles(scenario: MissionScenario, count: int, departure_spacing: float = 0.0) -> MissionScenario:
    """``scenario`` flown by ``count`` vehicles uav1..uavN (the command line's ``--vehicles``): the
    scenario's controller and vehicle each; a planned mission's vehicles depart ``departure_spacing`` s
    apart from the same start (seeds plan.seed + index: a path each), a spiral's are shifted apart in
    y by the spiral's diameter + 2 m."""
    import dataclasses

    if count < 1:
        raise ScenarioError(f'--vehicles must be at least 1, got {count}')
    if not (math.isfinite(departure_spacing) and departure_spacing >= 0.0):
        raise ScenarioError(f'--departure-spacing must be >= 0 s, got {departure_spacing}')
    if scenario.vehicles:
        raise ScenarioError(f'{scenario.source} lists its own vehicles; --vehicles would replace them: '
                            'edit the list instead')
    planned = scenario.plan is not None
    gap = 0.0 if planned else 2.0 * scenario.tracking.spiral.radius + 2.0
    specs = tuple(VehicleSpec(f'uav{i + 1}', scenario.controller, scenario.tracking.vehicle,
                              scenario.tracking.schedule, departure=i * departure_spacing if planned else 0.0,
                              offset=(0.0, i * gap, 0.0))
                  for i in range(count))
    if not planned and departure_spacing:
        raise ScenarioError('--departure-spacing applies to planned missions (a path has a clock that can '
                            'start later; a spiral is a function of simulated time)')
    return dataclasses.replace(scenario, vehicles=specs)


def with_controller(scenario: MissionScenario, controller: str) -> MissionScenario:
    """``scenario`` with every vehicle flying ``controller`` (the command line's ``--controller``)."""
    import dataclasses

    return dataclasses.replace(scenario, controller=controller, vehicles=tuple(
        dataclasses.replace(v, controller=controller) for v in scenario.vehicles))


def load(name_or_path: str) -> MissionScenario:
    path = resolve(name_or_path)
    where = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{where}: not valid YAML: {exc}') from None
    data = _mapping(data, where, TOP_KEYS)
    controller = data.get('controller', 'ladrc')
    if controller not in CONTROLLERS:
        raise ScenarioError(f"{where}: controller: unknown '{controller}'; valid: {', '.join(sorted(CONTROLLERS))}")
    has_plan, has_tracking = 'plan' in data, 'tracking' in data
    if has_plan == has_tracking:
        raise ScenarioError(f'{where}: give exactly one of tracking (fly the spiral) or plan (fly a planned path)')
    duration = None if data.get('duration') is None else _positive(data['duration'], f'{where}: duration')
    switch = _switches(data.get('switch'), f'{where}: switch')
    if has_tracking:
        for key in ('path', 'vehicle', 'disturbances', 'control_rate_hz', 'odometry'):
            if key in data:
                raise ScenarioError(f'{where}: {key}: belongs inside tracking (or use plan)')
        tracking = data['tracking']
        base = path.parent
        if isinstance(tracking, str):
            tracking_path = (base / tracking).resolve()
            if not tracking_path.is_file():
                raise ScenarioError(f'{where}: tracking: file {tracking_path} does not exist')
            tracking = yaml.safe_load(tracking_path.read_text(encoding='utf-8'))
            base, source = tracking_path.parent, f'{where}: tracking ({tracking_path})'
        else:
            source = f'{where}: tracking'
        try:
            track = scenario_from_dict(tracking, source=source, base_dir=str(base))
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        return MissionScenario(path.stem, where, str(data.get('description', '')), controller, track,
                               duration=duration, switch=switch,
                               vehicles=_vehicle_specs(data.get('vehicles'), f'{where}: vehicles', controller,
                                                       track, planned=False))

    plan = _mapping(data['plan'], f'{where}: plan', PLAN_KEYS)
    seed = _seed(plan.get('seed', 0), f'{where}: plan.seed')
    spec = PlanSpec(map=str(plan.get('map', 'default')), algorithm=str(plan.get('algorithm', 'hamt_aisl_pso')),
                    seed=seed, start=_point(plan.get('start'), f'{where}: plan.start'),
                    goal=_point(plan.get('goal'), f'{where}: plan.goal'))
    path_data = _mapping(data.get('path'), f'{where}: path', PATH_KEYS)
    path_spec = PathSpec(**{k: _positive(v, f'{where}: path.{k}') for k, v in path_data.items()})
    try:
        track = scenario_from_dict({k: data[k] for k in ('vehicle', 'disturbances', 'control_rate_hz', 'odometry')
                                    if k in data},
                                   source=where, base_dir=str(path.parent))
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    return MissionScenario(path.stem, where, str(data.get('description', '')), controller, track,
                           plan=spec, path=path_spec, duration=duration, switch=switch,
                           vehicles=_vehicle_specs(data.get('vehicles'), f'{where}: vehicles', controller, track,
                                                   planned=True))
