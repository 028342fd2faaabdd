"""Parameters declared once, from a table, with descriptions and ranges.

Each entry gives the name, the default, a description with units, and an optional numeric range
or list of choices. Ranges go into the ParameterDescriptor (so `ros2 param describe` shows them
and later sets are checked by rclpy) and are also checked at start-up, where an invalid value
raises ``ParameterError`` naming the parameter and its allowed range instead of a bare rclpy
error.

Dataclass configs of the pure cores become parameter tables with ``dataclass_params``, so
gains are declared from the very fields the core reads (``ladrc.omega_o`` ...).
"""
from __future__ import annotations

import dataclasses
import array
import math
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult


class ParameterError(ValueError):
    """A parameter value outside its declared range or choices."""


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple = ()
    read_only: bool = False

    def allowed(self) -> str:
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        lo = '-inf' if self.min is None else repr(self.min)
        hi = 'inf' if self.max is None else repr(self.max)
        return f'in [{lo}, {hi}]'

    def check(self, value) -> None:
        if self.choices and value not in self.choices:
            raise ParameterError(f"parameter '{self.name}' = {value!r} is invalid: allowed values are "
                                 f"{self.allowed()}")
        # rclpy hands array parameters over as array.array, not lists: check their elements too.
        values = list(value) if isinstance(value, (list, tuple, array.array)) else [value]
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(f"parameter '{self.name}' = {value!r} is not finite")
            if (self.min is not None and v < self.min) or (self.max is not None and v > self.max):
                raise ParameterError(f"parameter '{self.name}' = {value!r} is out of range: allowed "
                                     f"{self.allowed()}")

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices:
            d.additional_constraints = 'one of: ' + ', '.join(str(c) for c in self.choices)
        scalar = self.default
        if isinstance(scalar, bool) or (self.min is None and self.max is None):
            return d
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        if isinstance(scalar, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        elif isinstance(scalar, int):
            int_lo = -(2 ** 62) if lo == -math.inf else int(lo)
            int_hi = 2 ** 62 if hi == math.inf else int(hi)
            d.integer_range = [IntegerRange(from_value=int_lo, to_value=int_hi, step=1)]
        else:
            d.additional_constraints = f'each element {self.allowed()}'
        return d


def declare(node, table: list[Param]) -> dict[str, Any]:
    """Declare every parameter of `table` on `node`; return {name: value} after overrides.

    Raises ParameterError for a start-up value outside its range/choices. Later
    `ros2 param set` calls are validated by the same rules (the set is refused with the reason).
    """
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    by_name = {p.name: p for p in table}
    values = {}
    for p in table:
        try:
            value = node.declare_parameter(p.name, p.default, p.descriptor()).value
        except InvalidParameterValueException:
            raise ParameterError(f"parameter '{p.name}' is out of range: allowed {p.allowed()}") from None
        except InvalidParameterTypeException as exc:
            raise ParameterError(f"parameter '{p.name}' has the wrong type ({exc}); its default is "
                                 f"{p.default!r}") from None
        p.check(value)
        values[p.name] = value

    def validate(params) -> SetParametersResult:
        for param in params:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            if spec.read_only:
                return SetParametersResult(successful=False, reason=f"parameter '{param.name}' is read-only")
            try:
                spec.check(param.value)
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    return values


def dataclass_params(prefix: str, config, ranges: dict[str, tuple] | None = None,
                     descriptions: dict[str, str] | None = None) -> list[Param]:
    """Parameters `<prefix>.<field>` for every scalar/sequence field of a config dataclass.

    `ranges` maps field names to (min, max); `descriptions` to text (the field's name otherwise).
    Tuples become lists (ROS array parameters); None-valued fields are skipped.
    """
    ranges = ranges or {}
    descriptions = descriptions or {}
    out = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if value is None or dataclasses.is_dataclass(value):
            continue
        if isinstance(value, tuple):
            value = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in value]
        lo, hi = ranges.get(f.name, (None, None))
        out.append(Param(f'{prefix}.{f.name}', value, descriptions.get(f.name, f.name.replace('_', ' ')),
                         min=lo, max=hi))
    return out


def dataclass_from_params(config_type, prefix: str, values: dict[str, Any], base=None):
    """Build `config_type` from declared values `<prefix>.<field>` (lists back to tuples)."""
    base = config_type() if base is None else base
    changes = {}
    for f in dataclasses.fields(config_type):
        key = f'{prefix}.{f.name}'
        if key in values:
            v = values[key]
            changes[f.name] = tuple(v) if isinstance(v, list) else v
    return dataclasses.replace(base, **changes)
