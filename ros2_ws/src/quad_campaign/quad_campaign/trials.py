"""Trial kinds: what one trial of a campaign runs, as a pure function of its parameters and seed.

A trial kind is a :class:`TrialKind` in :data:`KINDS`:

* ``run(params, seed) -> dict`` of metrics (floats, ints, bools, strings or lists of floats);
  the same params and seed give the same metrics, bit for bit, on any machine with the same code
  (timing metrics excepted, see :data:`TIMING_METRICS`);
* ``validate(params)``: builds what the trial would build (optimiser config, controller,
  vehicle, reference, noise) without running it, and raises :class:`ParamError` naming the
  parameter at fault;
* ``defaults``, ``num_cpus`` (Ray resources of one trial), ``packages`` (whose source is the
  kind's code version, see :func:`code_version`), ``stochastic(params)`` (False when the seed
  cannot change the result: the engine then runs one seed only) and ``inputs(params)`` (files
  the trial reads, hashed into the trial key).

Parameters are flat mappings; groups use dotted keys (``gains.kp_xy``, ``vehicle.mass_scale``,
``spiral.duration``, ``noise.position``). Units are SI, positions in the world frame (ENU),
body quantities in FLU, quaternions [x, y, z, w].

Kinds
-----
``mission``
    The whole ROS graph in separate processes, one flight through quad_bringup's mission API
    (``quad_bringup.mission.run``: recorder, plant, controller and for planned missions the
    planner, each trial on its own leased ROS_DOMAIN_ID, discovery on loopback). Keys:
    ``scenario`` (a mission scenario quad_bringup ships, ``smoke``, ``paper_spiral``,
    ``planned_mission``, or a path), ``controller`` (default: the scenario's), ``duration`` (s),
    ``keep_mcap`` (keep the MCAP and figures under ``mcap_dir``, one folder per trial; default:
    recorded to a temporary folder and dropped). A planned mission plans with the trial's seed.
    Metrics: mae_x/y/z and max_x/y/z (m, read back from the MCAP), crashed, sim_time (s),
    messages (recorded), real_time_factor and mission_wall_time (wall clock), recording (path
    or ""). 2 CPUs.

``plan``
    ``quad_planner.planning.plan`` on a map. Keys: ``map`` (bundled name or YAML path),
    ``algorithm`` (registry name, or ``package.module:name`` of a module registering it on
    import), ``max_iterations`` / ``population_size`` (budget; 0 or absent
    keeps the algorithm's paper budget), every field of that algorithm's ``Config`` (e.g.
    ``n_subswarms``, ``w_min``; lists become tuples), the :class:`PlannerOptions` fields
    (``max_attempts``, ``required_clearance``, ...) and ``scale_inertia_prior`` (HAMT-AISL-PSO:
    move the actor's prior inertia into [w_min, w_max], see :func:`_scaled_inertia_prior`). Metrics: success, cost, length (m),
    min_clearance (m), max_curvature (1/m), nfev, nit, plan_attempts (optimiser runs),
    planning_time (s, wall), error_code (the ErrorCode name), convergence (best cost per
    iteration, a list), split (the map's split in quad_planner's map_splits.yaml: ``train``,
    ``test`` = held out, or ""), best_known (the map's best-known cost, NaN if none: bundled
    maps record it in their file, generated ones in ``config/best_known_generated.yaml``) and
    cost_gap (cost / best_known - 1).

``track``
    ``quad_control.closed_loop.fly`` with the plant core ``quad_sim.dynamics.Simulator``.
    Keys: ``scenario`` (tracking scenario: a name quad_bringup ships, ``paper_spiral``, or a YAML
    path; gives the vehicle,
    the spiral, the control rate and the pulses), ``controller`` (pid | lqr | ladrc),
    ``gains_preset`` (a named gain set, :func:`gain_presets`: ``full_order_eso`` for LADRC is the
    paper's third-order LESO with its own tuned gains), ``gains.<field>`` (controller config
    overrides, applied after the preset), ``vehicle.<field>`` (VehicleParams
    overrides, e.g. ``vehicle.mass_scale``, ``vehicle.motor_time_constant_scale``),
    ``reference`` (spiral | step | hover | path) with ``spiral.<field>`` (SpiralConfig),
    ``step.initial`` / ``step.final`` (m) / ``step.time`` (s), ``hover.position`` (m),
    ``duration`` (s, step and hover flights), ``path.waypoints`` (list of [x, y, z] m) or
    ``path.plan`` (a nested ``plan`` parameter mapping, planned with the trial's seed),
    ``path.max_speed`` (m/s), ``path.max_acceleration`` (m/s^2), ``path.settle`` (s flown after
    the path ends); disturbances ``pulses`` (``scenario``, ``none`` or a list of
    ``{start, duration, torque, force}``), ``pulse_scale`` (factor on every pulse's force and
    torque), ``pulse_timing`` (``scaled``: pulse start times scale with the spiral duration
    relative to the scenario's; ``absolute``), ``pulse_jitter`` (s: each pulse start moves by a
    uniform draw in [-jitter, +jitter] from the trial's seed); odometry ``noise`` (a level of
    ``quad_sim.odometry.NOISE_LEVELS``: ``none``, ``mocap``, ``gps_imu``) and ``noise.<field>``
    (SensorNoise overrides, per-sample sigma), ``latency_steps`` (odometry delay in whole
    control steps); both default to ``scenario``, the scenario file's ``odometry`` (exact for
    paper_spiral), and are the plant's odometry model (``quad_sim.odometry.Odometer``, the one the
    plant node publishes with). The noise is drawn from the trial's seed (the scenario's
    odometry seed is for single flights: ``Scenario.fly`` and missions).
    Metrics (``quad_control.closed_loop.error_metrics``; pulse windows, band and recovery as
    ``quad_control.closed_loop.RecoveryBand`` defines them: window = pulse start to its end + 2 s,
    cut at the next pulse; band = 95th percentile of the error norm over the second before, at
    least 1 mm; recovered = back within 2x the band for good): over the whole flight
    mae_x/y/z, rmse_x/y/z, max_x/y/z, itae_x/y/z (m, m, m, m*s^2); inside the pulse windows
    pulse_mae_x/y/z and outside them quiet_mae_x/y/z (m); crashed, samples, pulse<i>_peak (m,
    peak deviation: largest error norm in pulse i's window), pulse<i>_recovery (s, NaN = not
    recovered within the window), pulse<i>_mean_error (m, mean error norm in the window),
    pulse_peak_max, pulse_peak_mean, pulse_recovery_max and pulse_recovery_mean (NaN unless
    every pulse recovered), pulses_unrecovered, max_tilt (rad, largest |roll| or |pitch|),
    final_error (m, error norm at the last sample), path_length (m, path references) and
    flight_time (s, simulated).
    The vehicle starts at rest, hovering (rotor speeds trimmed for the true plant), on the
    reference's first point (``reference.start``: a step's initial set-point).
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

__all__ = [
    "ParamError", "TrialKind", "KINDS", "get_kind", "code_version",
    "TIMING_METRICS", "resolve_map", "resolve_tracking_scenario", "noise_level",
]

#: Metrics that measure wall time or depend on it (a mission's recorded message count includes
#: log messages of wall-clock watchdogs): they differ between runs and machines; everything
#: else is reproduced bit for bit.
TIMING_METRICS = ("planning_time", "real_time_factor", "mission_wall_time", "messages")


class ParamError(ValueError):
    """A trial parameter is invalid. ``key``: the parameter, ``message``: what is allowed."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}")
        self.key = key
        self.message = message


@dataclass(frozen=True)
class TrialKind:
    """One kind of trial (module docstring)."""

    name: str
    run: Callable[[dict, int], dict]
    validate: Callable[[dict], None]
    defaults: Mapping[str, Any]
    metrics: tuple
    num_cpus: float = 1.0
    packages: tuple = ()
    stochastic: Callable[[dict], bool] = lambda params: True
    inputs: Callable[[dict], list] = lambda params: []
    #: regular expressions of metric names whose number depends on the trial (pulse<i>_peak).
    metric_patterns: tuple = ()
    description: str = ""
    #: Run once per worker process before its first trial of the kind (engine), outside that
    #: trial's wall time: imports the kind's code and loads its compiled kernels.
    warm_up: Callable[[], None] = lambda: None

    def knows_metric(self, name: str) -> bool:
        return name in self.metrics or any(re.fullmatch(p, name) for p in self.metric_patterns)

    def with_defaults(self, params: Mapping[str, Any]) -> dict:
        out = dict(self.defaults)
        out.update(params)
        return out


# --- shared helpers --------------------------------------------------------------------------
def _number(params: Mapping, key: str, low: float | None = None, high: float | None = None,
            integer: bool = False, low_open: bool = False) -> float:
    value = params[key]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParamError(key, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParamError(key, f"must be finite, got {value!r}")
    if integer and value != int(value):
        raise ParamError(key, f"expected a whole number, got {value!r}")
    if low is not None and (value < low or (low_open and value == low)):
        bound = f"> {low:g}" if low_open else f">= {low:g}"
        raise ParamError(key, f"must be {bound}" + (f" and <= {high:g}" if high is not None else "")
                         + f", got {value!r}")
    if high is not None and value > high:
        raise ParamError(key, f"must be <= {high:g}, got {value!r}")
    return int(value) if integer else value


def _group(params: Mapping, prefix: str) -> dict:
    """``{field: value}`` of the keys ``<prefix>.<field>``."""
    p = prefix + "."
    return {k[len(p):]: v for k, v in params.items() if k.startswith(p)}


def _build_group(p: Mapping, prefix: str, fields: list[str], what: str, build: Callable,
                 base: Mapping | None = None):
    """``build(values)`` of the ``<prefix>.<field>`` parameters (over ``base``); ParamError
    naming the parameter when a field is unknown or ``build`` refuses a value."""
    values = dict(base or {})
    values.update(_group(p, prefix))
    for k in values:
        if k not in fields:
            raise ParamError(f"{prefix}.{k}", f"not a {what} field; valid: {', '.join(fields)}")
    try:
        return build({k: _tupled(v) for k, v in values.items()})
    except (ValueError, TypeError) as exc:
        raise ParamError(_error_key(exc, f"{prefix}.", fields, prefix, p), str(exc)) from None


def _tupled(value):
    """YAML lists as tuples (the config dataclasses are frozen and hashable)."""
    if isinstance(value, list):
        return tuple(_tupled(v) for v in value)
    return value


def _error_key(exc: Exception, prefix: str, fields: list[str], fallback: str,
               given: Mapping | None = None) -> str:
    """The ``prefix.field`` a config's ValueError is about (its message names it; fields the
    campaign set come first), else ``fallback``."""
    text = str(exc)
    named = [f for f in sorted(fields, key=len, reverse=True)
             if re.search(rf"\b{re.escape(f)}\b", text)]
    if given:
        named.sort(key=lambda f: f"{prefix}{f}" not in given and f not in given)
    return f"{prefix}{named[0]}" if named else fallback


def _file_digest(path: str | os.PathLike) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()[:16]


# --- maps and scenarios ----------------------------------------------------------------------
def resolve_map(spec: str):
    """The :class:`quad_planner.problem.PlanningProblem` of a map spec, and the file it came
    from (None for a generated map: the generator and its settings are part of the code
    version). ``spec``: whatever ``quad_planner.maps.resolve_map`` takes (bundled name,
    ``generated/<split>/<i>``, ``gen:<seed>``, YAML path). Raises ValueError."""
    from quad_planner.maps import resolve_map as resolve
    from quad_planner.problem import available_maps, maps_dir

    text = str(spec).strip()
    problem = resolve(text)
    if text in available_maps():
        return problem, str(maps_dir() / f"{text}.yaml")
    return problem, (text if os.path.isfile(text) else None)


def resolve_tracking_scenario(spec: str) -> str:
    """Path of a tracking scenario (``quad_control.scenario`` format): a path, or the name of
    one that quad_bringup ships (``paper_spiral``: share/quad_bringup/scenarios/tracking/).
    Raises ValueError."""
    from quad_bringup.paths import share_directory, tracking_scenario

    spec = str(spec)
    if spec.endswith((".yaml", ".yml")) or os.sep in spec:
        if not os.path.isfile(spec):
            raise ValueError(f"scenario file {spec!r} not found")
        return spec
    try:
        return str(tracking_scenario(spec))
    except FileNotFoundError:
        names = sorted(p.stem for p in (share_directory() / "scenarios" / "tracking").glob("*.yaml"))
        raise ValueError(f"unknown tracking scenario {spec!r}; shipped: {', '.join(names)}, "
                         "or give a path") from None


@lru_cache(maxsize=32)
def _load_tracking_scenario(path: str):
    from quad_control.scenario import load_scenario

    return load_scenario(path)


# --- plan ------------------------------------------------------------------------------------
PLAN_DEFAULTS = {"map": "default", "algorithm": "hamt_aisl_pso"}
#: Plan parameters that are not config fields (see :func:`_scaled_inertia_prior`).
PLAN_EXTRAS = ("scale_inertia_prior",)
PLAN_METRICS = ("success", "cost", "length", "min_clearance", "max_curvature", "nfev", "nit",
                "plan_attempts", "planning_time", "error_code", "convergence", "split", "best_known",
                "cost_gap")
_BUDGET_KEYS = ("max_iterations", "population_size")


def _plan_parts(params: Mapping):
    """(problem, algorithm, config, options) of plan parameters; ParamError on bad ones."""
    from quad_planner.optimizers import available, get_optimizer
    from quad_planner.planning import PlannerOptions, make_config
    from quad_planner.problem import PlanningError

    p = {**PLAN_DEFAULTS, **params}
    algorithm = _plugin_algorithm(str(p["algorithm"]).strip())
    try:
        _, config_cls = get_optimizer(algorithm)
    except ValueError:
        raise ParamError("algorithm", f"unknown algorithm {p['algorithm']!r}; valid: "
                                      f"{', '.join(available())}, or 'package.module:name' of a "
                                      "module that registers name in quad_planner.optimizers.OPTIMIZERS") from None
    config_fields = [f.name for f in dataclasses.fields(config_cls)]
    option_fields = [f.name for f in dataclasses.fields(PlannerOptions)]
    allowed = set(PLAN_DEFAULTS) | set(config_fields) | set(option_fields) | set(PLAN_EXTRAS)
    for key in p:
        if key not in allowed:
            raise ParamError(key, f"not a parameter of plan with algorithm {algorithm}; valid: "
                                  f"map, algorithm, {', '.join(config_fields)}, "
                                  f"{', '.join(option_fields)}")
    try:
        problem, _ = resolve_map(p["map"])
    except ValueError as exc:
        raise ParamError("map", str(exc)) from None
    except Exception as exc:  # a broken map file: schema or validation error
        raise ParamError("map", f"{type(exc).__name__}: {exc}") from None
    overrides = {k: _tupled(v) for k, v in p.items() if k in config_fields and k not in _BUDGET_KEYS}
    if p.get("scale_inertia_prior"):
        if "parameter_prior_start" not in config_fields:
            raise ParamError("scale_inertia_prior", f"only for hamt_aisl_pso, not {algorithm}")
        overrides.update(_scaled_inertia_prior(config_cls, overrides))
    budget = {}
    for key in _BUDGET_KEYS:
        if p.get(key) not in (None, 0):
            budget[key] = _number(p, key, low=1, integer=True)
    try:
        config = make_config(algorithm, overrides, **budget)
    except PlanningError as err:
        raise ParamError(_error_key(ValueError(err.message), "", config_fields, "algorithm", params),
                         err.message) from None
    except (ValueError, TypeError) as exc:
        raise ParamError(_error_key(exc, "", config_fields, "algorithm", params), str(exc)) from None
    try:
        options = PlannerOptions(**{k: _tupled(v) for k, v in p.items() if k in option_fields})
    except (ValueError, TypeError) as exc:
        raise ParamError(_error_key(exc, "", option_fields, "max_attempts"), str(exc)) from None
    return problem, algorithm, config, options


def _plugin_algorithm(spec: str) -> str:
    """The registry name of an ``algorithm`` parameter. ``package.module:name`` first imports the
    module (importable where the trial runs), which registers ``name`` in
    ``quad_planner.optimizers.OPTIMIZERS`` when imported: an optimiser outside quad_planner (the
    benchmarks' pyswarms baseline) runs in the worker processes without a registry change there."""
    import importlib

    if ":" not in spec:
        return spec.lower()
    module_name, _, name = spec.partition(":")
    try:
        importlib.import_module(module_name)
    except ImportError as exc:
        raise ParamError("algorithm", f"cannot import {module_name!r} for {spec!r}: {exc}") from None
    return name.strip().lower()


def _scaled_inertia_prior(config_cls, overrides: Mapping) -> dict:
    """HAMT-AISL-PSO's actor prior with its inertia entries moved into the trial's range.

    The prior schedule's w (first entry of ``parameter_prior_start`` / ``_end``) must lie in
    [w_min, w_max]; a sensitivity grid over inertia ranges keeps it at the same relative place
    in each range as the default prior has in the default range (0.75 and 0.30 in [0.2, 0.8]:
    11/12 and 1/6 of the way), the other entries unchanged.
    """
    default = config_cls()
    lo = float(overrides.get("w_min", default.w_min))
    hi = float(overrides.get("w_max", default.w_max))
    out = {}
    for name in ("parameter_prior_start", "parameter_prior_end"):
        prior = list(overrides.get(name, getattr(default, name)))
        frac = (prior[0] - default.w_min) / (default.w_max - default.w_min)
        prior[0] = lo + frac * (hi - lo)
        out[name] = tuple(prior)
    return out


def validate_plan(params: Mapping) -> None:
    _plan_parts(params)


def plan_result(params: Mapping, seed: int):
    """The :class:`quad_planner.planning.PlanResult` of plan parameters and a seed."""
    from quad_planner.planning import plan

    problem, algorithm, config, options = _plan_parts(params)
    return plan(problem, algorithm, config, seed=int(seed), options=options)


@lru_cache(maxsize=1)
def _split_of_maps() -> dict:
    from quad_planner.maps import available_splits, list_maps

    return {spec: name for name in available_splits() for spec in list_maps(name)}


def map_split(spec: str) -> str:
    """The split of ``config/map_splits.yaml`` holding map ``spec`` (``train``, ``test``), or ""."""
    return _split_of_maps().get(str(spec).strip(), "")


def run_plan(params: Mapping, seed: int) -> dict:
    problem = _plan_parts(params)[0]
    res = plan_result(params, seed)
    best = problem.best_known.cost if problem.best_known is not None else math.nan
    return {"success": bool(res.success), "cost": float(res.cost), "length": float(res.length),
            "min_clearance": float(res.min_clearance), "max_curvature": float(res.max_curvature),
            "nfev": int(res.nfev), "nit": int(res.nit), "plan_attempts": int(res.attempts),
            "planning_time": float(res.planning_time), "error_code": res.error_code.name,
            "convergence": [float(v) for v in res.convergence],
            "split": map_split({**PLAN_DEFAULTS, **params}["map"]), "best_known": float(best),
            "cost_gap": float(res.cost / best - 1.0) if math.isfinite(best) else math.nan}


def warm_up_plan() -> None:
    """A two-iteration plan on the default map: imports the planner and loads the numba
    kernels every algorithm's objective shares (numba's on-disk cache)."""
    plan_result({"max_iterations": 2, "population_size": 20}, 0)


def plan_inputs(params: Mapping) -> list:
    try:
        path = resolve_map({**PLAN_DEFAULTS, **params}["map"])[1]
    except Exception:  # validation reports a bad map
        return []
    return [path] if path else []


# --- track -----------------------------------------------------------------------------------
def noise_level(name: str, rate_hz: float):
    """The :class:`quad_control.closed_loop.SensorNoise` (the plant's
    ``quad_sim.odometry.OdometryNoise``) of a named odometry noise level at control rate
    ``rate_hz``: ``none``, ``mocap`` or ``gps_imu``; the sigmas and their sources are in
    ``OdometryNoise.level``. White noise per sample on what the controller sees; the plant's
    true state is untouched."""
    from quad_sim.odometry import OdometryNoise

    return OdometryNoise.level(name, rate_hz)


REFERENCES = ("spiral", "step", "hover", "path")
PULSE_TIMINGS = ("scaled", "absolute")

TRACK_DEFAULTS = {
    "scenario": "paper_spiral", "controller": "ladrc", "reference": "spiral", "pulses": "scenario",
    "pulse_scale": 1.0, "pulse_timing": "scaled", "pulse_jitter": 0.0, "noise": "scenario",
    "latency_steps": "scenario",
}
#: Named gain sets (applied before ``gains.<field>``): controller -> preset -> config overrides.
def gain_presets() -> dict:
    from quad_control.ladrc import FULL_ORDER_ESO

    return {"ladrc": {"full_order_eso": dict(FULL_ORDER_ESO)}}


_TRACK_PLAIN = set(TRACK_DEFAULTS) | {"gains_preset", "duration", "step.initial", "step.final", "step.time",
                                      "hover.position", "path.waypoints", "path.plan",
                                      "path.max_speed", "path.max_acceleration", "path.settle"}
_TRACK_GROUPS = ("gains", "vehicle", "spiral", "noise")
TRACK_METRICS = tuple(f"{m}_{a}" for m in ("mae", "rmse", "max", "itae", "pulse_mae", "quiet_mae")
                      for a in "xyz") + (
    "crashed", "samples", "pulse_peak_max", "pulse_peak_mean", "pulse_recovery_max",
    "pulse_recovery_mean", "pulses_unrecovered", "max_tilt", "final_error", "path_length",
    "flight_time")


@dataclass
class _Flight:
    """Everything a track trial builds before it flies."""

    vehicle: Any
    controller: Any
    reference: Any
    duration: float
    rate_hz: float
    schedule: Any
    noise: Any
    latency_steps: int = 0
    path_length: float = math.nan
    extras: dict = field(default_factory=dict)


def _vec3(params: Mapping, key: str) -> np.ndarray:
    try:
        v = np.asarray(params[key], dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParamError(key, f"expected [x, y, z] in m, got {params[key]!r}") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParamError(key, f"expected 3 finite numbers [x, y, z] in m, got {params[key]!r}")
    return v


def _pulses(p: Mapping, scenario, spiral_duration: float | None, rng) -> Any:
    from quad_sim.disturbance import DisturbanceSchedule, Pulse, schedule_from_dict

    spec = p["pulses"]
    if spec == "scenario":
        pulses = list(scenario.pulses)
        if p["pulse_timing"] == "scaled" and spiral_duration is not None:
            k = spiral_duration / scenario.spiral.duration
            pulses = [dataclasses.replace(q, start=q.start * k) for q in pulses]
    elif spec == "none" or spec is None:
        pulses = []
    elif isinstance(spec, list):
        try:
            pulses = list(schedule_from_dict({"pulses": spec}, source="pulses").pulses)
        except ValueError as exc:
            raise ParamError("pulses", str(exc)) from None
    else:
        raise ParamError("pulses", f"expected 'scenario', 'none' or a list of {{start, duration, "
                                   f"torque, force}}, got {spec!r}")
    scale = _number(p, "pulse_scale", low=0.0)
    jitter = _number(p, "pulse_jitter", low=0.0)
    out = []
    for q in pulses:
        start = q.start + (float(rng.uniform(-jitter, jitter)) if jitter > 0.0 else 0.0)
        out.append(Pulse(start=max(start, 0.0), duration=q.duration,
                         force=tuple(scale * f for f in q.force),
                         torque=tuple(scale * t for t in q.torque)))
    return DisturbanceSchedule(tuple(out)) if out else None


def _track_flight(params: Mapping, seed: int | None) -> _Flight:
    """Build the flight of track parameters (``seed`` None: validation only, no planning)."""
    from quad_control.registry import CONFIGS, CONTROLLERS, make_controller
    from quad_sim.vehicle import VehicleParams

    p = {**TRACK_DEFAULTS, **params}
    for key in p:
        head = key.split(".", 1)[0]
        if key not in _TRACK_PLAIN and not ("." in key and head in _TRACK_GROUPS):
            raise ParamError(key, "not a parameter of track; valid: "
                                  f"{', '.join(sorted(_TRACK_PLAIN))} and "
                                  f"{', '.join(g + '.<field>' for g in _TRACK_GROUPS)}")
    try:
        scenario = _load_tracking_scenario(resolve_tracking_scenario(p["scenario"]))
    except (ValueError, OSError) as exc:
        raise ParamError("scenario", str(exc)) from None
    rate = scenario.control_rate_hz

    vehicle = _build_group(p, "vehicle", [f.name for f in dataclasses.fields(VehicleParams)],
                           "vehicle", lambda v: scenario.vehicle.replace(**v))

    name = p["controller"]
    if isinstance(name, str) and ":" in name:
        return _external_flight(p, scenario, vehicle, rate, seed)
    if name not in CONTROLLERS:
        raise ParamError("controller", f"unknown controller {name!r}; valid: {', '.join(CONTROLLERS)}"
                                       " or 'package.module:Factory'")
    preset = p.get("gains_preset")
    base = {}
    if preset not in (None, "", "none"):
        presets = gain_presets().get(name, {})
        if preset not in presets:
            raise ParamError("gains_preset", f"unknown preset {preset!r} for {name}; valid: "
                                             f"{', '.join(presets) or 'none'}")
        base = presets[preset]
    controller = _build_group(p, "gains", [f.name for f in dataclasses.fields(CONFIGS[name])],
                              f"{name} gain", lambda g: make_controller(name, vehicle, rate, g), base)

    return _reference_flight(p, scenario, vehicle, controller, rate, seed)


def _reference_flight(p: Mapping, scenario, vehicle, controller, rate: float, seed) -> _Flight:
    """The rest of a flight once vehicle and controller are built: reference, pulses, noise."""
    from quad_control.closed_loop import SensorNoise
    from quad_control.references import Hover, PathReference, Spiral, SpiralConfig, Step

    ref_name = p["reference"]
    if ref_name not in REFERENCES:
        raise ParamError("reference", f"unknown reference {ref_name!r}; valid: {', '.join(REFERENCES)}")
    rng = np.random.default_rng(seed if seed is not None else 0)
    spiral_duration = None
    path_length = math.nan
    if ref_name == "spiral":
        reference = _build_group(p, "spiral", [f.name for f in dataclasses.fields(SpiralConfig)],
                                 "spiral", lambda o: Spiral(scenario.spiral, **o))
        spiral_duration = reference.duration
        duration = reference.duration
    elif ref_name in ("step", "hover"):
        duration = _number({"duration": p.get("duration", 10.0)}, "duration", low=0.0, low_open=True)
        if ref_name == "step":
            initial = _vec3({"step.initial": p.get("step.initial", [0.0, 0.0, 3.0])}, "step.initial")
            final = _vec3({"step.final": p.get("step.final", [1.0, 0.0, 3.0])}, "step.final")
            t_step = _number({"step.time": p.get("step.time", 1.0)}, "step.time", low=0.0)
            reference = Step(initial, final, step_time=t_step, duration=duration)
        else:
            reference = Hover(_vec3({"hover.position": p.get("hover.position", [0.0, 0.0, 3.0])},
                                    "hover.position"), duration=duration)
    else:
        has_wp, has_plan = "path.waypoints" in p, "path.plan" in p
        if has_wp == has_plan:
            raise ParamError("path.waypoints", "a path reference needs exactly one of "
                                               "path.waypoints (list of [x, y, z] m) or path.plan "
                                               "(a plan parameter mapping)")
        speed = _number({"path.max_speed": p.get("path.max_speed", 2.0)}, "path.max_speed",
                        low=0.0, low_open=True)
        accel = _number({"path.max_acceleration": p.get("path.max_acceleration", 2.0)},
                        "path.max_acceleration", low=0.0, low_open=True)
        settle = _number({"path.settle": p.get("path.settle", 2.0)}, "path.settle", low=0.0)
        if has_plan:
            plan_params = p["path.plan"]
            if not isinstance(plan_params, Mapping):
                raise ParamError("path.plan", f"expected a mapping of plan parameters, got {plan_params!r}")
            try:
                _plan_parts(plan_params)
            except ParamError as err:
                raise ParamError(f"path.plan.{err.key}", err.message) from None
            if seed is None:
                points = [[0.0, 0.0, 3.0], [1.0, 0.0, 3.0]]  # validation: planning is the trial's job
            else:
                res = plan_result(plan_params, seed)
                if not res.success:
                    raise RuntimeError(f"path.plan: planning failed ({res.error_code.name}): {res.message}")
                points = res.path
        else:
            points = p["path.waypoints"]
        try:
            reference = PathReference(points, speed, accel)
        except (ValueError, TypeError) as exc:
            raise ParamError("path.waypoints" if has_wp else "path.plan", str(exc)) from None
        path_length = reference.length
        duration = reference.duration + settle

    if p["pulse_timing"] not in PULSE_TIMINGS:
        raise ParamError("pulse_timing", f"unknown {p['pulse_timing']!r}; valid: {', '.join(PULSE_TIMINGS)}")
    schedule = _pulses(p, scenario, spiral_duration, rng)

    level = p["noise"]
    try:
        base_noise = scenario.odometry.noise if level == "scenario" else noise_level(level, rate)
    except ValueError as exc:
        raise ParamError("noise", f"{exc} or 'scenario' (the scenario file's odometry)") from None
    noise = _build_group(p, "noise", [f.name for f in dataclasses.fields(SensorNoise)], "noise",
                         lambda n: dataclasses.replace(base_noise, **n))
    if noise.exact:
        noise = None
    from quad_sim.odometry import MAX_LATENCY_STEPS

    if p["latency_steps"] == "scenario":
        latency = scenario.odometry.latency_steps
    else:
        latency = _number(p, "latency_steps", low=0.0, high=float(MAX_LATENCY_STEPS), integer=True)
    return _Flight(vehicle=vehicle, controller=controller, reference=reference, duration=duration,
                   rate_hz=rate, schedule=schedule, noise=noise, latency_steps=latency,
                   path_length=path_length)


def _external_flight(p: Mapping, scenario, vehicle, rate: float, seed):
    """A flight with a controller from outside quad_control: ``controller`` is
    ``package.module:Factory`` (importable where the trial runs), called as
    ``Factory(vehicle, rate_hz=..., **gains)`` and returning an object with ``reset()`` and
    ``update(t, state, reference) -> WrenchCommand`` (quad_control's controller interface)."""
    import importlib

    module_name, _, attr = str(p["controller"]).partition(":")
    try:
        factory = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise ParamError("controller", f"cannot load {p['controller']!r}: {exc}") from None
    if "gains_preset" in p:
        raise ParamError("gains_preset", "presets are for quad_control's controllers only")
    try:
        controller = factory(vehicle, rate_hz=rate, **_group(p, "gains"))
    except (TypeError, ValueError) as exc:
        raise ParamError("gains", f"{p['controller']}: {exc}") from None
    return _reference_flight(p, scenario, vehicle, controller, rate, seed)


def validate_track(params: Mapping) -> None:
    _track_flight(params, None)


def track_stochastic(params: Mapping) -> bool:
    """Whether the seed can change a track trial: noise, pulse jitter or a planned path."""
    p = {**TRACK_DEFAULTS, **params}
    level = p["noise"]
    if level == "scenario":
        try:
            exact = _load_tracking_scenario(resolve_tracking_scenario(p["scenario"])).odometry.noise.exact
        except (ValueError, OSError):
            exact = False   # validation reports the scenario
        level = "none" if exact else "scenario"
    noisy = level != "none" or any(float(v) != 0.0 for v in _group(p, "noise").values())
    return bool(noisy or float(p["pulse_jitter"]) > 0.0 or "path.plan" in p)


def run_track(params: Mapping, seed: int) -> dict:
    return fly_track(params, seed)[0]


def fly_track(params: Mapping, seed: int):
    """``(metrics row, quad_control.closed_loop.FlightLog)`` of the track trial ``params`` with
    ``seed``: :func:`run_track`'s flight, for callers that judge more than the row (the
    controller tuning's step-settling check reads the commands of the last second)."""
    from quad_control.closed_loop import fly, tracking_metrics
    from quad_sim.dynamics import Simulator
    from quad_sim.odometry import Odometer
    from quad_sim.state import QuadState
    from quad_sim.vehicle import hover_rotor_speeds

    flight = _track_flight(params, seed)
    # At rest on the reference's first point (a step's initial set-point), at its yaw, trimmed.
    state = QuadState.at_rest(flight.reference.start, flight.reference(0.0).yaw,
                              hover_rotor_speeds(flight.vehicle))
    sim = Simulator(flight.vehicle, disturbances=flight.schedule, initial_state=state)
    flight.controller.reset()
    # The plant's odometry (quad_sim.odometry, the plant node's model). The noise stream is its
    # own generator (seed, 1): the pulse jitter drew from (seed) already, and a change of the
    # jitter must not change the noise samples.
    rng = np.random.default_rng([int(seed), 1]) if flight.noise is not None else None
    odometer = Odometer(flight.noise, flight.latency_steps, rng)
    log = fly(sim, flight.controller, flight.reference, flight.duration, flight.rate_hz,
              odometer=odometer)
    pulses = flight.schedule.pulses if flight.schedule is not None else ()
    return metrics_row(tracking_metrics(log, pulses), log, flight.rate_hz, flight.path_length), log


def warm_up_track() -> None:
    """A 0.1 s flight of the default scenario (imports the plant and controller cores)."""
    run_track({"duration": 0.1}, 0)


def metrics_row(m, log, rate_hz: float, path_length: float = math.nan) -> dict:
    """The ``track`` metrics (module docstring) of a flight's
    :class:`quad_control.closed_loop.TrackingMetrics` and its log."""
    out = {}
    for name, values in (("mae", m.mae), ("rmse", m.rmse), ("max", m.max_error), ("itae", m.itae),
                         ("pulse_mae", m.pulse_mae), ("quiet_mae", m.quiet_mae)):
        for axis, v in zip("xyz", values):
            out[f"{name}_{axis}"] = float(v)
    out["crashed"] = bool(m.crashed)
    out["samples"] = int(m.samples)
    peaks = [float(r.max_error) for r in m.pulses]
    recoveries = [float(r.recovery_time) for r in m.pulses]
    for i, r in enumerate(m.pulses, start=1):
        out[f"pulse{i}_peak"] = float(r.max_error)
        out[f"pulse{i}_recovery"] = float(r.recovery_time)
        out[f"pulse{i}_mean_error"] = float(r.mean_error)
    finite_peaks = [v for v in peaks if not math.isnan(v)]
    out["pulse_peak_max"] = max(finite_peaks) if finite_peaks else math.nan
    out["pulse_peak_mean"] = float(np.mean(finite_peaks)) if finite_peaks else math.nan
    out["pulses_unrecovered"] = int(sum(math.isnan(v) for v in recoveries))
    finite = [v for v in recoveries if not math.isnan(v)]
    every = bool(finite) and len(finite) == len(recoveries)
    out["pulse_recovery_max"] = max(finite) if every else math.nan
    out["pulse_recovery_mean"] = float(np.mean(finite)) if every else math.nan
    out["max_tilt"] = float(np.abs(log.euler[:, :2]).max())
    out["final_error"] = float(np.linalg.norm(log.error[-1]))
    out["path_length"] = float(path_length)
    out["flight_time"] = float(log.t[-1] - log.t[0]) + 1.0 / rate_hz if len(log) else 0.0
    # One NaN object for every missing value, so that rows compare equal like their tables do.
    return {k: math.nan if isinstance(v, float) and math.isnan(v) else v for k, v in out.items()}


def track_inputs(params: Mapping) -> list:
    p = {**TRACK_DEFAULTS, **params}
    files = []
    try:
        files.append(resolve_tracking_scenario(p["scenario"]))
    except ValueError:
        pass  # validation reports it
    if isinstance(p.get("path.plan"), Mapping):
        files += plan_inputs(p["path.plan"])
    return files


# --- mission -----------------------------------------------------------------------------------
MISSION_DEFAULTS = {"scenario": "smoke", "keep_mcap": False}
_MISSION_KEYS = set(MISSION_DEFAULTS) | {"controller", "duration", "mcap_dir"}
MISSION_METRICS = ("mae_x", "mae_y", "mae_z", "max_x", "max_y", "max_z", "crashed", "sim_time",
                   "messages", "real_time_factor", "mission_wall_time", "recording")


def _mission_scenario(params: Mapping):
    from quad_bringup.scenario import ScenarioError, load
    from quad_control.registry import CONTROLLERS

    p = {**MISSION_DEFAULTS, **params}
    for key in p:
        if key not in _MISSION_KEYS:
            raise ParamError(key, f"not a parameter of mission; valid: {', '.join(sorted(_MISSION_KEYS))}")
    try:
        scenario = load(str(p["scenario"]))
    except (ScenarioError, FileNotFoundError, ValueError) as exc:
        raise ParamError("scenario", str(exc)) from None
    controller = p.get("controller", scenario.controller)
    if controller not in CONTROLLERS:
        raise ParamError("controller", f"unknown controller {controller!r}; valid: {', '.join(CONTROLLERS)}")
    duration = None
    if p.get("duration") is not None:
        duration = _number(p, "duration", low=0.0, low_open=True)
    if p["keep_mcap"] and not p.get("mcap_dir"):
        raise ParamError("mcap_dir", "keep_mcap needs mcap_dir: the folder the recordings are kept in")
    return p, scenario, controller, duration


def validate_mission(params: Mapping) -> None:
    _mission_scenario(params)


def mission_stochastic(params: Mapping) -> bool:
    """A planned mission plans with the trial's seed; a spiral mission is deterministic
    (lockstep: the same inputs give bit-identical flights)."""
    try:
        return _mission_scenario(params)[1].plan is not None
    except ParamError:
        return True


def run_mission(params: Mapping, seed: int) -> dict:
    """One flight of the whole ROS graph through quad_bringup's mission API (its own leased
    ROS_DOMAIN_ID, loopback discovery); the MCAP is kept under ``mcap_dir`` (one folder per
    trial key) with ``keep_mcap``, else recorded to a temporary folder and dropped."""
    import shutil
    import tempfile

    from quad_bringup import mission

    p, scenario, controller, duration = _mission_scenario(params)
    digest = hashlib.sha256(repr((sorted(p.items()), int(seed))).encode()).hexdigest()[:16]
    if p["keep_mcap"]:
        out = Path(p["mcap_dir"]) / f"{scenario.name}-{controller}-{seed}-{digest}"
        if out.exists():
            shutil.rmtree(out)  # an earlier attempt of this very trial
        out.mkdir(parents=True)
        tmp = None
    else:
        tmp = tempfile.mkdtemp(prefix="quad_campaign_mission_")
        out = Path(tmp) / "flight"
        out.mkdir()
    # A Ray worker runs with SIGINT blocked, and the node processes the mission starts would
    # inherit that mask: they could not be stopped by SIGINT (each stop would wait for its
    # SIGTERM timeout). Unblock it for the flight.
    import signal

    mask = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        seed_arg = int(seed) if scenario.plan is not None else None
        result = mission.run(scenario, [controller], out, seed=seed_arg, duration=duration,
                             progress=False)[0]
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    metrics = {f"mae_{a}": float(v) for a, v in zip("xyz", result.mae)}
    metrics.update({f"max_{a}": float(v) for a, v in zip("xyz", result.max_error)})
    metrics.update(crashed=bool(result.crashed), sim_time=float(result.sim_time),
                   messages=int(sum(result.topics.values())) if result.topics else 0,
                   real_time_factor=float(result.real_time_factor),
                   mission_wall_time=float(result.wall_time),
                   recording=str(result.recording) if p["keep_mcap"] else "")
    return metrics


# --- registry, code version -------------------------------------------------------------------
KINDS: dict[str, TrialKind] = {
    "plan": TrialKind(
        name="plan", run=run_plan, validate=validate_plan, defaults=PLAN_DEFAULTS,
        metrics=PLAN_METRICS, num_cpus=1.0, packages=("quad_planner",),
        inputs=plan_inputs, warm_up=warm_up_plan,
        description="quad_planner.planning.plan() on a map: any algorithm, config field, budget"),
    "track": TrialKind(
        name="track", run=run_track, validate=validate_track, defaults=TRACK_DEFAULTS,
        metrics=TRACK_METRICS, num_cpus=1.0, packages=("quad_control", "quad_sim", "quad_planner"),
        stochastic=track_stochastic, inputs=track_inputs, warm_up=warm_up_track,
        metric_patterns=(r"pulse\d+_peak", r"pulse\d+_recovery", r"pulse\d+_mean_error"),
        description="closed-loop flight (quad_control.closed_loop.fly on the quad_sim plant core)"),
    "mission": TrialKind(
        name="mission", run=run_mission, validate=validate_mission, defaults=MISSION_DEFAULTS,
        metrics=MISSION_METRICS, num_cpus=2.0,
        packages=("quad_bringup", "quad_control", "quad_sim", "quad_planner", "quad_util"),
        stochastic=mission_stochastic,
        description="the whole ROS graph in separate processes (quad_bringup.mission.run)"),
}


def get_kind(name: str) -> TrialKind:
    """The trial kind ``name``; ValueError listing the valid ones."""
    if name not in KINDS:
        raise ValueError(f"unknown trial kind {name!r}; valid: {', '.join(KINDS)}")
    return KINDS[name]


def _package_files(package: str) -> tuple[Path, list[Path]]:
    """(root the paths are relative to, source and config files) of an importable package."""
    import importlib.util

    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise ValueError(f"package {package!r} not importable")
    pkg_dir = Path(list(spec.submodule_search_locations)[0]).resolve()
    files = sorted(pkg_dir.rglob("*.py"))
    # Package data that changes results (vehicle defaults, maps, controller defaults): the
    # source tree's config/ beside the package, or the installed share/<package>/config.
    config = pkg_dir.parent / "config"
    if not config.is_dir():
        for parent in pkg_dir.parents:
            cand = parent / "share" / package / "config"
            if cand.is_dir():
                config = cand
                break
    if config.is_dir():
        files += sorted(p for p in config.rglob("*") if p.is_file() and p.suffix in (".yaml", ".yml"))
    return pkg_dir.parent, [f for f in files if "__pycache__" not in f.parts]


@lru_cache(maxsize=16)
def code_version(kind: str) -> str:
    """Hash of the code a trial kind runs: every ``*.py`` file (and ``config/*.yaml``) of its
    packages plus this module, by path relative to its package and content (16 hex digits).

    Part of every trial key, so ``--resume`` re-runs trials whose code changed.
    """
    h = hashlib.sha256()
    here = Path(__file__).resolve()
    sources = [_package_files(p) for p in get_kind(kind).packages] + [(here.parents[1], [here])]
    for base, files in sources:
        for f in files:
            try:
                rel = f.relative_to(base)
            except ValueError:  # an installed share/<package>/config file
                rel = Path(f.parent.name) / f.name
            h.update(str(rel).encode())
            h.update(b"\0")
            h.update(f.read_bytes())
            h.update(b"\0")
    return h.hexdigest()[:16]


def inputs_digest(kind: str, params: Mapping) -> str:
    """Hash of the files a trial reads (map, scenario), so editing one re-runs its trials."""
    h = hashlib.sha256()
    for path in get_kind(kind).inputs(params):
        h.update(str(Path(path).name).encode())
        h.update(_file_digest(path).encode())
    return h.hexdigest()[:16]
