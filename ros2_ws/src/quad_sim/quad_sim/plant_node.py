"""`ros2 run quad_sim plant`: the 6-DOF quadrotor plant as a ROS 2 node.

Topics (relative names, so ``--ros-args -r __ns:=/uav1`` namespaces a vehicle):
  sub  cmd           quad_msgs/ThrustTorque   thrust (N) and body torques (N*m) answering a step
  pub  odom          nav_msgs/Odometry        pose in ``world`` (ENU), twist in ``base_link`` (FLU)
  pub  /clock        rosgraph_msgs/Clock      simulated time, every step
  pub  disturbance   geometry_msgs/WrenchStamped  mean pulse wrench over each step, in ``base_link``,
                                                stamped at the step's start (acts for one period)
  pub  pose          geometry_msgs/PoseStamped    vehicle pose at ``pose_rate_hz`` (for Rerun's importer)
  pub  status        quad_msgs/SimStatus      step, time, crash, rejected commands, real-time factor
Services: ``reset`` (quad_msgs/ResetSim), ``inject_disturbance`` (quad_msgs/InjectDisturbance),
``start`` (std_srvs/Trigger: begins the run when ``autostart`` is false, so an orchestrator can
first connect a recorder to every topic).

Lockstep (default, the PX4 SITL scheme): odometry for step k carries the stamp k*T (T = 1 /
control_rate_hz); the plant advances one period only when a command for step k arrives (its
``header.stamp`` equal to that odometry's and ``step == k``), so trajectories are bit-identical
whatever the machine load. While waiting it re-publishes the pending odometry once per
``resend_period`` s of wall time (a controller that starts later still gets it) and never
busy-spins. Free-running (``lockstep: false``) advances on a wall timer at
``real_time_factor`` x real time with the latest command held.

Bad commands never stop the node and never slow the loop: unreadable bytes (empty, short,
truncated, oversized, garbage: ``quad_util.cdr.MalformedMessage``) are rejected and the plant
goes on waiting for the pending step's command; a non-finite command is rejected and the
previous accepted command is held for that step; commands beyond what the rotors can produce
are limited by the mixer (counted as saturated); a command for a step ahead or with a stamp
that does not match its step is rejected; an answer to a step already taken is counted as
stale (the controller answers re-sent odometry again, in case its first answer was lost).
Rejections are logged at most every 2 s per kind of fault; ``status`` carries the counts.
"""
from __future__ import annotations

import math
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import SimStatus, ThrustTorque
from quad_msgs.srv import InjectDisturbance, ResetSim
from std_srvs.srv import Trigger
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from quad_util.cdr import MalformedMessage, read_raw, read_thrust_torque
from quad_util.executor import HotPathExecutor
from quad_util.node import ThrottledWarning, run_node
from quad_util.params import Param, ParameterError, declare
from quad_util.qos import LOCKSTEP_QOS, STREAM_QOS
from rosgraph_msgs.msg import Clock

from .disturbance import DisturbanceSchedule, Pulse, load_paper_schedule, load_schedule
from .dynamics import PlantConfig, Simulator
from .state import QuadState, WrenchCommand, rotate_inverse
from .vehicle import hover_rotor_speed, load_vehicle

PARAMETERS = [
    Param('vehicle_file', '', 'vehicle YAML (quad_sim.vehicle format); empty = the packaged default'),
    Param('mass_scale', 1.0, 'true mass / nominal mass: model uncertainty the controllers do not know',
          min=0.2, max=5.0),
    Param('inertia_scale', 1.0, 'true inertia / nominal inertia: model uncertainty', min=0.2, max=5.0),
    Param('physics_rate_hz', 1000.0, 'Hz, fixed RK4 integration rate (a multiple of control_rate_hz)',
          min=50.0, max=20000.0),
    Param('control_rate_hz', 250.0, 'Hz, command period: one lockstep step', min=1.0, max=5000.0),
    Param('lockstep', True, 'true: advance one step per command (deterministic); false: free-run'),
    Param('real_time_factor', 1.0, 'free-running speed, simulated s per wall s', min=0.01, max=100.0),
    Param('resend_period', 0.5, 's wall, re-publish the pending odometry while waiting', min=0.05, max=10.0),
    Param('disturbance_file', '', "pulse schedule YAML; 'paper' = the packaged paper scenario; empty = none"),
    Param('initial_position', [0.0, 0.0, 0.0], 'm, world ENU start position (z = 0 rests on the ground)'),
    Param('initial_yaw', 0.0, 'rad, start heading about world +z', min=-math.pi, max=math.pi),
    Param('start_in_hover', True, 'start with rotors at hover speed when initial z > 0'),
    Param('small_angle', False, "use the paper's small-angle attitude kinematics (eq. 15)"),
    Param('motor_lag', True, 'first-order rotor speed lag'),
    Param('autostart', True, 'publish and step at once; false: wait for the start service'),
    Param('stop_time', 0.0, 's simulated, stop stepping at this time (0: run forever)', min=0.0, max=1e7),
    Param('pose_rate_hz', 50.0, 'Hz of simulated time, PoseStamped on pose (0 disables)', min=0.0, max=5000.0),
    Param('status_rate_hz', 10.0, 'Hz of simulated time, SimStatus on status', min=0.1, max=1000.0),
]


class PlantNode(Node):
    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        p = declare(self, PARAMETERS)
        self.p = p
        self.period_ns = round(1e9 / p['control_rate_hz'])
        self.period = self.period_ns * 1e-9
        physics_per_step = p['physics_rate_hz'] / p['control_rate_hz']
        if abs(physics_per_step - round(physics_per_step)) > 1e-9:
            raise ParameterError(f"parameter 'physics_rate_hz' = {p['physics_rate_hz']} must be a whole "
                                 f"multiple of control_rate_hz = {p['control_rate_hz']}")
        if len(p['initial_position']) != 3:
            raise ParameterError("parameter 'initial_position' must have 3 elements [x, y, z] (m)")
        try:
            vehicle = load_vehicle(p['vehicle_file'] or None, mass_scale=p['mass_scale'],
                                   inertia_scale=p['inertia_scale'])
            schedule = self._load_schedule(p['disturbance_file'])
            config = PlantConfig(physics_rate_hz=p['physics_rate_hz'], small_angle=p['small_angle'],
                                 motor_lag=p['motor_lag'])
            self.sim = Simulator(vehicle, config, schedule, self._initial_state(vehicle, p))
        except (OSError, ValueError) as exc:
            raise ParameterError(str(exc)) from None
        self.vehicle = vehicle

        self.odom_pub = self.create_publisher(Odometry, 'odom', STREAM_QOS)
        self.clock_pub = self.create_publisher(Clock, '/clock', STREAM_QOS)
        self.dist_pub = self.create_publisher(WrenchStamped, 'disturbance', STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, 'pose', STREAM_QOS)
        self.status_pub = self.create_publisher(SimStatus, 'status', STREAM_QOS)
        self._make_messages()
        # Raw: the loop reads the five numbers it needs straight from the CDR bytes (quad_util.cdr).
        self.cmd_sub = self.create_subscription(ThrustTorque, 'cmd', self._on_command, LOCKSTEP_QOS, raw=True)
        self.create_service(ResetSim, 'reset', self._on_reset)
        self.create_service(InjectDisturbance, 'inject_disturbance', self._on_inject)
        self.create_service(Trigger, 'start', self._on_start)
        self.started = p['autostart']
        self.stop_step = round(p['stop_time'] / self.period) if p['stop_time'] > 0.0 else None

        self.pose_every = self._decimation(p['pose_rate_hz'])
        self.status_every = max(1, self._decimation(p['status_rate_hz']))
        self.rejected = 0
        self.stale = 0
        self.saturated = 0
        self._warn = ThrottledWarning(self.get_logger())
        self._rtf_mark = (time.monotonic(), 0)
        self.rtf = 0.0
        self._reset_loop()

        if p['lockstep']:
            self._said_waiting = False
            self.create_timer(p['resend_period'], self._resend_pending)
        else:
            self.create_timer(self.period / p['real_time_factor'], self._free_run_tick)
        self.get_logger().info(
            f"plant ready: {'lockstep' if p['lockstep'] else 'free-running x%.2f' % p['real_time_factor']}, "
            f"control {p['control_rate_hz']:g} Hz, physics {p['physics_rate_hz']:g} Hz, "
            f"mass {vehicle.true_mass:.3f} kg (scale {vehicle.mass_scale:g}), "
            f"{len(schedule)} scheduled pulse(s)" + ('' if self.started else "; waiting for the 'start' service"))
        if self.started:
            self._publish_step()

    # --- set-up helpers -------------------------------------------------------------------
    @staticmethod
    def _load_schedule(source: str) -> DisturbanceSchedule:
        if not source:
            return DisturbanceSchedule()
        if source == 'paper':
            return load_paper_schedule()
        return load_schedule(source)

    @staticmethod
    def _initial_state(vehicle, p) -> QuadState:
        position = [float(v) for v in p['initial_position']]
        rotors = (0.0,) * 4
        if p['start_in_hover'] and position[2] > 0.0:
            rotors = (hover_rotor_speed(vehicle),) * 4
        return QuadState.at_rest(position, p['initial_yaw'], rotors)

    def _decimation(self, rate_hz: float) -> int:
        return 0 if rate_hz <= 0.0 else max(1, round(self.p['control_rate_hz'] / rate_hz))

    def _reset_loop(self) -> None:
        self.step = 0
        self._crash_logged = False
        self.command = WrenchCommand(self.vehicle.hover_thrust if self.sim.state.position[2] > 0 else 0.0)

    # --- stepping -------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        return self.stop_step is not None and self.step >= self.stop_step

    def _on_command(self, data: bytes) -> None:
        if not self.started or self.finished:
            return
        try:
            sec, nanosec, step, thrust, tx, ty, tz = read_raw(data, read_thrust_torque, ThrustTorque,
                                                              _command_fields)
        except MalformedMessage as exc:
            self._reject(f'unreadable command ({len(data)} B, {exc})', exc.kind)
            return
        stamp_ns = sec * 1_000_000_000 + nanosec
        if self.p['lockstep'] and (step != self.step or stamp_ns != self.step * self.period_ns):
            # A duplicate answer to a re-sent odometry, or a controller on another rate.
            if step > self.step or stamp_ns != step * self.period_ns:
                self._reject(f'command for step {step} (stamp {stamp_ns * 1e-9:.4f} s) does not match '
                             f'the pending step {self.step} at {self.step * self.period:.4f} s: are plant and '
                             'controller on the same control_rate_hz?', 'step')
            else:
                self.stale += 1
            return
        isfinite = math.isfinite
        if isfinite(thrust) and isfinite(tx) and isfinite(ty) and isfinite(tz):
            self.command = WrenchCommand(thrust, (tx, ty, tz))
        else:
            self._reject(f'non-finite command {(thrust, tx, ty, tz)} for step {step}; '
                         'holding the previous command', 'non-finite')
        if self.p['lockstep']:
            self._advance()

    def _reject(self, why: str, kind: str) -> None:
        """Count a rejected command; log it at most every 2 s per kind of reason."""
        self.rejected += 1
        self._warn(kind, f'rejected command ({self.rejected} so far): {why}')

    def _advance(self) -> None:
        quaternion = self._quaternion  # attitude at the start of the step
        info = self.sim.step(self.command, self.period)
        self.step += 1
        # The lockstep's critical path ends with this publish: the controller computes its
        # answer while we publish the telemetry below, on the other core.
        self._publish_odom()
        self._publish_disturbance(info, quaternion)
        self._publish_telemetry()
        if info.saturated:
            self.saturated += 1
        if info.crashed and not self._crash_logged:
            self._crash_logged = True
            self.get_logger().error(f'vehicle crashed at t = {info.time:.3f} s: {info.crash_reason}')
        if self.finished:
            self._publish_status(waiting=False)
            self.get_logger().info(f'stop_time reached at step {self.step} ({self.step * self.period:.3f} s)')

    def _free_run_tick(self) -> None:
        if self.started and not self.finished:
            self._advance()

    def _resend_pending(self) -> None:
        if not self.started or self.finished:
            self._publish_status(waiting=False)
            return
        if self.step == 0 and not self._said_waiting:
            self._said_waiting = True
            self.get_logger().info("lockstep: waiting for the first command on 'cmd' (publishing odometry "
                                   f'for step 0 every {self.p["resend_period"]:g} s until it comes)')
        if time.monotonic() - self._last_publish_wall >= self.p['resend_period']:
            self.odom_pub.publish(self._odom)
            self._publish_status(waiting=True)

    # --- publishing -----------------------------------------------------------------------
    # One message object per topic, refilled each step: building an Odometry from scratch costs
    # more than integrating the step (publish() serialises at once, so reuse is safe).
    def _make_messages(self) -> None:
        self._odom = Odometry()
        self._odom.header.frame_id = 'world'
        self._odom.child_frame_id = 'base_link'
        self._clock_msg = Clock()
        self._wrench = WrenchStamped()
        self._wrench.header.frame_id = 'base_link'
        self._pose = PoseStamped()
        self._pose.header.frame_id = 'world'

    def _stamp(self) -> Time:
        ns = self.step * self.period_ns
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def _publish_step(self) -> None:
        self._publish_odom()
        self._publish_telemetry()

    def _publish_odom(self) -> None:
        px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = self.sim.state_tuple()[:13]
        self._quaternion = (qx, qy, qz, qw)
        odom = self._odom
        odom.header.stamp = self._stamp_msg = self._stamp()
        pose = odom.pose.pose
        pos, q = pose.position, pose.orientation
        pos.x, pos.y, pos.z = px, py, pz
        q.x, q.y, q.z, q.w = qx, qy, qz, qw
        lin, ang = odom.twist.twist.linear, odom.twist.twist.angular
        lin.x, lin.y, lin.z = rotate_inverse(self._quaternion, vx, vy, vz)  # twist in base_link
        ang.x, ang.y, ang.z = wx, wy, wz
        self.odom_pub.publish(odom)
        self._last_publish_wall = time.monotonic()

    def _publish_telemetry(self) -> None:
        """/clock every step, pose and status decimated, all stamped like the odometry."""
        stamp = self._stamp_msg
        self._clock_msg.clock = stamp
        self.clock_pub.publish(self._clock_msg)
        if self.pose_every and self.step % self.pose_every == 0:
            self._pose.header.stamp = stamp
            self._pose.pose = self._odom.pose.pose
            self.pose_pub.publish(self._pose)
        if self.step % self.status_every == 0:
            self._publish_status(waiting=self.p['lockstep'])

    def _publish_disturbance(self, info, quaternion) -> None:
        """The mean pulse wrench over the step just integrated, stamped at that step's start.

        Force rotated into base_link with the attitude at the step's start (pulses define it
        in world), torque already in base_link.
        """
        wrench = self._wrench
        ns = (self.step - 1) * self.period_ns
        wrench.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        force, torque = wrench.wrench.force, wrench.wrench.torque
        fx, fy, fz = info.disturbance_force.tolist()
        force.x, force.y, force.z = rotate_inverse(quaternion, fx, fy, fz)
        torque.x, torque.y, torque.z = info.disturbance_torque.tolist()
        self.dist_pub.publish(wrench)

    def _publish_status(self, waiting: bool) -> None:
        now = time.monotonic()
        mark_wall, mark_step = self._rtf_mark
        if self.step > mark_step and now > mark_wall:
            self.rtf = (self.step - mark_step) * self.period / (now - mark_wall)
            self._rtf_mark = (now, self.step)
        status = SimStatus()
        status.header.stamp = self._stamp()
        status.header.frame_id = 'world'
        status.step = self.step
        status.sim_time = self.step * self.period
        status.lockstep = self.p['lockstep']
        status.waiting_for_command = waiting and self.started and not self.finished
        status.started = self.started
        status.finished = self.finished
        status.crashed = self.sim.crashed
        status.crash_reason = self.sim.crash_reason
        status.rejected_commands = self.rejected
        status.stale_commands = self.stale
        status.saturated_commands = self.saturated
        status.odom_subscribers = self.odom_pub.get_subscription_count()
        status.cmd_publishers = self.cmd_sub.get_publisher_count()
        status.real_time_factor = float(self.rtf)
        self.status_pub.publish(status)

    # --- services -------------------------------------------------------------------------
    def _on_reset(self, request: ResetSim.Request, response: ResetSim.Response):
        position = [request.position.x, request.position.y, request.position.z]
        try:
            if not all(math.isfinite(v) for v in (*position, request.yaw)):
                raise ValueError('position and yaw must be finite')
            p = dict(self.p, initial_position=position, initial_yaw=request.yaw)
            self.sim.reset(self._initial_state(self.vehicle, p), clear_injected=request.clear_disturbances)
        except ValueError as exc:
            response.success, response.message = False, f'reset refused: {exc}'
            return response
        self._reset_loop()
        self._rtf_mark = (time.monotonic(), 0)
        self._publish_step()
        response.success = True
        response.message = f'reset to {position} m, yaw {request.yaw:.3f} rad at step 0'
        self.get_logger().info(response.message)
        return response

    def _on_start(self, request: Trigger.Request, response: Trigger.Response):
        if self.started:
            response.success, response.message = True, 'already started'
            return response
        self.started = True
        self._rtf_mark = (time.monotonic(), self.step)
        self._publish_step()
        response.success, response.message = True, f'started at step {self.step}'
        self.get_logger().info(response.message)
        return response

    def _on_inject(self, request: InjectDisturbance.Request, response: InjectDisturbance.Response):
        pulse = request.pulse
        try:
            scheduled = self.sim.add_pulse(Pulse(
                pulse.start if pulse.start >= 0.0 else self.sim.time, pulse.duration,
                (pulse.force.x, pulse.force.y, pulse.force.z), (pulse.torque.x, pulse.torque.y, pulse.torque.z)))
        except ValueError as exc:
            response.success, response.message = False, f'pulse refused: {exc}'
            return response
        response.success = True
        response.message = (f'pulse scheduled at {scheduled.start:.3f} s for {scheduled.duration:.3f} s: '
                            f'force {scheduled.force} N (world), torque {scheduled.torque} N*m (body)')
        self.get_logger().info(response.message)
        return response


def _command_fields(msg: ThrustTorque) -> tuple:
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.step, msg.thrust,
            msg.torque.x, msg.torque.y, msg.torque.z)


def _executor(node: PlantNode):
    # In lockstep the command subscription is the loop; free-running, the step timer is.
    return HotPathExecutor(node.cmd_sub) if node.p['lockstep'] else SingleThreadedExecutor()


def main(args=None):
    run_node(PlantNode, 'plant', args, executor_factory=_executor)


if __name__ == '__main__':
    main()
