"""The ROS graph flies the plant's noisy, delayed odometry exactly as the core closed loop does.

One mission (recorder, plant, controller as separate processes, lockstep) of the smoke spiral
with mocap-level odometry noise, 2 steps of latency, seed 7 and a model error the controller
does not know; the same scenario flown by the core (quad_control.scenario.Scenario.fly, the
plant's quad_sim.odometry.Odometer with the same seed). Compared step by step on what the bag
holds: the plant's true pose (``pose``, every step when the odometry is not exact), the odometry
(``odom``) and the commands (``cmd``).

Why not bit for bit: the plant sends the velocity in base_link (rotated with the measured
attitude) and the controller node turns it back into world axes, and the node's clock is the
odometry stamp in nanoseconds while the core's is a sum of physics steps; both round in the
last bits (~1e-16 relative). The closed loop is stable, so those differences stay at that
level instead of growing: the bounds below are 1e-9 m, far below the noise (5.6 mm) and the
latency's effect, which are reproduced exactly (the same draws on the same delayed states).
"""
from __future__ import annotations

import subprocess

import numpy as np
import yaml

from quad_bringup.paths import scenario_directory

SEED, LATENCY = 7, 2


def stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_graph_and_core_fly_the_same_noisy_delayed_odometry(ros_env, ros_domain, tmp_path):
    from quad_bringup.recorder.sample import read_with_rosbags
    from quad_bringup.scenario import load
    from quad_control.closed_loop import tracking_metrics
    from quad_control.registry import make_controller

    smoke = yaml.safe_load((scenario_directory() / 'smoke.yaml').read_text())
    tracking = {**smoke['tracking'], 'odometry': {'noise': 'mocap', 'latency_steps': LATENCY, 'seed': SEED}}
    tracking['vehicle'] = {**tracking['vehicle'], 'thrust_coefficient_scale': 0.95,
                           'com_offset': [0.005, 0.0, -0.01]}
    path = tmp_path / 'noisy.yaml'
    path.write_text(yaml.safe_dump({**smoke, 'description': 'smoke with noisy, late odometry',
                                    'tracking': tracking}))
    out = tmp_path / 'noisy'
    done = subprocess.run(['ros2', 'run', 'quad_bringup', 'mission', '--no-progress', '--output', str(out),
                           '--domain-id', str(ros_domain), '--scenario', str(path)],
                          env=ros_env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr + done.stdout

    scenario = load(str(path))
    rate = scenario.tracking.control_rate_hz
    # The recording ends with the odometry of step n (the state at stop_time) and the
    # controller's answer to it: the core flies that one step more, to log the same n + 1 states.
    spiral = scenario.tracking.reference()
    n = round(spiral.duration * rate) + 1
    core = scenario.tracking.fly(make_controller('ladrc', scenario.tracking.vehicle, rate), duration=n / rate)
    assert len(core) == n
    period = round(1e9 / rate)

    bagged, _, _ = read_with_rosbags(out / 'bag')
    truth = {stamp(m): (m.pose.position.x, m.pose.position.y, m.pose.position.z) for m in bagged['/pose']}
    odom = {stamp(m): (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z)
            for m in bagged['/odom']}
    cmd = {}
    for m in bagged['/cmd']:
        cmd.setdefault(int(m.step), []).append((m.thrust, m.torque.x, m.torque.y, m.torque.z))
    steps = range(n)
    graph_truth = np.array([truth[k * period] for k in steps])
    graph_odom = np.array([odom[k * period] for k in steps])
    # Before the plant starts, the controller holds its failsafe (hover thrust, no torque) for
    # step 0; the plant ignores those. Each step's answer is the one that is not the failsafe.
    failsafe = (scenario.tracking.vehicle.hover_thrust, 0.0, 0.0, 0.0)
    graph_cmd = np.array([next((c for c in cmd[k] if c != failsafe), failsafe) for k in steps])

    # The odometry is the truth of LATENCY steps before plus noise, and the same in both.
    assert np.abs(core.measured_position - core.position).max() > 1e-3
    assert np.allclose(core.measured_position[LATENCY:] - core.position[:-LATENCY],
                       graph_odom[LATENCY:] - graph_truth[:-LATENCY], atol=1e-9, rtol=0.0)
    np.testing.assert_allclose(graph_truth, core.position, atol=1e-9, rtol=0.0)
    np.testing.assert_allclose(graph_odom, core.measured_position, atol=1e-9, rtol=0.0)
    np.testing.assert_allclose(graph_cmd, core.command, atol=1e-7, rtol=0.0)

    # The mission's metrics are taken on the true pose, by the same function as the core's.
    metrics = yaml.safe_load((out / 'metrics.json').read_text())['tracking']
    assert metrics['error_source'] == 'pose'
    core_metrics = tracking_metrics(core, scenario.tracking.pulses)
    np.testing.assert_allclose([metrics[a]['mae'] for a in 'xyz'], core_metrics.mae, atol=1e-9)
    assert abs(metrics['pulses'][0]['peak_m'] - core_metrics.pulses[0].max_error) < 1e-9
