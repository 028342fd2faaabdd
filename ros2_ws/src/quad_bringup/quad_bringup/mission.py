"""Run a mission: start the graph, fly a scenario in lockstep, record everything, summarise.

One flight, in order (every wait is on a condition of the graph, none is a sleep):
  1. the recorder starts (every topic) and reports that it records;
  2. for a planned mission the planner starts and `plan_path` is called (the obstacles and the
     path are latched, so they are in the recording);
  3. plant (``autostart:=false``, ``stop_time:=duration``) and controller start; the run
     begins (plant ``start`` service) only once the controller is matched to the plant and the
     recorder is subscribed to every topic of both;
  4. the flight runs to ``stop_time`` in simulated time, with a progress bar;
  5. the recorder catches up, every node is stopped (SIGINT to its process group, then
     SIGTERM/SIGKILL), the MCAP is read back for the metrics, figures and the Rerun recording.
A node that dies is reported with the tail of its log; the others are stopped, the recording
finalised, and the run fails. Ctrl-C does the same and exits 130.
"""
from __future__ import annotations

import json
import math
import shutil
import signal
import sys
import time
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from quad_bringup.launch import DomainLease, NodeProcess, exit_reason, ros_environment, stop_all
from quad_bringup.scenario import MissionScenario, VehicleSpec

PLANT_TOPICS = ('odom', '/clock', 'disturbance', 'pose', 'status', '/tf', '/tf_static')
#: A vehicle's own topics in a world of several (under its namespace); /clock, /tf, /tf_static are shared.
VEHICLE_TOPICS = ('odom', 'disturbance', 'pose', 'status')
SHARED_TOPICS = ('/clock', '/tf', '/tf_static')
CONTROLLER_TOPICS = ('cmd', 'reference', 'tracking_error', 'controller_switch')
#: The run folder's rosbag2 bag (metadata.yaml + bag_0.mcap); `ros2 bag info <run>/bag`.
BAG_FOLDER = 'bag'
PLANNER_TOPICS = ('obstacles', 'path')
# Table 4 of the paper: MAE per axis (m).
PAPER_MAE = {'pid': (0.1551, 0.1065, 0.0255), 'lqr': (0.1126, 0.0830, 0.0210), 'ladrc': (0.1035, 0.0789, 0.0143)}


class MissionError(RuntimeError):
    """A run that could not complete; the message says what failed and why."""


class Interrupted(MissionError):
    pass


@dataclass
class VehicleResult:
    """One vehicle of a multi-vehicle flight: its plan, tracking errors (m) and fate."""

    name: str
    controller: str
    departure: float = 0.0
    mae: tuple = (math.nan,) * 3
    max_error: tuple = (math.nan,) * 3
    plan: dict | None = None
    crashed: bool = False
    figures: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {'name': self.name, 'controller': self.controller, 'departure': self.departure,
                'mae': list(self.mae), 'max_error': list(self.max_error), 'plan': self.plan,
                'crashed': self.crashed, 'figures': self.figures, 'notes': self.notes}


@dataclass
class Leg:
    """What the orchestrator prepares for one vehicle before the flight."""

    namespace: str                      # '' for the lone, un-namespaced plant
    result: VehicleResult
    controller_params: dict = field(default_factory=dict)
    plant_params: dict = field(default_factory=dict)
    duration: float = 0.0               # s of simulated time its reference needs
    path: np.ndarray | None = None


@dataclass
class FlightResult:
    controller: str
    output: Path
    recording: Path
    sim_time: float = 0.0
    wall_time: float = 0.0
    catch_up_time: float = 0.0   # s of wall time after the flight until the recorder held every step
    mae: tuple = (math.nan,) * 3
    max_error: tuple = (math.nan,) * 3
    plan: dict | None = None
    topics: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    rrd: str = ''
    crashed: bool = False
    notes: list = field(default_factory=list)
    vehicles: list = field(default_factory=list)   # VehicleResult per vehicle of a world of several

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else 0.0

    def to_dict(self) -> dict:
        return {'controller': self.controller, 'output': str(self.output), 'recording': str(self.recording),
                'sim_time': self.sim_time, 'wall_time': self.wall_time, 'real_time_factor': self.real_time_factor,
                'catch_up_time': self.catch_up_time,
                'mae': list(self.mae), 'max_error': list(self.max_error), 'plan': self.plan,
                'topics': self.topics, 'figures': self.figures, 'rrd': self.rrd, 'crashed': self.crashed,
                'notes': self.notes, 'vehicles': [v.to_dict() for v in self.vehicles]}


class Progress:
    """A progress bar on simulated time (a bar on a terminal, a line per 10% otherwise)."""

    def __init__(self, label: str, total: float, stream=sys.stderr, enabled: bool = True):
        self.label, self.total, self.stream, self.enabled = label, total, stream, enabled
        self.tty = enabled and stream.isatty()
        self._next_decile = 1

    def update(self, sim_time: float, rtf: float) -> None:
        if not self.enabled:
            return
        frac = min(1.0, sim_time / self.total) if self.total > 0 else 1.0
        if self.tty:
            bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
            self.stream.write(f'\r{self.label} [{bar}] {sim_time:6.1f}/{self.total:.1f} s sim  x{rtf:4.1f} real time')
            self.stream.flush()
        elif frac * 10 >= self._next_decile:
            self._next_decile = int(frac * 10) + 1
            print(f'{self.label}: {sim_time:.1f}/{self.total:.1f} s simulated ({100 * frac:.0f}%), x{rtf:.1f} real time',
                  file=self.stream, flush=True)

    def close(self) -> None:
        if self.tty:
            self.stream.write('\n')
            self.stream.flush()


class Probe:
    """The orchestrator's own rclpy node: service calls, graph checks, status."""

    def __init__(self, domain_id: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticStatus
        from quad_msgs.msg import SimStatus
        from quad_util.qos import LATCHED_QOS
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rclpy.signals import SignalHandlerOptions

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('orchestrator', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._SimStatus, self._status_qos, self._latched_qos = SimStatus, QoSProfile(depth=100), LATCHED_QOS
        self.statuses: dict = {}
        self._vehicle_endpoints: list = []
        self.recorder = None
        self.node.create_subscription(DiagnosticStatus, '/recorder/status', self._on_recorder, LATCHED_QOS)

    def watch_vehicles(self, namespaces: list[str]) -> None:
        """Follow the status of these vehicles ('' is the lone plant's ``/status``): ``statuses[ns]``."""
        self.statuses = {ns: None for ns in namespaces}
        for ns in namespaces:
            self._vehicle_endpoints.append(self.node.create_subscription(
                self._SimStatus, _in(ns, 'status'), lambda msg, ns=ns: self.statuses.__setitem__(ns, msg),
                self._status_qos))

    def latch_path(self, namespace: str, points: np.ndarray) -> None:
        """Publish a vehicle's planned path on ``/<ns>/path`` (latched: its controller follows it,
        the recorder records it)."""
        from nav_msgs.msg import Path as PathMsg
        from geometry_msgs.msg import PoseStamped

        message = PathMsg()
        message.header.frame_id = 'world'
        for x, y, z in points:
            pose = PoseStamped()
            pose.header.frame_id = 'world'
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = float(x), float(y), float(z)
            pose.pose.orientation.w = 1.0
            message.poses.append(pose)
        publisher = self.node.create_publisher(PathMsg, _in(namespace, 'path'), self._latched_qos)
        publisher.publish(message)
        self._vehicle_endpoints.append(publisher)

    def forget_vehicles(self) -> None:
        """Drop the subscriptions and latched paths of the last flight."""
        for endpoint in self._vehicle_endpoints:
            if hasattr(endpoint, 'publish'):
                self.node.destroy_publisher(endpoint)
            else:
                self.node.destroy_subscription(endpoint)
        self._vehicle_endpoints, self.statuses = [], {}

    def _on_recorder(self, msg) -> None:
        from quad_bringup.recorder.status import RecorderStatus
        self.recorder = RecorderStatus.from_message(msg)

    def spin(self, seconds: float = 0.05) -> None:
        self.executor.spin_once(timeout_sec=seconds)

    def call(self, srv_type, name: str, request, timeout: float, watch):
        client = self.node.create_client(srv_type, name)
        try:
            self.wait(lambda: client.service_is_ready(), timeout, f"service '{name}'", watch)
            future = client.call_async(request)
            self.wait(future.done, timeout, f"the answer of '{name}'", watch)
            return future.result()
        finally:
            self.node.destroy_client(client)

    def wait(self, predicate, timeout: float, what: str, watch) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            watch()
            if time.monotonic() > deadline:
                raise MissionError(f'timed out after {timeout:.0f} s waiting for {what}')
            self.spin(0.05)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


class Flight:
    """One controller flying one scenario, with its own output folder and recording."""

    def __init__(self, scenario: MissionScenario, controller: str, out: Path, env: dict, probe: Probe,
                 seed: int | None, duration: float | None, progress: bool, interrupted):
        self.s, self.controller, self.out, self.env, self.probe = scenario, controller, out, env, probe
        self.seed = scenario.plan.seed if scenario.plan is not None and seed is None else seed
        self.duration_override = duration
        self.progress = progress
        self.interrupted = interrupted
        self.nodes: list[NodeProcess] = []
        self.result = FlightResult(controller, out, out / BAG_FOLDER)
        # The summary's name for this flight: the controller, or 'N vehicles' for a world of several.
        self.label = controller if not scenario.vehicles else f'{len(scenario.vehicles)} vehicles'

    # -- processes ----------------------------------------------------------------------
    def start(self, name: str, command: list[str]) -> NodeProcess:
        node = NodeProcess(name, command, self.out / 'logs' / f'{name}.log', self.env).start()
        self.nodes.append(node)
        return node

    def ros2_run(self, name: str, package: str, executable: str, params: dict, namespace: str = '',
                 params_file: Path | None = None) -> NodeProcess:
        args = ['--ros-args']
        if namespace:
            args += ['-r', f'__ns:=/{namespace}']
        for key, value in params.items():
            args += ['-p', f'{key}:={_param_text(value)}']
        if params_file is not None:
            args += ['--params-file', str(params_file)]
        return self.start(name, ['ros2', 'run', package, executable, *args])

    def watch(self) -> None:
        """Raise if Ctrl-C was pressed or a node died."""
        if self.interrupted():
            raise Interrupted('interrupted (Ctrl-C)')
        for node in self.nodes:
            code = node.poll()
            if code is not None:
                what = exit_reason(code)
                if node.name == 'recorder':
                    what += ('; the recording ends at its last complete chunk (at most max_chunk_age, 1 s, '
                             f'before the fault) and stays readable: {self.result.recording}')
                raise MissionError(f'{node.name} died ({what}); the other nodes were stopped; last lines of '
                                   f'{node.log_path}:\n' + _indent(node.log_tail(15)))

    # -- the flight ---------------------------------------------------------------------
    def run(self) -> FlightResult:
        self.out.mkdir(parents=True, exist_ok=True)
        try:
            self._fly()
        finally:
            self._stop()
        self._analyse()
        return self.result

    def _fly(self) -> None:
        from std_srvs.srv import Trigger

        from quad_bringup.recorder.node import recorder_command

        s, probe = self.s, self.probe
        self.start('recorder', recorder_command(self.result.recording))
        probe.wait(lambda: probe.recorder is not None and probe.recorder.state == 'recording', 60.0,
                   'the recorder', self.watch)
        rate = s.tracking.control_rate_hz
        vehicles = s.vehicles or (VehicleSpec('', self.controller, s.tracking.vehicle, s.tracking.schedule),)
        alone = not s.vehicles
        topics = [] if alone else ['/clock', '/tf', '/tf_static']
        if s.plan is not None:
            self.ros2_run('planner', 'quad_planner', 'planner', {'map': s.plan.map})
            topics += list(PLANNER_TOPICS)
        legs = [self._prepare(index, spec, alone) for index, spec in enumerate(vehicles)]
        for leg in legs:
            topics += [_in(leg.namespace, t) for t in (PLANT_TOPICS if alone else VEHICLE_TOPICS) + CONTROLLER_TOPICS]
            if leg.path is not None and not alone:
                topics.append(_in(leg.namespace, 'path'))
        duration = self.duration_override or s.duration or max(leg.duration for leg in legs)
        steps = round(duration * rate)
        clock = {'control_rate_hz': rate, 'autostart': False, 'stop_time': steps / rate}
        if alone:
            self.ros2_run('plant', 'quad_sim', 'plant', {**legs[0].plant_params, **clock})
        else:
            params_file = self.out / 'world.yaml'
            params_file.write_text(yaml.safe_dump({f'/{leg.namespace}/plant': {'ros__parameters': leg.plant_params}
                                                   for leg in legs}, sort_keys=False))
            self.ros2_run('world', 'quad_sim', 'world', {'vehicles': [leg.namespace for leg in legs], **clock},
                          params_file=params_file)
        for leg in legs:
            self.ros2_run(_node_name('controller', leg.namespace), 'quad_control', 'controller',
                          leg.controller_params, namespace=leg.namespace)
        namespaces = [leg.namespace for leg in legs]
        probe.watch_vehicles(namespaces)

        # Matched endpoints as the plant itself sees them (graph discovery alone can run ahead
        # of matching), and the recorder subscribed to every topic of the run.
        def connected() -> bool:
            return (all(st is not None and st.odom_subscribers >= 2 and st.cmd_publishers >= 1
                        for st in probe.statuses.values())
                    and probe.recorder is not None and probe.recorder.covers(topics))

        probe.wait(connected, 60.0, 'the ' + ('plant' if alone else 'world') + ', controllers and recorder '
                   'to be connected', self.watch)
        answer = probe.call(Trigger, 'start', Trigger.Request(), 30.0, self.watch)
        if not answer.success:
            raise MissionError(f'the plant refused to start: {answer.message}')

        bar = Progress(f'{self.s.name}/{self.label}', steps / rate, enabled=self.progress)
        wall0 = time.monotonic()
        deadline = wall0 + 120.0 + 20.0 * duration * len(legs)
        while True:
            self.watch()
            probe.spin(0.1)
            statuses = list(probe.statuses.values())
            if all(st is not None for st in statuses):
                slowest = min(statuses, key=lambda st: st.sim_time)
                bar.update(slowest.sim_time, slowest.real_time_factor)
                if all(st.finished for st in statuses):
                    break
            if time.monotonic() > deadline:
                raise MissionError(f'the flight did not finish within {deadline - wall0:.0f} s of wall time')
        self.result.wall_time = time.monotonic() - wall0
        bar.close()
        self.result.sim_time = min(st.sim_time for st in statuses)
        for leg in legs:
            st = probe.statuses[leg.namespace]
            who = 'the vehicle' if alone else f'vehicle {leg.namespace}'
            log = 'logs/plant.log' if alone else 'logs/world.log'
            leg.result.crashed = st.crashed
            if st.crashed:
                leg.result.notes.append(f'{who} crashed: {st.crash_reason}')
            if st.rejected_commands:
                n = st.rejected_commands
                leg.result.notes.append(f'{n} command{"s" if n != 1 else ""} of {who} rejected by the plant '
                                        '(unreadable, non-finite, or for a step ahead of the pending one); '
                                        f'see {log}')
        self.result.crashed = any(leg.result.crashed for leg in legs)
        if alone:
            self.result.plan = legs[0].result.plan
            self.result.notes += legs[0].result.notes
        else:
            self.result.vehicles = [leg.result for leg in legs]
        # Every step's messages must be in the file before the recorder stops.
        # A crashed vehicle of a world of several is no longer waited for: its controller answers
        # the odometry it happens to read (its lockstep reader is best-effort), so only the
        # world's own streams of it are complete.
        need = {'/clock': steps + 1}
        for leg in legs:
            ns = leg.namespace
            need.update({_in(ns, '/odom'): steps + 1, _in(ns, '/disturbance'): steps})
            if alone or not leg.result.crashed:
                need.update({_in(ns, '/cmd'): steps, _in(ns, '/reference'): steps})

        def recorded() -> dict:
            topics = probe.recorder.topics if probe.recorder is not None else {}
            return {t: topics[t].messages if t in topics else 0 for t in need}

        try:
            probe.wait(lambda: all(recorded()[t] >= n for t, n in need.items()), 60.0,
                       'the recorder to catch up', self.watch)
        except MissionError as exc:
            raise MissionError(f'{exc}: recorded {recorded()}, expected at least {need}') from None
        self.result.catch_up_time = time.monotonic() - wall0 - self.result.wall_time

    def _prepare(self, index: int, spec: VehicleSpec, alone: bool) -> 'Leg':
        """One vehicle's reference (planned or spiral), plant and controller parameters."""
        s = self.s
        leg = Leg(spec.name, VehicleResult(spec.name or 'vehicle', spec.controller if not alone else self.controller,
                                           departure=spec.departure))
        suffix = '' if alone else f'_{spec.name.replace("/", "_")}'
        vehicle_file = self.out / f'vehicle{suffix}.yaml'
        vehicle_file.write_text(yaml.safe_dump(_vehicle_dict(spec.vehicle), sort_keys=False))
        pulses_file = self.out / f'disturbances{suffix}.yaml'
        pulses_file.write_text(yaml.safe_dump({'pulses': [
            {'start': p.start, 'duration': p.duration, 'force': list(p.force), 'torque': list(p.torque)}
            for p in spec.pulses]}, sort_keys=False))
        leg.controller_params = {'controller_type': leg.result.controller,
                                 'control_rate_hz': s.tracking.control_rate_hz, 'vehicle_file': str(vehicle_file)}
        if s.switch:
            leg.controller_params['switch_schedule'] = s.switch_schedule
        if s.plan is not None:
            from quad_control.references import PathReference
            seed = self.seed if alone else (spec.seed if spec.seed is not None else (self.seed + index) % 2 ** 32)
            points, leg.result.plan = self._plan(spec, seed)
            reference = PathReference(points, s.path.max_speed, s.path.max_acceleration)
            leg.duration = spec.departure + reference.duration + s.path.settle_time
            initial, yaw = points[0], 0.0
            leg.path = points
            leg.controller_params.update({'reference': 'path', 'path.max_speed': s.path.max_speed,
                                          'path.max_acceleration': s.path.max_acceleration})
            if spec.departure:
                leg.controller_params['path.departure_time'] = spec.departure
            if not alone:
                self.probe.latch_path(spec.name, points)
        else:
            c = s.tracking.spiral
            center = (c.center[0] + spec.offset[0], c.center[1] + spec.offset[1])
            z_shift = spec.offset[2]
            spiral = s.tracking.reference(center=center, z_start=c.z_start + z_shift, z_end=c.z_end + z_shift)
            leg.duration = spiral.duration
            first = spiral(0.0)
            initial, yaw = first.position, first.yaw
            leg.controller_params.update({'reference': 'spiral', 'spiral.radius': c.radius, 'spiral.turns': c.turns,
                                          'spiral.z_start': c.z_start + z_shift, 'spiral.z_end': c.z_end + z_shift,
                                          'spiral.duration': c.duration, 'spiral.ramp_time': c.ramp_time,
                                          'spiral.center': list(center), 'yaw': c.yaw})
        # Each vehicle's odometry noise draws from its own seed (the lone vehicle keeps the
        # scenario's, so a one-vehicle mission is the single-plant mission).
        odometry = s.tracking.odometry
        if not alone:
            odometry = dataclasses.replace(odometry, seed=(odometry.seed + index) % 2 ** 32)
        leg.plant_params = {
            'vehicle_file': str(vehicle_file), **plant_uncertainty_parameters(spec.vehicle),
            **odometry_parameters(odometry, s.tracking.control_rate_hz),
            'disturbance_file': str(pulses_file),
            'initial_position': [float(v) for v in initial], 'initial_yaw': float(yaw)}
        return leg

    def _plan(self, spec: VehicleSpec, seed: int):
        """Plan one vehicle's path through the planner's ``plan_path`` (one request per vehicle)."""
        from quad_msgs.srv import PlanPath

        s = self.s
        request = PlanPath.Request(algorithm=s.plan.algorithm, seed=seed)
        start, goal = self._plan_endpoints(spec)
        request.start.x, request.start.y, request.start.z = start
        request.goal.x, request.goal.y, request.goal.z = goal
        answer = self.probe.call(PlanPath, 'plan_path', request, 120.0, self.watch)
        who = f' for {spec.name}' if spec.name else ''
        if not answer.success:
            raise MissionError(f'planning{who} failed: error {answer.error_code}: {answer.message}')
        points = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in answer.path.poses])
        plan = {'algorithm': s.plan.algorithm, 'seed': seed, 'cost': answer.cost,
                'length': answer.length, 'planning_time': answer.planning_time,
                'min_clearance': answer.min_clearance, 'max_curvature': answer.max_curvature,
                'evaluations': answer.evaluations, 'convergence': list(answer.convergence)}
        return points, plan

    def _plan_endpoints(self, spec: VehicleSpec | None = None):
        from quad_planner.maps import resolve_map
        plan = self.s.plan
        problem = resolve_map(plan.map)
        start = next((p for p in (spec and spec.start, plan.start) if p is not None), tuple(problem.start))
        goal = next((p for p in (spec and spec.goal, plan.goal) if p is not None), tuple(problem.goal))
        return [float(v) for v in start], [float(v) for v in goal]

    def _stop(self) -> None:
        # Nodes first, the recorder last, so it records their last messages and finalises.
        workers = [n for n in self.nodes if n.name != 'recorder']
        stop_all(workers)
        for node in self.nodes:
            if node.name == 'recorder':
                code = node.stop(timeout=30.0)
                if code not in (0, None):
                    self.result.notes.append(f'recorder exited with {code}: {node.log_tail(5)}')

    def _analyse(self) -> None:
        from quad_bringup.figures import make_figures, tracking_metrics
        from quad_bringup.rerun.convert import convert
        from quad_bringup.rerun.run_data import read_run

        if not self.result.recording.exists():
            self.result.notes.append('no recording was written')
            return
        if self.result.vehicles:
            self._analyse_vehicles()
            return
        run = read_run(self.result.recording)
        self.result.topics = dict(run.topics)
        metrics = tracking_metrics(run)
        if metrics:
            self.result.mae = tuple(metrics[a]['mae'] for a in 'xyz')
            self.result.max_error = tuple(metrics[a]['max_abs'] for a in 'xyz')
        convergence = self.result.plan['convergence'] if self.result.plan else None
        figures = make_figures(run, self.out, convergence=convergence)
        self.result.figures = figures.paths
        rrd = self.out / 'run.rrd'
        converted = convert(self.result.recording, rrd, run=run)
        self.result.rrd = str(rrd) if converted.success else ''
        if not converted.success:
            self.result.notes.append(f'rerun conversion: {converted.message}')


    def _analyse_vehicles(self) -> None:
        """Per vehicle: its tracking metrics and figures (in a subfolder named after it); one Rerun
        recording with every vehicle."""
        from quad_bringup.figures import make_figures, tracking_metrics, vehicles_figure
        from quad_bringup.rerun.convert import convert_vehicles
        from quad_bringup.rerun.run_data import read_vehicle_runs

        runs = read_vehicle_runs(self.result.recording, [v.name for v in self.result.vehicles])
        self.result.topics = {t: n for run in runs.values() for t, n in run.topics.items()}
        for vehicle in self.result.vehicles:
            run = runs[vehicle.name]
            metrics = tracking_metrics(run)
            if metrics:
                vehicle.mae = tuple(metrics[a]['mae'] for a in 'xyz')
                vehicle.max_error = tuple(metrics[a]['max_abs'] for a in 'xyz')
            convergence = vehicle.plan['convergence'] if vehicle.plan else None
            folder = self.out / vehicle.name
            folder.mkdir(parents=True, exist_ok=True)
            vehicle.figures = make_figures(run, folder, convergence=convergence).paths
        self.result.figures = {'vehicles_top_view': vehicles_figure(runs, self.out)}
        rrd = self.out / 'run.rrd'
        converted = convert_vehicles(self.result.recording, rrd, runs)
        self.result.rrd = str(rrd) if converted.success else ''
        if not converted.success:
            self.result.notes.append(f'rerun conversion: {converted.message}')


def plant_uncertainty_parameters(vehicle) -> dict:
    """The plant node's model-uncertainty parameters of a vehicle (they override its file)."""
    from quad_sim.vehicle import MODEL_SCALES

    return {**{name: getattr(vehicle, name) for name in MODEL_SCALES},
            'com_offset': [float(v) for v in vehicle.com_offset]}


def odometry_parameters(model, rate_hz: float) -> dict:
    """The plant node's odometry parameters of a ``quad_sim.odometry.OdometryModel``. With a
    delayed or noisy odom the true pose is published every step (``pose_rate_hz`` = the control
    rate), so the metrics can be taken on the ground truth, as the core closed loop takes them."""
    out = {'odometry_latency_steps': model.latency_steps, 'odometry_seed': model.seed}
    out.update({f'odometry_noise.{name}': float(getattr(model.noise, name))
                for name in ('position', 'velocity', 'attitude', 'angular_velocity')})
    if not model.exact:
        out['pose_rate_hz'] = float(rate_hz)
    return out


def _vehicle_dict(vehicle) -> dict:
    data = vehicle.to_dict()
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in data.items()}


def _param_text(value) -> str:
    if isinstance(value, str):
        # rcl reads -p values as YAML: quote a string that would read back as something else.
        return value if yaml.safe_load(value) == value else json.dumps(value)
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(v, str) for v in value):
            return '[' + ', '.join(value) + ']'     # names: a YAML list of plain words
        return '[' + ', '.join(_param_text(float(v)) for v in value) + ']'
    return str(value)


def _in(namespace: str, topic: str) -> str:
    """``topic`` of the vehicle in ``namespace``: relative names under it, absolute ones as they are
    ('' is the root namespace: the name unchanged)."""
    if not namespace or topic in SHARED_TOPICS:
        return topic
    return f'/{namespace}/{topic.lstrip("/")}'


def _node_name(base: str, namespace: str) -> str:
    """Process (and log file) name of a vehicle's node: ``controller`` or ``controller_uav1``."""
    return base if not namespace else f'{base}_{namespace.replace("/", "_")}'


def _indent(text: str) -> str:
    return '\n'.join('    ' + line for line in text.splitlines())


def prepare_output(path: Path, force: bool) -> Path:
    """A fresh output folder; an existing one is an error unless --force says to replace it."""
    if path.exists():
        if not force:
            raise MissionError(f'output folder {path} exists; choose another --output or pass --force to replace it')
        shutil.rmtree(path)
    path.mkdir(parents=True)
    return path


def run(scenario: MissionScenario, controllers: list[str], output: Path, seed: int | None = None,
        duration: float | None = None, domain_id: int | None = None, progress: bool = True) -> list[FlightResult]:
    """Fly `scenario` with each controller in turn (subfolders when several); the results."""
    stop_requested = []

    def on_signal(signum, frame):
        stop_requested.append(signum)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    # An explicit domain is the caller's to keep free; otherwise lease one no other run holds.
    lease = DomainLease() if domain_id is None else None
    domain = domain_id if lease is None else lease.domain_id
    probe = None
    results = []
    try:
        env = ros_environment(domain)
        probe = Probe(domain)
        for controller in controllers:
            out = output / controller if len(controllers) > 1 else output
            flight = Flight(scenario, controller, out, env, probe, seed, duration, progress,
                            lambda: bool(stop_requested))
            try:
                results.append(flight.run())
            finally:
                probe.forget_vehicles()
    finally:
        if probe is not None:
            probe.close()
        if lease is not None:
            lease.release()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    (output / 'summary.json').write_text(json.dumps([r.to_dict() for r in results], indent=1))
    return results


def vehicle_table(result: FlightResult) -> list[str]:
    """The per-vehicle lines of a flight of several vehicles: MAE and max error per axis (m)."""
    lines = [f'{len(result.vehicles)} vehicles in one world: {result.sim_time:.1f} s simulated in '
             f'{result.wall_time:.1f} s wall (x{result.real_time_factor:.2f} real time)',
             f'{"vehicle":<10} {"ctrl":<6} {"depart":>6} {"MAE x":>8} {"MAE y":>8} {"MAE z":>8} {"max x":>8} '
             f'{"max y":>8} {"max z":>8} {"path m":>7}  fate']
    for v in result.vehicles:
        length = f'{v.plan["length"]:7.1f}' if v.plan else f'{"-":>7}'
        lines.append(f'{v.name:<10} {v.controller:<6} {v.departure:6.1f} '
                     + ' '.join(f'{x:8.4f}' for x in (*v.mae, *v.max_error))
                     + f' {length}  ' + ('CRASHED' if v.crashed else 'ok'))
    for v in result.vehicles:
        if v.plan:
            p = v.plan
            lines.append(f"{v.name} planning ({p['algorithm']}, seed {p['seed']}): cost {p['cost']:.4f}, "
                         f"{p['planning_time']:.3f} s, min clearance {p['min_clearance']:.1f} m")
    return lines


def summary_text(scenario: MissionScenario, results: list[FlightResult]) -> str:
    lines = [f'scenario {scenario.name} ({scenario.kind}): {scenario.description}']
    plan = next((r.plan for r in results if r.plan), None)
    if plan:
        lines.append(f"planning ({plan['algorithm']}, seed {plan['seed']}): cost {plan['cost']:.4f}, length "
                     f"{plan['length']:.1f} m, {plan['planning_time']:.3f} s, min clearance {plan['min_clearance']:.1f} m, "
                     f"max curvature {plan['max_curvature']:.4f} 1/m")
    if any(not r.vehicles for r in results):
        lines.append(f'{"controller":<10} {"MAE x":>8} {"MAE y":>8} {"MAE z":>8} {"max x":>8} {"max y":>8} '
                     f'{"max z":>8} {"sim s":>7} {"wall s":>7} {"RTF":>6}')
    for r in results:
        if r.vehicles:
            continue
        lines.append(f'{r.controller:<10} ' + ' '.join(f'{v:8.4f}' for v in (*r.mae, *r.max_error))
                     + f' {r.sim_time:7.1f} {r.wall_time:7.1f} {r.real_time_factor:6.2f}')
    for r in results:
        if r.vehicles:
            lines += vehicle_table(r)
    if len(results) > 1 and scenario.plan is None:
        lines.append('paper Table 4 (MAE x / y / z, m): ' + '; '.join(
            f'{name} {x:.4f}/{y:.4f}/{z:.4f}' for name, (x, y, z) in PAPER_MAE.items()))
    for r in results:
        lines.append(f'{r.controller if not r.vehicles else "world"}: recording {r.recording}' + (f', rerun {r.rrd}' if r.rrd else '')
                     + (f", figures in {r.output}" if r.figures or r.vehicles else ''))
        for note in r.notes + [n for v in r.vehicles for n in v.notes]:
            lines.append(f'  note: {note}')
    return '\n'.join(lines)
