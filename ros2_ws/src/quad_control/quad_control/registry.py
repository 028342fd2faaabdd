"""Controllers by name, and the table their ROS parameters are declared from.

    controller = make_controller("ladrc", vehicle, rate_hz=250.0, config={"omega_o_rp": 60.0})

Parameter keys are ``<name>.<config field>`` (e.g. ``pid.kp_xy``, ``ladrc.omega_o_rp``); the
defaults shipped in ``config/controllers.yaml`` are the config dataclasses' defaults.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from quad_util.config import settings_of

from .base import DEFAULT_RATE_HZ, config_from
from .ladrc import LADRCController
from .lqr import LQRController
from .pid import PIDController

#: name -> controller class
CONTROLLERS = {"pid": PIDController, "lqr": LQRController, "ladrc": LADRCController}

#: name -> config dataclass
CONFIGS = {name: cls.config_class for name, cls in CONTROLLERS.items()}


def _check_name(name: str) -> str:
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; valid: {sorted(CONTROLLERS)}")
    return name


def make_controller(name: str, vehicle, rate_hz: float = DEFAULT_RATE_HZ, config=None):
    """Build controller ``name`` ("pid", "lqr" or "ladrc").

    Args:
        vehicle: ``quad_sim.vehicle.VehicleParams``; only its nominal values are used.
        rate_hz: control rate, Hz; the discretisations assume an update every 1/rate_hz s.
        config: None (defaults), the controller's config dataclass, or a dict of overrides
            keyed by config field (unknown keys raise ValueError listing the valid ones).
    """
    _check_name(name)
    return CONTROLLERS[name](vehicle, config_from(CONFIGS[name], config), rate_hz)


@dataclass(frozen=True)
class ParameterSpec:
    """One ROS parameter: ``key`` = "<controller>.<field>", default value, unit, description."""

    key: str
    field: str
    default: object
    unit: str
    description: str


def parameter_table(name: str) -> list[ParameterSpec]:
    """Every config field of controller ``name`` as a :class:`ParameterSpec`, in field order."""
    _check_name(name)
    defaults = CONFIGS[name]()
    return [ParameterSpec(key=f"{name}.{field}", field=field, default=getattr(defaults, field),
                          unit=spec.unit, description=spec.description)
            for field, spec in settings_of(CONFIGS[name]).items()]


def config_from_parameters(name: str, parameters: dict):
    """Config of controller ``name`` from a mapping of ``"<name>.<field>"`` (or bare field) keys.

    Keys of other controllers (``"pid.*"`` when building "lqr") are ignored so a node can pass
    all its parameters; unknown fields of this controller raise ValueError.
    """
    _check_name(name)
    prefix = name + "."
    overrides = {}
    for key, value in parameters.items():
        if key.startswith(prefix):
            overrides[key[len(prefix):]] = value
        elif "." not in key:
            overrides[key] = value
    return config_from(CONFIGS[name], overrides)


def parse_switch_schedule(text: str) -> tuple[tuple[float, str], ...]:
    """A controller switch schedule: ``'8.0:lqr, 16.0:pid'`` -> ((8.0, 'lqr'), (16.0, 'pid')),
    times in s of simulated time (finite, >= 0, increasing), controllers by name. ValueError
    says which entry is wrong and why."""
    entries: list[tuple[float, str]] = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        when, sep, kind = item.partition(":")
        kind = kind.strip()
        try:
            t = float(when)
        except ValueError:
            raise ValueError(f"switch_schedule entry {item!r}: expected 'time:controller', the time in s") \
                from None
        if not sep or kind not in CONTROLLERS:
            raise ValueError(f"switch_schedule entry {item!r}: the controller must be one of "
                             f"{', '.join(sorted(CONTROLLERS))}")
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"switch_schedule entry {item!r}: the time must be finite and >= 0 s")
        if entries and t <= entries[-1][0]:
            raise ValueError(f"switch_schedule entry {item!r}: times must increase")
        entries.append((t, kind))
    return tuple(entries)


def format_switch_schedule(entries) -> str:
    """The text :func:`parse_switch_schedule` reads back for ((time s, controller), ...)."""
    return ", ".join(f"{float(t)!r}:{kind}" for t, kind in entries)


def default_parameters_yaml(node_name: str = "controller") -> str:
    """Text of ``config/controllers.yaml``: every controller's defaults as a ROS 2 params file."""
    lines = ["# Default gains of the quad_control controllers (ROS 2 parameters file).",
             "# Generated from the config dataclasses by quad_control.registry."
             "default_parameters_yaml();",
             "# keys are <controller>.<field>; units after each value. The node uses the",
             "# block of the controller selected by its `controller_type` parameter.",
             f"{node_name}:", "  ros__parameters:"]
    for name in CONTROLLERS:
        for spec in parameter_table(name):
            value = spec.default
            if isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, str):
                text = f'"{value}"'
            else:
                text = repr(float(value))
            comment = (f"{spec.unit}, {spec.description}" if spec.unit not in ("", "-")
                       else spec.description)
            lines.append(f"    {spec.key}: {text}  # {comment}")
    return "\n".join(lines) + "\n"
