"""Every QoS profile the quadstack nodes use, defined once.

Four kinds of traffic (all KEEP_LAST; every writer RELIABLE):

``STREAM_QOS``  (depth 10000, volatile) — what the plant and the controller publish every step:
    odom, /clock, disturbance, pose, status, cmd, reference, tracking_error. Reliable, because
    the recorder must lose nothing and a lost lockstep message stalls the loop until the plant
    re-sends. Volatile, so a late reader (``ros2 topic echo``, a viewer) gets current samples,
    never a backlog from before it started or from before a reset. The deep writer history is
    what keeps a recorder that lags behind lossless: a reliable writer keeps every sample a
    matched reader has not acknowledged, up to `depth` per topic (10,000 samples = 40 s of steps
    at 250 Hz, 8 s at 5x real time; bench/bench_recorder.py measures it). The orchestrator
    starts the run only once the recorder is matched, so nothing is written before it listens.

``LOCKSTEP_QOS``  (depth 100, volatile, best-effort) — the reader side of the loop: the
    plant's subscription to cmd and the controller's subscription to odom. Volatile, because a
    node that starts late must answer the step that is pending now, not replay history (the
    plant re-sends the pending odometry while it waits). Depth 100 absorbs bursts while the
    reader is busy (a free-running plant keeps publishing). Best-effort, because a reliable
    reader delivers each writer's samples in order, and a sample it can never receive holds
    back everything after it: rclpy publishes a 0-byte serialised message through Fast DDS as
    a DATA submessage without payload, which readers drop, so a reliable cmd reader waits for
    that sequence number until the writer's KEEP_LAST history (10,000 samples) forgets it --
    measured: the loop fell from ~1500 steps/s to 0 (issue #15). A best-effort reader takes
    the next valid sample at once. What reliability would add is covered by the protocol: a
    lost odometry is re-sent by the plant after ``resend_period``, and the controller answers
    a re-sent odometry again with the same command. (A best-effort reader matches the reliable
    writers; the recorder keeps its reliable subscriptions and sees every sample.)

``LATCHED_QOS``  (depth 1, transient-local) — state rather than a stream: the planner's
    obstacles and path, the controller's last switch, the recorder's status, and the
    controller's subscription to the path. The last sample is what matters, and a late
    subscriber gets it at once.

``TF_QOS`` / ``TF_STATIC_QOS`` — tf2's own broadcaster profiles for ``/tf`` (depth 100,
    volatile) and ``/tf_static`` (depth 1, transient-local), so RViz, Foxglove and tf2
    listeners match them as they match any ROS 2 robot.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STREAM_QOS = QoSProfile(depth=10000, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
LOCKSTEP_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TF_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = LATCHED_QOS
