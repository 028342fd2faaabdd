"""The recorder over DDS: nothing lost, latched topics, signals, the bag folder, its parameters.

The recorder (ros2 run quad_bringup recorder) and a publisher helper run as separate processes on
the test's leased domain; the publisher counts what it sends, the file must hold exactly that.
The file format and the status protocol are tested without a graph in quad_bringup/test.
"""
from __future__ import annotations

import os
import re
import signal
import sys
import textwrap
import time

from quad_bringup.mcap_schema import message_definition, parse_offered_qos_yaml
from quad_bringup.recorder.node import recorder_command
from quad_bringup.recorder.status import RecorderStatus
from quad_bringup.waiting import spin_until, wait_for

STREAMS = {'/odom': 'nav_msgs/msg/Odometry', '/cmd': 'quad_msgs/msg/ThrustTorque',
           '/tracking_error': 'geometry_msgs/msg/Vector3Stamped'}
LATCHED = {'/path': 'nav_msgs/msg/Path'}

# A publisher process: one latched Path at start (before any recorder runs), then, once every
# stream publisher sees a subscriber, `steps` lockstep-like steps each publishing one message on
# every stream topic at `rate` steps/s; a second burst of `second` steps after `go` appears.
PUBLISHER = textwrap.dedent('''
    import os, sys, time
    import rclpy
    from rclpy.qos import QoSProfile, DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from nav_msgs.msg import Odometry, Path
    from quad_msgs.msg import ThrustTorque

    steps, rate, depth, second, go = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    awaited = sys.argv[6].split(',')
    rclpy.init()
    node = rclpy.create_node('burst_publisher')
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    stream = QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
    path_pub = node.create_publisher(Path, 'path', latched)
    plan = Path()
    plan.header.frame_id = 'world'
    for i in range(7):
        pose = PoseStamped()
        pose.pose.position.x = float(i)
        plan.poses.append(pose)
    path_pub.publish(plan)
    print('latched published', flush=True)
    pubs = [node.create_publisher(Odometry, 'odom', stream), node.create_publisher(ThrustTorque, 'cmd', stream),
            node.create_publisher(Vector3Stamped, 'tracking_error', stream)]
    while any(p.get_subscription_count() < 1 for p in pubs if p.topic_name in awaited):
        rclpy.spin_once(node, timeout_sec=0.01)
    odom, cmd, err = Odometry(), ThrustTorque(), Vector3Stamped()
    odom.header.frame_id, odom.child_frame_id, err.header.frame_id = 'world', 'base_link', 'world'
    sent = 0

    def burst(n, first):
        global sent
        start = time.perf_counter()
        for k in range(first, first + n):
            ns = k * 4_000_000
            for msg in (odom, cmd, err):
                msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
            odom.pose.pose.position.x = float(k)
            cmd.step, cmd.thrust = k, 9.81 + k * 1e-3
            err.vector.z = float(k)
            for pub, msg in zip(pubs, (odom, cmd, err)):
                pub.publish(msg)
            sent += 1
            delay = start + (k - first + 1) / rate - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        print(f'sent {sent} per topic', flush=True)

    burst(steps, 0)
    if second:
        while not os.path.exists(go):
            time.sleep(0.01)
        burst(second, steps)
    try:
        rclpy.spin(node)
    except BaseException:
        pass
''')


# --- graph tests ---------------------------------------------------------------------------

def _publisher(tmp_path, start, steps, rate, depth=1000, second=0, awaited=tuple(STREAMS)):
    script = tmp_path / 'burst_publisher.py'
    script.write_text(PUBLISHER)
    go = tmp_path / 'go_second_burst'
    node = start('publisher', [sys.executable, str(script), str(steps), str(rate), str(depth),
                               str(second), str(go), ','.join(awaited)])
    wait_for(lambda: 'latched published' in node.log_tail(), 20, what='the latched publication')
    return node, go


def _status_listener(rclpy_node):
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    latest = {}
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    rclpy_node.create_subscription(DiagnosticStatus, '/recorder/status',
                                   lambda msg: latest.update(status=RecorderStatus.from_message(msg),
                                                             text=msg.message), qos)
    return latest


def _recorder(tmp_path, start, name='bag', *extra):
    output = tmp_path / name
    cmd = recorder_command(output, (), '--max-chunk-age', '0.5', '--status-period', '0.2', *extra)
    return start('recorder', cmd), output


def _messages(folder):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from quad_bringup.recorder.bag import storage_files

    (path,) = storage_files(folder)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return reader.get_header(), reader.get_summary(), [
            (channel.topic, message, decoded) for _, channel, message, decoded in reader.iter_decoded_messages()]


def test_records_every_message_latched_topic_and_finalises_on_sigint(tmp_path, processes, rclpy_node):
    steps = 1700                         # x 3 topics = 5100 messages, at 3000 messages/s
    publisher, _ = _publisher(tmp_path, processes, steps, rate=1000.0)
    status = _status_listener(rclpy_node)
    started = time.time_ns()
    recorder, output = _recorder(tmp_path, processes)
    # The orchestrator's readiness check: every topic subscribed with its publisher matched.
    spin_until(rclpy_node.executor, lambda: 'status' in status and status['status'].covers([*STREAMS, *LATCHED]),
               30, what='the recorder to match all publishers')
    assert re.fullmatch(r'recording \d+ topics', status['text'])
    wait_for(lambda: f'sent {steps} per topic' in publisher.log_tail(), 30, what='the burst to be sent')
    spin_until(rclpy_node.executor, lambda: all(status['status'].topics[t].messages == steps for t in STREAMS),
               20, what='the recorder to receive every message')
    assert recorder.stop(timeout=10.0) == 0
    assert 'total' in recorder.log_tail(30) and 'finished' in recorder.log_tail(30)
    finished = time.time_ns()

    header, summary, messages = _messages(output)
    assert header.profile == 'ros2'
    by_topic = {}
    for topic, message, decoded in messages:
        by_topic.setdefault(topic, []).append((message, decoded))
    counts = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
    for topic in STREAMS:
        assert counts[topic] == len(by_topic[topic]) == steps, topic
    assert counts['/path'] == 1 and [p.pose.position.x for p in by_topic['/path'][0][1].poses] == list(range(7))
    # Each stream arrives complete, once, in order; sequence counts per channel from 1.
    assert [d.pose.pose.position.x for _, d in by_topic['/odom']] == list(range(steps))
    assert [d.step for _, d in by_topic['/cmd']] == list(range(steps))
    assert [m.sequence for m, _ in by_topic['/tracking_error']] == list(range(1, steps + 1))
    for topic, pairs in by_topic.items():
        for message, _ in pairs:
            assert started - 60e9 < message.publish_time <= message.log_time + 5_000_000 and \
                message.log_time <= finished, topic
    channels = {c.topic: c for c in summary.channels.values()}
    for topic, type_name in {**STREAMS, **LATCHED}.items():
        schema = summary.schemas[channels[topic].schema_id]
        assert (schema.name, schema.encoding) == (type_name, 'ros2msg')
        assert schema.data == message_definition(type_name).data
        assert channels[topic].message_encoding == 'cdr'
        assert channels[topic].metadata['topic_type_hash'].startswith('RIHS01_')
        (offer,) = parse_offered_qos_yaml(channels[topic].metadata['offered_qos_profiles'])
        assert offer.reliability == 'reliable'
        assert offer.durability == ('transient_local' if topic in LATCHED else 'volatile')
    assert len(summary.chunk_indexes) > 1 and {c.compression for c in summary.chunk_indexes} == {'zstd'}
    assert summary.statistics.message_count == len(messages)
    # The folder is a rosbag2 bag: an independent reader opens it and gets every message.
    from quad_bringup.recorder.sample import read_with_rosbags
    bagged, count, _ = read_with_rosbags(output)
    assert count == len(messages) and {t: len(m) for t, m in bagged.items()} == counts
    assert [m.step for m in bagged['/cmd']] == list(range(steps))


def _read_prefix(folder):
    """Messages a non-seeking reader gets from a file without a summary, and why it stopped."""
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    from quad_bringup.recorder.bag import storage_files

    (path,) = storage_files(folder)
    got, stop = [], None
    with open(path, 'rb') as f:
        try:
            for _, channel, message, decoded in NonSeekingReader(
                    f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=False):
                got.append((channel.topic, decoded))
        except Exception as error:  # the record the kill cut through
            stop = error
    return got, stop


def test_sigkill_leaves_a_readable_prefix(tmp_path, processes, rclpy_node):
    from quad_bringup.rerun.run_data import read_run

    first, second = 400, 3000
    publisher, go = _publisher(tmp_path, processes, first, rate=1000.0, second=second)
    status = _status_listener(rclpy_node)
    recorder, output = _recorder(tmp_path, processes)
    spin_until(rclpy_node.executor, lambda: 'status' in status and status['status'].covers(STREAMS), 30,
               what='the recorder to match the publishers')
    wait_for(lambda: f'sent {first} per topic' in publisher.log_tail(), 30, what='the first burst')
    # Within max_chunk_age (0.5 s) of arriving, the first burst is in a written chunk.
    wait_for(lambda: sum(t == '/odom' for t, _ in _read_prefix(output)[0]) == first, 10,
             what='the first burst to reach the file')
    go.touch()
    spin_until(rclpy_node.executor, lambda: status['status'].topics['/odom'].messages > first + 200, 20,
               what='the second burst to start arriving')
    recorder.signal(signal.SIGKILL)
    wait_for(lambda: recorder.poll() is not None, 10, what='the recorder to die')

    got, stop = _read_prefix(output)
    odom = [d.pose.pose.position.x for t, d in got if t == '/odom']
    assert len(odom) >= first
    assert odom == list(range(len(odom)))          # a prefix: nothing missing before the cut
    assert any(t == '/path' for t, _ in got)
    assert stop is None                             # the file ends on its provisional footer
    from quad_bringup.recorder.bag import storage_files
    from rosbags.rosbag2.storage_mcap import McapReader
    independent = McapReader(storage_files(output)[0])   # and a rosbag2 reader reads the same prefix
    independent.open()
    counts = {}
    # No summary, and reception order is not log-time order across topics: scan the file.
    for connection, _, _ in independent.messages_scan(independent.connections):
        counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert counts['/odom'] == len(odom)
    run = read_run(output)                          # the replay reads it too
    assert len(run.odom) == len(odom) and any('no summary' in n for n in run.notes)
    # metadata.yaml, rewritten after every chunk on disk, counts no more than the file holds
    # and is a valid bag description (ros2 bag info reads it; reindex rebuilds it exactly).
    from quad_bringup.recorder.bag import read_metadata
    info = read_metadata(output)
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}
    assert first <= counts['/odom'] <= len(odom)
    assert info['message_count'] == sum(counts.values()) <= len(got)


def test_sigterm_finalises_the_file(tmp_path, processes, rclpy_node):
    steps = 300
    publisher, _ = _publisher(tmp_path, processes, steps, rate=2000.0, awaited=['/odom'])
    status = _status_listener(rclpy_node)
    recorder, output = _recorder(tmp_path, processes, 'term', '--topics', '/odom', '/path',
                                 '--compression', 'lz4')
    wait_for(lambda: f'sent {steps} per topic' in publisher.log_tail(), 40, what='the burst')
    spin_until(rclpy_node.executor, lambda: 'status' in status and status['status'].topics.get('/odom')
               and status['status'].topics['/odom'].messages == steps, 20, what='all messages')
    assert set(status['status'].topics) == {'/odom', '/path'}
    # To the recorder itself: `ros2 run`, like ros2run, dies of a SIGTERM sent to it.
    os.kill(recorder.node_pid(), signal.SIGTERM)
    wait_for(lambda: recorder.poll() is not None, 15, what='the recorder to exit')
    assert recorder.poll() == 0
    _, summary, messages = _messages(output)
    assert {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()} == \
        {'/odom': steps, '/path': 1}
    assert {c.compression for c in summary.chunk_indexes} == {'lz4'}


def test_record_cli_help_and_refuses_to_overwrite(tmp_path, ros_env):
    import subprocess

    out = subprocess.run(['ros2', 'run', 'quad_bringup', 'recorder', '--help'],
                         capture_output=True, text=True, env=ros_env, timeout=60)
    assert out.returncode == 0 and '--topics' in out.stdout and '/<node>/status' in out.stdout
    assert 'ROS parameter' in out.stdout
    existing = tmp_path / 'exists'
    existing.mkdir()
    (existing / 'keep.txt').write_text('mine')
    out = subprocess.run(recorder_command(existing), capture_output=True, text=True, env=ros_env, timeout=60)
    assert out.returncode == 2 and '--overwrite' in out.stderr, out.stderr
    assert (existing / 'keep.txt').read_text() == 'mine'
    out = subprocess.run(['ros2', 'run', 'quad_bringup', 'recorder'], capture_output=True, text=True,
                         env=ros_env, timeout=60)
    assert out.returncode == 2 and 'no output bag folder' in out.stderr, out.stderr


def test_recorder_parameters_are_declared_and_the_options_map_onto_them(tmp_path, processes, rclpy_node):
    """`-o` and `--compression` arrive as the parameters output and compression, read-only, with
    descriptions; `--ros-args -p` sets the others; a live one (status_period) takes a set."""
    from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
    from rclpy.parameter import Parameter, parameter_value_to_python

    recorder, output = _recorder(tmp_path, processes, 'bag', '--compression', 'lz4', '--ros-args',
                                 '-p', 'progress_period:=2.5')
    status = _status_listener(rclpy_node)
    spin_until(rclpy_node.executor, lambda: 'status' in status, 30, what='the recorder')
    names = ['output', 'compression', 'progress_period', 'max_chunk_age', 'topics']
    got = _call(rclpy_node, GetParameters, '/recorder/get_parameters', GetParameters.Request(names=names))
    values = [parameter_value_to_python(v) for v in got.values]
    assert values[:4] == [str(output), 'lz4', 2.5, 0.5]
    described = _call(rclpy_node, DescribeParameters, '/recorder/describe_parameters',
                      DescribeParameters.Request(names=['output', 'max_chunk_age', 'compression']))
    output_d, age_d, compression_d = described.descriptors
    assert output_d.read_only and 'bag folder' in output_d.description
    assert not age_d.read_only and age_d.floating_point_range[0].to_value == 3600.0
    assert compression_d.additional_constraints == 'one of: zstd, lz4, none'
    answer = _call(rclpy_node, SetParameters, '/recorder/set_parameters', SetParameters.Request(
        parameters=[Parameter('output', value='/tmp/elsewhere').to_parameter_msg(),
                    Parameter('status_period', value=0.5).to_parameter_msg()]))
    assert not answer.results[0].successful and 'read-only' in answer.results[0].reason
    assert answer.results[1].successful
    assert recorder.stop(timeout=10.0) == 0


def _call(node, srv_type, name, request):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=30.0), name
    future = client.call_async(request)
    spin_until(node.executor, future.done, 30.0, what=name)
    node.destroy_client(client)
    return future.result()
