"""`ros2 run quad_control controller --ros-args -p controller_type:=ladrc`: a flight controller node.

Topics (relative names):
  sub  odom               nav_msgs/Odometry          from the plant (pose world ENU, twist base_link FLU)
  sub  path               nav_msgs/Path              reference path (transient-local), used with reference:=path
  pub  cmd                quad_msgs/ThrustTorque     one command per odometry step, answering that step
  pub  reference          geometry_msgs/PoseStamped  the reference pose tracked at this step
  pub  tracking_error     geometry_msgs/Vector3Stamped  reference - measured position, world ENU, m
  pub  controller_switch  quad_msgs/ControllerSwitch  latched: each change of the flying law or its gains
  pub  ~/status           diagnostic_msgs/DiagnosticStatus  counters (latched, 2 Hz): steps answered,
                          answers re-sent, rejected odometry and paths by kind (see ``status_values``)

Lockstep: each odometry message at stamp k*T (T = 1 / control_rate_hz) is answered by exactly one
command with ``step = k`` and the same stamp; a repeated odometry for the step just answered (the
plant re-sends it while it waits) is answered again with the same command, in case the first
answer was lost; a step counter going backwards (plant reset) resets the controller. The control law
is the pure core (quad_control.registry); this node only converts messages.

Parameters (``ros2 param describe /controller <name>``): ``controller_type`` and every gain
(``pid.*``, ``lqr.*``, ``ladrc.*``, the cores' config fields with their ranges) are live: a set
is validated like a start-up value and, for the flying law, takes effect at the next step with
bumpless transfer (``controller.initialize`` from the state and the last command), logged and
published on ``controller_switch``. ``switch_schedule`` switches by simulated time, which keeps
lockstep runs bit-identical. The reference (``reference``, ``yaw``, ``spiral.*``, ``hover.*``,
``step.*``) applies at the next reset; ``control_rate_hz`` and ``vehicle_file`` are read-only.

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
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from quad_msgs.msg import ControllerSwitch, ThrustTorque
from quad_sim.state import QuadState, rotate
from quad_sim.vehicle import load_vehicle
from quad_util.cdr import (CdrLayout, MalformedMessage, StampedWriter, deserialize_other, read_odometry,
                           read_raw)
from quad_util.config import ON_RESET, READ_ONLY, Checked, check_settings, setting
from quad_util.executor import HotPathExecutor
from quad_util.node import ThrottledWarning, frame_prefix, run_node
from quad_util.params import LiveParameters
from quad_util.qos import LATCHED_QOS, LOCKSTEP_QOS, STREAM_QOS
from rclpy.node import Node
from std_msgs.msg import Header

from .references import Hover, PathReference, Spiral, SpiralConfig, Step
from .registry import CONFIGS, CONTROLLERS, make_controller, parse_switch_schedule

REFERENCES = ('spiral', 'hover', 'step', 'path')
WORLD_FRAME = 'world'   # the plant's odometry frame (quad_sim), that of every reference and path
CONTROLLER_TYPES = tuple(sorted(CONTROLLERS))
_SPIRAL = SpiralConfig()


@dataclass(frozen=True)
class ControllerParameters:
    """The controller node's own parameters (the gains are the core configs, ``<type>.<field>``)."""

    controller_type: str = setting('ladrc', 'control law flown; a change switches at the next step, '
                                   'bumplessly (integrators and observers from the state and the last '
                                   'command)', choices=CONTROLLER_TYPES)
    switch_schedule: str = setting('', "switches by simulated time, 'time:controller, ...' (e.g. "
                                   "'8.0:lqr, 16.0:pid'), taken at the first step stamped at or after each "
                                   "time, so lockstep runs stay bit-identical; restarts at a plant reset "
                                   'from the controller_type it began with', 's')
    control_rate_hz: float = setting(250.0, 'must equal the plant control_rate_hz (lockstep period)', 'Hz',
                                     ge=1.0, le=5000.0, change=READ_ONLY)
    vehicle_file: str = setting('', 'vehicle YAML for the nominal model; empty = the packaged default',
                                change=READ_ONLY)
    reference: str = setting('spiral', 'what to track', choices=REFERENCES, change=ON_RESET)
    yaw: float = setting(0.0, 'reference heading', 'rad', ge=-math.pi, le=math.pi, change=ON_RESET)
    odom_timeout: float = setting(0.5, 'wall-clock odometry silence before the failsafe', 's',
                                  ge=0.01, le=60.0)
    failsafe_rate_hz: float = setting(20.0, 'failsafe command rate (wall clock) while odometry is stale',
                                      'Hz', ge=1.0, le=1000.0)

    def __post_init__(self):
        check_settings(self)
        parse_switch_schedule(self.switch_schedule)

    @property
    def schedule(self) -> tuple[tuple[float, str], ...]:
        return parse_switch_schedule(self.switch_schedule)


@dataclass(frozen=True)
class SpiralParameters(Checked):
    radius: float = setting(_SPIRAL.radius, 'spiral radius', 'm', ge=0.1, le=1000.0, change=ON_RESET)
    turns: float = setting(_SPIRAL.turns, 'spiral revolutions', ge=0.1, le=100.0, change=ON_RESET)
    z_start: float = setting(_SPIRAL.z_start, 'spiral start altitude', 'm', ge=0.0, le=10000.0,
                             change=ON_RESET)
    z_end: float = setting(_SPIRAL.z_end, 'spiral end altitude', 'm', ge=0.0, le=10000.0, change=ON_RESET)
    duration: float = setting(_SPIRAL.duration, 'spiral duration incl. ramps', 's', ge=1.0, le=1e5,
                              change=ON_RESET)
    ramp_time: float = setting(_SPIRAL.ramp_time, 'speed ramp at each end', 's', ge=0.0, le=1e4,
                               change=ON_RESET)
    center: tuple = setting(tuple(float(c) for c in _SPIRAL.center), '(x, y) of the spiral axis', 'm',
                            length=2, change=ON_RESET)


@dataclass(frozen=True)
class HoverParameters(Checked):
    position: tuple = setting((0.0, 0.0, 1.0), 'world ENU hover point (reference:=hover)', 'm', length=3,
                              change=ON_RESET)


@dataclass(frozen=True)
class StepParameters(Checked):
    initial: tuple = setting((0.0, 0.0, 1.0), 'position before the step (reference:=step)', 'm', length=3,
                             change=ON_RESET)
    final: tuple = setting((1.0, 0.0, 1.0), 'position after the step', 'm', length=3, change=ON_RESET)
    time: float = setting(1.0, 'time of the step', 's', ge=0.0, le=1e5, change=ON_RESET)


@dataclass(frozen=True)
class PathParameters(Checked):
    max_speed: float = setting(8.0, 'speed limit of the path time parametrisation (applies to the next '
                               'path received)', 'm/s', ge=0.1, le=100.0)
    max_acceleration: float = setting(3.0, 'acceleration limit along the path (applies to the next path '
                                      'received)', 'm/s^2', ge=0.1, le=50.0)
    departure_time: float = setting(0.0, "simulated time before which the vehicle holds the path's first "
                                    "point; the path's clock starts then (or at the first step answered, "
                                    'if later): departures spaced in a multi-vehicle mission', 's',
                                    ge=0.0, le=1e6, change=ON_RESET)


#: Parameter groups: prefix -> config dataclass (the gains are the cores' own configs).
GROUPS = {'': ControllerParameters, 'spiral': SpiralParameters, 'hover': HoverParameters,
          'step': StepParameters, 'path': PathParameters, **CONFIGS}
_REFERENCE_GROUPS = ('spiral', 'hover', 'step')


def reference_from(configs: dict):
    """The reference trajectory the parameters describe (None for reference:=path)."""
    node = configs['']
    yaw = node.yaw
    if node.reference == 'spiral':
        c = configs['spiral']
        return Spiral(SpiralConfig(radius=c.radius, turns=c.turns, z_start=c.z_start, z_end=c.z_end,
                                   duration=c.duration, ramp_time=c.ramp_time, center=tuple(c.center),
                                   yaw=yaw))
    if node.reference == 'hover':
        return Hover(configs['hover'].position, yaw)
    if node.reference == 'step':
        c = configs['step']
        return Step(c.initial, c.final, step_time=c.time, yaw=yaw)
    return None


class ControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self.vehicle = None
        self._built: dict = {}          # controller type -> (config, controller) prepared by validation
        self._pending_reference = None
        self.params = LiveParameters(self, GROUPS, validate=self._validate, apply=self._apply)
        p = self.params['']
        self.kind = p.controller_type
        self.period_ns = round(1e9 / p.control_rate_hz)
        self.controller = self._controller(self.kind)
        self._reference_mode = p.reference
        self._path_points = None
        self.reference = reference_from(self.params.configs)
        self._schedule = p.schedule
        self._schedule_base = self.kind
        # Simulated time at which the reference's and the switch schedule's clocks start: 0, or
        # the stamp of a world vehicle's re-placement (its reset on the running clock).
        self._time_origin_ns = 0
        self._replaced_at_ns = None     # stamp of a re-placement announced on 'resets', not yet reached
        self._last_replacement_ns = -1  # stamp of the last re-placement applied
        self._next_switch = 0
        self._next_switch_ns = self._switch_at(0)
        self._pending = None            # (controller, type, reason, changed) taken over at the next step
        self.last_command = None        # WrenchCommand answering the last step

        prefix = frame_prefix(self.get_namespace())
        self.cmd_pub = self.create_publisher(ThrustTorque, 'cmd', STREAM_QOS)
        self.ref_pub = self.create_publisher(PoseStamped, 'reference', STREAM_QOS)
        self.err_pub = self.create_publisher(Vector3Stamped, 'tracking_error', STREAM_QOS)
        self.switch_pub = self.create_publisher(ControllerSwitch, 'controller_switch', LATCHED_QOS)
        self._make_messages(prefix)
        # Raw: the loop reads the 13 numbers it needs straight from the CDR bytes (quad_util.cdr).
        self.odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom, LOCKSTEP_QOS, raw=True)
        # Raw, so that bytes rclpy could not read are counted here rather than dropped silently
        # inside the DDS take. Always subscribed: the reference mode may become 'path' at a reset.
        self.create_subscription(Path, 'path', self._on_path, LATCHED_QOS, raw=True)
        # A world vehicle's resets (quad_sim: the stamp of its first odometry after one); also read
        # directly before each odometry is answered, so a reset lands on its own step.
        self.resets_sub = self.create_subscription(Header, 'resets', self._on_reset_event, LATCHED_QOS)
        self._watchdog_timer = self.create_timer(1.0 / p.failsafe_rate_hz, self._watchdog)
        self.status_pub = self.create_publisher(DiagnosticStatus, '~/status', LATCHED_QOS)
        self.create_timer(0.5, self.publish_status)
        self.counts = Counter()   # see status_values()

        self.last_step = -1
        self.path_t0 = None   # s, simulated time the current path's clock started
        self._prepared = (None, -1, None, 0, None)   # (reference, stamp ns, path_t0, origin, value): next step
        self.last_stamp_ns = None
        self.last_stamp = None
        self.last_odom_wall = time.monotonic()
        self.stale = False
        self.invalid_odom = 0
        self._warn = ThrottledWarning(self.get_logger())
        self._said_waiting_for_path = False
        self.get_logger().info(f'controller ready: {self.kind} at {p.control_rate_hz:g} Hz, '
                               f'reference {p.reference}'
                               + ('' if self.reference is None else f' ({self.reference.duration:g} s)')
                               + (f', switch schedule {p.switch_schedule}' if self._schedule else ''))

    # --- parameters -----------------------------------------------------------------------
    def _controller(self, kind: str, configs: dict | None = None):
        """The controller of type ``kind`` for ``configs`` (built once per config)."""
        configs = self.params.configs if configs is None else configs
        config = configs[kind]
        built = self._built.get(kind)
        if built is None or built[0] != config:
            if self.vehicle is None:
                self.vehicle = load_vehicle(configs[''].vehicle_file or None).nominal()
            built = (config, make_controller(kind, self.vehicle, configs[''].control_rate_hz, config))
            self._built[kind] = built
        return built[1]

    def _validate(self, configs: dict) -> None:
        """Refuse what could not fly: a vehicle file that does not load, a law that does not
        build (e.g. LQR weights without a solution), a reference that cannot be made."""
        try:
            node = configs['']
            needed = {node.controller_type, *(kind for _, kind in node.schedule)}
            for kind in needed:
                self._controller(kind, configs)
            reference_from(configs)
        except OSError as exc:
            raise ValueError(str(exc)) from None

    def _apply(self, changes) -> None:
        configs = self.params.configs
        node = configs['']
        changed = {(c.prefix, f) for c in changes for f in c.fields}
        names = sorted(f'{prefix}.{f}' if prefix else f for prefix, f in changed)
        if ('', 'controller_type') in changed:
            self._pending = (self._controller(node.controller_type), node.controller_type, 'parameter', names)
        elif any(prefix == self.kind for prefix, _ in changed):
            self._pending = (self._controller(self.kind), self.kind, 'gains', names)
        if ('', 'switch_schedule') in changed:
            self._set_schedule(node.schedule, self.last_stamp_ns)
        if any(prefix in _REFERENCE_GROUPS or (prefix, f) in {('', 'reference'), ('', 'yaw')}
               for prefix, f in changed):
            self._pending_reference = (node.reference, reference_from(configs))
            self.get_logger().info(f'{", ".join(names)}: the new reference applies at the next reset')
        if ('', 'failsafe_rate_hz') in changed:
            self.destroy_timer(self._watchdog_timer)
            self._watchdog_timer = self.create_timer(1.0 / node.failsafe_rate_hz, self._watchdog)

    def _set_schedule(self, schedule, stamp_ns) -> None:
        self._schedule = schedule
        self._schedule_base = self.kind
        now = -1 if stamp_ns is None else stamp_ns
        self._next_switch = next((i for i in range(len(schedule)) if self._switch_at(i) > now), len(schedule))
        self._next_switch_ns = self._switch_at(self._next_switch)

    def _take_over(self, step: int, stamp, t: float, state, reference) -> None:
        """Install the pending controller at this step, bumplessly from the last command."""
        controller, kind, reason, changed = self._pending
        self._pending = None
        previous = self.kind
        bumpless = state is not None and self.last_command is not None
        if bumpless:
            controller.initialize(t, state, reference, self.last_command)
        else:
            controller.reset()
        self.controller, self.kind = controller, kind
        msg = ControllerSwitch(step=step, from_controller=previous, to_controller=kind, reason=reason,
                               changed=list(changed), bumpless=bumpless)
        msg.header.stamp = stamp
        msg.header.frame_id = self._frame_id
        self.switch_pub.publish(msg)
        what = f'{previous} -> {kind}' if kind != previous else f'{kind} with new gains'
        self.get_logger().info(f'switched {what} at step {step} (t = {t:.3f} s, {reason}: '
                               f'{", ".join(changed)}), '
                               + ('bumpless from the last command' if bumpless else 'from rest'))

    def _scheduled_switch(self) -> None:
        when, kind = self._schedule[self._next_switch]
        self._next_switch += 1
        self._next_switch_ns = self._switch_at(self._next_switch)
        if kind != self.kind:
            self._pending = (self._controller(kind), kind, 'schedule', [f'switch_schedule@{when:g}s'])
            self.params.record('controller_type', kind)

    def _switch_at(self, index: int) -> int | float:
        """ns of simulated time of switch schedule entry `index`, on the clock started at the origin."""
        return _switch_ns(self._schedule, index) + self._time_origin_ns

    def _on_reset_event(self, msg: Header) -> None:
        sec, nanosec = msg.stamp.sec, msg.stamp.nanosec
        stamp_ns = simulated_ns(sec, nanosec)
        if stamp_ns is None:
            self._count('resets', 'bad_stamp', f"'resets' message stamped {sec} s {nanosec} ns; ignored")
            return
        if stamp_ns > self._last_replacement_ns:
            # Two announced before the first is reached: the vehicle starts over at the later.
            self._replaced_at_ns = stamp_ns if self._replaced_at_ns is None else max(stamp_ns, self._replaced_at_ns)

    def _take_reset_events(self) -> None:
        sub = self.resets_sub
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, False)
            if taken is None:
                return
            self._on_reset_event(taken[0])

    def _on_reset(self, step: int, origin_ns: int = 0) -> None:
        """The plant was reset: a lone plant's clock went back to 0, or (``origin_ns``) a world
        vehicle was re-placed from that stamp on, its clock running on."""
        if origin_ns:
            self.get_logger().info(f'plant reset announced: the vehicle was re-placed at step '
                                   f'{origin_ns // self.period_ns} '
                                   f'(t = {origin_ns * 1e-9:.3f} s): resetting the controller, its reference '
                                   'and switch schedule start again from there')
        else:
            self.get_logger().info(f'plant reset detected (step {self.last_step} -> {step}): resetting '
                                   'the controller')
        self._time_origin_ns = origin_ns
        if self._pending_reference is not None:
            (self._reference_mode, self.reference), self._pending_reference = self._pending_reference, None
            self.get_logger().info('the new reference parameters apply from this reset on')
            if self._reference_mode == 'path' and self._path_points is not None:
                self._follow_path(self._path_points, received=False)
        if self._schedule and self._schedule_base != self.kind:
            self._pending = None
            self.controller, self.kind = self._controller(self._schedule_base), self._schedule_base
            self.params.record('controller_type', self.kind)
        self._next_switch = 0
        self._next_switch_ns = self._switch_at(0)
        self.controller.reset()
        self.last_command = None
        if isinstance(self.reference, PathReference):
            self.path_t0 = None

    # --- inputs ---------------------------------------------------------------------------
    def _on_path(self, data: bytes) -> None:
        try:
            CdrLayout.of(Path).check(data)
            msg = deserialize_other(data, Path)
        except MalformedMessage as exc:
            self._count('path', exc.kind, f'unreadable path ({len(data)} B, {exc}); ignored')
            return
        frames = {msg.header.frame_id, *(ps.header.frame_id for ps in msg.poses)} - {'', WORLD_FRAME}
        if frames:
            # Positions are compared with the odometry's; the node holds no transforms.
            self._count('path', 'frame', f"path in frame {', '.join(sorted(map(repr, frames)))}, not the "
                        f"odometry's {WORLD_FRAME!r}: refused (publish it in {WORLD_FRAME!r})")
            return
        points = np.array([[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z] for ps in msg.poses])
        self._path_points = points
        if self._reference_mode == 'path':
            self._follow_path(points)

    def _follow_path(self, points, received: bool = True) -> None:
        """Track `points`; `received` is False when a reset re-applies a path counted before."""
        limits, yaw = self.params['path'], self.params[''].yaw
        try:
            reference = PathReference(points, limits.max_speed, limits.max_acceleration, yaw=yaw)
        except Exception as exc:  # noqa: BLE001 - a path the spline cannot take must not stop the node
            if received:
                self._count('path', 'refused', f'path refused ({len(points)} poses): {exc}')
            return
        if received:
            self.counts['path.accepted'] += 1
        self.reference = reference
        # The path's clock starts at the next step answered.
        self.path_t0 = None
        self.get_logger().info(f'tracking a path of {reference.length:.1f} m in {reference.duration:.1f} s '
                               f'(max {limits.max_speed:g} m/s, {limits.max_acceleration:g} m/s^2)')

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
        stamp_ns = simulated_ns(sec, nanosec)
        if stamp_ns is None:
            # No step has this stamp (and no command could carry its step back).
            self._invalid(f'odometry stamped {sec} s {nanosec} ns: not a step of simulated time; ignored',
                          'bad_stamp')
            return
        step = round(stamp_ns / self.period_ns)
        if step == self.last_step and stamp_ns == self.last_stamp_ns:
            # The plant re-sent the step we answered: our answer may have been lost (the
            # lockstep readers are best-effort, quad_util.qos), so send the same one again.
            if self._cmd_bytes is not None:
                self.cmd_pub.publish(self._cmd_bytes)
            self.counts['odom.resent_answers'] += 1
            return
        self._take_reset_events()
        if step < self.last_step:
            self.counts['odom.backwards'] += 1
            self._replaced_at_ns, self._last_replacement_ns = None, -1
            self._on_reset(step)
        elif self._replaced_at_ns is not None and self._replaced_at_ns <= stamp_ns:
            self.counts['resets.applied'] += 1
            origin, self._replaced_at_ns = self._replaced_at_ns, None
            self._last_replacement_ns = origin
            self._on_reset(step, origin)
        if self.reference is None:
            if not self._said_waiting_for_path:
                self._said_waiting_for_path = True
                self.get_logger().info("waiting for a path on 'path' before answering odometry")
            return
        stamp = Time(sec=sec, nanosec=nanosec)
        self.last_step, self.last_stamp_ns, self.last_stamp = step, stamp_ns, stamp
        t = stamp_ns * 1e-9
        if isinstance(self.reference, PathReference) and self.path_t0 is None:
            self.path_t0 = max(t, self._time_origin_ns * 1e-9 + self.params['path'].departure_time)
        reference = self._reference_at(stamp_ns)
        state = self._state(values)
        if stamp_ns >= self._next_switch_ns:
            self._scheduled_switch()
        if self._pending is not None:
            self._take_over(step, stamp, t, state, reference)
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
        self.last_command = command
        self._publish(step, sec, nanosec, command, reference, state)
        self.counts['odom.answered'] += 1
        # The next step's reference, computed while the plant integrates rather than on the
        # lockstep's critical path (references are functions of time alone).
        next_ns = stamp_ns + self.period_ns
        self._prepared = (self.reference, next_ns, self.path_t0, self._time_origin_ns,
                          self.reference(self._reference_time(next_ns)))

    def _reference_time(self, stamp_ns: int) -> float:
        """s on the reference's clock: simulated time since the origin (0, or a world vehicle's
        re-placement), or time since the path's clock started."""
        if isinstance(self.reference, PathReference):
            return stamp_ns * 1e-9 - self.path_t0
        return (stamp_ns - self._time_origin_ns) * 1e-9

    def _reference_at(self, stamp_ns: int):
        source, prepared_ns, path_t0, origin, prepared = self._prepared
        if (source is self.reference and prepared_ns == stamp_ns and path_t0 == self.path_t0
                and origin == self._time_origin_ns):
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
        ``quad_util.cdr.REJECT_KINDS``, ``bad_stamp`` (before 0 s, or nanosec >= 1e9) and those of
        ``unusable_odometry``), ``command.non_finite`` (the law
        overflowed; the failsafe went out), ``path.accepted``, ``path.refused`` and
        ``path.<kind>``, ``resets.applied`` (a world vehicle's re-placements announced on 'resets')
        and ``resets.bad_stamp``; every one since start."""
        return dict(self.counts)

    def publish_status(self) -> None:
        values = self.status_values()
        rejected = sum(n for key, n in values.items()
                       if key.split('.')[1] not in ('answered', 'resent_answers', 'backwards', 'accepted',
                                                    'applied'))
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
    def _make_messages(self, prefix: str) -> None:
        # The three per-step messages are published as bytes packed straight from the numbers
        # (quad_util.cdr writers: ~1 us instead of rclpy's 16-33 us conversion of a typed message).
        self._frame_id = prefix + 'base_link'
        self._cmd_bytes = None          # the last answer, re-sent as it was
        self._cmd_writer = StampedWriter(ThrustTorque, self._frame_id)
        self._ref_writer = StampedWriter(PoseStamped, WORLD_FRAME)
        self._err_writer = StampedWriter(Vector3Stamped, WORLD_FRAME)

    def _publish(self, step, sec, nanosec, command, reference, state) -> None:
        tx, ty, tz = command.torque
        self._cmd_bytes = self._cmd_writer(sec, nanosec, step, float(command.thrust), tx, ty, tz)
        self.cmd_pub.publish(self._cmd_bytes)

        rx, ry, rz = reference.position.tolist()
        half_yaw = 0.5 * reference.yaw
        self.ref_pub.publish(self._ref_writer(sec, nanosec, rx, ry, rz, 0.0, 0.0, math.sin(half_yaw),
                                              math.cos(half_yaw)))
        if state is not None:
            px, py, pz = state.position.tolist()
            self.err_pub.publish(self._err_writer(sec, nanosec, rx - px, ry - py, rz - pz))

    def _watchdog(self) -> None:
        timeout = self.params[''].odom_timeout
        if self.last_stamp is None or time.monotonic() - self.last_odom_wall < timeout:
            return
        if not self.stale:
            self.stale = True
            self.get_logger().warn(f'no odometry for {timeout:g} s: failsafe (level attitude, hover thrust)')
        command = self.controller.safe_command()
        cmd = ThrustTorque()
        cmd.header.stamp = self.last_stamp
        cmd.header.frame_id = self._frame_id
        cmd.step = self.last_step
        cmd.thrust = float(command.thrust)
        self.cmd_pub.publish(cmd)


def simulated_ns(sec: int, nanosec: int) -> int | None:
    """ns of simulated time a stamp names, or None if it names none: simulated time starts at 0
    and a Time's nanosec is below 1e9."""
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


def _switch_ns(schedule, index: int) -> int | float:
    """ns of simulated time of schedule entry `index` (inf past the end): switches compare whole
    nanoseconds with the odometry stamp, so they land on the same step in every run."""
    return round(schedule[index][0] * 1e9) if index < len(schedule) else math.inf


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
