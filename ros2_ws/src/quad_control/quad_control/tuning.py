"""The controller tuning's training set (``config/tuning_flights.yaml``), as data.

Every gain default of PID, LQR and LADRC was fitted by ``bench/bench_tracking.py --tune`` on
these flights only: the benchmark (the paper spiral with its pulses) and the campaigns' test
flights are never among them (``test/test_tuning_set.py`` checks it). The file's header says
what the flights span and why.

Each :class:`TrainingFlight` holds the parameters of one ``track`` trial of quad_campaign
(flat dotted keys, ``spiral.radius``; this module only reads them, the campaign's trial kind
flies them), its noise seed and its role: ``track`` flights make the cost (summed per-axis
MAE of the true position), ``step`` flights the step-response penalty. Pure (no ROS).

The search also keeps every candidate inside what the control rate and the cascade can realise
(:func:`sampling_violations`): every closed-loop and observer pole of the linear channel
models at most :data:`MAX_POLE_DT` / dt rad/s, every measurement filter at or below Nyquist,
the attitude loop at least :data:`MIN_CASCADE_SEPARATION` times faster than the horizontal
position loop, every observer at least :data:`MIN_OBSERVER_SEPARATION` times faster than its
channel's loop.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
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


#: Largest |s| dt of any closed-loop or observer pole of a tuned channel: the control rate must
#: be at least 4 pi / 0.5 ~ 12.6 times every loop's bandwidth in Hz (the usual rule of thumb
#: for a sampled design to behave like its continuous model is 10-30 times). Beyond it the
#: discrete loops no longer follow the continuous designs the options and tests assume (the
#: forward-Euler ESO diverges at omega_o dt = 2; the search over the training set without this
#: bound drove LADRC's omega_o_rp to 671 rad/s = 2.7 / dt).
MAX_POLE_DT = 0.5


def channel_gains(controller) -> dict:
    """(kp, kd, ki) per channel (``xy``, ``z``, ``rp``, ``yaw``) of a PID or LQR controller:
    each channel is a double integrator closed by a = kp e + ki int(e) - kd rate (position loops
    in 1/s^2, 1/s, 1/s^3 on metres, attitude loops the same on radians), so its closed-loop
    poles are the roots of s^3 + kd s^2 + kp s + ki. LQR's come from its cascade realisation
    (``position_gains``, ``attitude_gains``)."""
    c = controller.config
    if controller.name == "pid":
        return {"xy": (c.kp_xy, c.kd_xy, c.ki_xy), "z": (c.kp_z, c.kd_z, c.ki_z),
                "rp": (c.kp_rp, c.kd_rp, c.ki_rp), "yaw": (c.kp_yaw, c.kd_yaw, c.ki_yaw)}
    if controller.name == "lqr":
        pos, att = controller.position_gains, controller.attitude_gains
        return {"xy": tuple(pos[0]), "z": tuple(pos[2]), "rp": tuple(att[0]), "yaw": tuple(att[2])}
    raise ValueError(f"channel_gains: no (kp, kd, ki) channels in controller {controller.name!r}")


def loop_rates(controller) -> dict:
    """Largest pole magnitude (rad/s) of each linear channel model of ``controller``: for PID and
    LQR the roots of :func:`channel_gains`' polynomials; for LADRC the controller bandwidths
    ``omega_c_*`` (double pole at -omega_c) and observer bandwidths ``omega_o_*`` (every ESO pole
    at -omega_o)."""
    c = controller.config
    if controller.name == "ladrc":
        return {f"{kind}_{axis}": float(getattr(c, f"omega_{kind[0]}_{axis}"))
                for kind in ("controller", "observer") for axis in ("xy", "z", "rp", "yaw")}
    return {axis: float(np.abs(np.roots([1.0, kd, kp, ki])).max())
            for axis, (kp, kd, ki) in channel_gains(controller).items()}


def filter_cutoffs(controller) -> dict:
    """Cutoffs (Hz) of the measurement low-pass filters of ``controller`` that are on (> 0)."""
    c = controller.config
    names = {"pid": ("d_cutoff_pos_hz", "d_cutoff_att_hz"),
             "lqr": ("rate_cutoff_pos_hz", "rate_cutoff_att_hz")}.get(controller.name, ())
    return {n: float(getattr(c, n)) for n in names if getattr(c, n) > 0.0}


#: Smallest ratio of the attitude (roll/pitch) loop's rate to the horizontal position loop's
#: (:func:`loop_rates`, fastest pole of each): the cascade treats the attitude as reached when
#: the position law asks for it, which holds only if the inner loop is several times faster
#: (the usual design rule is 3-5). Closer, the loops couple: the unconstrained search's PID
#: (13.5 vs 16.5 rad/s) limit-cycled at 2 cm in hover, and a LADRC with omega_c_xy 6.4 against
#: omega_c_rp 14.9 rad/s did the same once its nonlinear feedback (``nlsef_enabled``) slowed the
#: attitude loop for large errors.
MIN_CASCADE_SEPARATION = 3.0


#: Smallest ratio of an extended state observer's bandwidth to the bandwidth of the loop it
#: serves (LADRC's ``omega_o_*`` against ``omega_c_*``, per channel). The loop acts on the
#: observer's estimates, so they must settle faster than the loop moves: the usual ADRC rule is
#: omega_o = 3-10 omega_c. With omega_o_yaw 12.5 against omega_c_yaw 12.1 rad/s the yaw loop
#: went unstable once the tracking differentiator (``td_enabled``) added its lag. PID and LQR
#: have no observers; their measurement filters are checked against Nyquist only.
MIN_OBSERVER_SEPARATION = 3.0


def _cascade_rates(controller) -> tuple:
    rates = loop_rates(controller)
    if controller.name == "ladrc":
        return rates["controller_xy"], rates["controller_rp"]
    return rates["xy"], rates["rp"]


def sampling_violations(controller, max_pole_dt: float = MAX_POLE_DT,
                        min_separation: float = MIN_CASCADE_SEPARATION,
                        min_observer_separation: float = MIN_OBSERVER_SEPARATION) -> list:
    """What ``controller`` asks of its control rate and cascade that they cannot give, as
    messages (empty: none): a channel pole beyond ``max_pole_dt`` / dt (:func:`loop_rates`), a
    filter cutoff above Nyquist (a "filter" there is no filter at this rate;
    :func:`filter_cutoffs`), an attitude loop less than ``min_separation`` times faster than the
    horizontal position loop it serves, an observer less than ``min_observer_separation`` times
    faster than its channel's loop."""
    dt = 1.0 / controller.rate_hz
    out = [f"{name}: pole {rate:.4g} rad/s, |s| dt = {rate * dt:.3g} > {max_pole_dt:g}"
           for name, rate in loop_rates(controller).items() if rate * dt > max_pole_dt]
    nyquist = 0.5 * controller.rate_hz
    out += [f"{name}: {hz:.4g} Hz above Nyquist ({nyquist:g} Hz)"
            for name, hz in filter_cutoffs(controller).items() if hz > nyquist]
    outer, inner = _cascade_rates(controller)
    if inner < min_separation * outer:
        out.append(f"cascade: attitude loop {inner:.4g} rad/s is less than {min_separation:g} x the "
                   f"horizontal position loop's {outer:.4g} rad/s")
    if controller.name == "ladrc":
        rates = loop_rates(controller)
        for axis in ("xy", "z", "rp", "yaw"):
            loop, observer = rates[f"controller_{axis}"], rates[f"observer_{axis}"]
            if observer < min_observer_separation * loop:
                out.append(f"observer_{axis}: {observer:.4g} rad/s is less than "
                           f"{min_observer_separation:g} x its loop's {loop:.4g} rad/s")
    return out
