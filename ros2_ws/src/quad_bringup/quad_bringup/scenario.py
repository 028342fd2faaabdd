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
            'control_rate_hz', 'odometry', 'duration', 'switch')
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
                               duration=duration, switch=switch)

    plan = _mapping(data['plan'], f'{where}: plan', PLAN_KEYS)
    seed = plan.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise ScenarioError(f'{where}: plan.seed: expected an integer in [0, 2^32), got {seed!r}')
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
                           plan=spec, path=path_spec, duration=duration, switch=switch)
