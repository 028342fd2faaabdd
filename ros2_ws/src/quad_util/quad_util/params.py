"""The ROS side shared by the quadstack nodes (plant, controller, planner).

``run_node`` is their standard ``main`` (ros2/demos shape: shutdown on Ctrl-C or an external
shutdown, a clear fatal message and exit code 2 for an invalid configuration).
``HotPathExecutor`` serves a lockstep loop's hot subscriptions without the executor's
per-message overhead; ``read_raw`` reads their raw messages (``quad_sim.cdr``).

Parameters are declared once, from a table, with descriptions and ranges. Each entry gives the name, the
default, a description with units, and an optional numeric range or list of choices. Ranges
go into the ParameterDescriptor (so `ros2 param describe` shows them and later sets are
checked by rclpy) and are also checked at start-up, where an invalid value raises
``ParameterError`` naming the parameter and its allowed range instead of a bare rclpy error.

Dataclass configs of the pure cores become parameter tables with ``dataclass_params``, so
gains are declared from the very fields the core reads (``ladrc.omega_o`` ...).
"""
from __future__ import annotations

import dataclasses
import math
import time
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
        values = value if isinstance(value, (list, tuple)) else [value]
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


def run_node(factory, name: str, args=None, executor_factory=None) -> None:
    """Create the node with `factory()` and spin it until Ctrl-C / shutdown.

    A ParameterError while creating it logs ``invalid configuration: ...`` and exits with 2.
    `executor_factory(node)` builds the executor (default: rclpy's single-threaded one).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = executor_factory(node) if executor_factory else SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except ParameterError as exc:
        rclpy.logging.get_logger(name).fatal(f'invalid configuration: {exc}')
        raise SystemExit(2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


class ThrottledWarning:
    """A logger's warnings at most once per ``period`` s of wall time for each kind of reason."""

    def __init__(self, logger, period: float = 2.0):
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}

    def __call__(self, kind: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last.get(kind, -math.inf) > self._period:
            self._last[kind] = now
            self._logger.warn(text)


def read_raw(data: bytes, reader, msg_type, fields):
    """``reader(data)`` (a ``quad_sim.cdr`` reader), or for bytes it does not read (another
    encapsulation) ``fields(msg)`` of the message rclpy deserialises. Malformed data raises."""
    values = reader(data)
    if values is None:
        from rclpy.serialization import deserialize_message

        values = fields(deserialize_message(data, msg_type))
    return values


class HotPathExecutor:
    """A single-threaded executor with a fast lane for the subscriptions that carry the load.

    A lockstep step is a round trip between two processes, and rclpy's executor spends more
    time rebuilding its wait set over every timer, service, event handler and parameter
    service than the plant or the controller spends computing (a recorder with a dozen
    subscriptions spends three quarters of its time there). This waits on the hot
    subscriptions alone (the pattern of ``rclpy.wait_for_message``), takes their messages and
    runs their callbacks directly, and gives every other entity (timers, services,
    parameters, other subscriptions) an ordinary ``spin_once`` at least every
    ``service_period`` seconds (services and parameter calls answer within that) and whenever
    the hot lane is idle. Callbacks run on this one thread, so the node sees the same
    semantics.

    ``hot`` is one subscription, a list of them, or a function returning the current list
    (for a node that subscribes as it discovers topics).
    """

    def __init__(self, hot, service_period: float = 0.05, context=None):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.impl.implementation_singleton import rclpy_implementation
        from rclpy.subscription import Subscription

        self._rclpy = rclpy_implementation
        if callable(hot):
            self._subscriptions = hot
        else:
            fixed = list(hot) if isinstance(hot, (list, tuple)) else [hot]
            self._subscriptions = lambda: fixed
        self._inner = SingleThreadedExecutor(context=context)
        self._period = service_period
        self._context = self._inner.context
        self._with_info = Subscription.CallbackType.WithMessageInfo
        self._wait_set = None
        self._wait_size = -1

    def add_node(self, node) -> bool:
        return self._inner.add_node(node)

    def _take_hot(self, timeout_ns: int) -> bool:
        subs = self._subscriptions()
        if not subs:
            return False
        if len(subs) != self._wait_size:
            self._wait_set = self._rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, self._context.handle)
            self._wait_size = len(subs)
        ws = self._wait_set
        ws.clear_entities()
        for sub in subs:
            with sub.handle:
                ws.add_subscription(sub.handle)
        ws.wait(timeout_ns)
        took = False
        for i, sub in enumerate(subs):
            if not ws.is_ready('subscription', i):
                continue
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                took = True
                if sub._callback_type is self._with_info:
                    sub.callback(*taken)
                else:
                    sub.callback(taken[0])
        return took

    def spin_once(self, timeout_sec: float | None = None) -> None:
        deadline = time.monotonic() + self._period
        try:
            while self._context.ok():
                remaining = deadline - time.monotonic()
                if remaining <= 0.0 or not self._take_hot(int(remaining * 1e9)):
                    break
        except Exception:
            # Ctrl-C shuts the context down from rclpy's signal handler, possibly while a
            # callback is publishing: that is a shutdown, not a failure of the node.
            if self._context.ok():
                raise
            from rclpy.executors import ExternalShutdownException

            raise ExternalShutdownException() from None
        if self._context.ok():
            # Nothing hot yet (a recorder before discovery): let the timers and services run.
            self._inner.spin_once(timeout_sec=0.0 if self._subscriptions() else self._period)

    def spin(self) -> None:
        while self._context.ok():
            self.spin_once()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        return self._inner.shutdown(timeout_sec)
