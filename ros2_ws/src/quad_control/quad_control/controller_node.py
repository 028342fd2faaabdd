"""`ros2 run quad_control controller --ros-args -p controller_type:=ladrc`: a flight controller node.

Topics (relative names):
  sub  odom            nav_msgs/Odometry          from the plant (pose world ENU, twist base_link FLU)
  sub  path            nav_msgs/Path              reference path (transient-local), with reference:=path
  pub  cmd             quad_msgs/ThrustTorque     one command per odometry step, answering that step
  pub  reference       geometry_msgs/PoseStamped  the reference pose tracked at this step
  pub  tracking_error  geometry_msgs/Vector3Stamped  reference - measured position, world ENU, m
  pub  ~/status        diagnostic_msgs/DiagnosticStatus  counters (latched, 2 Hz): steps answered,
                       answers re-sent, rejected odometry and paths by kind (see ``status_values``)

Lockstep: each odometry message at stamp k*T (T = 1 / control_rate_hz) is answered by exactly one
command with ``step = k`` and the same stamp; a repeated odometry for the step just answered (the
plant re-sends it while it waits) is answered again with the same command, in case the first
answer was lost; a step counter going backwards (plant reset) resets the controller. The control law
is the pure core (quad_control.registry); this node only converts messages.

Safety: odometry containing NaN/inf never reaches the control law: the answer is the level,
hover-thrust failsafe; bytes that are no readable Odometry or Path (``quad_util.cdr``:
empty, short, truncated, oversized, garbage) are counted, logged throttled and ignored, as are
paths the reference refuses (fewer than 2 points, non-finite). With no odometry for ``odom_timeout`` s of wall time the node warns and
publishes the failsafe command for the last step at ``failsafe_rate_hz`` (what a free-running
plant then holds).
"""
from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from quad_msgs.msg import ThrustTorque
from quad_sim.state import QuadState, rotate
from quad_sim.vehicle import load_vehicle
from quad_util.cdr import CdrLayout, MalformedMessage, deserialize_other, read_odometry, read_raw
from quad_util.executor import HotPathExecutor
from quad_util.node import ThrottledWarning, run_node
from quad_util.params import Param, ParameterError, declare
from quad_util.qos import LATCHED_QOS, LOCKSTEP_QOS, STREAM_QOS
from rclpy.node import Node

from .references import Hover, PathReference, Spiral, SpiralConfig, Step
from .registry import CONTROLLERS, config_from_parameters, make_controller, parameter_table

REFERENCES = ('spiral', 'hover', 'step', 'path')
_SPIRAL = SpiralConfig()

PARAMETERS = [
    Param('controller_type', 'ladrc', 'control law', choices=tuple(sorted(CONTROLLERS))),
    Param('control_rate_hz', 250.0, 'Hz, must equal the plant control_rate_hz (lockstep period)',
          min=1.0, max=5000.0),
    Param('vehicle_file', '', 'vehicle YAML for the nominal model; empty = the packaged default'),
    Param('reference', 'spiral', 'what to track', choices=REFERENCES),
    Param('spiral.radius', _SPIRAL.radius, 'm, spiral radius', min=0.1, max=1000.0),
    Param('spiral.turns', _SPIRAL.turns, 'spiral revolutions', min=0.1, max=100.0),
    Param('spiral.z_start', _SPIRAL.z_start, 'm, spiral start altitude', min=0.0, max=10000.0),
    Param('spiral.z_end', _SPIRAL.z_end, 'm, spiral end altitude', min=0.0, max=10000.0),
    Param('spiral.duration', _SPIRAL.duration, 's, spiral duration incl. ramps', min=1.0, max=1e5),
    Param('spiral.ramp_time', _SPIRAL.ramp_time, 's, speed ramp at each end', min=0.0, max=1e4),
    Param('spiral.center', [float(c) for c in _SPIRAL.center], 'm, (x, y) of the spiral axis'),
    Param('hover.position', [0.0, 0.0, 1.0], 'm, world ENU hover point (reference:=hover)'),
    Param('step.initial', [0.0, 0.0, 1.0], 'm, position before the step (reference:=step)'),
    Param('step.final', [1.0, 0.0, 1.0], 'm, position after the step'),
    Param('step.time', 1.0, 's, time of the step', min=0.0, max=1e5),
    Param('yaw', 0.0, 'rad, reference heading', min=-math.pi, max=math.pi),
    Param('path.max_speed', 8.0, 'm/s, speed limit of the path time parametrisation', min=0.1, max=100.0),
    Param('path.max_acceleration', 3.0, 'm/s^2, acceleration limit along the path', min=0.1, max=50.0),
    Param('odom_timeout', 0.5, 's wall, odometry silence before the failsafe', min=0.01, max=60.0),
    Param('failsafe_rate_hz', 20.0, 'Hz wall, failsafe command rate while odometry is stale',
          min=1.0, max=1000.0),
]


def gain_parameters() -> list[Param]:
    """Every controller's gains as `<type>.<field>`, from the core's config dataclasses."""
    table = []
    for name in sorted(CONTROLLERS):
        for spec in parameter_table(name):
            default = spec.default
            if isinstance(default, tuple):
                default = [float(v) for v in default]
            unit = f' [{spec.unit}]' if spec.unit else ''
            table.append(Param(spec.key, default, f'{spec.description}{unit}'.strip()))
    return table


class ControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self.p = p = declare(self, PARAMETERS + gain_parameters())
        self.kind = p['controller_type']
        self.period_ns = round(1e9 / p['control_rate_hz'])
        try:
            vehicle = load_vehicle(p['vehicle_file'] or None).nominal()
            config = config_from_parameters(self.kind, {k: tuple(v) if isinstance(v, list) else v
                                                        for k, v in p.items() if k.startswith(self.kind + '.')})
            self.controller = make_controller(self.kind, vehicle, p['control_rate_hz'], config)
            self.reference = None if p['reference'] == 'path' else self._parameter_reference(p)
        except (OSError, ValueError) as exc:
            raise ParameterError(str(exc)) from None

        self.cmd_pub = self.create_publisher(ThrustTorque, 'cmd', STREAM_QOS)
        self.ref_pub = self.create_publisher(PoseStamped, 'reference', STREAM_QOS)
        self.err_pub = self.create_publisher(Vector3Stamped, 'tracking_error', STREAM_QOS)
        self._make_messages()
        # Raw: the loop reads the 13 numbers it needs straight from the CDR bytes (quad_util.cdr).
        self.odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom, LOCKSTEP_QOS, raw=True)
        if p['reference'] == 'path':
            # Raw, so that bytes rclpy could not read are counted here rather than dropped
            # silently inside the DDS take.
            self.create_subscription(Path, 'path', self._on_path, LATCHED_QOS, raw=True)
        self.create_timer(1.0 / p['failsafe_rate_hz'], self._watchdog)
        self.status_pub = self.create_publisher(DiagnosticStatus, '~/status', LATCHED_QOS)
        self.create_timer(0.5, self.publish_status)
        self.counts = Counter()   # see status_values()

        self.last_step = -1
        self.path_t0 = None   # s, simulated time the current path's clock started
        self._prepared = (None, -1, None, None)   # (reference, stamp ns, path_t0, value): next step
        self.last_stamp_ns = None
        self.last_stamp = None
        self.last_odom_wall = time.monotonic()
        self.stale = False
        self.invalid_odom = 0
        self._warn = ThrottledWarning(self.get_logger())
        self._said_waiting_for_path = False
        self.get_logger().info(f'controller ready: {self.kind} at {p["control_rate_hz"]:g} Hz, '
                               f'reference {p["reference"]}'
                               + ('' if self.reference is None else f' ({self.reference.duration:g} s)'))

    @staticmethod
    def _parameter_reference(p):
        yaw = p['yaw']
        if p['reference'] == 'spiral':
            return Spiral(SpiralConfig(radius=p['spiral.radius'], turns=p['spiral.turns'],
                                       z_start=p['spiral.z_start'], z_end=p['spiral.z_end'],
                                       duration=p['spiral.duration'], ramp_time=p['spiral.ramp_time'],
                                       center=tuple(p['spiral.center']), yaw=yaw))
        if p['reference'] == 'hover':
            return Hover(p['hover.position'], yaw)
        return Step(p['step.initial'], p['step.final'], step_time=p['step.time'], yaw=yaw)

    # --- inputs ---------------------------------------------------------------------------
    def _on_path(self, data: bytes) -> None:
        try:
            CdrLayout.of(Path).check(data)
            msg = deserialize_other(data, Path)
        except MalformedMessage as exc:
            self._count('path', exc.kind, f'unreadable path ({len(data)} B, {exc}); ignored')
            return
        points = np.array([[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z] for ps in msg.poses])
        try:
            reference = PathReference(points, self.p['path.max_speed'], self.p['path.max_acceleration'],
                                      yaw=self.p['yaw'])
        except Exception as exc:  # noqa: BLE001 - a path the spline cannot take must not stop the node
            self._count('path', 'refused', f'path refused ({len(msg.poses)} poses): {exc}')
            return
        self.counts['path.accepted'] += 1
        self.reference = reference
        # The path's clock starts at the next step answered.
        self.path_t0 = None
        self.get_logger().info(f'tracking a path of {reference.length:.1f} m in {reference.duration:.1f} s '
                               f'(max {self.p["path.max_speed"]:g} m/s, {self.p["path.max_acceleration"]:g} m/s^2)')

    def _on_odom(self, data: bytes) -> None:
        self.last_odom_wall = time.monotonic()
        if self.stale:
            self.stale = False
            self.get_logger().info('odometry is back; failsafe cleared')
        try:
            sec, nanosec, values = read_raw(data, read_odometry, Odometry, _odometry_fields)
        except MalformedMessage as exc:
            self._invalid(f'unreadable odometry ({len(data)} B, {exc}); ignored', exc.kind)
            return
        stamp_ns = sec * 1_000_000_000 + nanosec
        step = round(stamp_ns / self.period_ns)
        if step == self.last_step and stamp_ns == self.last_stamp_ns:
            # The plant re-sent the step we answered: our answer may have been lost (the
            # lockstep readers are best-effort, quad_util.qos), so send the same one again.
            self.cmd_pub.publish(self._cmd)
            self.counts['odom.resent_answers'] += 1
            return
        if step < self.last_step:
            self.counts['odom.backwards'] += 1
            self.get_logger().info(f'plant reset detected (step {self.last_step} -> {step}): resetting '
                                   'the controller')
            self.controller.reset()
            if isinstance(self.reference, PathReference):
                self.path_t0 = None
        if self.reference is None:
            if not self._said_waiting_for_path:
                self._said_waiting_for_path = True
                self.get_logger().info("waiting for a path on 'path' before answering odometry")
            return
        stamp = Time(sec=sec, nanosec=nanosec)
        self.last_step, self.last_stamp_ns, self.last_stamp = step, stamp_ns, stamp
        t = stamp_ns * 1e-9
        if isinstance(self.reference, PathReference) and self.path_t0 is None:
            self.path_t0 = t
        reference = self._reference_at(stamp_ns)
        state = self._state(values)
        if state is None:
            command = self.controller.safe_command()
            kind = unusable_odometry(values)
            self._invalid(f'{kind.replace("_", "-")} odometry at step {step}: sending the level hover failsafe',
                          kind)
        else:
            command = self.controller.update(t, state, reference)
            if not math.isfinite(command.thrust + sum(command.torque)):
                # Finite but absurd odometry (1e300 m) can overflow the law: never send that.
                command = self.controller.safe_command()
                self._count('command', 'non_finite', f'the control law gave a non-finite command at step {step} '
                            'for finite odometry: sending the level hover failsafe')
        self._publish(step, stamp, command, reference, state)
        self.counts['odom.answered'] += 1
        # The next step's reference, computed while the plant integrates rather than on the
        # lockstep's critical path (references are functions of time alone).
        next_ns = stamp_ns + self.period_ns
        self._prepared = (self.reference, next_ns, self.path_t0,
                          self.reference(self._reference_time(next_ns)))

    def _reference_time(self, stamp_ns: int) -> float:
        """s on the reference's clock: simulated time, or time since the path arrived."""
        t = stamp_ns * 1e-9
        return t - self.path_t0 if isinstance(self.reference, PathReference) else t

    def _reference_at(self, stamp_ns: int):
        source, prepared_ns, path_t0, prepared = self._prepared
        if source is self.reference and prepared_ns == stamp_ns and path_t0 == self.path_t0:
            return prepared
        return self.reference(self._reference_time(stamp_ns))

    def _invalid(self, why: str, kind: str) -> None:
        """Count an unusable odometry message; log it at most every 2 s per kind of reason."""
        self.invalid_odom += 1
        self._count('odom', kind, f'{why} ({self.invalid_odom} invalid odometry messages so far)')

    def _count(self, topic: str, kind: str, text: str) -> None:
        self.counts[f'{topic}.{kind}'] += 1
        self._warn(f'{topic}.{kind}', text)

    def status_values(self) -> dict[str, int]:
        """The counters ``~/status`` carries: ``odom.answered``, ``odom.resent_answers``,
        ``odom.backwards`` (plant resets seen), ``odom.<kind>`` for rejected odometry (the
        ``quad_util.cdr.REJECT_KINDS`` and those of ``unusable_odometry``), ``command.non_finite`` (the law
        overflowed; the failsafe went out), ``path.accepted``, ``path.refused`` and
        ``path.<kind>``; every one since start."""
        return dict(self.counts)

    def publish_status(self) -> None:
        values = self.status_values()
        rejected = sum(n for key, n in values.items()
                       if key.split('.')[1] not in ('answered', 'resent_answers', 'backwards', 'accepted'))
        msg = DiagnosticStatus(level=DiagnosticStatus.OK if not rejected else DiagnosticStatus.WARN,
                               name=self.get_fully_qualified_name(),
                               message=f'{self.kind}: {values.get("odom.answered", 0)} steps answered, '
                                       f'{rejected} inputs rejected')
        msg.values = [KeyValue(key=key, value=str(values[key])) for key in sorted(values)]
        self.status_pub.publish(msg)

    @staticmethod
    def _state(values) -> QuadState | None:
        """Odometry's 13 numbers (``quad_util.cdr.read_odometry``) as a QuadState (velocity
        rotated into world), or None if unusable (see ``unusable_odometry``)."""
        # A NaN or inf anywhere, or numbers so large they overflow, propagate into the sum.
        if not math.isfinite(sum(values)):
            return None
        px, py, pz, ox, oy, oz, ow, vx, vy, vz, wx, wy, wz = values
        norm = math.sqrt(ox * ox + oy * oy + oz * oz + ow * ow)
        if not 1e-6 <= norm < math.inf:
            return None
        q = (ox / norm, oy / norm, oz / norm, ow / norm)
        velocity_world = rotate(q, vx, vy, vz)
        return QuadState.from_vector((px, py, pz, *velocity_world, *q, wx, wy, wz, 0.0, 0.0, 0.0, 0.0))

    # --- outputs --------------------------------------------------------------------------
    def _make_messages(self) -> None:
        # One message per topic, refilled each step (publish() serialises at once).
        self._cmd = ThrustTorque()
        self._cmd.header.frame_id = 'base_link'
        self._ref = PoseStamped()
        self._ref.header.frame_id = 'world'
        self._err = Vector3Stamped()
        self._err.header.frame_id = 'world'

    def _publish(self, step, stamp, command, reference, state) -> None:
        cmd = self._cmd
        cmd.header.stamp = stamp
        cmd.step = step
        cmd.thrust = float(command.thrust)
        cmd.torque.x, cmd.torque.y, cmd.torque.z = command.torque
        self.cmd_pub.publish(cmd)

        ref = self._ref
        ref.header.stamp = stamp
        rx, ry, rz = reference.position.tolist()
        position = ref.pose.position
        position.x, position.y, position.z = rx, ry, rz
        ref.pose.orientation.z = math.sin(0.5 * reference.yaw)
        ref.pose.orientation.w = math.cos(0.5 * reference.yaw)
        self.ref_pub.publish(ref)

        if state is not None:
            err = self._err
            err.header.stamp = stamp
            px, py, pz = state.position.tolist()
            err.vector.x, err.vector.y, err.vector.z = rx - px, ry - py, rz - pz
            self.err_pub.publish(err)

    def _watchdog(self) -> None:
        if self.last_stamp is None or time.monotonic() - self.last_odom_wall < self.p['odom_timeout']:
            return
        if not self.stale:
            self.stale = True
            self.get_logger().warn(f'no odometry for {self.p["odom_timeout"]:g} s: failsafe (level attitude, '
                                   'hover thrust)')
        command = self.controller.safe_command()
        cmd = ThrustTorque()
        cmd.header.stamp = self.last_stamp
        cmd.header.frame_id = 'base_link'
        cmd.step = self.last_step
        cmd.thrust = float(command.thrust)
        self.cmd_pub.publish(cmd)


def unusable_odometry(values) -> str | None:
    """Why the controller cannot use odometry's 13 numbers (pose, orientation [x, y, z, w],
    body twist): 'non_finite' (a NaN or inf), 'overflowing' (finite, but their sum or the
    orientation's norm overflows a double), 'no_orientation' (a norm below 1e-6); None if usable."""
    if not all(math.isfinite(v) for v in values):
        return 'non_finite'
    norm_squared = sum(v * v for v in values[3:7])
    if not math.isfinite(sum(values)) or not math.isfinite(norm_squared):
        return 'overflowing'
    return 'no_orientation' if math.sqrt(norm_squared) < 1e-6 else None


def _odometry_fields(msg: Odometry) -> tuple:
    pose, twist = msg.pose.pose, msg.twist.twist
    p, o, v, w = pose.position, pose.orientation, twist.linear, twist.angular
    return (msg.header.stamp.sec, msg.header.stamp.nanosec,
            (p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z))


def main(args=None):
    run_node(ControllerNode, 'controller', args, executor_factory=lambda node: HotPathExecutor(node.odom_sub))


if __name__ == '__main__':
    main()
