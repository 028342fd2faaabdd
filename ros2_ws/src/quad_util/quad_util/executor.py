"""An executor for a lockstep loop: the hot subscriptions without the executor's overhead."""
from __future__ import annotations

import time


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
