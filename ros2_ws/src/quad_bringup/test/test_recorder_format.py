"""The recorder's file format, QoS choice, topic selection and status protocol, without a graph.

Messages are real CDR from rclpy's serializer and definitions the real .msg files of the
install; tests/test_recorder.py records over DDS.
"""
import pytest

from quad_bringup.mcap_schema import (DELIMITER, QosOffer, ament_share_directory,
                                      build_message_definition, message_definition,
                                      offered_qos_yaml, parse_message_definition,
                                      parse_offered_qos_yaml)
from quad_bringup.recorder.mcap_writer import McapRecording
from quad_bringup.recorder.node import RecorderConfig, request_qos, select_topics
from quad_bringup.recorder.status import RecorderStatus, TopicStatus


def test_message_definition_has_rosbag2_layout():
    text = message_definition('geometry_msgs/msg/PoseStamped').text
    share = {pkg: ament_share_directory(pkg) for pkg in ('geometry_msgs', 'std_msgs', 'builtin_interfaces')}
    read = lambda pkg, name: (share[pkg] / 'msg' / f'{name}.msg').read_text()  # noqa: E731
    # Depth-first, each level's dependencies sorted, every type once, names as written.
    expected = read('geometry_msgs', 'PoseStamped')
    for dep in ('geometry_msgs/Pose', 'geometry_msgs/Point', 'geometry_msgs/Quaternion',
                'std_msgs/Header', 'builtin_interfaces/Time'):
        pkg, name = dep.split('/')
        expected += '\n' + '=' * 80 + '\n' + f'MSG: {dep}\n' + read(pkg, name)
    assert text == expected
    sections = parse_message_definition(message_definition('quad_msgs/ThrustTorque').text)
    assert set(sections) == {'', 'std_msgs/Header', 'builtin_interfaces/Time', 'geometry_msgs/Vector3'}


def test_message_definition_reports_missing_files():
    with pytest.raises(LookupError, match='no_such_pkg'):
        build_message_definition('no_such_pkg/msg/Thing')
    with pytest.raises(ValueError, match='pkg/msg/Type'):
        message_definition('not a type')
    # A package-relative field type resolves in the referring package.
    texts = {('p', 'msg', 'A'): 'B b\nuint8 K = 1\n# C comment\nstring s\n', ('p', 'msg', 'B'): 'float64 x\n'}
    text = build_message_definition('p/A', read=lambda *key: texts[key]).text
    assert text == texts['p', 'msg', 'A'] + '\n' + DELIMITER + 'MSG: p/B\n' + 'float64 x\n'


def test_offered_qos_yaml_layout_and_round_trip():
    offers = [QosOffer(), QosOffer(durability='transient_local', reliability='best_effort', depth=1,
                                   history='keep_last', deadline_ns=1_500_000_000)]
    text = offered_qos_yaml(offers)
    assert text.splitlines()[:6] == ['- history: unknown', '  depth: 0', '  reliability: reliable',
                                    '  durability: volatile', '  deadline:', '    sec: 9223372036']
    assert '  deadline:\n    sec: 1\n    nsec: 500000000' in text
    assert parse_offered_qos_yaml(text) == offers
    # rosbag2 before Jazzy wrote the policies as integers.
    old = text.replace('history: unknown', 'history: 3').replace('reliability: reliable', 'reliability: 1') \
        .replace('durability: volatile', 'durability: 2').replace('liveliness: automatic', 'liveliness: 1')
    assert parse_offered_qos_yaml(old)[0] == offers[0]
    assert offered_qos_yaml([]) == '[]'
    with pytest.raises(ValueError, match='transient_local'):
        QosOffer(durability='latched')


def test_request_qos_follows_every_publisher():
    reliable, latched, best = QosOffer(), QosOffer(durability='transient_local'), QosOffer(reliability='best_effort')
    def policies(q):
        return q.reliability, q.durability, q.depth

    assert policies(request_qos([latched, latched], 50)) == ('reliable', 'transient_local', 50)
    assert policies(request_qos([latched, reliable], 50)) == ('reliable', 'volatile', 50)
    assert policies(request_qos([reliable, best], 5)) == ('best_effort', 'volatile', 5)
    assert policies(request_qos([], 5))[:2] == ('best_effort', 'volatile')


def test_select_topics_honours_hidden_exclude_explicit_and_own():
    graph = [('/odom', ['nav_msgs/msg/Odometry']), ('/_hidden/x', ['std_msgs/msg/String']),
             ('/recorder/status', ['diagnostic_msgs/msg/DiagnosticStatus']),
             ('/rosout', ['rcl_interfaces/msg/Log']), ('/pose', ['geometry_msgs/PoseStamped'])]
    own = ['/recorder/status']
    assert select_topics(graph, RecorderConfig(), own) == [
        ('/odom', 'nav_msgs/msg/Odometry'), ('/rosout', 'rcl_interfaces/msg/Log'),
        ('/pose', 'geometry_msgs/msg/PoseStamped')]
    assert [t for t, _ in select_topics(graph, RecorderConfig(exclude='^/rosout$'), own)] == ['/odom', '/pose']
    assert [t for t, _ in select_topics(graph, RecorderConfig(topics=('odom', '/_hidden/x')), own)] == \
        ['/odom', '/_hidden/x']
    with pytest.raises(ValueError, match="'zstd', 'lz4', 'none'"):
        RecorderConfig(compression='gzip')


def test_recorder_status_round_trip_and_coverage():
    status = RecorderStatus('recording', 'run.mcap', 12, {
        '/odom': TopicStatus('nav_msgs/msg/Odometry', 1, 10), '/path': TopicStatus('nav_msgs/msg/Path', 0, 2)})
    assert RecorderStatus.from_key_values(status.to_key_values()) == status
    assert status.covers(['odom'])
    assert not status.covers(['/odom', '/path'])           # /path has no matched publisher
    assert not status.covers(['/odom'], {'/odom': 2})
    assert not RecorderStatus('finished', '', 0, status.topics).covers(['/odom'])


def test_recording_writes_profile_schemas_and_channels(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    path = tmp_path / 'small.mcap'
    rec = McapRecording(path, compression='lz4')
    channel = rec.add_channel('/chatter', 'std_msgs/String', [QosOffer()], 'RIHS01_00')
    for i in range(3):
        rec.write(channel, serialize_message(String(data=f'hello {i}')), 1000 + i, 500 + i)
    with pytest.raises(ValueError, match='already'):
        rec.add_channel('/chatter', 'std_msgs/msg/String')
    summary = rec.close()
    assert summary.messages == 3 and summary.topics[0].messages == 3
    with pytest.raises(FileExistsError):
        McapRecording(path)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        (schema,) = reader.get_summary().schemas.values()
        assert (schema.name, schema.encoding) == ('std_msgs/msg/String', 'ros2msg')
        (ch,) = reader.get_summary().channels.values()
        assert ch.message_encoding == 'cdr' and ch.metadata['topic_type_hash'] == 'RIHS01_00'
        assert reader.get_summary().chunk_indexes[0].compression == 'lz4'
        got = [(m.log_time, m.publish_time, m.sequence, d.data) for _, _, m, d in reader.iter_decoded_messages()]
    assert got == [(1000 + i, 500 + i, i + 1, f'hello {i}') for i in range(3)]


def test_bag_folder_is_what_rosbag2_and_rosbags_read(tmp_path):
    import yaml
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from quad_bringup.recorder.bag import METADATA_FILE, BagError, BagRecording, storage_files

    folder = tmp_path / 'run_bag'
    bag = BagRecording(folder, compression='zstd')
    # Written at once, before any message: a folder killed right away is still a bag.
    first = yaml.safe_load((folder / METADATA_FILE).read_text())['rosbag2_bagfile_information']
    assert (first['version'], first['storage_identifier'], first['ros_distro']) == (9, 'mcap', 'jazzy')
    assert first['relative_file_paths'] == ['run_bag_0.mcap'] and first['message_count'] == 0
    chatter = bag.add_channel('/chatter', 'std_msgs/msg/String',
                              [QosOffer(durability='transient_local')], 'RIHS01_' + '1' * 64)
    for i in range(5):
        bag.write(chatter, serialize_message(String(data=f'hello {i}')), 1_000 + i * 100, 900 + i * 100)
    bag.close()
    info = yaml.safe_load((folder / METADATA_FILE).read_text())['rosbag2_bagfile_information']
    assert '&id' not in (folder / METADATA_FILE).read_text(), 'no YAML aliases'
    assert info['message_count'] == 5
    assert info['starting_time'] == {'nanoseconds_since_epoch': 1000}
    assert info['duration'] == {'nanoseconds': 400}
    (topic,) = info['topics_with_message_count']
    assert topic['message_count'] == 5
    assert topic['topic_metadata'] == {
        'name': '/chatter', 'type': 'std_msgs/msg/String', 'serialization_format': 'cdr',
        'offered_qos_profiles': [{
            'history': 'unknown', 'depth': 0, 'reliability': 'reliable', 'durability': 'transient_local',
            'deadline': {'sec': 9223372036, 'nsec': 854775807}, 'lifespan': {'sec': 9223372036, 'nsec': 854775807},
            'liveliness': 'automatic', 'liveliness_lease_duration': {'sec': 9223372036, 'nsec': 854775807},
            'avoid_ros_namespace_conventions': False}],
        'type_description_hash': 'RIHS01_' + '1' * 64}
    assert info['files'] == [{'path': 'run_bag_0.mcap', 'starting_time': {'nanoseconds_since_epoch': 1000},
                              'duration': {'nanoseconds': 400}, 'message_count': 5}]
    assert (info['compression_format'], info['compression_mode'], info['custom_data']) == ('', '', {})

    from quad_bringup.recorder.sample import read_with_rosbags

    messages, count, connections = read_with_rosbags(folder)
    assert count == 5 and [m.data for m in messages['/chatter']] == [f'hello {i}' for i in range(5)]
    assert connections['/chatter'].digest == 'RIHS01_' + '1' * 64
    assert storage_files(folder) == [folder / 'run_bag_0.mcap']
    assert storage_files(folder / 'run_bag_0.mcap') == [folder / 'run_bag_0.mcap']

    # The MCAP carries the same metadata in the record rosbag2's storage (and `reindex`) read.
    from mcap.reader import make_reader
    with open(folder / 'run_bag_0.mcap', 'rb') as f:
        (record,) = [m for m in make_reader(f).iter_metadata() if m.name == 'rosbag2']
    assert yaml.safe_load(record.metadata['serialized_metadata'])['message_count'] == 5

    with pytest.raises(BagError, match='not empty'):
        BagRecording(folder)
    BagRecording(folder, overwrite=True).close()                 # replaces the bag it finds
    (folder / 'notes.txt').write_text('mine')
    with pytest.raises(BagError, match='notes.txt'):
        BagRecording(folder, overwrite=True)                      # but never anything else
    with pytest.raises(BagError, match='no metadata.yaml'):
        storage_files(tmp_path)


def test_metadata_follows_every_chunk_on_disk(tmp_path):
    """After each chunk reaches the disk, metadata.yaml counts what is in the file: what a
    recorder killed later leaves is consistent."""
    import yaml
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from quad_bringup.recorder.bag import METADATA_FILE, BagRecording

    bag = BagRecording(tmp_path / 'b')
    channel = bag.add_channel('/chatter', 'std_msgs/msg/String', [QosOffer()])
    for i in range(3):
        bag.write(channel, serialize_message(String(data='x')), 10 + i, 10 + i)
    assert bag.flush_if_older(0.0)
    info = yaml.safe_load((tmp_path / 'b' / METADATA_FILE).read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == 3 and info['topics_with_message_count'][0]['message_count'] == 3
    bag.close()


def test_recorder_config_refuses_an_mcap_output_and_bad_regex():
    with pytest.raises(ValueError, match='bag folder'):
        RecorderConfig(output='run.mcap')
    with pytest.raises(ValueError, match='no regular expression'):
        RecorderConfig(exclude='(')
    with pytest.raises(ValueError, match=r'max_chunk_age = 0.0 is out of range'):
        RecorderConfig(max_chunk_age=0.0)
