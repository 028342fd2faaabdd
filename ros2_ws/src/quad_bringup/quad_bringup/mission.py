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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from quad_bringup.launch import DomainLease, NodeProcess, exit_reason, ros_environment, stop_all
from quad_bringup.scenario import MissionScenario

PLANT_TOPICS = ('odom', '/clock', 'disturbance', 'pose', 'status', '/tf', '/tf_static')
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

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else 0.0

    def to_dict(self) -> dict:
        return {'controller': self.controller, 'output': str(self.output), 'recording': str(self.recording),
                'sim_time': self.sim_time, 'wall_time': self.wall_time, 'real_time_factor': self.real_time_factor,
                'catch_up_time': self.catch_up_time,
                'mae': list(self.mae), 'max_error': list(self.max_error), 'plan': self.plan,
                'topics': self.topics, 'figures': self.figures, 'rrd': self.rrd, 'crashed': self.crashed,
                'notes': self.notes}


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
        self.status = None
        self.recorder = None
        self.node.create_subscription(SimStatus, 'status', self._on_status, QoSProfile(depth=100))
        self.node.create_subscription(DiagnosticStatus, '/recorder/status', self._on_recorder, LATCHED_QOS)

    def _on_status(self, msg) -> None:
        self.status = msg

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

    # -- processes ----------------------------------------------------------------------
    def start(self, name: str, command: list[str]) -> NodeProcess:
        node = NodeProcess(name, command, self.out / 'logs' / f'{name}.log', self.env).start()
        self.nodes.append(node)
        return node

    def ros2_run(self, name: str, package: str, executable: str, params: dict) -> NodeProcess:
        args = ['--ros-args']
        for key, value in params.items():
            args += ['-p', f'{key}:={_param_text(value)}']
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
        from quad_msgs.srv import PlanPath
        from std_srvs.srv import Trigger

        from quad_bringup.recorder.node import recorder_command

        s, probe = self.s, self.probe
        self.start('recorder', recorder_command(self.result.recording))
        probe.wait(lambda: probe.recorder is not None and probe.recorder.state == 'recording', 60.0,
                   'the recorder', self.watch)
        rate = s.tracking.control_rate_hz
        vehicle_file = self.out / 'vehicle.yaml'
        vehicle_file.write_text(yaml.safe_dump(_vehicle_dict(s.tracking.vehicle), sort_keys=False))
        pulses_file = self.out / 'disturbances.yaml'
        pulses_file.write_text(yaml.safe_dump({'pulses': [
            {'start': p.start, 'duration': p.duration, 'force': list(p.force), 'torque': list(p.torque)}
            for p in s.tracking.pulses]}, sort_keys=False))
        controller_params = {'controller_type': self.controller, 'control_rate_hz': rate,
                             'vehicle_file': str(vehicle_file)}
        if s.switch:
            controller_params['switch_schedule'] = s.switch_schedule
        topics = list(PLANT_TOPICS + CONTROLLER_TOPICS)

        if s.plan is not None:
            from quad_control.references import PathReference
            self.ros2_run('planner', 'quad_planner', 'planner', {'map': s.plan.map})
            topics += PLANNER_TOPICS
            request = PlanPath.Request(algorithm=s.plan.algorithm, seed=self.seed)
            start, goal = self._plan_endpoints()
            request.start.x, request.start.y, request.start.z = start
            request.goal.x, request.goal.y, request.goal.z = goal
            answer = probe.call(PlanPath, 'plan_path', request, 120.0, self.watch)
            if not answer.success:
                raise MissionError(f'planning failed: error {answer.error_code}: {answer.message}')
            points = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in answer.path.poses])
            reference = PathReference(points, s.path.max_speed, s.path.max_acceleration)
            duration = reference.duration + s.path.settle_time
            initial, yaw = points[0], 0.0
            self.result.plan = {'algorithm': s.plan.algorithm, 'seed': self.seed, 'cost': answer.cost,
                                'length': answer.length, 'planning_time': answer.planning_time,
                                'min_clearance': answer.min_clearance, 'max_curvature': answer.max_curvature,
                                'evaluations': answer.evaluations, 'convergence': list(answer.convergence)}
            controller_params.update({'reference': 'path', 'path.max_speed': s.path.max_speed,
                                      'path.max_acceleration': s.path.max_acceleration})
        else:
            spiral = s.tracking.reference()
            duration = spiral.duration
            first = spiral(0.0)
            initial, yaw = first.position, first.yaw
            c = s.tracking.spiral
            controller_params.update({'reference': 'spiral', 'spiral.radius': c.radius, 'spiral.turns': c.turns,
                                      'spiral.z_start': c.z_start, 'spiral.z_end': c.z_end,
                                      'spiral.duration': c.duration, 'spiral.ramp_time': c.ramp_time,
                                      'spiral.center': list(c.center), 'yaw': c.yaw})
        duration = self.duration_override or s.duration or duration
        steps = round(duration * rate)
        self.ros2_run('plant', 'quad_sim', 'plant', {
            'vehicle_file': str(vehicle_file), 'mass_scale': s.tracking.vehicle.mass_scale,
            'inertia_scale': s.tracking.vehicle.inertia_scale, 'control_rate_hz': rate,
            'disturbance_file': str(pulses_file), 'initial_position': [float(v) for v in initial],
            'initial_yaw': float(yaw), 'autostart': False, 'stop_time': steps / rate})
        self.ros2_run('controller', 'quad_control', 'controller', controller_params)

        # Matched endpoints as the plant itself sees them (graph discovery alone can run ahead
        # of matching), and the recorder subscribed to every topic of the run.
        probe.wait(lambda: probe.status is not None and probe.status.odom_subscribers >= 2
                   and probe.status.cmd_publishers >= 1
                   and probe.recorder is not None and probe.recorder.covers(topics),
                   60.0, 'the plant, controller and recorder to be connected', self.watch)
        answer = probe.call(Trigger, 'start', Trigger.Request(), 30.0, self.watch)
        if not answer.success:
            raise MissionError(f'the plant refused to start: {answer.message}')

        bar = Progress(f'{self.s.name}/{self.controller}', steps / rate, enabled=self.progress)
        wall0 = time.monotonic()
        deadline = wall0 + 120.0 + 20.0 * duration
        while True:
            self.watch()
            probe.spin(0.1)
            st = probe.status
            if st is not None:
                bar.update(st.sim_time, st.real_time_factor)
                if st.finished:
                    break
            if time.monotonic() > deadline:
                raise MissionError(f'the flight did not finish within {deadline - wall0:.0f} s of wall time')
        self.result.wall_time = time.monotonic() - wall0
        bar.close()
        self.result.sim_time = st.sim_time
        self.result.crashed = st.crashed
        if st.crashed:
            self.result.notes.append(f'the vehicle crashed: {st.crash_reason}')
        if st.rejected_commands:
            n = st.rejected_commands
            self.result.notes.append(f'{n} command{"s" if n != 1 else ""} rejected by the plant (unreadable, '
                                     'non-finite, or for a step ahead of the pending one); see '
                                     'logs/plant.log')
        # Every step's messages must be in the file before the recorder stops.
        # (tracking_error is not among them: the controller leaves it out for unusable odometry.)
        need = {'/odom': steps + 1, '/clock': steps + 1, '/cmd': steps, '/disturbance': steps,
                '/reference': steps}

        def recorded() -> dict:
            topics = probe.recorder.topics if probe.recorder is not None else {}
            return {t: topics[t].messages if t in topics else 0 for t in need}

        try:
            probe.wait(lambda: all(recorded()[t] >= n for t, n in need.items()), 60.0,
                       'the recorder to catch up', self.watch)
        except MissionError as exc:
            raise MissionError(f'{exc}: recorded {recorded()}, expected at least {need}') from None
        self.result.catch_up_time = time.monotonic() - wall0 - self.result.wall_time

    def _plan_endpoints(self):
        from quad_planner.maps import resolve_map
        plan = self.s.plan
        problem = resolve_map(plan.map)
        start = plan.start if plan.start is not None else tuple(problem.start)
        goal = plan.goal if plan.goal is not None else tuple(problem.goal)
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
        return '[' + ', '.join(_param_text(float(v)) for v in value) + ']'
    return str(value)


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
            results.append(flight.run())
            probe.status = None
    finally:
        if probe is not None:
            probe.close()
        if lease is not None:
            lease.release()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    (output / 'summary.json').write_text(json.dumps([r.to_dict() for r in results], indent=1))
    return results


def summary_text(scenario: MissionScenario, results: list[FlightResult]) -> str:
    lines = [f'scenario {scenario.name} ({scenario.kind}): {scenario.description}']
    plan = next((r.plan for r in results if r.plan), None)
    if plan:
        lines.append(f"planning ({plan['algorithm']}, seed {plan['seed']}): cost {plan['cost']:.4f}, length "
                     f"{plan['length']:.1f} m, {plan['planning_time']:.3f} s, min clearance {plan['min_clearance']:.1f} m, "
                     f"max curvature {plan['max_curvature']:.4f} 1/m")
    lines.append(f'{"controller":<10} {"MAE x":>8} {"MAE y":>8} {"MAE z":>8} {"max x":>8} {"max y":>8} {"max z":>8}'
                 f' {"sim s":>7} {"wall s":>7} {"RTF":>6}')
    for r in results:
        lines.append(f'{r.controller:<10} ' + ' '.join(f'{v:8.4f}' for v in (*r.mae, *r.max_error))
                     + f' {r.sim_time:7.1f} {r.wall_time:7.1f} {r.real_time_factor:6.2f}')
    if len(results) > 1 and scenario.plan is None:
        lines.append('paper Table 4 (MAE x / y / z, m): ' + '; '.join(
            f'{name} {x:.4f}/{y:.4f}/{z:.4f}' for name, (x, y, z) in PAPER_MAE.items()))
    for r in results:
        lines.append(f'{r.controller}: recording {r.recording}' + (f', rerun {r.rrd}' if r.rrd else '')
                     + (f", figures in {r.output}" if r.figures else ''))
        for note in r.notes:
            lines.append(f'  note: {note}')
    return '\n'.join(lines)
