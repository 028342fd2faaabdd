"""HotPathExecutor on a real node in this process: every message reaches its callback, and in
batch mode the wake-ups are spaced while nothing is lost."""
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from quad_util.executor import HotPathExecutor  # noqa: E402
from quad_util.qos import STREAM_QOS  # noqa: E402
from std_msgs.msg import UInt32  # noqa: E402


@pytest.fixture
def node(monkeypatch):
    from quad_bringup.launch import DomainLease

    with DomainLease() as lease:
        monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        node = rclpy.create_node('executor_test', context=context)
        yield node
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('batch_period', [0.0, 0.05])
def test_every_message_reaches_the_callback(node, batch_period):
    received = []
    sub = node.create_subscription(UInt32, 'numbers', lambda msg: received.append(msg.data), STREAM_QOS)
    pub = node.create_publisher(UInt32, 'numbers', STREAM_QOS)
    executor = HotPathExecutor(sub, context=node.context, batch_period=batch_period)
    executor.add_node(node)
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        executor.spin_once()
    wakes = []
    take_hot = executor._take_hot

    def counted(timeout_ns):
        took = take_hot(timeout_ns)
        wakes.append(took)
        return took

    executor._take_hot = counted
    sent = 600
    for i in range(sent):
        pub.publish(UInt32(data=i))
        if i % 100 == 99:   # six bursts of 100
            executor.spin_once()
    while len(received) < sent and time.monotonic() < deadline:
        executor.spin_once()
    assert received == list(range(sent))
    if batch_period:
        # A wake-up takes what is queued: a handful of wake-ups for six bursts, not 600.
        assert sum(wakes) <= 30, sum(wakes)
    else:
        assert sum(wakes) >= sent   # one message per wake-up on the loop
