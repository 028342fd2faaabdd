"""A node's config dataclasses as ROS 2 parameters: declared with full descriptors, validated
on every set by the same checks and messages as at start-up, applied live through a hook.

    class PlantNode(Node):
        def __init__(self):
            super().__init__('plant')
            self.params = LiveParameters(self, {'': PlantParameters}, validate=self._check,
                                         apply=self._apply)
            self.config = self.params['']          # a PlantParameters instance

The fields' ``quad_util.config.Setting`` metadata become the ParameterDescriptor
(``ros2 param describe``): description with unit, ``floating_point_range``/``integer_range``
for the bounds, ``additional_constraints`` for choices, strict bounds and array lengths,
``read_only`` for READ_ONLY settings. Groups: prefix ``''`` declares ``<field>``, prefix
``'ladrc'`` declares ``ladrc.<field>`` (the way ros2_controllers namespaces plug-in gains).

One validation path, at start-up and for every later set:
  1. rclpy applies the descriptor (type, closed range, read-only) and answers with its reason;
  2. each changed field is checked against its Setting, under its parameter name;
  3. the group's dataclass is rebuilt (its ``__post_init__``: cross-field rules), errors
     prefixed with the group (``ladrc: ...``);
  4. the node's ``validate(candidates)`` hook (e.g. a file that must load, a controller that
     must build) raises ValueError to refuse.
A start-up failure raises ParameterError with the same reason text a refused
``ros2 param set`` returns. An accepted set calls ``apply(changes)`` from rclpy's post-set
hook with the new configs; the node caches what its hot path needs (no parameter lookups
there).
"""
from __future__ import annotations

import array
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult

from .config import READ_ONLY, Setting, SettingError, settings_of

# rcl's integer parameters are int64; a bound-less side of a ranged integer ends here.
_INT_LIMIT = 2 ** 63 - 1


def _declare_empty_array(node, name: str, spec: Setting, full: ParameterDescriptor):
    """Declare an array parameter whose default is empty: rclpy infers no element type from
    ``[]``, so declare it typed, give it the empty value unless overridden, then apply the full
    descriptor (read-only last, or the value could not be set)."""
    from rclpy.parameter import Parameter

    kind = {str: Parameter.Type.STRING_ARRAY, float: Parameter.Type.DOUBLE_ARRAY,
            int: Parameter.Type.INTEGER_ARRAY, bool: Parameter.Type.BOOL_ARRAY}[spec.items]
    open_descriptor = ParameterDescriptor(description=full.description,
                                          additional_constraints=full.additional_constraints)
    value = node.declare_parameter(name, kind, open_descriptor).value
    if value is None:
        node.set_parameters([Parameter(name, kind, [])])
        value = []
    full.type = kind.value
    node.set_descriptor(name, full)
    return value


def _declare_canonical(node, name: str, spec: Setting, default: Any):
    """Declare a ``fold_case`` parameter and keep the canonical choice as its value: a start-up
    override ``PSO`` is shown as ``pso`` by ``ros2 param get``. (Declaring applies no pre-set
    callback, so the value is set once more; a read-only one gets its read-only flag after that.)"""
    from rclpy.parameter import Parameter

    full = descriptor(spec, default)
    writable = descriptor(spec, default)      # rclpy keeps the object it is given: a separate one
    writable.read_only = False
    value = node.declare_parameter(name, default, writable).value
    canonical = spec.canonical(value)
    if canonical != value:
        node.set_parameters([Parameter(name, Parameter.Type.STRING, canonical)])
        value = canonical
    if full.read_only:
        full.type = writable.type
        node.set_descriptor(name, full)
    return value


class ParameterError(ValueError):
    """An invalid start-up configuration; the message is the reason a set would be refused with."""


def descriptor(spec: Setting, default: Any) -> ParameterDescriptor:
    """The ParameterDescriptor of one setting (``name`` is filled in by rclpy)."""
    d = ParameterDescriptor(description=spec.full_description(), read_only=spec.change == READ_ONLY)
    constraints = []
    if spec.choices:
        constraints.append('one of: ' + ', '.join(str(c) for c in spec.choices)
                           + (' (any letter case; the value kept is the name as listed)' if spec.fold_case else ''))
    elif spec.gt is not None or spec.lt is not None:
        constraints.append(spec.allowed())
    scalar = default[0] if isinstance(default, (list, tuple)) and default else default
    if isinstance(default, (list, tuple)):
        if spec.length is not None:
            constraints.append(f'exactly {spec.length} elements')
        if spec.bounded:
            constraints.append(f'each element {spec.allowed()}')
    elif spec.bounded and not isinstance(scalar, bool):
        if isinstance(scalar, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                         to_value=float(spec.high), step=0.0)]
        elif isinstance(scalar, int):
            low = -_INT_LIMIT if spec.low == -math.inf else math.ceil(spec.low)
            high = _INT_LIMIT if spec.high == math.inf else math.floor(spec.high)
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    d.additional_constraints = '; '.join(constraints)
    return d


def to_parameter_value(value: Any) -> Any:
    """A field value as rclpy takes it: tuples become lists of floats/ints/strings."""
    if isinstance(value, tuple):
        if not value:
            raise TypeError('an empty array has no ROS parameter type; give the setting a non-empty default')
        return [float(v) if isinstance(v, float) else v for v in value]
    return value


def to_field_value(value: Any) -> Any:
    # rclpy hands array parameters over as lists or as array.array (a set through the
    # SetParameters service): both become tuples, so every element is range-checked.
    return tuple(value) if isinstance(value, (list, array.array)) else value


@dataclass(frozen=True)
class Change:
    """An accepted set: the group's config before and after, and the fields that changed."""

    prefix: str
    old: Any
    new: Any
    fields: tuple[str, ...]


class LiveParameters:
    """The config dataclasses of a node, declared as parameters and kept in step with them.

    Args:
        node: the rclpy Node.
        groups: {prefix: config dataclass type}; ``''`` for the node's own settings.
        validate: ``validate(candidates)`` with {prefix: config} after a proposed change
            (every group, changed or not); raise ValueError to refuse with its message.
        apply: ``apply(changes)`` with the list of :class:`Change` after a set was accepted.

    Raises ParameterError at construction for an invalid start-up configuration.
    """

    def __init__(self, node, groups: dict[str, type], validate: Callable[[dict], None] | None = None,
                 apply: Callable[[list[Change]], None] | None = None):
        from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

        self._node = node
        self._validate = validate
        self._apply = apply
        self._fields: dict[str, tuple[str, str, Setting]] = {}   # parameter name -> (prefix, field, spec)
        self._quiet = False
        self._accepted: list[Change] = []
        values: dict[str, dict[str, Any]] = {}
        for prefix, config_type in groups.items():
            defaults = config_type()
            values[prefix] = {}
            for field, spec in settings_of(config_type).items():
                name = f'{prefix}.{field}' if prefix else field
                self._fields[name] = (prefix, field, spec)
                default = getattr(defaults, field)
                try:
                    if default == () and spec.items is not None:
                        value = _declare_empty_array(node, name, spec, descriptor(spec, default))
                    elif spec.fold_case:
                        value = _declare_canonical(node, name, spec, default)
                    else:
                        default = to_parameter_value(default)
                        value = node.declare_parameter(name, default, descriptor(spec, default)).value
                except InvalidParameterValueException as exc:
                    # rclpy's own reason: the text a later `ros2 param set` of this value gets.
                    # (rclpy words it "Invalid parameter value (v) for parameter. Reason: R: name".)
                    reason = exc.args[0].split('Reason: ', 1)[-1]
                    raise ParameterError(reason.removesuffix(f': {name}')) from None
                except InvalidParameterTypeException as exc:
                    raise ParameterError(exc.args[0].removesuffix(f': {name}')) from None
                values[prefix][field] = to_field_value(value)
        self.configs: dict[str, Any] = {}
        for prefix, config_type in groups.items():
            try:
                self.configs[prefix] = self._build(prefix, config_type(), values[prefix])
            except ValueError as exc:
                raise ParameterError(str(exc)) from None
        if validate is not None:
            try:
                validate(dict(self.configs))
            except ValueError as exc:
                raise ParameterError(str(exc)) from None
        if any(spec.fold_case for _, _, spec in self._fields.values()):
            # Before validation: a set of 'PSO' is stored, echoed and reported as 'pso'. (rclpy
            # joins the lists of several pre-set callbacks, so a node registers no other.)
            node.add_pre_set_parameters_callback(self._canonical_parameters)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_post_set)

    def __getitem__(self, prefix: str):
        return self.configs[prefix]

    def _build(self, prefix: str, base, fields: dict[str, Any]):
        """``base`` with ``fields`` replaced; ValueError with the reason a set is refused with."""
        for field, value in fields.items():
            name = f'{prefix}.{field}' if prefix else field
            self._fields[name][2].check(name, value)
        try:
            return dataclasses.replace(base, **fields)
        except SettingError as exc:
            raise ValueError(f'{prefix}.{exc}' if prefix else str(exc)) from None
        except ValueError as exc:
            raise ValueError(f'{prefix}: {exc}' if prefix else str(exc)) from None

    def _canonical_parameters(self, parameters):
        """The parameters of a set with every ``fold_case`` value replaced by the choice it names."""
        from rclpy.parameter import Parameter

        out = []
        for p in parameters:
            spec = self._fields.get(p.name, (None, None, None))[2]
            if spec is not None and spec.fold_case and isinstance(p.value, str) and spec.canonical(p.value) != p.value:
                p = Parameter(p.name, Parameter.Type.STRING, spec.canonical(p.value))
            out.append(p)
        return out

    def _on_set(self, parameters) -> SetParametersResult:
        self._accepted = []
        if self._quiet:
            return SetParametersResult(successful=True)
        by_group: dict[str, dict[str, Any]] = {}
        for p in parameters:
            if p.name in self._fields:
                prefix, field, _ = self._fields[p.name]
                by_group.setdefault(prefix, {})[field] = to_field_value(p.value)
        if not by_group:
            return SetParametersResult(successful=True)
        candidates = dict(self.configs)
        changes = []
        try:
            for prefix, fields in by_group.items():
                old = self.configs[prefix]
                candidates[prefix] = new = self._build(prefix, old, fields)
                changed = tuple(f for f in fields if getattr(old, f) != getattr(new, f))
                changes.append(Change(prefix, old, new, changed))
            if self._validate is not None:
                self._validate(candidates)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._accepted = changes
        return SetParametersResult(successful=True)

    def _on_post_set(self, parameters) -> None:
        changes, self._accepted = self._accepted, []
        if self._quiet or not changes:
            return
        for change in changes:
            self.configs[change.prefix] = change.new
        if self._apply is not None:
            self._apply([c for c in changes if c.fields])

    def record(self, name: str, value: Any) -> None:
        """Show a value the node chose itself (e.g. a scheduled controller switch) as the
        parameter's value, without validating or applying it again."""
        from rclpy.parameter import Parameter

        prefix, field, _ = self._fields[name]
        self._quiet = True
        try:
            self._node.set_parameters([Parameter(name, value=to_parameter_value(value))])
        finally:
            self._quiet = False
        self.configs[prefix] = dataclasses.replace(self.configs[prefix], **{field: to_field_value(value)})
