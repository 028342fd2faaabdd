"""Typed settings: dataclass fields that carry their unit, description, range or choices, and
when a change takes effect. Pure Python (no ROS), so the cores validate themselves with it.

    @dataclass(frozen=True)
    class Gains:
        kp: float = setting(2.0, 'position gain', '1/s^2', gt=0.0)
        mode: str = setting('fast', 'update mode', choices=('fast', 'exact'))
        rate_hz: float = setting(250.0, 'loop rate', 'Hz', ge=1.0, le=5000.0, change=READ_ONLY)

        def __post_init__(self):
            check_settings(self)          # every field against its own metadata

The same metadata is what ``quad_util.params`` turns into ROS parameter descriptors
(``ros2 param describe`` shows the range, the choices and read-only), so a core's limits and
its node's parameter ranges are one set of numbers.

``change`` says when a new value takes effect on a running node:
  ``LIVE``       at once (the node applies it at its next step);
  ``ON_RESET``   accepted now, applied at the next reset of the run (said in the description);
  ``READ_ONLY``  only at start-up (lockstep, rates, files): a set is refused.

``fold_case=True`` (string choices only) accepts a choice in any letter case, with blanks
around it, and keeps the choice itself: a registry name given as ``PSO`` is ``pso``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

LIVE = 'live'
ON_RESET = 'on_reset'
READ_ONLY = 'read_only'
CHANGES = (LIVE, ON_RESET, READ_ONLY)

#: Key of the Setting in a dataclass field's metadata.
METADATA_KEY = 'setting'


class SettingError(ValueError):
    """A value outside its setting's range or choices; the message names the setting."""


@dataclass(frozen=True)
class Setting:
    """What a field means and allows. Bounds: ``ge``/``le`` inclusive, ``gt``/``lt`` exclusive;
    ``length``: exact element count of an array value; ``items``: the element type of an
    array whose default is empty (ROS needs it to type the parameter); ``choices``: the allowed
    values; ``fold_case``: string choices match whatever their letter case and surrounding
    blanks, and the value kept is the choice itself (:meth:`canonical`)."""

    description: str
    unit: str = ''
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    choices: tuple = ()
    length: int | None = None
    change: str = LIVE
    items: type | None = None
    fold_case: bool = False

    def __post_init__(self) -> None:
        if self.change not in CHANGES:
            raise ValueError(f'change must be one of {CHANGES}, got {self.change!r}')
        if self.fold_case and not (self.choices and all(isinstance(c, str) and c == c.strip() for c in self.choices)):
            raise ValueError('fold_case needs string choices without surrounding blanks')
        if self.ge is not None and self.gt is not None or self.le is not None and self.lt is not None:
            raise ValueError('give at most one lower (ge or gt) and one upper (le or lt) bound')

    # --- bounds as a closed interval (what a ROS range can say) and the strict parts -------------
    @property
    def low(self) -> float:
        return self.ge if self.ge is not None else self.gt if self.gt is not None else -math.inf

    @property
    def high(self) -> float:
        return self.le if self.le is not None else self.lt if self.lt is not None else math.inf

    @property
    def bounded(self) -> bool:
        return math.isfinite(self.low) or math.isfinite(self.high)

    def canonical(self, value: Any) -> Any:
        """With ``fold_case``, the choice a string names in any letter case (``' PSO'`` -> ``'pso'``);
        otherwise, or when it names none, ``value`` itself."""
        if self.fold_case and isinstance(value, str):
            folded = value.strip().casefold()
            for choice in self.choices:
                if choice.casefold() == folded:
                    return choice
        return value

    def allowed(self) -> str:
        """The constraint in words: "one of 'a', 'b'", "> 0", "in [1.0, 5000.0]"."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices) + (' (in any letter case)' if self.fold_case
                                                                          else '')
        parts = []
        if self.gt is not None:
            parts.append(f'> {self.gt!r}')
        if self.lt is not None:
            parts.append(f'< {self.lt!r}')
        if parts and (self.ge is None and self.le is None):
            return ' and '.join(parts)
        lo = '(' if self.gt is not None else '['
        hi = ')' if self.lt is not None else ']'
        low = '-inf' if self.low == -math.inf else repr(self.low)
        high = 'inf' if self.high == math.inf else repr(self.high)
        return f'in {lo}{low}, {high}{hi}'

    def full_description(self) -> str:
        """Description with the unit and, unless live, when a change applies."""
        text = self.description + (f' [{self.unit}]' if self.unit and self.unit not in ('-', '1') else '')
        if self.change == ON_RESET:
            text += ' (a change applies at the next reset)'
        elif self.change == READ_ONLY:
            text += ' (read-only: set at start-up)'
        return text

    def check(self, name: str, value: Any) -> None:
        """Raise SettingError naming ``name`` unless ``value`` is allowed."""
        if self.choices:
            if self.canonical(value) not in self.choices:
                raise SettingError(f"{name} = {value!r} is invalid: allowed values are {self.allowed()}")
            return
        if self.length is not None and isinstance(value, (list, tuple)) and len(value) != self.length:
            raise SettingError(f'{name} = {_show(value)} must have {self.length} elements, got {len(value)}')
        for v in value if isinstance(value, (list, tuple)) else (value,):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            if not math.isfinite(v):
                raise SettingError(f'{name} = {_show(value)} is not finite')
            if (self.ge is not None and v < self.ge or self.gt is not None and v <= self.gt
                    or self.le is not None and v > self.le or self.lt is not None and v >= self.lt):
                raise SettingError(f'{name} = {_show(value)} is out of range: allowed {self.allowed()}')


def _show(value) -> str:
    return repr(list(value)) if isinstance(value, tuple) else repr(value)


def setting(default, description: str, unit: str = '', *, ge=None, gt=None, le=None, lt=None,
            choices=(), length=None, change: str = LIVE, items: type | None = None, fold_case: bool = False):
    """A dataclass field with its Setting (see the module docstring)."""
    spec = Setting(description, unit, ge, gt, le, lt, tuple(choices), length, change, items, fold_case)
    if isinstance(default, list):
        raise TypeError('use a tuple default for an array setting (dataclass fields must be immutable)')
    return dataclasses.field(default=default, metadata={METADATA_KEY: spec})


def settings_of(config_type) -> dict[str, Setting]:
    """{field name: Setting} of a dataclass (type or instance), in field order; fields without
    a Setting are left out."""
    return {f.name: f.metadata[METADATA_KEY] for f in dataclasses.fields(config_type)
            if METADATA_KEY in f.metadata}


def check_settings(config, prefix: str = '') -> None:
    """Check every field of ``config`` against its Setting; SettingError names the first bad one
    as ``<prefix><field>``. Cores call it first thing in ``__post_init__``. A ``fold_case`` field
    is set to its canonical choice first (``'PSO'`` is kept as ``'pso'``), frozen or not."""
    for name, spec in settings_of(config).items():
        value = getattr(config, name)
        canonical = spec.canonical(value)
        if canonical is not value:
            object.__setattr__(config, name, canonical)
        spec.check(prefix + name, canonical)


class Checked:
    """Mixin for a settings dataclass whose only rules are its fields' own: ``__post_init__``
    runs :func:`check_settings` (a subclass with cross-field rules calls it itself)."""

    def __post_init__(self) -> None:
        check_settings(self)
