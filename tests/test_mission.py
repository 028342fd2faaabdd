"""The orchestrator end to end: real processes, a real MCAP read back, faults handled."""
from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

from quad_bringup.launch import processes_on_domain as on_domain
from quad_bringup.waiting import spin_until

MISSION = ['ros2', 'run', 'quad_bringup', 'mission', '--no-progress']
# Topics of a spiral flight and the least each must hold for the smoke scenario's 1000 steps.
EXPECTED = {'/odom': 1001, '/clock': 1001, '/disturbance': 1000, '/pose': 80, '/status': 10,
            '/cmd': 1000, '/reference': 1000, '/tracking_error': 1000}


def processes_on_domain(domain: int) -> list[str]:
    """Command lines of live processes started with ROS_DOMAIN_ID=domain (the test's excluded)."""
    return on_domain(domain, exclude=(os.getpid(),))


def start_mission(ros_env, ros_domain, out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([*MISSION, '--output', str(out), '--domain-id', str(ros_domain), *args],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def read_mcap(path: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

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

    summary, counts = read_mcap(out / 'run.mcap')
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

    from quad_bringup.rerun.convert import rrd_entities
    entities = rrd_entities(out / 'run.rrd')
    assert entities, 'the Rerun recording has no entities'
    for figure in ('tracking.png', 'errors.png', 'path_3d.png'):
        assert (out / figure).stat().st_size > 1000
    assert processes_on_domain(ros_domain) == []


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
    summary, counts = read_mcap(out / 'run.mcap')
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
    summary, counts = read_mcap(out / 'run.mcap')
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
