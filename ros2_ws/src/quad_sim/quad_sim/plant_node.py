"""`ros2 run quad_sim plant`: the 6-DOF quadrotor plant as a ROS 2 node.

Topics (relative names, so ``--ros-args -r __ns:=/uav1`` namespaces a vehicle):
  sub  cmd           quad_msgs/ThrustTorque   thrust (N) and body torques (N*m) answering a step
  pub  odom          nav_msgs/Odometry        pose in ``world`` (ENU), twist in ``<ns>/base_link`` (FLU): the
                                                odometry (quad_sim.odometry), ``odometry_latency_steps`` late
                                                and with ``odometry_noise.*``; exact by default
  pub  /clock        rosgraph_msgs/Clock      simulated time, every step
  pub  disturbance   geometry_msgs/WrenchStamped  mean pulse wrench over each step, in ``<ns>/base_link``,
                                                stamped at the step's start (acts for one period)
  pub  pose          geometry_msgs/PoseStamped    TRUE vehicle pose at ``pose_rate_hz`` (ground truth)
  pub  status        quad_msgs/SimStatus      step, time, crash, rejected/stale commands, real-time factor
  pub  /tf           tf2_msgs/TFMessage       ``world`` -> ``<ns>/base_link`` (true pose) at ``tf_rate_hz``
  pub  /tf_static    tf2_msgs/TFMessage       ``<ns>/base_link`` -> ``<ns>/rotor_1..4`` (latched)
The streams are reliable and volatile (quad_util.qos): a late reader sees current samples only.
Frame prefix: the node namespace (``/uav1`` -> ``uav1/base_link``; none in the root namespace).
Services: ``reset`` (quad_msgs/ResetSim), ``inject_disturbance`` (quad_msgs/InjectDisturbance),
``start`` (std_srvs/Trigger: begins the run when ``autostart`` is false, so an orchestrator can
first connect a recorder to every topic).

One implementation for one vehicle and for many: a ``PlantNode`` is one vehicle, and a
``World`` steps its vehicles on one clock (``quad_sim.lockstep``). ``ros2 run quad_sim plant``
is a world of one vehicle in the node's own namespace whose node also holds the world's clock
(``/clock``, ``start``, the clock parameters); ``ros2 run quad_sim world`` (world_node) hosts
several vehicles, ``/<name>/plant`` each, under a ``/world`` node that holds the clock.

Lockstep (default, the PX4 SITL scheme): odometry for step k carries the stamp k*T (T = 1 /
control_rate_hz); the plant advances one period only when a command for step k arrives (its
``header.stamp`` equal to that odometry's and ``step == k``), so trajectories are bit-identical
whatever the machine load. While waiting it re-publishes the pending odometry once per
``resend_period`` s of wall time (a controller that starts later still gets it) and never
busy-spins. With ``odometry_latency_steps`` = d the odometry of step k still carries the stamp
k*T (the handshake) but the measurement of step k - d (the state of step 0 before the run has d
steps); its noise is drawn once per step from ``numpy.random.default_rng(odometry_seed)``, so
lockstep runs stay bit-identical and a reset repeats the same stream. Free-running (``lockstep: false``) advances on a wall timer at
``real_time_factor`` x real time with the latest command held.

Parameters: rates, lockstep, the vehicle, its model uncertainty (``mass_scale``,
``inertia_scale``, ``motor_time_constant_scale``, ``thrust_coefficient_scale``,
``drag_coefficient_scale``, ``com_offset``; they override the vehicle file's), the odometry
latency and seed and the initial pose are read-only (``ros2 param describe``); telemetry rates,
the disturbance file and limits, ``odometry_noise.*``, ``stop_time``, ``real_time_factor`` and
``resend_period`` are live; ``start_in_hover`` applies at the next reset.

Bad commands never stop the node and never slow the loop: unreadable bytes (empty, short,
truncated, oversized, garbage: ``quad_util.cdr.MalformedMessage``) are rejected and the plant
goes on waiting for the pending step's command; a non-finite command is rejected and the
previous accepted command is held for that step; commands beyond what the rotors can produce
are limited by the mixer (counted as saturated); a command for a step ahead or with a stamp
that does not match its step is rejected; an answer to a step already taken, or to odometry
from before a reset, is counted as stale (debug log; the controller answers re-sent odometry
again, in case its first answer was lost).
Rejections are logged at most every 2 s per kind of fault; ``status`` carries the counts.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields

import numpy as np

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry
from quad_msgs.msg import SimStatus, ThrustTorque
from quad_msgs.srv import InjectDisturbance, ResetSim
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from quad_util.cdr import (MalformedMessage, OdometryWriter, StampedWriter, TransformWriter, clock_bytes,
                           read_raw, read_thrust_torque)
from quad_util.config import ON_RESET, READ_ONLY, check_settings, setting
from quad_util.executor import HotPathExecutor
from quad_util.node import ThrottledWarning, frame_prefix, run_node
from quad_util.params import LiveParameters, ParameterError
from quad_util.qos import LATCHED_QOS, LOCKSTEP_QOS, STREAM_QOS, TF_QOS, TF_STATIC_QOS
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage

from .disturbance import DisturbanceSchedule, Pulse, PulseLimits, load_paper_schedule, load_schedule
from .dynamics import PlantConfig, Simulator, check_pulse_duration
from .lockstep import Verdict, WorldClock
from .odometry import Odometer, OdometryNoise
from .state import QuadState, WrenchCommand, rotate_inverse
from .vehicle import MODEL_SCALES, hover_rotor_speeds, load_vehicle, torque_authority, true_rotor_positions


@dataclass(frozen=True)
class ClockParameters:
    """The world's clock, one for all its vehicles: on ``/plant`` for a lone plant, on ``/world``
    for a world of several (``ros2 param describe /world control_rate_hz``)."""

    control_rate_hz: float = setting(250.0, 'command period: one lockstep step', 'Hz', ge=1.0, le=5000.0,
                                     change=READ_ONLY)
    lockstep: bool = setting(True, 'true: advance one step per command (deterministic); false: free-run',
                             change=READ_ONLY)
    real_time_factor: float = setting(1.0, 'free-running speed, simulated s per wall s', ge=0.01, le=100.0)
    resend_period: float = setting(0.5, 'wall time between re-sends of the pending odometry while waiting',
                                   's', ge=0.05, le=10.0)
    autostart: bool = setting(True, 'publish and step at once; false: wait for the start service',
                              change=READ_ONLY)
    stop_time: float = setting(0.0, 'stop stepping at this simulated time (0: run forever)', 's',
                               ge=0.0, le=1e7)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class VehicleParameters:
    """One vehicle's parameters (``ros2 param describe /uav1/plant mass_scale``)."""

    vehicle_file: str = setting('', 'vehicle YAML (quad_sim.vehicle format); empty = the packaged default',
                                change=READ_ONLY)
    mass_scale: float = setting(1.0, 'true mass / nominal mass: model uncertainty the controllers do not know',
                                ge=0.2, le=5.0, change=READ_ONLY)
    inertia_scale: float = setting(1.0, 'true inertia / nominal inertia: model uncertainty', ge=0.2, le=5.0,
                                   change=READ_ONLY)
    motor_time_constant_scale: float = setting(1.0, 'true rotor lag / nominal rotor lag: model uncertainty',
                                               ge=0.1, le=10.0, change=READ_ONLY)
    thrust_coefficient_scale: float = setting(1.0, 'true rotor thrust coefficient k_f / nominal: model '
                                              'uncertainty (the mixer uses the nominal k_f)', ge=0.5, le=2.0,
                                              change=READ_ONLY)
    drag_coefficient_scale: float = setting(1.0, 'true rotor reaction-torque coefficient k_m / nominal: model '
                                            'uncertainty', ge=0.2, le=5.0, change=READ_ONLY)
    com_offset: tuple = setting((0.0, 0.0, 0.0), 'true centre of mass - geometric centre, body FLU: model '
                                'uncertainty (thrust and drag act at the geometric centre)', 'm', length=3,
                                change=READ_ONLY)
    odometry_latency_steps: int = setting(0, 'odom carries the state of this many control steps ago (its stamp '
                                          'stays the current step: the lockstep handshake)', 'steps', ge=0,
                                          le=1000, change=READ_ONLY)
    odometry_seed: int = setting(0, 'seed of the odometry noise (odometry_noise.*); a reset starts the same '
                                 'stream again', ge=0, le=2 ** 31 - 1, change=READ_ONLY)
    physics_rate_hz: float = setting(1000.0, 'fixed RK4 integration rate (a multiple of control_rate_hz)',
                                     'Hz', ge=50.0, le=20000.0, change=READ_ONLY)
    disturbance_file: str = setting('', "pulse schedule YAML; 'paper' = the packaged paper scenario; empty = "
                                    'none; a change replaces the schedule at once (its times are simulated '
                                    'time since the last reset)')
    initial_position: tuple = setting((0.0, 0.0, 0.0), 'world ENU start position (z = 0 rests on the ground); '
                                      'the reset service takes its own', 'm', length=3, change=READ_ONLY)
    initial_yaw: float = setting(0.0, 'start heading about world +z', 'rad', ge=-math.pi, le=math.pi,
                                 change=READ_ONLY)
    start_in_hover: bool = setting(True, 'start (and reset) with rotors at hover speed when z > 0',
                                   change=ON_RESET)
    small_angle: bool = setting(False, "use the paper's small-angle attitude kinematics (eq. 15)",
                                change=READ_ONLY)
    motor_lag: bool = setting(True, 'first-order rotor speed lag', change=READ_ONLY)
    pose_rate_hz: float = setting(50.0, 'PoseStamped on pose, per s of simulated time (0 disables)', 'Hz',
                                  ge=0.0, le=5000.0)
    status_rate_hz: float = setting(10.0, 'SimStatus on status, per s of simulated time', 'Hz',
                                    ge=0.1, le=1000.0)
    tf_rate_hz: float = setting(50.0, 'world -> <ns>/base_link on /tf, per s of simulated time (0 disables)',
                                'Hz', ge=0.0, le=5000.0)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class PlantParameters(VehicleParameters, ClockParameters):
    """The lone plant's parameters: its vehicle's and its world's clock (``ros2 param describe
    /plant <name>``)."""

    def __post_init__(self) -> None:
        check_settings(self)
        check_rates(self.physics_rate_hz, self.control_rate_hz)


def check_rates(physics_rate_hz: float, control_rate_hz: float) -> None:
    """ValueError unless a control period is a whole number of physics steps."""
    per_step = physics_rate_hz / control_rate_hz
    if abs(per_step - round(per_step)) > 1e-9:
        raise ValueError(f'physics_rate_hz = {physics_rate_hz!r} must be a whole multiple of '
                         f'control_rate_hz = {control_rate_hz!r}')


#: Fields of the clock: on the node that holds the world's clock, applied by the World.
CLOCK_FIELDS = frozenset(f.name for f in fields(ClockParameters))


GROUPS = {'': PlantParameters, 'disturbance_limits': PulseLimits, 'odometry_noise': OdometryNoise}
#: A vehicle of a world of several: its clock is the world node's.
VEHICLE_GROUPS = {'': VehicleParameters, 'disturbance_limits': PulseLimits, 'odometry_noise': OdometryNoise}


def _seconds(value: float) -> str:
    """A time in s for a message: to the ms, or in exponent form when that would be a long number."""
    return f'{value:.3f}' if abs(value) < 1e7 else f'{value:.6g}'


def load_disturbances(source: str) -> DisturbanceSchedule:
    """The schedule a ``disturbance_file`` value names (OSError/ValueError if it cannot load)."""
    if not source:
        return DisturbanceSchedule()
    if source == 'paper':
        return load_paper_schedule()
    return load_schedule(source)


class PlantNode(Node):
    """One vehicle: its simulator, its topics and services, the commands it reads.

    Alone (``clock=None``, ``ros2 run quad_sim plant``) it declares the clock parameters too and
    ``make_plant`` gives it a World of its own; in a world of several, ``clock`` is the world
    node's ClockParameters and the node is ``/<name>/plant``. Stepping is the World's: the node
    hands it each command it accepts and integrates and publishes when the World says.
    """

    def __init__(self, clock: ClockParameters | None = None, **kwargs):
        super().__init__('plant', **kwargs)
        self.alone = clock is None
        self._loaded = {}     # disturbance_file -> schedule, loaded by validation
        self._shared_clock = clock
        self.params = LiveParameters(self, GROUPS if self.alone else VEHICLE_GROUPS,
                                     validate=self._validate, apply=self._apply)
        p = self.params['']
        self.clock_settings = p if self.alone else clock
        self.lockstep = self.clock_settings.lockstep
        self.period_ns = round(1e9 / self.clock_settings.control_rate_hz)
        self.period = self.period_ns * 1e-9
        schedule = self._loaded[p.disturbance_file]
        try:
            vehicle = load_vehicle(p.vehicle_file or None, **{name: getattr(p, name) for name in MODEL_SCALES},
                                   com_offset=tuple(p.com_offset))
            config = PlantConfig(physics_rate_hz=p.physics_rate_hz, small_angle=p.small_angle,
                                 motor_lag=p.motor_lag)
            self.sim = Simulator(vehicle, config, schedule, self._initial_state(
                vehicle, p.initial_position, p.initial_yaw, p.start_in_hover))
        except (OSError, ValueError) as exc:
            raise ParameterError(str(exc)) from None
        self.vehicle = vehicle
        self.authority = torque_authority(vehicle)
        # What odom reports (quad_sim.odometry); exact unless latency or noise is set.
        self.odometer = Odometer(self.params['odometry_noise'], p.odometry_latency_steps,
                                 np.random.default_rng(p.odometry_seed))
        self.frame_prefix = frame_prefix(self.get_namespace())
        self.world: World | None = None   # set by World.__init__
        self.index = 0                    # this vehicle's place in its world

        self.odom_pub = self.create_publisher(Odometry, 'odom', STREAM_QOS)
        self.dist_pub = self.create_publisher(WrenchStamped, 'disturbance', STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, 'pose', STREAM_QOS)
        self.status_pub = self.create_publisher(SimStatus, 'status', STREAM_QOS)
        self.tf_pub = self.create_publisher(TFMessage, '/tf', TF_QOS)
        self.tf_static_pub = self.create_publisher(TFMessage, '/tf_static', TF_STATIC_QOS)
        # In a world of several the clock runs on through a reset, so the odometry's stamps cannot
        # tell the controller: this says from which stamp the odometry is the re-placed vehicle's.
        self.resets_pub = self.create_publisher(Header, 'resets', LATCHED_QOS)
        self._make_messages()
        # Raw: the loop reads the five numbers it needs straight from the CDR bytes (quad_util.cdr).
        self.cmd_sub = self.create_subscription(ThrustTorque, 'cmd', self._on_command, LOCKSTEP_QOS, raw=True)
        self.create_service(ResetSim, 'reset', self._on_reset)
        self.create_service(InjectDisturbance, 'inject_disturbance', self._on_inject)
        self._set_rates(p)
        self.rejected = 0
        self.stale = 0
        self.saturated = 0
        self._warn = ThrottledWarning(self.get_logger())
        self._said_waiting = False
        self._replacement = None   # (state, clear_injected): a reset applied at the next step
        self._reset_loop()
        c = self.clock_settings
        self.get_logger().info(
            f"plant ready: {'lockstep' if c.lockstep else 'free-running x%.2f' % c.real_time_factor}, "
            f"control {c.control_rate_hz:g} Hz, physics {p.physics_rate_hz:g} Hz, "
            f"mass {vehicle.true_mass:.3f} kg (scale {vehicle.mass_scale:g}), "
            + ('' if not vehicle.uncertain else 'model uncertainty ' + _uncertainty(vehicle) + ', ')
            + ('exact odometry, ' if self.odometer.exact else
               f'odometry {p.odometry_latency_steps} step(s) late with noise {self.params["odometry_noise"]}, ')
            + f"{len(schedule)} scheduled pulse(s), frames world -> {self.frame_prefix}base_link"
            + ('' if c.autostart else "; waiting for the 'start' service"))
        self.tf_static_pub.publish(self._static_transforms())

    # --- parameters -----------------------------------------------------------------------
    def _validate(self, configs) -> None:
        if not self.alone:
            check_rates(configs[''].physics_rate_hz, self._shared_clock.control_rate_hz)
        source = configs[''].disturbance_file
        if source not in self._loaded:
            try:
                self._loaded = {source: load_disturbances(source)}
            except OSError as exc:
                raise ValueError(f"disturbance_file = {source!r}: {exc}") from None
            except ValueError as exc:
                raise ValueError(f"disturbance_file = {source!r}: {exc}") from None
        for pulse in self._loaded[source].pulses:
            try:
                check_pulse_duration(pulse, configs[''].physics_rate_hz)
            except ValueError as exc:
                raise ValueError(f"disturbance_file = {source!r}: pulse at {pulse.start:g} s: {exc}") from None

    def _apply(self, changes) -> None:
        p = self.params['']
        fields = {f for c in changes if c.prefix == '' for f in c.fields}
        if 'disturbance_file' in fields:
            self.sim.disturbances = self._loaded[p.disturbance_file]
            self.get_logger().info(f'disturbance schedule {p.disturbance_file or "(none)"}: '
                                   f'{len(self.sim.disturbances)} pulse(s)')
        if fields & {'pose_rate_hz', 'status_rate_hz', 'tf_rate_hz'}:
            self._set_rates(p)
        if self.alone and fields & CLOCK_FIELDS:
            self.clock_settings = p
            self.world.apply_clock(p, fields & CLOCK_FIELDS)
        if any(c.prefix == 'odometry_noise' for c in changes):
            self.odometer.noise = self.params['odometry_noise']
            self.get_logger().info(f'odometry noise from the next step: {self.params["odometry_noise"]}')

    def _set_rates(self, p: VehicleParameters) -> None:
        self.pose_every = self._decimation(p.pose_rate_hz)
        self.status_every = max(1, self._decimation(p.status_rate_hz))
        self.tf_every = self._decimation(p.tf_rate_hz)

    # --- set-up helpers -------------------------------------------------------------------
    @staticmethod
    def _initial_state(vehicle, position, yaw: float, start_in_hover: bool) -> QuadState:
        position = [float(v) for v in position]
        rotors = (0.0,) * 4
        if start_in_hover and position[2] > 0.0:
            rotors = hover_rotor_speeds(vehicle)   # trimmed for the true plant
        return QuadState.at_rest(position, yaw, rotors)

    def _decimation(self, rate_hz: float) -> int:
        return 0 if rate_hz <= 0.0 else max(1, round(self.clock_settings.control_rate_hz / rate_hz))

    def _reset_loop(self) -> None:
        self._crash_logged = False
        self.command = WrenchCommand(self.vehicle.hover_thrust if self.sim.state.position[2] > 0 else 0.0)

    # --- commands -------------------------------------------------------------------------
    @property
    def step(self) -> int:
        """The world's pending step (the clock is shared)."""
        return self.world.clock.step

    def _on_command(self, data: bytes) -> None:
        world = self.world
        if not world.started or world.finished:
            return
        try:
            sec, nanosec, step, thrust, tx, ty, tz = read_raw(data, read_thrust_torque, ThrustTorque,
                                                              _command_fields)
        except MalformedMessage as exc:
            self._reject(f'unreadable command ({len(data)} B, {exc})', exc.kind)
            return
        if self.lockstep:
            verdict = world.clock.classify(self.index, step, sec * 1_000_000_000 + nanosec)
            if verdict is not Verdict.ACCEPT:
                self._refuse(verdict, step, sec * 1_000_000_000 + nanosec)
                return
        isfinite = math.isfinite
        if isfinite(thrust) and isfinite(tx) and isfinite(ty) and isfinite(tz):
            self.command = WrenchCommand(thrust, (tx, ty, tz))
        else:
            self._reject(f'non-finite command {(thrust, tx, ty, tz)} for step {step}; '
                         'holding the previous command', 'non-finite')
        if self.lockstep:
            world.command_arrived(self.index)

    def _refuse(self, verdict: Verdict, step: int, stamp_ns: int) -> None:
        """Count a lockstep command that does not answer the pending step."""
        if verdict is Verdict.BAD_STAMP:
            sec, nanosec = divmod(stamp_ns, 1_000_000_000)
            self._reject(f'command for step {step} is stamped {sec} s {nanosec} ns, not step x {self.period:g} s '
                         f'= {step * self.period_ns} ns: are plant and controller on the same control_rate_hz?',
                         'rate')
        elif verdict is Verdict.BEFORE_RESET:
            # The answer to odometry published before the latest reset, still in flight.
            self.stale += 1
            self.get_logger().debug(f'stale command for step {step} from before the reset ignored')
        elif verdict is Verdict.AHEAD:
            self._reject(f'command for step {step} ahead of the pending step {self.step}', 'future')
        elif verdict is not Verdict.IGNORED:
            self.stale += 1   # a second answer to a step (re-sent odometry), or to one already taken

    def _reject(self, why: str, kind: str) -> None:
        """Count a rejected command; log it at most every 2 s per kind of reason."""
        self.rejected += 1
        self._warn(kind, f'rejected command ({self.rejected} so far): {why}')

    # --- stepping (called by the World) ---------------------------------------------------
    def integrate(self):
        """Integrate one period with the held command; a pending re-placement lands after it."""
        self._step_quaternion = self._quaternion  # attitude at the start of the step
        info = self.sim.step(self.command, self.period)
        if self._replacement is not None:
            state, clear = self._replacement
            self._replacement = None
            self.sim.reset(state, clear_injected=clear, keep_time=True)
            self._reset_loop()
            self._announce_replacement()
        return info

    def _announce_replacement(self) -> None:
        """Publish on ``resets`` the stamp of the next odometry, the first of the re-placed
        vehicle, and hold the loop until every reader has it: the controller must know before
        that odometry arrives (a reliable sample acknowledged is in the reader's queue)."""
        sec, nanosec = divmod((self.step + 1) * self.period_ns, 1_000_000_000)
        event = Header(frame_id='world')
        event.stamp.sec, event.stamp.nanosec = sec, nanosec
        self.resets_pub.publish(event)
        if not self.resets_pub.wait_for_all_acked(Duration(seconds=1.0)):
            self.get_logger().warn("a reader of 'resets' did not acknowledge the reset within 1 s; its "
                                   'controller may answer the re-placed vehicle one step late')

    def publish_results(self, info) -> None:
        """What follows the step's odometry: the disturbance, telemetry, counts, the crash log."""
        self._publish_disturbance(info, self._step_quaternion)
        self._publish_telemetry()
        if info.saturated:
            self.saturated += 1
        if self.sim.crashed and not self._crash_logged:
            self._crash_logged = True
            self.get_logger().error(f'vehicle crashed at t = {info.time:.3f} s: {self.sim.crash_reason}'
                                    + ('' if len(self.world.vehicles) == 1 else
                                       '; the world no longer waits for its commands'))

    def resend_pending(self, resend_period: float) -> None:
        """While the world waits for this vehicle's command: re-send the pending odometry."""
        if self.step == 0 and not self._said_waiting:
            self._said_waiting = True
            self.get_logger().info("lockstep: waiting for the first command on 'cmd' (publishing odometry "
                                   f'for step 0 every {resend_period:g} s until it comes)')
        if time.monotonic() - self._last_publish_wall >= resend_period:
            self.odom_pub.publish(self._odom_bytes)
            self._publish_status(waiting=True)

    # --- publishing -----------------------------------------------------------------------
    # The per-step messages are published as bytes packed straight from the numbers
    # (quad_util.cdr writers): rclpy's conversion of a typed Odometry costs more than
    # integrating the step, and filling its fields as much again.
    def _make_messages(self) -> None:
        body = self.frame_prefix + 'base_link'
        self._odom_writer = OdometryWriter('world', body)
        self._odom_bytes = b''          # the pending step's odometry, re-sent as it is
        self._pose_values = (0.0,) * 6 + (1.0,)   # position, orientation [x, y, z, w] of the odometry
        self._wrench_writer = StampedWriter(WrenchStamped, body)
        self._pose_writer = StampedWriter(PoseStamped, 'world')
        self._tf_writer = TransformWriter('world', body)

    def _static_transforms(self) -> TFMessage:
        """<ns>/base_link -> <ns>/rotor_i at the rotor hubs (body FLU, m): where RViz draws them."""
        transforms = []
        for i, (x, y, z) in enumerate(true_rotor_positions(self.vehicle), start=1):
            t = TransformStamped()
            t.header.frame_id = self.frame_prefix + 'base_link'
            t.child_frame_id = f'{self.frame_prefix}rotor_{i}'
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
                float(x), float(y), float(z))
            t.transform.rotation.w = 1.0
            transforms.append(t)
        return TFMessage(transforms=transforms)

    def publish_odom(self) -> None:
        true = self.sim.state_tuple()[:13]
        # pose and /tf carry the true pose; the disturbance's frame is the true attitude.
        self._pose_values = true[:3] + true[6:10]
        self._quaternion = true[6:10]
        if self.odometer.exact:
            measured = true
        else:   # once per step, in step order: the seeded stream and the delay line advance here
            m = self.odometer.measure(QuadState.from_vector(self.sim.state_vector()))
            measured = (*m.position.tolist(), *m.velocity.tolist(), *m.quaternion.tolist(),
                        *m.angular_velocity.tolist())
        px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = measured
        self._stamp_sec, self._stamp_nanosec = sec, nanosec = divmod(self.step * self.period_ns, 1_000_000_000)
        # Twist in base_link, rotated with the attitude the odometry reports.
        twist = (*rotate_inverse((qx, qy, qz, qw), vx, vy, vz), wx, wy, wz)
        self._odom_bytes = self._odom_writer(sec, nanosec, (px, py, pz, qx, qy, qz, qw), twist)
        self.odom_pub.publish(self._odom_bytes)
        self._last_publish_wall = time.monotonic()

    def _publish_telemetry(self) -> None:
        """Pose and status decimated, stamped like the odometry (the World publishes /clock); pose
        and /tf carry the TRUE pose (the ground truth beside a delayed or noisy odom)."""
        sec, nanosec = self._stamp_sec, self._stamp_nanosec
        if self.pose_every and self.step % self.pose_every == 0:
            self.pose_pub.publish(self._pose_writer(sec, nanosec, *self._pose_values))
        if self.tf_every and self.step % self.tf_every == 0:
            self.tf_pub.publish(self._tf_writer(sec, nanosec, *self._pose_values))
        if self.step % self.status_every == 0:
            self._publish_status(waiting=self.lockstep)

    def _publish_disturbance(self, info, quaternion) -> None:
        """The mean pulse wrench over the step just integrated, stamped at that step's start.

        Force rotated into base_link with the attitude at the step's start (pulses define it
        in world), torque already in base_link.
        """
        sec, nanosec = divmod((self.step - 1) * self.period_ns, 1_000_000_000)
        fx, fy, fz = info.disturbance_force.tolist()
        self.dist_pub.publish(self._wrench_writer(sec, nanosec, *rotate_inverse(quaternion, fx, fy, fz),
                                                  *info.disturbance_torque.tolist()))

    def _publish_status(self, waiting: bool) -> None:
        world = self.world
        status = SimStatus()
        status.header.stamp = world.stamp()
        status.header.frame_id = 'world'
        status.step = self.step
        status.sim_time = self.step * self.period
        status.lockstep = self.lockstep
        status.waiting_for_command = (waiting and world.started and not world.finished
                                      and world.clock.waited_for(self.index)
                                      and not world.clock.has_command(self.index))
        status.started = world.started
        status.finished = world.finished
        status.crashed = self.sim.crashed
        status.crash_reason = self.sim.crash_reason
        status.rejected_commands = self.rejected
        status.stale_commands = self.stale
        status.saturated_commands = self.saturated
        status.odom_subscribers = self.odom_pub.get_subscription_count()
        status.cmd_publishers = self.cmd_sub.get_publisher_count()
        status.real_time_factor = float(world.real_time_factor())
        self.status_pub.publish(status)

    # --- services -------------------------------------------------------------------------
    def _on_reset(self, request: ResetSim.Request, response: ResetSim.Response):
        position = [request.position.x, request.position.y, request.position.z]
        world = self.world
        try:
            if not all(math.isfinite(v) for v in (*position, request.yaw)):
                raise ValueError('position and yaw must be finite')
            state = self._initial_state(self.vehicle, position, request.yaw, self.params[''].start_in_hover)
            if len(world.vehicles) == 1:
                self.sim.reset(state, clear_injected=request.clear_disturbances)
            else:
                self.sim.checked_state(state)
            # The same run again: the delay line empties and the seeded noise stream restarts.
            self.odometer.reset(np.random.default_rng(self.params[''].odometry_seed))
        except ValueError as exc:
            response.success, response.message = False, f'reset refused: {exc}'
            return response
        response.success = True
        if len(world.vehicles) == 1:
            # Alone in its world, the vehicle takes the clock back to step 0 with it.
            self._reset_loop()
            world.rewind()
            response.message = f'reset to {position} m, yaw {request.yaw:.3f} rad at step 0'
        else:
            # The others' time cannot go back: re-placed at the next step, on the running clock.
            self._replacement = (state, request.clear_disturbances)
            response.message = (f'reset to {position} m, yaw {request.yaw:.3f} rad from step {self.step + 1} '
                                f'(the clock runs on: {len(world.vehicles)} vehicles share it)')
        self.get_logger().info(response.message)
        return response

    def _on_inject(self, request: InjectDisturbance.Request, response: InjectDisturbance.Response):
        pulse = request.pulse
        now = self.sim.time
        try:
            values = (pulse.start, pulse.duration, pulse.force.x, pulse.force.y, pulse.force.z,
                      pulse.torque.x, pulse.torque.y, pulse.torque.z)
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f'every field must be finite, got start {pulse.start}, duration '
                                 f'{pulse.duration}, force {_vec(pulse.force)}, torque {_vec(pulse.torque)}')
            if 0.0 <= pulse.start < now:
                raise ValueError(f'start {_seconds(pulse.start)} s is in the past (simulated time is {now:.3f} s); '
                                 'give a later time, or a negative start for "now"')
            start = now if pulse.start < 0.0 else pulse.start
            scheduled = Pulse(start, pulse.duration, _vec(pulse.force), _vec(pulse.torque))
            size = self.params['disturbance_limits'].check(scheduled, self.vehicle.true_hover_thrust,
                                                           self.authority)
            self.sim.add_pulse(scheduled)
        except ValueError as exc:
            response.success, response.message = False, f'pulse refused: {exc}'
            return response
        response.success = True
        when = 'now' if pulse.start < 0.0 else f'in {_seconds(scheduled.start - now)} s'
        response.message = (f'pulse scheduled {when}: [{_seconds(scheduled.start)}, {_seconds(scheduled.end)}) s of '
                            f'simulated time, force {list(scheduled.force)} N (world), torque {list(scheduled.torque)} '
                            f'N*m (body); {size}')
        self.get_logger().info(response.message)
        return response


class World:
    """Vehicles on one simulated clock, stepped in lockstep (``quad_sim.lockstep``).

    ``host`` is the node that publishes ``/clock`` and offers ``start``: the lone plant node
    itself, or the world node. Step k completes when every vehicle the clock waits for has its
    command for step k; then every vehicle is integrated (in list order), the clock moves on,
    every odometry of step k + 1 goes out first (the lockstep's critical path: the controllers
    compute while the rest is published), then ``/clock``, then each vehicle's disturbance and
    telemetry. Free-running, a wall timer completes the steps with the held commands.
    """

    def __init__(self, host: Node, clock: ClockParameters, vehicles: list[PlantNode]):
        self.host = host
        self.vehicles = list(vehicles)
        self.lockstep = clock.lockstep
        self.period_ns = round(1e9 / clock.control_rate_hz)
        self.period = self.period_ns * 1e-9
        self.clock = WorldClock(len(self.vehicles), self.period_ns)
        for index, vehicle in enumerate(self.vehicles):
            vehicle.world, vehicle.index = self, index
        self.clock_pub = host.create_publisher(Clock, '/clock', STREAM_QOS)
        host.create_service(Trigger, 'start', self._on_start)
        self.started = clock.autostart
        self._settings = clock
        self._set_stop(clock)
        self._rtf_mark = (time.monotonic(), 0)
        self.rtf = 0.0
        self._timer = None
        self._start_timer(clock)
        if self.started:
            self.publish_step()

    # --- clock ----------------------------------------------------------------------------
    @property
    def step(self) -> int:
        return self.clock.step

    @property
    def finished(self) -> bool:
        return self.stop_step is not None and self.clock.step >= self.stop_step

    def stamp(self) -> Time:
        ns = self.clock.step * self.period_ns
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def real_time_factor(self) -> float:
        """Simulated s per wall s since the last call that saw a new step."""
        now = time.monotonic()
        mark_wall, mark_step = self._rtf_mark
        if self.clock.step > mark_step and now > mark_wall:
            self.rtf = (self.clock.step - mark_step) * self.period / (now - mark_wall)
            self._rtf_mark = (now, self.clock.step)
        return self.rtf

    def apply_clock(self, clock: ClockParameters, fields: set[str]) -> None:
        """Live clock parameters changed (stop_time, real_time_factor, resend_period)."""
        self._settings = clock
        if 'stop_time' in fields:
            self._set_stop(clock)
        if fields & {'real_time_factor', 'resend_period'}:
            self._start_timer(clock)

    def _set_stop(self, clock: ClockParameters) -> None:
        self.stop_step = round(clock.stop_time / self.period) if clock.stop_time > 0.0 else None

    def _start_timer(self, clock: ClockParameters) -> None:
        if self._timer is not None:
            self.host.destroy_timer(self._timer)
        if clock.lockstep:
            self._timer = self.host.create_timer(clock.resend_period, self._resend_pending)
        else:
            self._timer = self.host.create_timer(self.period / clock.real_time_factor, self._free_run_tick)

    # --- stepping -------------------------------------------------------------------------
    def command_arrived(self, index: int) -> None:
        """A vehicle accepted its command for the pending step; complete the step if it was the last."""
        if self.clock.arrive(index):
            self._advance()

    def _advance(self) -> None:
        infos = [vehicle.integrate() for vehicle in self.vehicles]
        self.clock.advance()
        # The lockstep's critical path ends with these publishes: the controllers compute their
        # answers while the telemetry below goes out, on the other core.
        for vehicle in self.vehicles:
            vehicle.publish_odom()
        self._publish_clock()
        for vehicle, info in zip(self.vehicles, infos):
            vehicle.publish_results(info)
            self.clock.set_crashed(vehicle.index, vehicle.sim.crashed)
        if self.finished:
            for vehicle in self.vehicles:
                vehicle._publish_status(waiting=False)
            self.host.get_logger().info(f'stop_time reached at step {self.step} ({self.step * self.period:.3f} s)')

    def _publish_clock(self) -> None:
        self.clock_pub.publish(clock_bytes(*divmod(self.clock.step * self.period_ns, 1_000_000_000)))

    def publish_step(self) -> None:
        """Every vehicle's odometry and telemetry for the pending step, and the clock."""
        for vehicle in self.vehicles:
            vehicle.publish_odom()
        self._publish_clock()
        for vehicle in self.vehicles:
            vehicle._publish_telemetry()

    def _free_run_tick(self) -> None:
        if self.started and not self.finished:
            self._advance()

    def _resend_pending(self) -> None:
        if not self.started or self.finished:
            for vehicle in self.vehicles:
                vehicle._publish_status(waiting=False)
            return
        for index in self.clock.missing():
            self.vehicles[index].resend_pending(self._settings.resend_period)

    def rewind(self) -> None:
        """Back to step 0 with the world's only vehicle (its reset)."""
        self.clock.rewind()
        for vehicle in self.vehicles:
            self.clock.set_crashed(vehicle.index, vehicle.sim.crashed)
        self._rtf_mark = (time.monotonic(), 0)
        self.publish_step()

    def _on_start(self, request: Trigger.Request, response: Trigger.Response):
        if self.started:
            response.success, response.message = True, 'already started'
            return response
        self.started = True
        self._rtf_mark = (time.monotonic(), self.step)
        self.publish_step()
        response.success, response.message = True, f'started at step {self.step}'
        self.host.get_logger().info(response.message)
        return response


def _uncertainty(vehicle) -> str:
    """The true plant's departures from the nominal model, for the start-up log line."""
    # mass_scale is on the log line already.
    parts = [f'{name} {getattr(vehicle, name):g}' for name in MODEL_SCALES
             if name != 'mass_scale' and getattr(vehicle, name) != 1.0]
    if any(vehicle.com_offset):
        parts.append(f'com_offset {list(vehicle.com_offset)} m')
    return ', '.join(parts) or 'mass only'


def _vec(v) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def _command_fields(msg: ThrustTorque) -> tuple:
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.step, msg.thrust,
            msg.torque.x, msg.torque.y, msg.torque.z)


def make_plant() -> PlantNode:
    """The lone plant: one vehicle in the node's namespace, in a world whose clock it holds."""
    node = PlantNode()
    World(node, node.params[''], [node])
    return node


def hot_path_executor(world: World):
    # In lockstep the command subscriptions are the loop; free-running, the step timer is.
    if world.lockstep:
        return HotPathExecutor([vehicle.cmd_sub for vehicle in world.vehicles])
    return SingleThreadedExecutor()


def main(args=None):
    run_node(make_plant, 'plant', args, executor_factory=lambda node: hot_path_executor(node.world))


if __name__ == '__main__':
    main()
