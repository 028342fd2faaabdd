"""Replay: column-wise CDR decoding, RunData, the .rrd conversion, blueprints and figures.

Recordings here are written without a graph (quad_bringup.recorder.sample.write_sample_recording / McapRecording
with real CDR from rclpy's serializer); test_recorder.py covers recordings made over DDS.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
from pathlib import Path

import numpy as np
import pytest

from quad_bringup.rerun import blueprint as bp
from quad_bringup.mcap_schema import QosOffer, message_definition
from quad_bringup.recorder.mcap_writer import McapRecording
from quad_bringup.recorder.sample import write_sample_recording
from quad_bringup.rerun.convert import convert, rrd_entities
from quad_bringup.rerun.decoder import LayoutError, decode_columns, parse_schema
from quad_bringup.rerun.importer import import_with_rerun
from quad_bringup.rerun.run_data import read_run

REPLAY = ['ros2', 'run', 'quad_bringup', 'replay']
SAMPLE_SECONDS = 4.0


@pytest.fixture(scope='module')
def sample(tmp_path_factory):
    path = tmp_path_factory.mktemp('sample') / 'run.mcap'
    write_sample_recording(path, SAMPLE_SECONDS, np.random.default_rng(3))
    return path


def _defs(type_name):
    definition = message_definition(type_name)
    return parse_schema(definition.name, definition.text), '/'.join(definition.name.split('/')[::2])


def _mcap_ros2(type_name, payloads):
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    d = message_definition(type_name)
    decode = DecoderFactory().decoder_for('cdr', Schema(id=1, name=d.name, encoding=d.encoding, data=d.data))
    return [decode(p) for p in payloads]


def test_column_decoding_equals_per_message_decoding_across_layouts():
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import SimStatus
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(11)
    frames = ['world', 'w', 'abcde', 'world', 'map_long_frame_name']   # equal and unequal lengths
    odoms = []
    for i in range(40):
        m = Odometry()
        m.header.frame_id, m.child_frame_id = frames[i % len(frames)], frames[(i * 3) % len(frames)]
        m.header.stamp.sec, m.header.stamp.nanosec = i, 1000 * i
        m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = rng.normal(size=3)
        m.pose.covariance = list(rng.normal(size=36))
        m.twist.twist.angular.z = float(i)
        odoms.append(serialize_message(m))
    defs, root = _defs('nav_msgs/msg/Odometry')
    cols = decode_columns(defs, root, odoms)
    ref = _mcap_ros2('nav_msgs/msg/Odometry', odoms)
    assert list(cols['header.frame_id']) == [r.header.frame_id for r in ref]
    assert list(cols['child_frame_id']) == [r.child_frame_id for r in ref]
    assert np.array_equal(cols['pose.pose.position.y'], [r.pose.pose.position.y for r in ref])
    assert np.array_equal(cols['pose.covariance'], [list(r.pose.covariance) for r in ref])
    assert np.array_equal(cols['twist.twist.angular.z'], np.arange(40.0))
    assert cols['header.stamp.nanosec'].dtype == np.uint32

    status = [serialize_message(SimStatus(step=k, crashed=bool(k % 2), crash_reason='x' * (k % 3),
                                          real_time_factor=k / 7)) for k in range(9)]
    defs, root = _defs('quad_msgs/msg/SimStatus')
    cols = decode_columns(defs, root, status)
    assert list(cols['crash_reason']) == ['x' * (k % 3) for k in range(9)]
    assert list(cols['crashed']) == [bool(k % 2) for k in range(9)]
    assert np.allclose(cols['real_time_factor'], np.arange(9) / 7)
    with pytest.raises(LayoutError):
        decode_columns(defs, root, [status[0][:20]])          # truncated payload


def test_sample_recording_is_reproducible(tmp_path):
    def content(path):
        # Decoded values, not bytes: rclpy's serializer leaves CDR alignment padding uninitialised.
        run = read_run(path)
        series = {name: {k: v.tolist() for k, v in s.values.items()} | {'t': s.t.tolist(),
                                                                        'log': s.log_time.tolist()}
                  for name in ('odom', 'reference', 'tracking_error', 'cmd', 'disturbance', 'status')
                  if (s := getattr(run, name)) is not None}
        shapes = [(s.kind, s.center.tolist(), s.size.tolist(), s.name) for s in run.obstacles]
        return series, shapes, run.path.tolist()

    a, b, c = tmp_path / 'a.mcap', tmp_path / 'b.mcap', tmp_path / 'c.mcap'
    for path, seed in ((a, 5), (b, 5), (c, 6)):
        write_sample_recording(path, 2.0, np.random.default_rng(seed))
    assert content(a) == content(b)
    assert content(a)[0]['disturbance'] != content(c)[0]['disturbance']


def test_read_run_arrays_units_and_frames(sample):
    run = read_run(sample)
    n = int(SAMPLE_SECONDS * 250)
    assert len(run.odom) == len(run.reference) == len(run.cmd) == len(run.tracking_error) == n
    assert np.allclose(np.diff(run.odom.t), 0.004)
    assert np.allclose(np.linalg.norm(run.odom.values['quaternion'], axis=1), 1.0)
    # tracking_error is reference - position (controller convention), matched by stamp here.
    assert np.allclose(run.tracking_error.values['error'],
                       run.reference.values['position'] - run.odom.values['position'])
    assert run.disturbance_frame == 'base_link'
    kinds = sorted(s.kind for s in run.obstacles)
    assert kinds == ['cylinder', 'cylinder', 'sphere', 'sphere', 'sphere', 'sphere']  # 2 domed cylinders, 2 domes
    assert run.path.shape[1] == 3 and len(run.path) > 100
    assert run.notes == [] and run.topics['/odom'] == n


def test_repeated_stamps_and_resets_are_handled(tmp_path):
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    path = tmp_path / 'resets.mcap'
    rec = McapRecording(path)
    channel = rec.add_channel('/uav1/odom', 'nav_msgs/msg/Odometry', [QosOffer()])
    # Run 1: steps 0..4, step 2 re-published twice (lockstep resend); then a reset: steps 0..2.
    for run, steps in ((1, [0, 1, 2, 2, 2, 3, 4]), (2, [0, 1, 2])):
        for k in steps:
            m = Odometry()
            m.header.stamp.nanosec = k * 4_000_000
            m.pose.pose.position.x = float(run * 10 + k)
            m.pose.pose.orientation.w = 1.0
            rec.write(channel, serialize_message(m), 1, 1)
    rec.close()
    run = read_run(path)
    assert run.odom.values['position'][:, 0].tolist() == [20.0, 21.0, 22.0]
    assert any('reset' in n for n in run.notes)
    assert run.reference is None


def test_convert_writes_the_expected_entities(sample, tmp_path):
    rrd = tmp_path / 'run.rrd'
    result = convert(sample, rrd)
    assert result.success, result.message
    rows = rrd_entities(rrd)
    n = int(SAMPLE_SECONDS * 250)
    expected = {'/world/vehicle', '/world/trajectory', '/world/reference', '/world/path',
                '/world/obstacles/cylinders', '/world/obstacles/spheres', '/world/vehicle/disturbance/force',
                *(f'/plots/position/{a}/{k}' for a in 'xyz' for k in ('actual', 'reference')),
                *(f'/plots/tracking_error/{a}' for a in 'xyz'), '/plots/command/thrust',
                *(f'/plots/disturbance/force/{a}' for a in 'xyz')}
    assert expected <= set(rows) and set(result.entities) <= set(rows)
    assert rows['/world/vehicle'] == n + 1          # n transforms + the static axes
    assert rows['/plots/command/thrust'] == n + 1   # n scalars + the static series style

    from rerun.chunk import RrdReader

    reader = RrdReader(rrd)
    (recording,) = reader.recordings()
    assert recording.application_id == 'quadstack_replay' and reader.blueprints()
    run = read_run(sample)
    translations, times = [], []
    for chunk in reader.stream():
        if chunk.entity_path == '/world/vehicle' and not chunk.is_static:
            batch = chunk.to_record_batch()
            translations += batch.column('Transform3D:translation').to_pylist()
            times += batch.column('sim_time').to_pylist()
    order = np.argsort([t.total_seconds() if hasattr(t, 'total_seconds') else t for t in times])
    got = np.array([row[0] for row in translations])[order]
    assert np.allclose(got, run.odom.values['position'], atol=1e-4)   # float32 in Rerun
    verify = subprocess.run(['rerun', 'rrd', 'verify', str(rrd)], capture_output=True, text=True,
                            timeout=120)
    assert verify.returncode == 0, verify.stderr


def test_shipped_blueprint_loads_and_matches_rerun_importer(sample, tmp_path):
    from rerun.chunk import RrdReader

    shipped_path = bp.shipped_blueprint()
    assert shipped_path.is_file()
    (entry,) = RrdReader(shipped_path).blueprints()
    assert entry.application_id == bp.MCAP_APPLICATION_ID
    shipped = RrdReader(shipped_path)
    import pyarrow as pa

    def leaves(value):
        if isinstance(value, (list, tuple)):
            for item in value:
                yield from leaves(item)
        elif isinstance(value, dict):
            for item in value.values():
                yield from leaves(item)
        elif isinstance(value, (str, float)):      # names, paths, selectors, sizes
            yield str(value)

    def strings(batch):
        # Ids (row ids, view/visualizer uuids as bytes or ints) and times differ between writes.
        return ' '.join(' '.join(leaves(batch.column(i).to_pylist())) for i, f in enumerate(batch.schema)
                        if not pa.types.is_timestamp(f.type) and not f.name.startswith('rerun.controls'))

    text = ' '.join(strings(chunk.to_record_batch()) for chunk in shipped.stream(store=entry))
    for _, entity, component, selector, _, _ in bp.MCAP_SERIES:
        assert component in text and selector in text
    # Regenerating gives the same views (ids differ, contents do not).
    uuid = re.compile(r'[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}')

    def contents(path):
        reader = RrdReader(path)
        (store,) = reader.blueprints()
        return sorted(uuid.sub('ID', f'{c.entity_path} {strings(c.to_record_batch())}')
                      for c in reader.stream(store=store))

    assert contents(bp.write_blueprint(tmp_path / 'again.rbl')) == contents(shipped_path)

    # What the layout refers to exists in Rerun's own import of a recording.
    rrd = tmp_path / 'imported.rrd'
    import_with_rerun(sample, rrd)
    reader = RrdReader(rrd)
    components: dict[str, set] = {}
    struct_fields: dict[str, object] = {}
    for chunk in reader.stream():
        batch = chunk.to_record_batch()
        components.setdefault(chunk.entity_path, set()).update(batch.schema.names)
        for name in batch.schema.names:
            struct_fields[f'{chunk.entity_path}@{name}'] = batch.schema.field(name).type
    def field_type(kind, path: str):
        for part in path.strip('.').split('.'):
            if part.endswith('[]'):
                kind = kind.field(part[:-2]).type.value_type
            else:
                kind = kind.field(part).type
        return kind

    selected = [(entity, component, selector) for entity, component, selector, *_ in bp.MCAP_TRAILS] + \
        [(entity, component, selector) for _, entity, component, selector, *_ in bp.MCAP_SERIES]
    for entity, component, selector in selected:
        assert component in components[f'/{entity}'], (entity, component)
        kind = struct_fields[f'/{entity}@{component}'].value_type      # List<Struct>
        *prefix, last = [part.strip() for part in selector.split('|')]
        for part in prefix:                                              # e.g. '.poses[]'
            kind = field_type(kind, part)
        for path in re.findall(r'(\.[\w.]+)!?', last):                 # '.a.b' or pack(.a!, .b!)
            assert str(field_type(kind, path)) == 'double', (entity, selector, path)
    assert reader.blueprints()                      # the layout travels inside the file
    verify = subprocess.run(['rerun', 'rrd', 'verify', str(shipped_path)], capture_output=True,
                            text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr


def test_figures_and_their_numbers(sample, tmp_path):
    from quad_bringup.figures import FIGURES, make_figures, tracking_metrics

    result = make_figures(sample, tmp_path, convergence={'hamt_aisl_pso': [5.0, 3.0, 2.5]})
    assert set(FIGURES) <= set(result.paths) and result.message == 'ok'
    for name in FIGURES:
        assert Path(result.paths[name]).stat().st_size > 10_000, name
    metrics = json.loads(Path(result.paths['metrics']).read_text())
    run = read_run(sample)
    mae = np.mean(np.abs(run.tracking_error.values['error']), axis=0)
    assert [metrics['tracking'][a]['mae'] for a in 'xyz'] == pytest.approx(mae)
    assert metrics['convergence_final'] == {'hamt_aisl_pso': 2.5}
    assert len(metrics['pulses_s']) >= 1 and metrics['flown_length_m'] > 0
    assert tracking_metrics(run)['x']['max_abs'] >= mae[0]

    bare = read_run(sample)
    bare.tracking_error = bare.reference = bare.disturbance = None
    bare.obstacles, bare.path = [], None
    partial = make_figures(bare, tmp_path / 'partial')
    assert 'tracking' in partial.paths and 'errors' not in partial.paths
    assert 'errors' in partial.message and 'convergence' in partial.message


def test_replay_cli(sample, tmp_path):
    out = tmp_path / 'cli.rrd'
    done = subprocess.run([*REPLAY, str(sample), '--save', str(out), '--figures', str(tmp_path / 'figs')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0 and (tmp_path / 'figs' / 'errors.png').exists()
    assert '/world/vehicle' in rrd_entities(out)
    bad = subprocess.run([*REPLAY, str(tmp_path / 'none.mcap')], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'no such bag folder or MCAP file' in bad.stderr


def test_replay_refuses_what_is_not_mcap_with_its_reason(sample, tmp_path):
    """A file that does not start with MCAP's magic is a bad argument (exit 2) naming the path,
    not a traceback from the MCAP reader; the same for a bag folder whose storage file is not MCAP."""
    cases = {'noise.mcap': bytes(range(256)) * 16, 'empty.mcap': b'', 'short.mcap': b'\x89MC',
             'notes.txt': b'not a recording\n'}
    for name, data in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        out = tmp_path / f'{name}.rrd'
        done = subprocess.run([*REPLAY, str(path), '--save', str(out)], capture_output=True, text=True, timeout=60)
        assert done.returncode == 2, (name, done.stderr)
        assert f'replay: error: {path}: not an MCAP file (' in done.stderr, (name, done.stderr)
        assert 'Traceback' not in done.stderr and not out.exists(), name
    from quad_bringup.recorder.bag import BagError, BagRecording, storage_files

    folder = tmp_path / 'bag'
    BagRecording(folder).close()
    (folder / 'bag_0.mcap').write_bytes(cases['noise.mcap'])
    with pytest.raises(BagError, match='bag_0.mcap: not an MCAP file'):
        storage_files(folder)
    done = subprocess.run([*REPLAY, str(folder), '--save', str(tmp_path / 'bag.rrd')], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and 'bag_0.mcap: not an MCAP file (it starts with' in done.stderr, done.stderr
    # A real recording still passes the check, and so does one cut short (it keeps its leading magic).
    assert storage_files(sample) == [sample]
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(sample.read_bytes()[:len(sample.read_bytes()) // 2])
    assert storage_files(cut) == [cut]


def _display_without_a_server() -> str:
    """An X display name no server listens on here (no socket of that number, abstract or not)."""
    sockets = Path('/proc/net/unix').read_text() if Path('/proc/net/unix').exists() else ''
    number = next(n for n in range(57, 200) if f'/tmp/.X11-unix/X{n}' not in sockets
                  and not Path(f'/tmp/.X11-unix/X{n}').exists())
    return f':{number}'


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex(('127.0.0.1', port)) == 0


@pytest.mark.skipif(_listening(9876), reason='a Rerun viewer listens on 127.0.0.1:9876 here: a replay without '
                    '--save streams to it, so "no viewer" cannot be set up')
def test_replay_without_save_says_when_no_viewer_can_be_reached(sample, tmp_path):
    """No --save and no viewer: a clear error suggesting --save and exit 3 (exit 1 means a recording
    without odometry or reference), not the SDK's gRPC RuntimeError seconds later."""
    env = {k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'WAYLAND_DISPLAY', 'WAYLAND_SOCKET')}
    for extra in ([], ['--importer']):
        done = subprocess.run([*REPLAY, str(sample), *extra], capture_output=True, text=True, env=env, timeout=60)
        assert done.returncode == 3, done.stderr
        assert 'replay: error: no Rerun viewer listens on 127.0.0.1:9876 and there is no display' in done.stderr
        assert '--save FILE.rrd' in done.stderr and 'Traceback' not in done.stderr
    # A display nothing serves: the viewer is started, never listens, and the replay says so.
    env['DISPLAY'] = _display_without_a_server()
    done = subprocess.run([*REPLAY, str(sample)], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 3, done.stderr
    assert 'the Rerun viewer started for this replay did not listen on 127.0.0.1:9876' in done.stderr
    assert '--save FILE.rrd' in done.stderr and 'Traceback' not in done.stderr
    shown = subprocess.run([*REPLAY, '--help'], capture_output=True, text=True, timeout=60).stdout
    assert '3 no --save and no Rerun viewer could\nbe reached' in shown and '1 the recording lacks odometry' in shown


@pytest.mark.skipif(not Path('/usr/share/vulkan/icd.d').is_dir() or shutil.which('rerun') is None,
                    reason='no Vulkan driver (apt-get install mesa-vulkan-drivers)')
def test_headless_screenshot_of_the_replay(sample, tmp_path):
    from quad_bringup.rerun.importer import screenshot

    rrd = tmp_path / 'shot.rrd'
    convert(sample, rrd)
    png = tmp_path / 'shot.png'
    problems = screenshot(rrd, png, window_size='1024x640', sim_time=2.0, settle=1.5)
    assert problems == []
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 50_000
    # Rerun's own import with the shipped layout: every mapping and selector resolves.
    imported = tmp_path / 'imported.rrd'
    import_with_rerun(sample, imported)
    assert screenshot(imported, tmp_path / 'imported.png', window_size='1024x640', sim_time=3.0,
                      timeline='ros2_timestamp', settle=1.5) == []
