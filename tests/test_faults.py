"""Faults in a mission (issue #15): a node SIGKILLed at a seeded random moment of a planned
mission, the recorder on a full disk, and two missions at once.

"Every message up to the fault", as tested here: the recording's odometry is every step from 0
without a gap, up to at least the step the plant had reported when the fault struck (the other
nodes are stopped after it, the recorder finalises the file). For a SIGKILLed recorder, the
file ends at its last complete chunk: every step older than max_chunk_age (1 s) plus the
recorder's lag at the kill (the test allows 2 s) is in it, and nothing is missing before its end.
Every file is read with the mcap library and with an independent rosbag2 reader (rosbags).
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from quad_bringup.launch import processes_on_domain
from quad_bringup.recorder.bag import storage_files
from quad_bringup.waiting import spin_until

MISSION = ['ros2', 'run', 'quad_bringup', 'mission', '--no-progress']
EXECUTABLES = {'planner': b'lib/quad_planner/planner', 'plant': b'lib/quad_sim/plant',
               'controller': b'lib/quad_control/controller', 'recorder': b'lib/quad_bringup/recorder'}
PERIOD_NS = 4_000_000
FLIGHT = 12.0        # s simulated: long enough that every kill moment falls inside the flight
RECORDER_LOSS = 2.0  # s wall: max_chunk_age (1 s) + the recorder's lag under load


def start_mission(env, domain: int, out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([*MISSION, '--output', str(out), '--domain-id', str(domain), *args],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def node_pids(name: str, domain: int) -> list[int]:
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / 'cmdline').read_bytes()
            environ = (entry / 'environ').read_bytes().split(b'\0')
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
        if EXECUTABLES[name] in cmdline and f'ROS_DOMAIN_ID={domain}'.encode() in environ:
            found.append(int(entry.name))
    return found


def bag_file(bag: Path) -> Path:
    """The one MCAP file of a bag folder (as metadata.yaml lists it)."""
    (path,) = storage_files(bag)
    return path


def odometry_stamps(path: Path) -> tuple[list[int], dict[str, int]]:
    """(odometry stamps in ns, file order; messages per topic) of an MCAP file, read with the
    mcap library, and the same counts read with rosbags' MCAP reader (asserted equal)."""
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2.storage_mcap import McapReader

    steps, counts = [], {}
    with open(path, 'rb') as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/odom':
                steps.append(decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec)
    independent = McapReader(path)
    independent.open()
    other = {}
    for connection, _, _ in independent.messages_scan(independent.connections):
        other[connection.topic] = other.get(connection.topic, 0) + 1
    assert other == counts, (other, counts)
    return steps, counts


class StatusLog:
    """(wall time, step) of every plant status the test hears."""

    def __init__(self, node):
        from quad_msgs.msg import SimStatus
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.rows = []
        node.create_subscription(SimStatus, 'status', self._on_status,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))

    def _on_status(self, msg):
        if msg.started:
            self.rows.append((time.monotonic(), msg.step, msg.sim_time))

    def step_at(self, wall: float) -> int:
        before = [step for t, step, _ in self.rows if t <= wall]
        return before[-1] if before else 0


@pytest.mark.parametrize('victim', ['planner', 'plant', 'controller', 'recorder'])
def test_sigkill_mid_mission_is_named_cleaned_up_and_recorded(victim, ros_env, ros_domain, rclpy_node, tmp_path):
    rng = np.random.default_rng(['planner', 'plant', 'controller', 'recorder'].index(victim) + 15)
    kill_at = float(rng.uniform(0.15, 0.6)) * FLIGHT          # s simulated, seeded per victim
    status = StatusLog(rclpy_node)
    out = tmp_path / victim
    # The recorder's guarantee is everything up to RECORDER_LOSS s of wall time before the kill:
    # a kill sooner than that after the start (at ~10x real time the whole 12 s flight takes
    # ~1.5 s) would leave it nothing to show. So the recorder dies at its simulated moment of a
    # longer flight and no sooner than RECORDER_LOSS + 1 s after the loop started.
    duration = FLIGHT if victim != 'recorder' else 5 * FLIGHT

    def kill_moment() -> bool:
        if not status.rows or status.rows[-1][2] < kill_at:
            return False
        return victim != 'recorder' or time.monotonic() - status.rows[0][0] >= RECORDER_LOSS + 1.0

    proc = start_mission(ros_env, ros_domain, out, '--scenario', 'planned_mission', '--duration', str(duration))
    spin_until(rclpy_node.executor, lambda: proc.poll() is not None or kill_moment(),
               180.0, what=f'simulated time {kill_at:.2f} s')
    assert proc.poll() is None, proc.communicate()
    pids = node_pids(victim, ros_domain)
    assert pids, f'no {victim} process found'
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    killed = time.monotonic()
    step_at_kill = status.step_at(killed)
    _, stderr = proc.communicate(timeout=120)

    assert proc.returncode == 1, stderr
    assert f'mission: FAILED: {victim} died (killed by SIGKILL' in stderr, stderr
    assert 'the other nodes were stopped' in stderr
    assert processes_on_domain(ros_domain, exclude=(os.getpid(),)) == []
    stamps, counts = odometry_stamps(bag_file(out / 'bag'))
    assert stamps, counts
    distinct = sorted({stamp // PERIOD_NS for stamp in stamps})
    assert distinct == list(range(distinct[-1] + 1)), 'a gap in the recorded odometry'
    if victim == 'recorder':
        assert distinct[-1] >= status.step_at(killed - RECORDER_LOSS), (distinct[-1], step_at_kill)
        assert 'the recording ends at its last complete chunk' in stderr
    else:
        assert distinct[-1] >= step_at_kill, (distinct[-1], step_at_kill)
        from mcap.reader import make_reader
        with open(bag_file(out / 'bag'), 'rb') as f:      # finalised: summary and indexes
            assert make_reader(f).get_summary().statistics.message_count == sum(counts.values())
    print(f'\n{victim} SIGKILLed at {kill_at:.2f} s simulated (step {step_at_kill}): recording holds '
          f'odometry steps 0..{distinct[-1]}, {sum(counts.values())} messages')


@pytest.fixture
def small_disk(tmp_path):
    """A real 3 MB tmpfs mounted for the test (needs root or CAP_SYS_ADMIN), unmounted after."""
    mount = tmp_path / 'disk'
    mount.mkdir()
    made = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=3m', 'tmpfs', str(mount)],
                          capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here: {made.stderr.strip()}')
    try:
        yield mount
    finally:
        subprocess.run(['umount', '-l', str(mount)], check=False)


def test_recorder_on_a_full_disk_stops_naming_the_path_and_keeps_what_it_wrote(small_disk, processes, rclpy_node):
    from nav_msgs.msg import Odometry
    from quad_bringup.recorder.node import recorder_command
    from quad_util.qos import STREAM_QOS
    from rclpy.serialization import serialize_message

    output = small_disk / 'run'            # the bag folder
    # Uncompressed, so the disk fills at a known pace: ~700 B per odometry.
    recorder = processes('recorder', recorder_command(output, ['/odom'], '--compression', 'none',
                                                      '--chunk-size', '65536', '--max-chunk-age', '0.2'))
    pub = rclpy_node.create_publisher(Odometry, '/odom', STREAM_QOS)
    spin_until(rclpy_node.executor, lambda: pub.get_subscription_count() > 0, 30.0, what='the recorder')
    rng = np.random.default_rng(15)
    sent = 0
    deadline = time.monotonic() + 60.0
    while recorder.poll() is None and time.monotonic() < deadline:
        for _ in range(200):
            msg = Odometry()
            msg.header.stamp.nanosec = sent
            msg.pose.covariance = rng.normal(size=36)       # incompressible either way
            pub.publish(serialize_message(msg))
            sent += 1
        rclpy_node.executor.spin_once(timeout_sec=0.01)
    assert recorder.poll() == 3, recorder.log_tail()
    log = recorder.log_tail(30)
    assert f'cannot write {output}/' in log and ': No space left on device' in log, log
    stamps, counts = odometry_stamps(bag_file(output))
    written = [int(line.split('The ')[1].split(' messages')[0]) for line in log.splitlines() if 'stay readable' in line]
    assert written and counts.get('/odom', 0) == written[-1] > 1000, (written, counts)
    # What is in the file is a prefix of what was sent, in order.
    assert stamps == list(range(len(stamps)))
    print(f'\nfull disk (3 MB tmpfs): {sent} odometry messages sent, {counts["/odom"]} readable in '
          f'{bag_file(output).stat().st_size / 1e6:.2f} MB, recorder exit code 3')


def test_mission_on_a_full_disk_reports_the_recorder_failure(small_disk, ros_env, ros_domain, rclpy_node):
    out = small_disk / 'run'
    # The 3 MB disk, less what is already on it, fills during a 40 s planned flight.
    (small_disk / 'ballast').write_bytes(bytes(2_600_000))
    proc = start_mission(ros_env, ros_domain, out, '--scenario', 'planned_mission', '--duration', '40')
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 1, stderr
    assert 'mission: FAILED: recorder died (exit code 3' in stderr, stderr
    assert f'cannot write {out / "bag"}/' in stderr and ': No space left on device' in stderr, stderr
    assert processes_on_domain(ros_domain, exclude=(os.getpid(),)) == []
    stamps, counts = odometry_stamps(bag_file(out / 'bag'))
    steps = sorted({stamp // PERIOD_NS for stamp in stamps})
    assert steps == list(range(len(steps))) and len(steps) > 100
    print(f'\nmission on a full disk: recorder exit 3, {sum(counts.values())} messages readable, '
          f'odometry steps 0..{steps[-1]}')


def test_two_missions_at_once_do_not_cross_talk(ros_env, tmp_path):
    """Two users' shells on one machine: each mission leases its own domain; each recording
    holds exactly its own run's steps and no message of the other."""
    env = {k: v for k, v in ros_env.items() if k != 'ROS_DOMAIN_ID'}
    runs = {'short': 3.0, 'long': 5.0}                          # s simulated: 750 and 1250 steps
    procs = {name: subprocess.Popen([*MISSION, '--output', str(tmp_path / name), '--scenario', 'smoke',
                                     '--duration', str(duration)],
                                    env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
             for name, duration in runs.items()}
    domains = {}
    deadline = time.monotonic() + 60.0
    while len(domains) < 2 and time.monotonic() < deadline and all(p.poll() is None for p in procs.values()):
        for name, proc in procs.items():
            domains.setdefault(name, _plant_domain(proc.pid))
            if domains[name] is None:
                del domains[name]
        time.sleep(0.2)
    outputs = {name: proc.communicate(timeout=300) for name, proc in procs.items()}
    for name, proc in procs.items():
        assert proc.returncode == 0, outputs[name][1]
    assert len(domains) == 2 and domains['short'] != domains['long'], domains
    for name, duration in runs.items():
        steps = round(duration * 250)
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory
        poses = {}
        with open(bag_file(tmp_path / name / 'bag'), 'rb') as f:
            for _, channel, _, odom in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                    topics=['/odom']):
                stamp = odom.header.stamp.sec * 10**9 + odom.header.stamp.nanosec
                p = odom.pose.pose.position
                # A repeat is the plant re-sending a step, bit for bit; another run's differs.
                assert poses.setdefault(stamp, (p.x, p.y, p.z)) == (p.x, p.y, p.z), (name, stamp)
        assert sorted(poses) == [k * PERIOD_NS for k in range(steps + 1)], name
        print(f'\n{name} mission (domain {domains[name]}): odometry steps 0..{steps}, each once or re-sent '
              'identically')


def _plant_domain(mission_pid: int) -> int | None:
    """The ROS_DOMAIN_ID of the plant a mission started (a descendant of the mission process)."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if EXECUTABLES['plant'] not in (entry / 'cmdline').read_bytes():
                continue
            environ = dict(kv.split(b'=', 1) for kv in (entry / 'environ').read_bytes().split(b'\0') if b'=' in kv)
            if _ancestor(int(entry.name), mission_pid):
                return int(environ[b'ROS_DOMAIN_ID'])
        except (FileNotFoundError, ProcessLookupError, PermissionError, KeyError, ValueError):
            continue
    return None


def _ancestor(pid: int, ancestor: int) -> bool:
    while pid > 1:
        try:
            pid = int((Path('/proc') / str(pid) / 'stat').read_text().rsplit(')', 1)[1].split()[1])
        except (FileNotFoundError, ProcessLookupError, IndexError, ValueError):
            return False
        if pid == ancestor:
            return True
    return False
