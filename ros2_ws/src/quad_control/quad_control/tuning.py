"""The controller tuning's training set (``config/tuning_flights.yaml``), as data.

Every gain default of PID, LQR and LADRC was fitted by ``bench/bench_tracking.py --tune`` on
these flights only: the benchmark (the paper spiral with its pulses) and the campaigns' test
flights are never among them (``test/test_tuning_set.py`` checks it). The file's header says
what the flights span and why.

Each :class:`TrainingFlight` holds the parameters of one ``track`` trial of quad_campaign
(flat dotted keys, ``spiral.radius``; this module only reads them, the campaign's trial kind
flies them), its noise seed and its role: ``track`` flights make the cost (summed per-axis
MAE of the true position), ``step`` flights the step-response penalty. Pure (no ROS).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

import yaml

from quad_sim.paths import package_config_path

ROLES = ("track", "step")
TRAINING_SET_FILE = "tuning_flights.yaml"


@dataclass(frozen=True)
class TrainingFlight:
    """One training flight: ``name``, ``role`` (``track`` | ``step``), ``params`` (a flat
    ``track`` trial parameter mapping, SI units) and ``seed`` (its odometry noise)."""

    name: str
    role: str
    params: Mapping[str, Any]
    seed: int


@dataclass(frozen=True)
class TrainingSet:
    """The flights of :data:`TRAINING_SET_FILE` and the step-settling tolerance ``settle`` (m)."""

    flights: tuple
    settle: float
    source: str = ""

    @property
    def tracking(self) -> tuple:
        return tuple(f for f in self.flights if f.role == "track")

    @property
    def steps(self) -> tuple:
        return tuple(f for f in self.flights if f.role == "step")


def training_set_path() -> str:
    """Path of the packaged ``config/tuning_flights.yaml``."""
    return package_config_path(os.path.dirname(os.path.realpath(__file__)), TRAINING_SET_FILE)


def flatten(mapping: Mapping, prefix: str = "") -> dict:
    """Nested mappings as dotted keys (``{"spiral": {"radius": 3}}`` -> ``{"spiral.radius": 3}``);
    lists (waypoints, pulses) are values and stay whole."""
    out = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def load_training_set(path: str | os.PathLike | None = None) -> TrainingSet:
    """Read a training-set file (default: the packaged one); ValueError names the file and the
    entry at fault."""
    path = training_set_path() if path is None else os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, Mapping) or not isinstance(data.get("flights"), list) or not data["flights"]:
        raise ValueError(f"{path}: expected a mapping with a non-empty list 'flights'")
    unknown = sorted(set(data) - {"flights", "settle"})
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {unknown}; valid: flights, settle")
    settle = data.get("settle", 0.02)
    if isinstance(settle, bool) or not isinstance(settle, (int, float)) or not (math.isfinite(settle) and settle > 0):
        raise ValueError(f"{path}: settle: expected a positive number of metres, got {settle!r}")
    flights, names = [], set()
    for i, entry in enumerate(data["flights"]):
        where = f"{path}: flights[{i}]"
        if not isinstance(entry, Mapping) or set(entry) - {"name", "role", "seed", "params"}:
            raise ValueError(f"{where}: expected a mapping of name, role, seed, params")
        name, role, seed, params = (entry.get(k) for k in ("name", "role", "seed", "params"))
        if not isinstance(name, str) or not name or name in names:
            raise ValueError(f"{where}: name: expected a new non-empty name, got {name!r}")
        if role not in ROLES:
            raise ValueError(f"{where} ({name}): role: expected one of {', '.join(ROLES)}, got {role!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"{where} ({name}): seed: expected a whole number >= 0, got {seed!r}")
        if not isinstance(params, Mapping):
            raise ValueError(f"{where} ({name}): params: expected a mapping of track trial parameters")
        names.add(name)
        flights.append(TrainingFlight(name, role, flatten(params), seed))
    out = TrainingSet(tuple(flights), float(settle), path)
    if not out.tracking or not out.steps:
        raise ValueError(f"{path}: needs at least one flight of each role ({', '.join(ROLES)})")
    return out
