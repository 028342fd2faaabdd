"""Waiting on conditions with a deadline, the one way the tools and tests wait (never a bare sleep)."""
from __future__ import annotations

import time


class WaitTimeout(TimeoutError):
    pass


def wait_for(predicate, timeout: float, interval: float = 0.05, what: str = 'condition'):
    """Poll `predicate` until it returns a truthy value (returned); WaitTimeout after `timeout` s."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise WaitTimeout(f'timed out after {timeout:.1f} s waiting for {what}')
        time.sleep(interval)


def spin_until(executor, predicate, timeout: float, what: str = 'condition'):
    """Spin an rclpy executor until `predicate()` is truthy (returned); WaitTimeout otherwise."""
    deadline = time.monotonic() + timeout
    while True:
        executor.spin_once(timeout_sec=0.05)
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise WaitTimeout(f'timed out after {timeout:.1f} s waiting for {what}')
