"""quad_util.qos: the one definition of the nodes' QoS profiles, with the values they had."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from quad_util import qos


def policies(profile):
    return profile.history, profile.depth, profile.reliability, profile.durability


def test_profiles_keep_their_values():
    keep_last, reliable = HistoryPolicy.KEEP_LAST, ReliabilityPolicy.RELIABLE
    assert policies(qos.STREAM_QOS) == (keep_last, 10000, reliable, DurabilityPolicy.TRANSIENT_LOCAL)
    # Best-effort since issue #15: an undeliverable sample must not hold the loop back.
    assert policies(qos.LOCKSTEP_QOS) == (keep_last, 100, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert policies(qos.LATCHED_QOS) == (keep_last, 1, reliable, DurabilityPolicy.TRANSIENT_LOCAL)

