"""The standard ``main`` of a quadstack node, and throttled warnings for its hot paths.

``run_node`` is the ros2/demos shape: shutdown on Ctrl-C or an external shutdown, a clear
fatal message and exit code 2 for an invalid configuration (``ParameterError``).
"""
from __future__ import annotations

import math
import time

from .params import ParameterError


def run_node(factory, name: str, args=None, executor_factory=None) -> None:
    """Create the node with `factory()` and spin it until Ctrl-C / shutdown.

    A ParameterError while creating it logs ``invalid configuration: ...`` and exits with 2.
    `executor_factory(node)` builds the executor (default: rclpy's single-threaded one). A node
    that hosts others in its process (the world node and its vehicles) lists them in
    ``node.hosted_nodes``: the executor spins them too, and they are destroyed with it.
    With ``QUADSTACK_PROFILE=<folder>`` the node samples where its CPU goes and writes the
    table there when it stops (quad_util.profiling).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from . import profiling

    rclpy.init(args=args)
    node = None
    sampler = None
    try:
        node = factory()
        executor = executor_factory(node) if executor_factory else SingleThreadedExecutor()
        for each in (node, *getattr(node, 'hosted_nodes', ())):
            executor.add_node(each)
        sampler = profiling.start_from_environment()
        executor.spin()
    except ParameterError as exc:
        rclpy.logging.get_logger(name).fatal(f'invalid configuration: {exc}')
        raise SystemExit(2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        profiling.finish(sampler, name)
        if node is not None:
            for each in (*getattr(node, 'hosted_nodes', ()), node):
                each.destroy_node()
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


def frame_prefix(namespace: str) -> str:
    """tf2 frame prefix of a node namespace (REP-105 names per vehicle): ``/`` -> ``''``,
    ``/uav1`` -> ``'uav1/'``, so the vehicle's body frame is ``uav1/base_link``."""
    stripped = namespace.strip('/')
    return f'{stripped}/' if stripped else ''
