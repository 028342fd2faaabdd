"""Fixtures for the graph tests: real nodes in separate processes, talking over DDS.

Every test gets its own ROS_DOMAIN_ID (leased machine-wide, see quad_bringup.launch.DomainLease)
and loopback-only discovery, so parallel workers and parallel CI runs never cross-talk.
The packages come from the workspace overlay (`source scripts/env.sh`; a symlink install, so
these are the source files).
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from quad_bringup.launch import NodeProcess


def pytest_configure(config):
    if not os.environ.get('AMENT_PREFIX_PATH') or 'quad_bringup' not in os.environ.get('AMENT_PREFIX_PATH', ''):
        raise pytest.UsageError('the quadstack environment is not active: run the tests with '
                                'scripts/test.sh, or `source scripts/env.sh` first')


@pytest.fixture
def ros_domain():
    from quad_bringup.launch import DomainLease

    with DomainLease() as lease:
        yield lease.domain_id


@pytest.fixture
def ros_env(ros_domain):
    from quad_bringup.launch import ros_environment

    return ros_environment(ros_domain)


@pytest.fixture
def rclpy_node(ros_domain):
    """An rclpy node in the test process, on the test's domain, in its own context.

    Spin it with ``rclpy_node.executor.spin_once()`` or ``spin_until(rclpy_node.executor, ...)``.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    node = rclpy.create_node(f'test_probe_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.fixture
def processes(ros_env, tmp_path):
    """start(name, argv) runs a process in its own group, logging to tmp_path/logs/NAME.log;
    all are stopped at teardown, which also checks that no process of any group is left."""
    from quad_bringup.launch import NodeProcess, group_alive

    started: list[NodeProcess] = []

    def start(name: str, argv: list[str]) -> NodeProcess:
        node = NodeProcess(name, argv, tmp_path / 'logs' / f'{name}.log', ros_env)
        started.append(node.start())
        return node

    yield start
    for node in started:
        node.stop(timeout=10.0)
    leftovers = [n.name for n in started if group_alive(n.pid)]
    assert not leftovers, f'processes left behind: {leftovers}'


@pytest.fixture
def launch(processes):
    """launch(package, executable, *args) starts `ros2 run ...` through ``processes``."""
    count = [0]

    def start(package: str, executable: str, *args: str, name: str | None = None) -> NodeProcess:
        count[0] += 1
        return processes(name or f'{package}_{executable}_{count[0] - 1}',
                         ['ros2', 'run', package, executable, *args])

    return start


def _start_when_matched(node, odom_subscribers: int, subscriptions=()) -> None:
    """Start a plant launched with autostart:=false once both ends of every link are matched:
    the plant sees its subscribers and the controller, and each of our `subscriptions` sees
    its publisher. A volatile reader that matches late never gets what was written before.
    """
    from quad_bringup.waiting import spin_until
    from quad_msgs.msg import SimStatus
    from std_srvs.srv import Trigger

    status = []
    sub = node.create_subscription(SimStatus, 'status', status.append, 10)
    spin_until(node.executor, lambda: status and status[-1].odom_subscribers >= odom_subscribers
               and status[-1].cmd_publishers >= 1 and all(s.get_publisher_count() >= 1 for s in subscriptions),
               30.0, what='plant, controller and test matched')
    node.destroy_subscription(sub)
    client = node.create_client(Trigger, 'start')
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(Trigger.Request())
    spin_until(node.executor, future.done, 20.0, what='the start service')
    assert future.result().success


@pytest.fixture
def start_when_matched():
    """The plant-start helper above, for graph tests that need every reader matched first."""
    return _start_when_matched
