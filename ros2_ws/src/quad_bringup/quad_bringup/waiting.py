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


def call(node, srv_type, name: str, request, timeout: float = 30.0):
    """Call service `name` of `srv_type` from `node` (its executor spun meanwhile) and return the
    answer; WaitTimeout if it is not offered or does not answer within `timeout` s."""
    client = node.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise WaitTimeout(f'{name} is not offered (waited {timeout:.1f} s)')
        future = client.call_async(request)
        spin_until(node.executor, future.done, timeout, what=f'the answer of {name}')
        return future.result()
    finally:
        node.destroy_client(client)


def set_parameter(node, target: str, name: str, value):
    """`ros2 param set TARGET NAME VALUE`: one SetParameters call; its SetParametersResult."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    (result,) = call(node, SetParameters, f'{target}/set_parameters', request).results
    return result
