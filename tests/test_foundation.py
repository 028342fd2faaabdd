"""The workspace behaves like a normal Jazzy workspace: quad_msgs over DDS, `ros2 run`, set-up checks."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from quad_bringup.waiting import spin_until, wait_for

ROOT = Path(__file__).resolve().parents[1]

# Long-running node executables of each package (plan_client is a one-shot client).
NODE_EXECUTABLES = [('quad_sim', 'plant', 'plant'),
                    ('quad_sim', 'world', 'world'),
                    ('quad_control', 'controller', 'controller'),
                    ('quad_planner', 'planner', 'planner')]


def test_quad_msgs_message_crosses_processes(rclpy_node, ros_env, tmp_path):
    from quad_msgs.msg import ThrustTorque

    received = []
    rclpy_node.create_subscription(ThrustTorque, 'cmd_probe', received.append, 10)
    publisher = textwrap.dedent('''
        import rclpy
        from quad_msgs.msg import ThrustTorque
        rclpy.init()
        node = rclpy.create_node('probe_publisher')
        pub = node.create_publisher(ThrustTorque, 'cmd_probe', 10)
        msg = ThrustTorque(step=7, thrust=14.7)
        msg.torque.x, msg.torque.y, msg.torque.z = 0.1, -0.2, 0.03
        timer = node.create_timer(0.05, lambda: pub.publish(msg))
        try:
            rclpy.spin(node)
        except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
            pass
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    ''')
    proc = subprocess.Popen([sys.executable, '-c', publisher], env=ros_env, start_new_session=True)
    try:
        spin_until(rclpy_node.executor, lambda: received, timeout=20.0, what='a ThrustTorque from the publisher process')
    finally:
        os.killpg(proc.pid, 2)
        proc.wait(timeout=10)
    msg = received[0]
    assert (msg.step, msg.thrust) == (7, 14.7)
    assert (msg.torque.x, msg.torque.y, msg.torque.z) == (0.1, -0.2, 0.03)


@pytest.mark.parametrize('package,executable,node_name', NODE_EXECUTABLES)
def test_ros2_run_starts_a_node_in_the_graph(package, executable, node_name, launch, rclpy_node):
    proc = launch(package, executable)

    def node_seen():
        assert proc.alive(), f'{package}/{executable} exited early:\n{proc.log_tail()}'
        return node_name in [name for name, _ in rclpy_node.get_node_names_and_namespaces()]

    wait_for(node_seen, timeout=30.0, what=f'node {node_name} in the ROS graph')


def test_ros2_run_namespaces_a_node(launch, rclpy_node):
    proc = launch('quad_sim', 'plant', '--ros-args', '-r', '__ns:=/uav1')

    def seen():
        assert proc.alive(), proc.log_tail()
        return ('plant', '/uav1') in rclpy_node.get_node_names_and_namespaces()

    wait_for(seen, timeout=30.0, what='/uav1/plant')


def run_ros2(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=60, env=env)


def test_ros2_run_unknown_package_fails_like_ros2run():
    result = run_ros2('run', 'no_such_package', 'plant')
    assert result.returncode == 1
    assert result.stderr.strip() == "Package 'no_such_package' not found"


def test_ros2_run_unknown_executable_fails_like_ros2run():
    result = run_ros2('run', 'quad_sim', 'no_such_executable')
    assert result.returncode == 1
    assert result.stderr.strip() == 'No executable found'


def test_ros2_pkg_executables_lists_every_node():
    listed = set(run_ros2('pkg', 'executables').stdout.splitlines())
    expected = {f'{p} {e}' for p, e, _ in NODE_EXECUTABLES} | {'quad_planner plan_client'} | {
        f'quad_bringup {e}' for e in ('mission', 'recorder', 'replay')}
    assert expected <= listed
    assert run_ros2('pkg', 'executables', 'quad_sim').stdout.split() == ['quad_sim', 'plant', 'quad_sim', 'world']


def test_env_sh_does_not_shadow_a_real_ros2(tmp_path):
    fake = tmp_path / 'bin' / 'ros2'
    fake.parent.mkdir()
    fake.write_text('#!/bin/sh\necho real-ros2cli\n')
    fake.chmod(0o755)
    env = {k: v for k, v in os.environ.items()}
    shim = str(ROOT / 'scripts' / 'ros2cli')
    env['PATH'] = os.pathsep.join([str(fake.parent)] + [p for p in env['PATH'].split(os.pathsep) if p != shim])
    out = subprocess.run(['bash', '-c', f'source {ROOT}/scripts/env.sh && command -v ros2 && ros2'],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(fake), 'real-ros2cli']


def test_env_sh_gives_rclpy_and_quad_msgs():
    """From a clean environment, even under `set -euo pipefail` (test.sh's own strict mode)."""
    out = subprocess.run(['bash', '-c', f'env -u AMENT_PREFIX_PATH -u PYTHONPATH bash -c '
                          f'"set -euo pipefail; source {ROOT}/scripts/env.sh && python -c \'import rclpy, quad_msgs.msg; print(42)\' '
                          f'&& echo $ROS_AUTOMATIC_DISCOVERY_RANGE"'],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['42', 'LOCALHOST']


def test_setup_names_a_missing_tool_and_changes_nothing(tmp_path):
    """Without cmake on PATH, setup stops at step 1 naming cmake and its Debian package."""
    project = tmp_path / 'project'
    shutil.copytree(ROOT / 'scripts', project / 'scripts', ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copy(ROOT / 'requirements.txt', project)
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    for directory in ('/usr/local/bin', '/usr/bin', '/bin'):
        for tool in Path(directory).iterdir():
            if tool.name != 'cmake' and not (bin_dir / tool.name).exists():
                (bin_dir / tool.name).symlink_to(tool)
    # The venv's base interpreter: pyenv shims would need pyenv itself on PATH.
    env = {'PATH': str(bin_dir), 'HOME': os.environ.get('HOME', '/root'),
           'QUADSTACK_PYTHON': getattr(sys, '_base_executable', sys.executable)}
    result = subprocess.run(['bash', str(project / 'scripts' / 'setup.sh')], capture_output=True, text=True,
                            env=env, timeout=60)
    assert result.returncode != 0
    assert 'FAILED at step 1/6 (checking prerequisites)' in result.stderr
    assert 'cmake (Debian/Ubuntu: apt-get install cmake)' in result.stderr
    assert not (project / '.venv').exists()


def _header_comment(text: str) -> list[str]:
    """The comment lines after the shebang, up to the first line that is not a comment, without '# '."""
    header = []
    for line in text.splitlines()[1:]:
        if not line.startswith('#'):
            break
        header.append(re.sub(r'^# ?', '', line))
    return header


def test_setup_help_is_exactly_its_header_and_lists_the_steps_it_runs(tmp_path):
    """--help once printed a fixed line range (ending in `set -euo pipefail`) and listed 5 of 6 steps."""
    script = ROOT / 'scripts' / 'setup.sh'
    text = script.read_text()
    header = _header_comment(text)
    for flag in ('--help', '-h'):
        shown = subprocess.run(['bash', str(script), flag], capture_output=True, text=True, timeout=30)
        assert shown.returncode == 0, shown.stderr
        assert shown.stdout.splitlines() == header
    assert 'set -euo pipefail' not in shown.stdout
    listed = [int(m.group(1)) for m in (re.match(r'\s+(\d+)\. ', line) for line in header) if m]
    declared = int(re.search(r'^STEPS=(\d+)$', text, re.M).group(1))
    run = len(re.findall(r'^step "', text, re.M))
    assert listed == list(range(1, declared + 1)) and run == declared, (listed, declared, run)
    # Robust to the header's length: a longer header is shown whole, and nothing after it.
    longer = tmp_path / 'setup.sh'
    lines = text.splitlines(keepends=True)
    longer.write_text(lines[0] + lines[1] + '# An added line of the header.\n#\n' + ''.join(lines[2:]))
    shown = subprocess.run(['bash', str(longer), '--help'], capture_output=True, text=True, timeout=30)
    assert shown.stdout.splitlines() == _header_comment(longer.read_text())
    assert 'An added line of the header.' in shown.stdout and shown.stdout.splitlines()[-1] == header[-1]
