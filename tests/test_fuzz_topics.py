"""Fuzzing the hot topics of the real nodes (issue #15): any bytes on cmd, odom, path or a
recorded topic are rejected one by one, counted, and the lockstep loop goes on at full speed.

Each test runs the node under test in its own process and the test process as its valid
lockstep partner (the plant's controller, the controller's plant). The clean rate is measured
first, then hypothesis (derandomised: the same cases every run) sends batches of bad inputs
interleaved with the valid steps, from the partner's own publisher -- the case that wedged the
loop before: a reliable reader held back every sample after a 0-byte one. Pass: the node stays
up, the loop rate during fuzzing is at least half the clean rate, and the node's counters equal
what the test sent, class by class. The classes and counts are printed (run with -s).

An empty payload never reaches any reader (Fast DDS drops a DATA submessage without payload,
see quad_util.qos), so no node can count it: the expected count of that class is 0, and the
test checks that it costs the loop nothing.
"""
from __future__ import annotations

import math
import time
from collections import Counter

import pytest
from quad_bringup.waiting import WaitTimeout, spin_until

hypothesis = pytest.importorskip('hypothesis')
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

PERIOD_NS = 4_000_000                         # 250 Hz, both nodes' default control rate
KNOWN_HEADERS = {bytes([0, k]) for k in (0, 1, 2, 3, 6, 7, 8, 9, 10, 11)}
# No shrinking: a node that wedges would make every shrink step wait for its timeout.
FUZZ = settings(derandomize=True, database=None, deadline=None, max_examples=20,
                phases=(Phase.explicit, Phase.generate), suppress_health_check=list(HealthCheck))


# --- payload classes (shared by every topic) ---------------------------------------------------

def byte_faults(valid: bytes, walks_big_endian: bool = False):
    """(class, bytes, expected reject kind or None for 'never delivered') strategies built
    around one valid serialised message of the topic's type. ``walks_big_endian``: the reader
    checks big-endian plain CDR field by field too (``CdrLayout.check``: the controller's path,
    the recorder), where the loop's direct readers hand it to rclpy (``read_raw``)."""
    def bad_header(pair):
        head, tail = pair
        return ('garbage_random', head + tail, 'encapsulation')

    def length_lie(length):
        data = bytearray(valid)
        data[12:16] = length.to_bytes(4, 'little')       # header.frame_id's length
        return ('length_lie', bytes(data), 'truncated')

    headers = st.binary(min_size=2, max_size=2).filter(lambda h: h not in KNOWN_HEADERS)
    return st.one_of(
        st.just(('empty', b'', None)),
        st.binary(min_size=1, max_size=3).map(lambda b: ('short', b, _short_kind(b, walks_big_endian))),
        st.tuples(headers, st.binary(min_size=2, max_size=4096)).map(bad_header),
        # Not within 4 B of the end: RTPS pads a payload to a multiple of 4 with zeros, which
        # would give a message back.
        st.integers(4, len(valid) - 4).map(lambda n: ('truncated', valid[:n], 'truncated')),
        st.binary(min_size=4, max_size=4096).map(lambda b: ('oversized', valid + b, 'oversized')),
        st.integers(len(valid), 2**32 - 1).map(length_lie),
    )


def _short_kind(data: bytes, walks_big_endian: bool = False) -> str:
    """What 1-3 bytes are on arrival: RTPS pads them to a 4-byte 'header' with zeros."""
    header = (data + bytes(4))[:2]
    if header == b'\x00\x01' or (walks_big_endian and header == b'\x00\x00'):
        return 'truncated'            # a plain CDR header the reader walks, and nothing after it
    return 'garbage' if header in KNOWN_HEADERS else 'encapsulation'


FLOATS = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 0.0]),
                   st.floats(allow_nan=True, allow_infinity=True))


def _odom_bytes(step: int, values=None, stamp=None) -> bytes:
    """Serialised odometry of `step` (or stamped `stamp` = (sec, nanosec)), at rest at 1 m or
    carrying `values` (quad_util.cdr.read_odometry's 13 numbers)."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    msg = Odometry()
    ns = step * PERIOD_NS
    msg.header.stamp.sec, msg.header.stamp.nanosec = (ns // 10**9, ns % 10**9) if stamp is None else stamp
    msg.header.frame_id, msg.child_frame_id = 'world', 'base_link'
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    p.z, o.w = 1.0, 1.0
    if values is not None:
        p.x, p.y, p.z, o.x, o.y, o.z, o.w, *twist = values
        v, w = msg.twist.twist.linear, msg.twist.twist.angular
        v.x, v.y, v.z, w.x, w.y, w.z = twist
    return serialize_message(msg)


def _command_bytes(step: int, stamp_ns: int | None = None, thrust: float = 14.7, torque=(0.0, 0.0, 0.0)):
    from quad_msgs.msg import ThrustTorque
    from rclpy.serialization import serialize_message

    msg = ThrustTorque(step=step, thrust=thrust)
    ns = step * PERIOD_NS if stamp_ns is None else stamp_ns
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10**9, ns % 10**9
    msg.header.frame_id = 'base_link'
    msg.torque.x, msg.torque.y, msg.torque.z = torque
    return serialize_message(msg)


def _report(title: str, sent: Counter, counted: dict, rates: tuple[float, float] | None = None) -> None:
    print(f'\n{title}' + ('' if rates is None else f': clean {rates[0]:.0f} steps/s, fuzzed '
                                                   f'{rates[1]:.0f} steps/s (ratio {rates[1] / rates[0]:.2f})'))
    for name in sorted(sent):
        print(f'  {name:<28} sent {sent[name]:>5}')
    for name in sorted(counted):
        print(f'  counter {name:<20} {counted[name]:>5}')


# --- the plant, fuzzed on cmd by its controller -------------------------------------------------

class ControllerStandIn:
    """The test process as the plant's controller: answers each odometry step at once (raw,
    like the real controller), re-answers re-sent odometry, and can put bytes in between."""

    def __init__(self, node):
        from nav_msgs.msg import Odometry
        from quad_msgs.msg import SimStatus, ThrustTorque
        from quad_util.cdr import read_odometry
        from quad_util.qos import LOCKSTEP_QOS, STREAM_QOS
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.node, self.read = node, read_odometry
        self.pub = node.create_publisher(ThrustTorque, 'cmd', STREAM_QOS)
        self.status = None
        node.create_subscription(Odometry, 'odom', self._on_odom, LOCKSTEP_QOS, raw=True)
        node.create_subscription(SimStatus, 'status', self._on_status,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.pending = None      # (step, stamp ns) of the odometry waiting for an answer
        self.answered = -1
        self.resent = 0

    def _on_status(self, msg):
        self.status = msg

    def _on_odom(self, data):
        sec, nanosec, _ = self.read(data)
        stamp = sec * 10**9 + nanosec
        step = stamp // PERIOD_NS
        if step == self.answered:
            self.pub.publish(_command_bytes(step))       # our answer may have been lost
            self.resent += 1
        elif step > self.answered:
            self.pending = (step, stamp)

    def next_step(self, timeout: float = 5.0) -> int:
        spin_until(self.node.executor, lambda: self.pending is not None, timeout, what='odometry')
        return self.pending[0]

    def answer(self, payload: bytes | None = None) -> None:
        step, _ = self.pending
        self.pub.publish(_command_bytes(step) if payload is None else payload)
        self.answered, self.pending = step, None

    def run(self, steps: int) -> float:
        """Answer `steps` steps; steps/s."""
        t0 = time.monotonic()
        for _ in range(steps):
            self.next_step()
            self.answer()
        return steps / (time.monotonic() - t0)


def plant_faults():
    """(class, action) pairs: an action gets (partner, step) and publishes; returns the expected
    plant counter ('rejected', 'stale' or None) and whether it answered the step itself."""
    valid = _command_bytes(7)

    def bytes_fault(case):
        name, data, kind = case

        def act(partner, step):
            partner.pub.publish(data)
            return ('rejected' if kind else None), False
        return (name, act)

    def value_fault(values):
        thrust, tx, ty, tz = values
        finite = all(math.isfinite(v) for v in values)
        name = 'extreme_finite' if finite else 'non_finite'

        def act(partner, step):
            partner.answer(_command_bytes(step, thrust=thrust, torque=(tx, ty, tz)))
            return (None if finite else 'rejected'), True
        return (name, act)

    def step_fault(args):
        how, delta = args

        def act(partner, step):
            if how == 'ahead':
                partner.pub.publish(_command_bytes(step + delta))
                return 'rejected', False
            if how == 'stamp':
                partner.pub.publish(_command_bytes(step, stamp_ns=step * PERIOD_NS + delta))
                return 'rejected', False
            if step - delta < 0:
                return None, False
            partner.pub.publish(_command_bytes(step - delta))
            return 'stale', False
        return (f'wrong_{how}', act)

    return st.one_of(
        byte_faults(valid).map(bytes_fault),
        st.tuples(FLOATS, FLOATS, FLOATS, FLOATS).map(value_fault),
        st.tuples(st.sampled_from(['ahead', 'stamp', 'behind']), st.integers(1, 10**6)).map(step_fault),
    )


def test_plant_survives_any_command(launch, rclpy_node):
    partner = ControllerStandIn(rclpy_node)
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[0.0, 0.0, 50.0]')
    partner.run(50)                                   # warm-up (numba, discovery)
    expected, sent = Counter(), Counter()
    fuzz_steps, fuzz_time, clean_time = [0], [0.0], [0.0]

    @FUZZ
    @given(st.lists(plant_faults(), min_size=1, max_size=12))
    def batch(faults):
        # The clean rate side by side: as many clean steps just before each batch (this
        # machine's speed drifts by tens of percent within a minute).
        clean_time[0] += 2 * len(faults) / partner.run(2 * len(faults))
        t0 = time.monotonic()
        for name, act in faults:
            step = partner.next_step()
            outcome, answered = act(partner, step)
            sent[name] += 1
            if outcome:
                expected[outcome] += 1
            if not answered:
                partner.answer()
            partner.next_step()                        # and one clean step between faults
            partner.answer()
            fuzz_steps[0] += 2
        fuzz_time[0] += time.monotonic() - t0

    batch()
    fuzzed = fuzz_steps[0] / fuzz_time[0]
    clean = fuzz_steps[0] / clean_time[0]
    partner.run(60)                                   # the status after the last fault
    status_step = partner.answered
    spin_until(rclpy_node.executor, lambda: partner.status is not None and partner.status.step >= status_step - 30,
               20.0, what='a fresh status')
    _report('plant, cmd', sent, {'rejected_commands': partner.status.rejected_commands,
                                 'stale_commands': partner.status.stale_commands,
                                 'expected rejected': expected['rejected'],
                                 'expected stale': expected['stale'] + partner.resent}, (clean, fuzzed))
    assert plant.alive(), plant.log_tail()
    assert partner.status.rejected_commands == expected['rejected']
    assert partner.status.stale_commands == expected['stale'] + partner.resent
    assert fuzzed >= 0.5 * clean, (fuzzed, clean)
    assert sent['empty'] > 0 and 'rejected command' in plant.log_tail(400)


# --- the controller, fuzzed on odom by its plant -----------------------------------------------

class PlantStandIn:
    """The test process as the controller's plant: odometry for step k, wait for the command
    answering k (re-sending the odometry after 0.5 s, as the plant does), then k + 1."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticStatus
        from quad_msgs.msg import ThrustTorque
        from quad_util.cdr import read_thrust_torque
        from quad_util.qos import LATCHED_QOS, LOCKSTEP_QOS, STREAM_QOS
        from nav_msgs.msg import Odometry

        self.node, self.read = node, read_thrust_torque
        self.pub = node.create_publisher(Odometry, 'odom', STREAM_QOS)
        node.create_subscription(ThrustTorque, 'cmd', self._on_cmd, LOCKSTEP_QOS, raw=True)
        node.create_subscription(DiagnosticStatus, '/controller/status', self._on_status, LATCHED_QOS)
        self.answers = {}
        self.status = {}
        self.step = 0
        self.resends = 0

    def _on_cmd(self, data):
        fields = self.read(data)
        self.answers[fields[2]] = fields

    def _on_status(self, msg):
        self.status = {kv.key: int(kv.value) for kv in msg.values}

    def publish_and_wait(self, step: int, payload: bytes | None = None) -> None:
        data = _odom_bytes(step) if payload is None else payload
        self.pub.publish(data)
        while True:
            try:
                spin_until(self.node.executor, lambda: step in self.answers, 0.5, what='an answer')
                return
            except WaitTimeout:
                self.resends += 1
                if self.resends > 100:
                    raise
                self.pub.publish(data)

    def run(self, steps: int) -> float:
        t0 = time.monotonic()
        for _ in range(steps):
            self.publish_and_wait(self.step)
            self.step += 1
        return steps / (time.monotonic() - t0)


def controller_faults():
    """(class, action) pairs; an action gets the partner and returns the expected counters."""
    valid = _odom_bytes(7)

    def bytes_fault(case):
        name, data, kind = case

        def act(partner):
            partner.pub.publish(data)
            return Counter({f'odom.{kind}': 1} if kind else {})
        return (name, act)

    def value_fault(values):
        from quad_control.controller_node import unusable_odometry

        why = unusable_odometry(values)

        def act(partner):
            # This step's odometry itself carries the values; the controller must answer it.
            partner.publish_and_wait(partner.step, _odom_bytes(partner.step, values))
            partner.step += 1
            return Counter({'odom.answered': 1, **({f'odom.{why}': 1} if why else {})})
        return (f'values_{why or "usable"}', act)

    def stamp_fault(delta):
        def act(partner):
            # A step far ahead or behind: answered (for that step), and the next real step
            # goes backwards once -- the controller takes it for a plant reset.
            fake = max(0, partner.step + delta)
            if fake in (partner.step - 1, partner.step):
                return Counter()
            partner.publish_and_wait(fake, _odom_bytes(fake))
            return Counter({'odom.answered': 1, 'odom.backwards': 1})
        return ('wrong_stamp', act)

    def impossible_stamp(stamp):
        def act(partner):
            # Before 0 s, or not a valid Time: at no step, so never answered (this crashed the
            # node once: the step it derived could not be written back into a command).
            partner.pub.publish(_odom_bytes(0, stamp=stamp))
            return Counter({'odom.bad_stamp': 1})
        return ('impossible_stamp', act)

    return st.one_of(
        byte_faults(valid).map(bytes_fault),
        st.lists(FLOATS, min_size=13, max_size=13).map(value_fault),
        st.one_of(st.integers(2, 10**6), st.integers(-10**6, -2)).map(stamp_fault),
        st.one_of(st.tuples(st.integers(-2**31, -1), st.integers(0, 2**32 - 1)),
                  st.tuples(st.integers(0, 2**31 - 1), st.integers(10**9, 2**32 - 1))).map(impossible_stamp),
    )


def test_controller_survives_any_odometry(launch, rclpy_node):
    partner = PlantStandIn(rclpy_node)
    controller = launch('quad_control', 'controller', '--ros-args', '-p', 'reference:=hover',
                        '-p', 'odom_timeout:=30.0')
    partner.run(50)
    expected, sent = Counter(), Counter()
    fuzz_steps, fuzz_time, valid_steps, clean_steps, clean_time = [0], [0.0], [0], [0], [0.0]

    @FUZZ
    @given(st.lists(controller_faults(), min_size=1, max_size=12))
    def batch(faults):
        clean_steps[0] += 2 * len(faults)         # the clean rate side by side, as for the plant
        clean_time[0] += 2 * len(faults) / partner.run(2 * len(faults))
        t0 = time.monotonic()
        for name, act in faults:
            counts = act(partner)
            expected.update(counts)
            sent[name] += 1
            partner.publish_and_wait(partner.step)      # the valid step after each fault
            partner.step += 1
            valid_steps[0] += 1
            fuzz_steps[0] += 1 + counts['odom.answered']
        fuzz_time[0] += time.monotonic() - t0

    before = Counter({'odom.answered': partner.step})
    batch()
    fuzzed = fuzz_steps[0] / fuzz_time[0]
    clean = clean_steps[0] / clean_time[0]
    expected.update(before)
    expected['odom.answered'] += valid_steps[0] + clean_steps[0]
    partner.run(20)
    expected['odom.answered'] += 20
    wanted = {k: v for k, v in expected.items() if k != 'odom.backwards'}
    try:
        spin_until(rclpy_node.executor, lambda: all(partner.status.get(k, 0) == v for k, v in wanted.items()),
                   10.0, what='the controller status to count every fault')
    finally:
        _report('controller, odom', sent, partner.status, (clean, fuzzed))
    assert controller.alive(), controller.log_tail()
    # A far-ahead step, then the real one: one reset; a step behind: one reset at the fake.
    assert partner.status.get('odom.backwards', 0) == expected['odom.backwards']
    # Each re-sent odometry is answered again, unless its first copy was the one lost.
    assert partner.status.get('odom.resent_answers', 0) <= partner.resends
    assert fuzzed >= 0.5 * clean, (fuzzed, clean)


# --- the controller's path, fuzzed by a planner stand-in -----------------------------------------

def _path_bytes(points, frame: str = 'world', pose_frame: str = 'world') -> bytes:
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from rclpy.serialization import serialize_message

    msg = Path()
    msg.header.frame_id = frame
    for x, y, z in points:
        pose = PoseStamped()
        pose.header.frame_id = pose_frame
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, z
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return serialize_message(msg)


def path_faults():
    """(class, bytes, expected counter) for the controller's path subscription."""
    valid = _path_bytes([(0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (2.0, 1.0, 1.5)])
    coordinate = st.floats(-1e3, 1e3)
    point = st.tuples(coordinate, coordinate, coordinate)

    def bytes_fault(case):
        name, data, kind = case
        return (name, data, f'path.{kind}' if kind else None)

    def refused(points):
        return ('refused_points', _path_bytes(points), 'path.refused')

    def usable(points):
        # PathReference needs two distinct positions once repeated ones are dropped.
        import numpy as np
        ok = bool(np.any(np.linalg.norm(np.diff(np.array(points), axis=0), axis=1) > 1e-9))
        return ('path_points', _path_bytes(points), 'path.accepted' if ok else 'path.refused')

    return st.one_of(
        byte_faults(valid, walks_big_endian=True).map(bytes_fault),
        st.lists(point, max_size=1).map(refused),                                    # 0 or 1 point
        st.lists(st.tuples(FLOATS, FLOATS, FLOATS), min_size=2, max_size=5).filter(
            lambda ps: not all(math.isfinite(v) for p in ps for v in p)).map(refused),  # non-finite
        st.lists(point, min_size=2, max_size=300).map(usable),
        # In another frame (of the path or of a pose): the node holds no transform to 'world'.
        st.tuples(st.sampled_from(['map', 'odom', 'uav1/base_link']), st.booleans()).map(
            lambda c: ('other_frame', _path_bytes([(0.0, 0.0, 1.0), (3.0, 0.0, 1.0)],
                                                  *((c[0], 'world') if c[1] else ('world', c[0]))), 'path.frame')),
    )


def test_controller_survives_any_path(launch, rclpy_node):
    from nav_msgs.msg import Path
    from quad_util.qos import LATCHED_QOS

    partner = PlantStandIn(rclpy_node)
    path_pub = rclpy_node.create_publisher(Path, 'path', LATCHED_QOS)
    # An empty payload holds back its writer's next sample until the writer's history (depth
    # 1 here) forgets it and a heartbeat tells the reader: the empties get their own writer.
    empty_pub = rclpy_node.create_publisher(Path, 'path', LATCHED_QOS)
    path_pub.publish(_path_bytes([(0.0, 0.0, 1.0), (5.0, 0.0, 1.0)]))
    controller = launch('quad_control', 'controller', '--ros-args', '-p', 'reference:=path',
                        '-p', 'odom_timeout:=30.0')
    partner.run(50)
    expected, sent = Counter({'path.accepted': 1}), Counter()

    @FUZZ
    @given(st.lists(path_faults(), min_size=1, max_size=6))
    def batch(faults):
        for name, data, counter in faults:
            (path_pub if data else empty_pub).publish(data)
            sent[name] += 1
            if counter:
                expected[counter] += 1
            # The latched path (depth 1) is taken between lockstep steps at least every 50 ms:
            # keep the loop running until then, so no sample is overwritten unread.
            t0 = time.monotonic()
            while time.monotonic() - t0 < 0.12:
                partner.run(5)

    batch()
    wanted = {k: v for k, v in expected.items()}
    try:
        spin_until(rclpy_node.executor, lambda: all(partner.status.get(k, 0) == v for k, v in wanted.items()),
                   10.0, what='the controller status to count every path')
    finally:
        _report('controller, path', sent, {**{k: v for k, v in partner.status.items() if k.startswith('path')},
                                           **{f'expected {k}': v for k, v in expected.items()}})
    assert controller.alive(), controller.log_tail()
    partner.run(50)                                   # still answering


# --- the recorder, fuzzed on the loop's own topics by a foreign tool ------------------------------

def test_recorder_refuses_bad_payloads_and_keeps_every_step(launch, processes, rclpy_node, tmp_path,
                                                           start_when_matched):
    from diagnostic_msgs.msg import DiagnosticStatus
    from nav_msgs.msg import Odometry
    from quad_bringup.recorder.node import recorder_command
    from quad_bringup.recorder.status import RecorderStatus
    from quad_msgs.msg import SimStatus, ThrustTorque
    from quad_util.qos import LATCHED_QOS, STREAM_QOS
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    output = tmp_path / 'fuzz'            # the bag folder
    recorder = processes('recorder', recorder_command(output, ['/odom', '/cmd', '/status'],
                                                      '--max-chunk-age', '0.2'))
    status, plant_status = {}, {}
    rclpy_node.create_subscription(DiagnosticStatus, '/recorder/status',
                                   lambda m: status.update(s=RecorderStatus.from_message(m)), LATCHED_QOS)
    rclpy_node.create_subscription(SimStatus, 'status', lambda m: plant_status.update(s=m),
                                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    # Writers like the nodes' (the recorder asks for what every publisher offers), and one per
    # topic for the empty payloads only: those hold back their own writer's stream (see above).
    writers = {'/odom': rclpy_node.create_publisher(Odometry, '/odom', STREAM_QOS),
               '/cmd': rclpy_node.create_publisher(ThrustTorque, '/cmd', STREAM_QOS)}
    empties = {'/odom': rclpy_node.create_publisher(Odometry, '/odom', STREAM_QOS),
               '/cmd': rclpy_node.create_publisher(ThrustTorque, '/cmd', STREAM_QOS)}
    # Started only once the plant's writer has matched the recorder too (as the mission does):
    # a volatile reader matched late never gets the steps before, which under load were the
    # first ~1700 (the recorder's side matching first says nothing of the writer's).
    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[0.0, 0.0, 50.0]',
                   '-p', 'autostart:=false')
    controller = launch('quad_control', 'controller', '--ros-args', '-p', 'reference:=hover',
                        '-p', 'hover.position:=[0.0, 0.0, 50.0]')
    spin_until(rclpy_node.executor, lambda: 's' in status and status['s'].covers(['/odom', '/cmd', '/status'],
                                                                                    {'/odom': 3, '/cmd': 3}),
               30.0, what='the recorder to match every publisher')
    start_when_matched(rclpy_node, odom_subscribers=2)
    spin_until(rclpy_node.executor, lambda: 's' in plant_status and plant_status['s'].step > 500, 30.0,
               what='the loop running')

    def steps_per_s(seconds: float, action=None) -> float:
        s0, t0 = plant_status['s'].step, time.monotonic()
        while time.monotonic() - t0 < seconds:
            if action is not None and action():
                action = None
            rclpy_node.executor.spin_once(timeout_sec=0.002)
        return (plant_status['s'].step - s0) / (time.monotonic() - t0)

    valid = {'/odom': _odom_bytes(3), '/cmd': _command_bytes(3)}
    expected, sent, rates = Counter(), Counter(), [[], []]

    @FUZZ
    @given(st.lists(st.sampled_from(['/odom', '/cmd']).flatmap(
        lambda topic: byte_faults(valid[topic], walks_big_endian=True).map(lambda case: (topic, *case))),
        min_size=1, max_size=20))
    def batch(faults):
        rates[0].append(steps_per_s(0.15))
        queue = list(faults)

        def publish_next():
            topic, name, data, kind = queue.pop(0)
            (writers if data else empties)[topic].publish(data)
            sent[f'{topic} {name}'] += 1
            if kind:
                expected[topic] += 1
            return not queue
        rates[1].append(steps_per_s(0.15, publish_next))

    batch()
    clean, fuzzed = sum(rates[0]) / len(rates[0]), sum(rates[1]) / len(rates[1])
    try:
        spin_until(rclpy_node.executor, lambda: all(status['s'].topics[t].rejected == expected[t]
                                                    for t in ('/odom', '/cmd')), 10.0,
                   what='the recorder to count every bad payload')
    finally:
        _report('recorder, /odom and /cmd', sent, {f'{t} rejected': status['s'].topics[t].rejected
                                                    for t in ('/odom', '/cmd')}, (clean, fuzzed))
    last_step = plant_status['s'].step
    assert plant.alive() and controller.alive() and recorder.alive()
    # Medians of the interleaved 0.15 s windows: a wedge (every fuzzed window slow) fails, a
    # window that the machine's load stalled (0 steps, seen under CPU hogs) does not.
    median_clean, median_fuzzed = (sorted(r)[len(r) // 2] for r in rates)
    assert median_fuzzed >= 0.5 * median_clean, (rates, fuzzed, clean)
    # The plant and the controller met the same payloads and counted them too.
    # (its status is periodic: the latest one may predate the last payload)
    spin_until(rclpy_node.executor, lambda: plant_status['s'].rejected_commands >= expected['/cmd'], 10.0,
               what='the plant to count every bad command')
    assert plant_status['s'].rejected_commands == expected['/cmd']
    spin_until(rclpy_node.executor, lambda: status['s'].topics['/odom'].messages > last_step, 10.0,
               what='the recorder to catch up')
    controller.stop()
    plant.stop()
    assert recorder.stop(timeout=20.0) == 0, recorder.log_tail()

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    stamps = set()
    from quad_bringup.recorder.bag import storage_files
    (mcap_file,) = storage_files(output)
    with open(mcap_file, 'rb') as f:
        for _, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if channel.topic == '/odom':
                stamps.add(decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec)
    # Every step's odometry is in the file (nothing bad was: every message decoded).
    missing = sorted(set(range(0, last_step * PERIOD_NS + 1, PERIOD_NS)) - stamps)
    assert not missing, (f'{len(missing)} of {last_step + 1} steps missing, steps '
                         f'{[m // PERIOD_NS for m in missing[:20]]}...{[m // PERIOD_NS for m in missing[-5:]]}; '
                         f'{len(stamps)} recorded')
