"""A recording of the quadstack graph's topics written without a graph: the fixture of the replay
tests, the conversion benchmark and the docs; and reading a bag back with the independent
``rosbags`` reader (a test dependency).

Importable without rclpy; writing the sample needs rclpy's serializer and the message packages.
"""
from __future__ import annotations

from pathlib import Path

from quad_bringup.mcap_schema import QosOffer
from quad_bringup.recorder.mcap_writer import McapRecording, RecordingSummary


SAMPLE_TOPICS = ('/clock', '/odom', '/pose', '/disturbance', '/status', '/cmd', '/reference',
                 '/tracking_error', '/obstacles', '/path')


def write_sample_recording(path: str | Path, duration: float, rng, rate_hz: float = 250.0,
                           pose_rate_hz: float = 50.0, status_rate_hz: float = 5.0,
                           overwrite: bool = False, compression: str = 'zstd',
                           start_ns: int = 1_700_000_000_000_000_000) -> RecordingSummary:
    """Write the recording a spiral flight of the quadstack graph would produce, without a graph.

    Same topics, types, frames and stamps as the plant/controller/planner nodes (odom, clock,
    disturbance, cmd, reference, tracking_error at `rate_hz`; pose at `pose_rate_hz`; status at
    `status_rate_hz`; latched obstacles and path first), real CDR from rclpy's serializer, written
    through McapRecording. The flight is the paper's spiral (radius 5 m, 3 turns, z 3 -> 10 m)
    tracked by a damped second-order response, with four pulse disturbances whose start times and
    directions come from `rng` (numpy.random.Generator). Log and publish times are `start_ns` plus
    the simulated time, so the same seed writes the same messages. For converter tests, benchmarks
    and docs.
    """
    import numpy as np
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped, Vector3Stamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from quad_msgs.msg import SimStatus, ThrustTorque
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from visualization_msgs.msg import Marker, MarkerArray

    dt = 1.0 / rate_hz
    steps = int(round(duration * rate_hz))
    t = np.arange(steps) * dt
    turns, radius, z0, z1 = 3.0, 5.0, 3.0, 10.0
    phase = 2 * np.pi * turns * t / max(duration, dt)
    ref = np.column_stack([radius * np.cos(phase), radius * np.sin(phase),
                           z0 + (z1 - z0) * t / max(duration, dt)])
    ref_vel = np.gradient(ref, dt, axis=0)
    ref_acc = np.gradient(ref_vel, dt, axis=0)
    mass = 1.0
    pulse_starts = np.sort(rng.uniform(0.1, 0.9, 4)) * duration
    pulse_dirs = rng.normal(size=(4, 3)) * np.array([1.0, 1.0, 0.3])
    pulse_dirs *= 3.0 / np.linalg.norm(pulse_dirs, axis=1, keepdims=True)   # 3 N pulses
    force = np.zeros((steps, 3))
    for start, f in zip(pulse_starts, pulse_dirs):
        force[(t >= start) & (t < start + 0.5)] = f
    # A feed-forward tracker with damped second-order error dynamics (omega 4 rad/s, zeta 0.9)
    # stands in for the closed loop: the error comes from the start and the pulses only.
    omega, zeta = 4.0, 0.9
    pos = np.empty_like(ref)
    vel = np.zeros(3)
    p = ref[0].copy()
    for k in range(steps):
        pos[k] = p
        acc = (ref_acc[k] + omega**2 * (ref[k] - p) + 2 * zeta * omega * (ref_vel[k] - vel)
               + force[k] / mass)
        vel = vel + acc * dt
        p = p + vel * dt
    yaw = np.unwrap(np.arctan2(np.gradient(pos[:, 1]), np.gradient(pos[:, 0])))
    roll = np.clip(0.05 * force[:, 1], -0.3, 0.3)
    pitch = np.clip(-0.05 * force[:, 0], -0.3, 0.3)
    quat = _quaternion_from_rpy(roll, pitch, yaw)

    # Around and inside the spiral, clear of it: x, y, base z, radius, cylinder height (0: hemisphere).
    obstacles = [(0.0, 0.0, 0.0, 1.5, 6.0), (8.5, 2.0, 0.0, 1.2, 8.0), (-8.0, -4.0, 0.0, 2.0, 0.0),
                 (2.0, -9.0, 0.0, 2.5, 0.0)]
    rec = McapRecording(path, compression=compression, overwrite=overwrite)
    t0 = int(start_ns)
    ids = {}

    def channel(topic, type_name, latched=False):
        offer = QosOffer(durability='transient_local' if latched else 'volatile')
        ids[topic] = rec.add_channel(topic, type_name, [offer])

    for topic, type_name, latched in (
            ('/obstacles', 'visualization_msgs/msg/MarkerArray', True),
            ('/path', 'nav_msgs/msg/Path', True), ('/clock', 'rosgraph_msgs/msg/Clock', False),
            ('/odom', 'nav_msgs/msg/Odometry', False), ('/disturbance', 'geometry_msgs/msg/WrenchStamped', False),
            ('/pose', 'geometry_msgs/msg/PoseStamped', False), ('/status', 'quad_msgs/msg/SimStatus', False),
            ('/cmd', 'quad_msgs/msg/ThrustTorque', False), ('/reference', 'geometry_msgs/msg/PoseStamped', False),
            ('/tracking_error', 'geometry_msgs/msg/Vector3Stamped', False)):
        channel(topic, type_name, latched)

    def put(topic, msg, stamp_ns):
        log_time = t0 + stamp_ns
        rec.write(ids[topic], serialize_message(msg), log_time, log_time)

    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = 'world'
    markers.markers.append(clear)
    for i, (x, y, zb, r, h) in enumerate(obstacles):
        pieces = ([(Marker.CYLINDER, zb + h / 2, (2 * r, 2 * r, h))] if h > 0 else []) + \
            [(Marker.SPHERE, zb + h, (2 * r,) * 3)]
        for j, (kind, z, scale) in enumerate(pieces):
            m = Marker(type=kind, action=Marker.ADD, id=2 * i + j,
                       ns='obstacle/cylinder' if h > 0 else 'obstacle/hemisphere')
            m.header.frame_id = 'world'
            m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = scale
            m.color.r, m.color.g, m.color.b, m.color.a = 0.55, 0.55, 0.6, 0.8
            markers.markers.append(m)
    put('/obstacles', markers, 0)
    planned = PathMsg()
    planned.header.frame_id = 'world'
    for point in ref[::max(1, steps // 200)]:
        ps = PoseStamped()
        ps.header.frame_id = 'world'
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in point)
        ps.pose.orientation.w = 1.0
        planned.poses.append(ps)
    put('/path', planned, 0)

    pose_every = max(1, int(round(rate_hz / pose_rate_hz)))
    status_every = max(1, int(round(rate_hz / status_rate_hz)))
    hover = mass * 9.81
    for k in range(steps):
        ns = int(round(t[k] * 1e9))
        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, 'world', 'base_link'
        pp, q = odom.pose.pose.position, odom.pose.pose.orientation
        pp.x, pp.y, pp.z = (float(v) for v in pos[k])
        q.x, q.y, q.z, q.w = (float(v) for v in quat[k])
        put('/odom', odom, ns)
        put('/clock', Clock(clock=stamp), ns)
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = stamp, 'base_link'
        body_force = _rotate(quat[k], force[k], inverse=True)
        wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (float(v) for v in body_force)
        put('/disturbance', wrench, ns)
        if k % pose_every == 0:
            pose = PoseStamped(header=odom.header, pose=odom.pose.pose)
            put('/pose', pose, ns)
        if k % status_every == 0:
            status = SimStatus(step=k, sim_time=float(t[k]), lockstep=True, real_time_factor=1.0)
            status.header.stamp, status.header.frame_id = stamp, 'world'
            put('/status', status, ns)
        cmd = ThrustTorque(step=k, thrust=float(hover + mass * omega**2 * (ref[k, 2] - pos[k, 2])))
        cmd.header.stamp, cmd.header.frame_id = stamp, 'base_link'
        cmd.torque.x, cmd.torque.y = float(0.02 * roll[k]), float(0.02 * pitch[k])
        put('/cmd', cmd, ns)
        reference = PoseStamped()
        reference.header.stamp, reference.header.frame_id = stamp, 'world'
        rp = reference.pose.position
        rp.x, rp.y, rp.z = (float(v) for v in ref[k])
        reference.pose.orientation.w = 1.0
        put('/reference', reference, ns)
        err = Vector3Stamped()
        err.header = reference.header
        err.vector.x, err.vector.y, err.vector.z = (float(v) for v in ref[k] - pos[k])
        put('/tracking_error', err, ns)
    return rec.close()


def read_with_rosbags(folder):
    """Every message of a bag folder through the rosbags library (an independent rosbag2 reader,
    a test dependency): ({topic: [decoded messages]}, the message count of the bag's metadata,
    {topic: connection}). The bag's own message definitions type the quadstack messages."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(folder) as reader:
        for connection in reader.connections:    # our own types, from the definitions in the bag
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        messages = {}
        for connection, _, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(store.deserialize_cdr(raw, connection.msgtype))
        return messages, reader.message_count, {c.topic: c for c in reader.connections}


def _quaternion_from_rpy(roll, pitch, yaw):
    """[x, y, z, w] rows for intrinsic Z-Y-X (yaw, pitch, roll) angles in rad."""
    import numpy as np

    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy])


def _rotate(q, v, inverse=False):
    """Rotate vector v by unit quaternion q = [x, y, z, w] (its inverse if `inverse`)."""
    import numpy as np

    u = -np.asarray(q[:3]) if inverse else np.asarray(q[:3])
    w = q[3]
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)
