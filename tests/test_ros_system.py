"""The nodes under the calls the real ros2cli makes, driven through rclpy's own clients:
parameters (DescribeParameters / SetParameters services, as `ros2 param describe|set`),
a controller switch in flight, topics read with `ros2 topic echo`'s default QoS, TF.
"""
from __future__ import annotations

import math

import numpy as np
from quad_bringup.waiting import call, set_parameter, spin_until, wait_for

SPIRAL_START = ['-p', 'initial_position:=[5.0, 0.0, 3.0]']
#: RIHS01 type hash of tf2_msgs/msg/TFMessage in ROS 2 Jazzy (see test_mission.TF_MESSAGE_HASH).
TF_MESSAGE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def describe(node, target: str, *names: str):
    """`ros2 param describe TARGET NAMES...`: the ParameterDescriptors."""
    from rcl_interfaces.srv import DescribeParameters

    return call(node, DescribeParameters, f'{target}/describe_parameters',
                DescribeParameters.Request(names=list(names))).descriptors


def get_parameter(node, target: str, name: str):
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    (value,) = call(node, GetParameters, f'{target}/get_parameters', GetParameters.Request(names=[name])).values
    return parameter_value_to_python(value)


def cli_default_qos(node, topic: str):
    """The QoS `ros2 topic echo TOPIC` subscribes with (ros2cli 0.32, no QoS flags): the
    sensor_data preset, made reliable / transient-local only when every publisher is."""
    from rclpy.qos import DurabilityPolicy, QoSPresetProfiles, ReliabilityPolicy

    wait_for(lambda: node.get_publishers_info_by_topic(topic), 30.0, what=f'a publisher of {topic}')
    infos = node.get_publishers_info_by_topic(topic)
    qos = QoSPresetProfiles.get_from_short_key('sensor_data')
    qos.reliability = (ReliabilityPolicy.RELIABLE if all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                                                          for i in infos) else ReliabilityPolicy.BEST_EFFORT)
    qos.durability = (DurabilityPolicy.TRANSIENT_LOCAL
                      if all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
                      else DurabilityPolicy.VOLATILE)
    return qos


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_parameters_are_described_refused_as_at_start_up_and_applied(launch, rclpy_node):
    from quad_msgs.srv import PlanPath

    planner = launch('quad_planner', 'planner', '--ros-args', '-p', 'map:=small')
    plant = launch('quad_sim', 'plant', '--ros-args', *SPIRAL_START, '-p', 'autostart:=false')
    launch('quad_control', 'controller')

    gain, kind = describe(rclpy_node, '/controller', 'ladrc.omega_c_xy', 'controller_type')
    assert 'rad/s' in gain.description and gain.additional_constraints == '> 0.0'
    assert (gain.floating_point_range[0].from_value, gain.floating_point_range[0].to_value) == (0.0, math.inf)
    assert kind.additional_constraints == 'one of: ladrc, lqr, pid' and not kind.read_only
    lockstep, tf_rate = describe(rclpy_node, '/plant', 'lockstep', 'tf_rate_hz')
    assert lockstep.read_only and not tf_rate.read_only and tf_rate.floating_point_range[0].to_value == 5000.0
    (map_descriptor,) = describe(rclpy_node, '/planner', 'map')
    assert map_descriptor.read_only

    refusals = {}
    for name, value in (('ladrc.omega_c_xy', -5.0), ('ladrc.omega_c_xy', 0.0), ('controller_type', 'mpc'),
                        ('pid.min_thrust_fraction', 0.99)):
        result = set_parameter(rclpy_node, '/controller', name, value)
        assert not result.successful, (name, value)
        refusals[(name, value)] = result.reason
    from quad_control.ladrc import LADRCConfig
    assert get_parameter(rclpy_node, '/controller', 'ladrc.omega_c_xy') == LADRCConfig().omega_c_xy, \
        'a refused value is not kept'
    assert 'read-only' in set_parameter(rclpy_node, '/controller', 'control_rate_hz', 100.0).reason
    assert 'read-only' in set_parameter(rclpy_node, '/plant', 'lockstep', False).reason
    refused = set_parameter(rclpy_node, '/planner', 'default_algorithm', 'nope')
    assert not refused.successful and 'hamt_aisl_pso' in refused.reason

    # The same values at start-up stop a node with the very reason the set got.
    starts = {key: launch('quad_control', 'controller', '--ros-args', '-r', f'__node:=bad{i}',
                          '-p', f'{key[0]}:={key[1]}', name=f'bad{i}')
              for i, key in enumerate(refusals)}
    for key, process in starts.items():
        wait_for(lambda: process.poll() is not None, 60.0, what=f'the controller to refuse {key}')
        assert process.poll() != 0
        assert f'invalid configuration: {refusals[key]}' in process.log_tail(), (refusals[key], process.log_tail())

    # A live planner parameter takes effect: the default algorithm plans the next request.
    assert set_parameter(rclpy_node, '/planner', 'default_algorithm', 'pso').successful
    from quad_planner.maps import resolve_map
    small = resolve_map('small')
    request = PlanPath.Request(seed=3, max_iterations=5, population_size=10)
    request.start.x, request.start.y, request.start.z = (float(v) for v in small.start)
    request.goal.x, request.goal.y, request.goal.z = (float(v) for v in small.goal)
    answer = call(rclpy_node, PlanPath, 'plan_path', request, timeout=120.0)
    assert answer.error_code in (PlanPath.Response.SUCCESS, PlanPath.Response.NO_VALID_PATH), answer.message
    wait_for(lambda: 'pso seed 3' in planner.log_tail(), 20.0, what='the planner log')
    assert plant.alive()


def test_switching_controllers_and_gains_in_flight(launch, rclpy_node):
    """`ros2 param set /controller controller_type lqr` while flying, then a gain of the flying
    law: each takes effect at the next step, is published, and the command does not jump."""
    from quad_msgs.msg import ControllerSwitch, ThrustTorque
    from quad_util.qos import LATCHED_QOS
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    commands, switches = {}, []
    subs = [rclpy_node.create_subscription(ThrustTorque, 'cmd', lambda m: commands.setdefault(m.step, m),
                                           QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)),
            rclpy_node.create_subscription(ControllerSwitch, 'controller_switch', switches.append, LATCHED_QOS)]
    plant = launch('quad_sim', 'plant', '--ros-args', *SPIRAL_START)
    controller = launch('quad_control', 'controller')
    wait_for(lambda: all(s.get_publisher_count() for s in subs), 30.0, what='cmd and controller_switch')
    spin_until(rclpy_node.executor, lambda: len(commands) > 300, 120.0, what='300 steps of ladrc')
    assert set_parameter(rclpy_node, '/controller', 'controller_type', 'lqr').successful
    spin_until(rclpy_node.executor, lambda: switches, 60.0, what='the switch to lqr')
    spin_until(rclpy_node.executor, lambda: max(commands) > switches[0].step + 300, 120.0,
               what='300 steps of lqr')
    assert set_parameter(rclpy_node, '/controller', 'lqr.q_pos_xy', 40.0).successful
    spin_until(rclpy_node.executor, lambda: len(switches) == 2, 60.0, what='the gain change')
    spin_until(rclpy_node.executor, lambda: max(commands) > switches[1].step + 5, 60.0, what='steps after it')
    assert get_parameter(rclpy_node, '/controller', 'controller_type') == 'lqr'

    first, second = switches
    assert (first.from_controller, first.to_controller, first.reason, list(first.changed), first.bumpless) == \
        ('ladrc', 'lqr', 'parameter', ['controller_type'], True)
    assert (second.from_controller, second.to_controller, second.reason, list(second.changed)) == \
        ('lqr', 'lqr', 'gains', ['lqr.q_pos_xy'])
    assert stamp_ns(first) == first.step * 4_000_000
    for switch in switches:
        s = switch.step
        assert all(k in commands for k in range(s - 51, s + 1)), 'the probe saw every step around the switch'
        u = np.array([(commands[k].thrust, commands[k].torque.x, commands[k].torque.y, commands[k].torque.z)
                      for k in range(s - 51, s + 1)])
        change = np.abs(np.diff(u, axis=0))
        assert np.all(change[-1] <= change[:-1].max(axis=0)), (switch.reason, change[-1], change[:-1].max(axis=0))
    assert 'switched ladrc -> lqr at step' in controller.log_tail(30)
    assert plant.alive() and controller.alive()


def test_echo_sees_current_samples_only_and_nothing_from_before_a_reset(launch, rclpy_node):
    """A late `ros2 topic echo` (its default QoS) gets samples from when it subscribed on,
    loses none, and none from before the last reset; the answer to pre-reset odometry still in
    flight at a reset counts as stale, never as a rate mismatch."""
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import SimStatus, ThrustTorque
    from quad_msgs.srv import ResetSim
    from rclpy.event_handler import SubscriptionEventCallbacks

    status = []
    rclpy_node.create_subscription(SimStatus, 'status', status.append, 100)
    plant = launch('quad_sim', 'plant', '--ros-args', *SPIRAL_START)
    launch('quad_control', 'controller')
    for _ in range(3):
        spin_until(rclpy_node.executor, lambda: status and status[-1].step > 300, 120.0, what='300 steps')
        request = ResetSim.Request()
        request.position.x, request.position.z = 5.0, 3.0
        assert call(rclpy_node, ResetSim, 'reset', request).success
        spin_until(rclpy_node.executor, lambda: status and status[-1].step < 100, 30.0, what='the reset')
    spin_until(rclpy_node.executor, lambda: status[-1].step > 200, 60.0, what='flight after the reset')
    current = status[-1].step

    lost, received = [], {'odom': [], 'status': [], 'cmd': []}
    events = SubscriptionEventCallbacks(message_lost=lost.append)
    for topic, kind in (('odom', Odometry), ('status', SimStatus), ('cmd', ThrustTorque)):
        rclpy_node.create_subscription(kind, topic, lambda m, topic=topic: received[topic].append(stamp_ns(m)),
                                       cli_default_qos(rclpy_node, topic), event_callbacks=events)
    spin_until(rclpy_node.executor, lambda: all(len(v) > 20 for v in received.values()), 60.0,
               what='samples on odom, status and cmd')
    for topic, stamps in received.items():
        assert stamps[0] >= (current - 5) * 4_000_000, f'{topic}: a sample older than the moment it subscribed'
        assert stamps == sorted(stamps), f'{topic}: samples of two runs mixed'
    assert lost == [], 'message lost events'
    last = status[-1]
    assert last.stale_commands >= 1, 'three resets in flight and no in-flight answer counted as stale'
    assert 'same control_rate_hz' not in plant.log_tail(200)


def test_tf_namespaced_per_vehicle_at_a_live_rate(launch, rclpy_node):
    from nav_msgs.msg import Odometry
    from quad_util.qos import TF_QOS, TF_STATIC_QOS
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    tf, static, odom = [], [], {}
    # A deep reader queue: a probe slowed down by a loaded machine must not drop /tf samples
    # (gaps would read as another rate). TF_QOS's writer side is what the plant offers.
    rclpy_node.create_subscription(TFMessage, '/tf', tf.append,
                                   QoSProfile(depth=10000, reliability=TF_QOS.reliability))
    rclpy_node.create_subscription(TFMessage, '/tf_static', static.append, TF_STATIC_QOS)
    rclpy_node.create_subscription(Odometry, '/uav1/odom', lambda m: odom.setdefault(stamp_ns(m), m),
                                   QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
    launch('quad_sim', 'plant', '--ros-args', '-r', '__ns:=/uav1', *SPIRAL_START)
    launch('quad_control', 'controller', '--ros-args', '-r', '__ns:=/uav1')
    # The probe's /tf and odom readers match the plant at their own moments, and the loop runs
    # at ~10x real time: wait until the two streams overlap by enough stamps.
    def overlap() -> int:
        return sum(1 for m in tf if stamp_ns(m.transforms[0]) in odom)

    spin_until(rclpy_node.executor, lambda: len(tf) > 50 and static and overlap() >= 20, 120.0,
               what='/tf and /tf_static, 20 /tf stamps also seen on odom')
    (info,) = rclpy_node.get_publishers_info_by_topic('/tf')
    assert str(info.topic_type_hash) == TF_MESSAGE_HASH, 'the type hash of ROS 2 Jazzy'
    assert {(t.header.frame_id, t.child_frame_id) for t in static[-1].transforms} == {
        ('uav1/base_link', f'uav1/rotor_{i}') for i in range(1, 5)}
    transforms = [m.transforms[0] for m in tf]
    assert {(t.header.frame_id, t.child_frame_id) for t in transforms} == {('world', 'uav1/base_link')}
    stamps = [stamp_ns(t) for t in transforms]
    assert all(s % 20_000_000 == 0 for s in stamps), '50 Hz of simulated time: every 5th 4 ms step'
    common = [t for t in transforms if stamp_ns(t) in odom]   # the probe may match one stream later
    assert len(common) >= 20
    for t in common:
        p = odom[stamp_ns(t)].pose.pose
        assert (t.transform.translation.x, t.transform.translation.z, t.transform.rotation.w) == \
            (p.position.x, p.position.z, p.orientation.w), 'the pose of the odometry at that stamp'
    assert odom[stamp_ns(common[0])].child_frame_id == 'uav1/base_link'

    assert set_parameter(rclpy_node, '/uav1/plant', 'tf_rate_hz', 25.0).successful
    count = len(tf)

    def after_switch():
        # The probe's deep queue may still hold samples the plant sent at the old rate before the
        # set: the new rate starts at the first step that is not 20 ms after the one before.
        gaps = np.diff([stamp_ns(m.transforms[0]) for m in tf[count:]])
        changed = np.flatnonzero(gaps != 20_000_000)
        return gaps[changed[0]:] if changed.size else gaps[:0]

    spin_until(rclpy_node.executor, lambda: len(after_switch()) >= 20, 120.0, what='/tf at the new rate')
    later = after_switch()
    # 25 Hz of simulated time: consecutive stamps 40 ms apart (a sample lost in transport
    # would leave a multiple of 40 ms, never the 20 ms of the old rate).
    assert later.min() == 40_000_000 and np.all(later % 40_000_000 == 0), later
