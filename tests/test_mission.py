"""The orchestrator end to end: real processes, a real MCAP read back, faults handled."""
from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import numpy as np
from quad_bringup.launch import processes_on_domain as on_domain
from quad_bringup.waiting import spin_until

MISSION = ['ros2', 'run', 'quad_bringup', 'mission', '--no-progress']
# Topics of a spiral flight and the least each must hold for the smoke scenario's 1000 steps.
EXPECTED = {'/odom': 1001, '/clock': 1001, '/disturbance': 1000, '/pose': 80, '/status': 10,
            '/cmd': 1000, '/reference': 1000, '/tracking_error': 1000, '/tf': 200, '/tf_static': 1}


def processes_on_domain(domain: int) -> list[str]:
    """Command lines of live processes started with ROS_DOMAIN_ID=domain (the test's excluded)."""
    return on_domain(domain, exclude=(os.getpid(),))


def start_mission(ros_env, ros_domain, out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([*MISSION, '--output', str(out), '--domain-id', str(ros_domain), *args],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def read_mcap(bag: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from quad_bringup.recorder.bag import storage_files

    (path,) = storage_files(bag)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts: dict[str, int] = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert decoded is not None
        return summary, counts


def test_smoke_scenario_end_to_end(ros_env, ros_domain, tmp_path):
    out = tmp_path / 'smoke'
    proc = start_mission(ros_env, ros_domain, out, '--scenario', 'smoke')
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr + stdout
    assert 'MAE x' in stdout and 'recording' in stdout

    summary, counts = read_mcap(out / 'bag')
    for topic, least in EXPECTED.items():
        assert counts.get(topic, 0) >= least, f'{topic}: {counts.get(topic)} < {least}'
    channels = {c.topic: c for c in summary.channels.values()}
    schemas = summary.schemas
    assert summary.statistics.message_count == sum(counts.values())
    for topic in EXPECTED:
        channel = channels[topic]
        assert channel.message_encoding == 'cdr'
        assert schemas[channel.schema_id].encoding == 'ros2msg'
        assert 'offered_qos_profiles' in channel.metadata
    assert schemas[channels['/cmd'].schema_id].name == 'quad_msgs/msg/ThrustTorque'
    assert b'MSG: geometry_msgs/Vector3' in schemas[channels['/cmd'].schema_id].data

    # The run's bag is a rosbag2 bag: an independent reader opens the folder and decodes every
    # message, its metadata counts what the file holds.
    from quad_bringup.recorder.bag import read_metadata
    from quad_bringup.recorder.sample import read_with_rosbags
    bagged, count, connections = read_with_rosbags(out / 'bag')
    assert {t: len(m) for t, m in bagged.items()} == counts and count == sum(counts.values())
    info = read_metadata(out / 'bag')
    assert {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']
            if t['message_count']} == counts
    assert connections['/tf'].digest == TF_MESSAGE_HASH
    assert bagged['/tf'][0].transforms[0].child_frame_id == 'base_link'

    from quad_bringup.rerun.convert import rrd_entities
    entities = rrd_entities(out / 'run.rrd')
    assert entities, 'the Rerun recording has no entities'
    assert_importer_draws_the_transforms(out / 'bag', tmp_path / 'imported.rrd', bagged)
    for figure in ('tracking.png', 'errors.png', 'path_3d.png'):
        assert (out / figure).stat().st_size > 1000
    assert processes_on_domain(ros_domain) == []


#: RIHS01 type hash of tf2_msgs/msg/TFMessage in ROS 2 Jazzy (share/tf2_msgs/msg/TFMessage.json of
#: an apt Jazzy install): ours, built from the same definition where no ROS provides it, matches.
TF_MESSAGE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def assert_importer_draws_the_transforms(bag: Path, rrd: Path, bagged) -> None:
    """Rerun's own MCAP importer (rerun-sdk 0.41) turns /tf into Transform3D rows from 'world' to
    'base_link' at the recorded positions, so its views can place the vehicle by TF."""
    from rerun.chunk import RrdReader

    done = subprocess.run(['ros2', 'run', 'quad_bringup', 'replay', str(bag), '--importer', '--save', str(rrd)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    translations, parents, children = [], set(), set()
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != '/tf' or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if 'Transform3D:translation' not in batch.schema.names:
            continue
        translations += [row[0] for row in batch.column('Transform3D:translation').to_pylist()]
        parents.update(row[0] for row in batch.column('Transform3D:parent_frame').to_pylist())
        children.update(row[0] for row in batch.column('Transform3D:child_frame').to_pylist())
    assert (parents, children) == ({'world'}, {'base_link'})
    recorded = [(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z)
                for msg in bagged['/tf'] for t in msg.transforms]
    assert len(translations) == len(recorded)
    # The same positions (each coordinate as a multiset; Rerun stores float32).
    assert np.allclose(np.sort(np.array(translations), axis=0), np.sort(np.array(recorded), axis=0), atol=1e-4)


def wait_until_flying(node, proc, seconds: float) -> None:
    """Spin the test node until the plant's status shows `seconds` of simulated flight."""
    from quad_msgs.msg import SimStatus
    latest = []
    node.create_subscription(SimStatus, 'status', latest.append, 10)
    spin_until(node.executor, lambda: proc.poll() is not None or (latest and latest[-1].sim_time >= seconds),
               180.0, what=f'{seconds} s of simulated flight')
    assert proc.poll() is None, proc.communicate()[1]


def test_sigint_mid_run_finalises_the_recording(ros_env, ros_domain, rclpy_node, tmp_path):
    out = tmp_path / 'interrupted'
    proc = start_mission(ros_env, ros_domain, out, '--scenario', 'paper_spiral', '--duration', '30')
    wait_until_flying(rclpy_node, proc, 1.0)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert 'interrupted' in stderr
    summary, counts = read_mcap(out / 'bag')
    assert summary is not None and counts.get('/odom', 0) > 10
    assert processes_on_domain(ros_domain) == []


def test_a_dead_controller_is_reported_and_everything_cleaned_up(ros_env, ros_domain, rclpy_node, tmp_path):
    out = tmp_path / 'killed'
    proc = start_mission(ros_env, ros_domain, out, '--scenario', 'paper_spiral', '--duration', '30')
    wait_until_flying(rclpy_node, proc, 0.5)
    controllers = [int(e.name) for e in Path('/proc').iterdir() if e.name.isdigit()
                   and _is_controller(e, ros_domain)]
    assert controllers, 'no controller process found'
    for pid in controllers:
        os.kill(pid, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert 'controller died' in stderr, stderr
    summary, counts = read_mcap(out / 'bag')
    assert counts.get('/odom', 0) > 0
    assert processes_on_domain(ros_domain) == []


def _is_controller(entry: Path, domain: int) -> bool:
    try:
        cmdline = (entry / 'cmdline').read_bytes()
        environ = (entry / 'environ').read_bytes().split(b'\0')
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return False
    return b'lib/quad_control/controller' in cmdline and f'ROS_DOMAIN_ID={domain}'.encode() in environ


def test_bad_scenarios_and_existing_outputs_are_refused(tmp_path, ros_env):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('controller: ladrc\ntracking:\n  spiral: {radius: -1.0}\n')
    result = subprocess.run([*MISSION, '--scenario', str(bad), '--output', str(tmp_path / 'o1')],
                            capture_output=True, text=True, env=ros_env, timeout=120)
    assert result.returncode == 2 and 'radius' in result.stderr
    typo = tmp_path / 'typo.yaml'
    typo.write_text('controller: ladrc\ntracking: {spiral: {}}\nplann: {}\n')
    result = subprocess.run([*MISSION, '--scenario', str(typo), '--output', str(tmp_path / 'o2')],
                            capture_output=True, text=True, env=ros_env, timeout=120)
    assert result.returncode == 2 and "'plann'" in result.stderr
    existing = tmp_path / 'exists'
    existing.mkdir()
    (existing / 'keep.txt').write_text('mine')
    result = subprocess.run([*MISSION, '--scenario', 'smoke', '--output', str(existing)],
                            capture_output=True, text=True, env=ros_env, timeout=120)
    assert result.returncode == 1 and 'exists' in result.stderr
    assert (existing / 'keep.txt').read_text() == 'mine'
    assert subprocess.run([*MISSION, '--help'], capture_output=True, text=True, env=ros_env,
                          timeout=60).stdout.count('--controller') >= 1


def test_numbers_outside_their_range_are_refused_before_anything_starts(tmp_path, ros_env):
    """--domain-id beyond ROS 2's 0..232 (Linux) once gave only an RTPS 'port number is too high'
    error, exit 1 and an empty output folder; every number is now checked by argparse: exit 2,
    the option and its range named, no process started, nothing created."""
    cases = [(['--domain-id', '300'], "argument --domain-id: 300 is out of range: allowed 0..232 (ROS 2's valid "
                                      'domain IDs on Linux)'),
             (['--domain-id', '-1'], 'argument --domain-id: -1 is out of range: allowed 0..232'),
             (['--seed', '-1'], 'argument --seed: -1 is out of range: allowed 0..4294967295'),
             (['--seed', '4294967296'], 'argument --seed: 4294967296 is out of range'),
             (['--duration', 'inf'], 'argument --duration: inf is not a finite number; allowed > 0'),
             (['--duration', '0'], 'argument --duration: 0 is out of range: allowed > 0'),
             (['--vehicles', '0'], 'argument --vehicles: 0 is out of range: allowed >= 1'),
             (['--vehicles', '2', '--departure-spacing', 'nan'], 'argument --departure-spacing: nan is not a finite'),
             (['--vehicles', '2', '--departure-spacing', '-1'], 'argument --departure-spacing: -1 is out of range')]
    for i, (extra, message) in enumerate(cases):
        out = tmp_path / f'out{i}'
        result = subprocess.run([*MISSION, '--scenario', 'smoke', '--output', str(out), *extra],
                                capture_output=True, text=True, env=ros_env, timeout=120)
        assert result.returncode == 2, (extra, result.stderr)
        assert f'mission: error: {message}' in result.stderr, (extra, result.stderr)
        assert not out.exists(), f'{extra}: {out} was created'
        assert 'RTPS' not in result.stderr and 'Traceback' not in result.stderr, extra
    assert processes_on_domain(300) == []
    shown = subprocess.run([*MISSION, '--help'], capture_output=True, text=True, env=ros_env, timeout=60).stdout
    assert '0..232 (the valid range on Linux' in ' '.join(shown.split())


def command_jumps(commands, switch_steps, window: int = 50):
    """For each switch step s: (J, R) with J = |u_s - u_(s-1)| per component (thrust, torque x, y,
    z) and R the outgoing controller's largest per-step change over the `window` steps before
    (quad_control/test/test_switching.py defines the bound)."""
    by_step = {int(c.step): (c.thrust, c.torque.x, c.torque.y, c.torque.z) for c in commands}
    u = np.array([by_step[k] for k in range(max(by_step) + 1)])
    change = np.abs(np.diff(u, axis=0))
    return [(change[s - 1], change[s - 1 - window:s - 1].max(axis=0)) for s in switch_steps]


def test_spiral_with_two_scheduled_switches(ros_env, ros_domain, tmp_path):
    """ladrc -> lqr at 1.5 s -> pid at 3 s, scheduled in the scenario: both switches happen at
    their steps, the command does not jump at either (within one step of the outgoing law),
    the recording and the Rerun conversion show them."""
    import yaml

    from quad_bringup.paths import scenario_directory
    from quad_bringup.recorder.sample import read_with_rosbags
    from quad_bringup.rerun.convert import rrd_entities

    smoke = yaml.safe_load((scenario_directory() / 'smoke.yaml').read_text())
    scenario = tmp_path / 'switching.yaml'
    scenario.write_text(yaml.safe_dump({**smoke, 'description': 'smoke with two switches',
                                        'switch': [{'time': 1.5, 'to': 'lqr'}, {'time': 3.0, 'to': 'pid'}]}))
    out = tmp_path / 'switching'
    proc = start_mission(ros_env, ros_domain, out, '--scenario', str(scenario))
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr + stdout

    bagged, _, _ = read_with_rosbags(out / 'bag')
    switches = bagged['/controller_switch']
    assert [(s.from_controller, s.to_controller, s.reason, int(s.step), s.bumpless) for s in switches] == [
        ('ladrc', 'lqr', 'schedule', 375, True), ('lqr', 'pid', 'schedule', 750, True)]
    for (jump, bound), s in zip(command_jumps(bagged['/cmd'], [375, 750]), switches):
        assert np.all(jump <= bound), f'switch at step {s.step}: jump {jump} > one step of the outgoing law {bound}'
    entities = rrd_entities(out / 'run.rrd')
    assert entities.get('/events/controller_switch') == 2
    assert 'switched ladrc -> lqr at step 375' in (out / 'logs' / 'controller.log').read_text()


def test_three_vehicles_in_one_world_one_crashing(ros_env, ros_domain, tmp_path):
    """A scenario's vehicles: list: one world, one bag; every vehicle's odometry (and /clock)
    carries the same stamps from the recording; per-vehicle MAE in the summary; the knocked
    vehicle crashes while the others fly to the end; the Rerun recording has every vehicle."""
    import yaml

    from quad_bringup.paths import scenario_directory
    from quad_bringup.recorder.sample import read_with_rosbags
    from quad_bringup.rerun.convert import rrd_entities

    smoke = yaml.safe_load((scenario_directory() / 'smoke.yaml').read_text())
    scenario = tmp_path / 'three.yaml'
    knock = {'pulses': [{'start': 1.0, 'duration': 0.3, 'torque': [6.0, 0.0, 0.0]}]}
    scenario.write_text(yaml.safe_dump({**smoke, 'description': 'three vehicles, the second knocked over',
                                        'vehicles': [{'name': 'uav1', 'controller': 'pid'},
                                                     {'name': 'uav2', 'controller': 'lqr', 'disturbances': knock,
                                                      'offset': [0.0, 6.0, 0.0]},
                                                     {'name': 'uav3', 'offset': [0.0, 12.0, 0.0],
                                                      'vehicle': {'mass_scale': 1.2}}]}))
    out = tmp_path / 'three'
    proc = start_mission(ros_env, ros_domain, out, '--scenario', str(scenario))
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 1, 'a crashed vehicle fails the mission\n' + stderr + stdout
    rows = {line.split()[0]: line.split() for line in stdout.splitlines() if line.startswith('uav')}
    assert {'uav1', 'uav2', 'uav3'} <= set(rows), stderr + stdout
    assert rows['uav2'][-1] == 'CRASHED' and rows['uav1'][-1] == rows['uav3'][-1] == 'ok', stdout
    assert [rows[v][1] for v in ('uav1', 'uav2', 'uav3')] == ['pid', 'lqr', 'ladrc']
    for v in ('uav1', 'uav3'):
        assert all(0.0 <= float(x) < 0.05 for x in rows[v][3:6]), f'{v} tracked: {rows[v]}'

    bagged, _, _ = read_with_rosbags(out / 'bag')
    stamps = {t: [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in bagged[t]]
              for t in ('/uav1/odom', '/uav2/odom', '/uav3/odom')}
    steps = [k * 4_000_000 for k in range(1001)]
    for topic, seq in stamps.items():
        assert sorted(set(seq)) == steps, f'{topic}: every step once on the world clock'
    assert sorted({m.clock.sec * 10**9 + m.clock.nanosec for m in bagged['/clock']}) == steps
    assert len(bagged['/clock']) == 1001, 'one /clock message per step for the whole world'
    frames = {t.child_frame_id for m in bagged['/tf'] for t in m.transforms}
    assert frames == {'uav1/base_link', 'uav2/base_link', 'uav3/base_link'}
    entities = rrd_entities(out / 'run.rrd')
    for v in ('uav1', 'uav2', 'uav3'):
        assert f'/world/{v}/vehicle' in entities and f'/plots/position/x/actual/{v}' in entities
        assert (out / v / 'tracking.png').stat().st_size > 1000
    assert (out / 'vehicles_top_view.png').stat().st_size > 1000
    assert processes_on_domain(ros_domain) == []
