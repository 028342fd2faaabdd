"""An executor for a lockstep loop: the hot subscriptions without the executor's overhead."""
from __future__ import annotations

import time

BATCH_TAKES = 10_000   # messages taken per subscription and wake-up in batch mode, at most


class HotPathExecutor:
    """A single-threaded executor with a fast lane for the subscriptions that carry the load.

    A lockstep step is a round trip between two processes, and rclpy's executor spends more
    time rebuilding its wait set over every timer, service, event handler and parameter
    service than the plant or the controller spends computing (a recorder with a dozen
    subscriptions spends three quarters of its time there). This waits on the hot
    subscriptions alone (the pattern of ``rclpy.wait_for_message``), takes their messages and
    runs their callbacks directly, and gives every other entity (timers, services,
    parameters, other subscriptions) their turn at least every ``service_period`` seconds
    (services and parameter calls answer within that) and whenever the hot lane is idle:
    every entity ready at that moment runs (up to ``other_per_turn``), so a latched path or a
    burst of parameter calls is not starved by the timers. Callbacks run on this one thread,
    so the node sees the same semantics.

    A take that fails in the middleware (rclpy raises) is logged at most every 2 s and the
    loop goes on; what callbacks raise propagates as with rclpy's executors (the nodes turn
    malformed payloads into counted rejections, quad_util.cdr.MalformedMessage).

    ``hot`` is one subscription, a list of them, or a function returning the current list
    (for a node that subscribes as it discovers topics).

    ``batch_period`` (s, default 0: wake at every message) spaces the hot lane's wake-ups at
    least that far apart, for a consumer that is not on the loop's critical path (the
    recorder): each wake-up then takes everything queued on every ready subscription (up to
    ``BATCH_TAKES`` each) instead of waking at every message and competing with the lockstep
    pair for the cores at each step; the DDS reader queues keep receiving meanwhile, so size
    their depth for ``batch_period`` times the message rate.
    """

    def __init__(self, hot, service_period: float = 0.05, context=None, other_per_turn: int = 16,
                 batch_period: float = 0.0):
        from rclpy.executors import SingleThreadedExecutor, TimeoutException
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
        self._other_per_turn = other_per_turn
        self._timeout_exception = TimeoutException
        self._batch_period = batch_period
        self._takes_per_wake = BATCH_TAKES if batch_period > 0.0 else 1
        self._last_wake = -1e9
        self.failed_takes = 0
        self._last_take_warning = -1e9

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
            # One message per wake-up on the loop; in batch mode, what the queue holds.
            for _ in range(self._takes_per_wake):
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, sub.raw)
                except Exception as exc:  # noqa: BLE001 - rclpy's RCLError/RMWError by layer
                    if not self._context.ok():
                        raise
                    self._failed_take(sub, exc)
                    break
                if taken is None:
                    break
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
                now = time.monotonic()
                if self._batch_period:
                    pause = min(self._last_wake + self._batch_period, deadline) - now
                    if pause > 0.0:
                        time.sleep(pause)
                        now += pause
                remaining = deadline - now
                if remaining <= 0.0 or not self._take_hot(int(remaining * 1e9)):
                    break
                self._last_wake = time.monotonic()
        except Exception:
            # Ctrl-C shuts the context down from rclpy's signal handler, possibly while a
            # callback is publishing: that is a shutdown, not a failure of the node.
            if self._context.ok():
                raise
            from rclpy.executors import ExternalShutdownException

            raise ExternalShutdownException() from None
        if self._context.ok():
            # Nothing hot yet (a recorder before discovery): let the timers and services run.
            self._serve_the_rest(0.0 if self._subscriptions() else self._period)

    def _serve_the_rest(self, timeout: float) -> None:
        """Run what is ready among the other entities: rclpy hands them out one by one from a
        single wait, so after the first this costs no further wait-set rebuild."""
        for turn in range(self._other_per_turn):
            try:
                handler, _, _ = self._inner.wait_for_ready_callbacks(timeout_sec=timeout if turn == 0 else 0.0)
            except self._timeout_exception:
                return
            handler()
            if handler.exception() is not None:
                raise handler.exception()

    def _failed_take(self, sub, exc: Exception) -> None:
        self.failed_takes += 1
        now = time.monotonic()
        if now - self._last_take_warning > 2.0:
            self._last_take_warning = now
            import rclpy.logging
            rclpy.logging.get_logger('hot_path_executor').warn(
                f'taking a message from {sub.topic_name} failed ({type(exc).__name__}: {exc}); '
                f'{self.failed_takes} failed takes so far, the loop goes on')

    def spin(self) -> None:
        while self._context.ok():
            self.spin_once()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        return self._inner.shutdown(timeout_sec)
