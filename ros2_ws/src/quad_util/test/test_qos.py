"""quad_util.qos: the one definition of the nodes' QoS profiles."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from quad_util import qos


def policies(profile):
    return profile.history, profile.depth, profile.reliability, profile.durability


def test_profiles_keep_their_values():
    keep_last, reliable = HistoryPolicy.KEEP_LAST, ReliabilityPolicy.RELIABLE
    # Volatile streams: a late reader (ros2 topic echo) gets current samples, never a backlog.
    assert policies(qos.STREAM_QOS) == (keep_last, 10000, reliable, DurabilityPolicy.VOLATILE)
    # Best-effort since issue #15: an undeliverable sample must not hold the loop back.
    assert policies(qos.LOCKSTEP_QOS) == (keep_last, 100, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert policies(qos.LATCHED_QOS) == (keep_last, 1, reliable, DurabilityPolicy.TRANSIENT_LOCAL)
    # tf2's broadcaster profiles, so tf2 listeners, RViz and Foxglove match /tf and /tf_static.
    assert policies(qos.TF_QOS) == (keep_last, 100, reliable, DurabilityPolicy.VOLATILE)
    assert policies(qos.TF_STATIC_QOS) == (keep_last, 1, reliable, DurabilityPolicy.TRANSIENT_LOCAL)

