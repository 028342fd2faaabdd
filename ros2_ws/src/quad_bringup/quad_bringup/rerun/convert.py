"""Log a run to Rerun: the 3D scene and the time series of a RunData, with the replay layout.

log_run sends every series with ``rr.send_columns`` (one call per entity) on the simulated-time
and log-time timelines, the map and the planned path as static data; convert writes an .rrd
(or feeds a viewer) with quad_bringup.rerun.blueprint's replay layout embedded.
"""
from __future__ import annotations

import os
import shutil
import socket
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quad_bringup.rerun.blueprint import replay_blueprint
from quad_bringup.rerun.constants import APPLICATION_ID, LOG_TIME, SIM_TIME
from quad_bringup.rerun.run_data import RunData, Series, Shape, TopicNames, read_run


@dataclass(frozen=True)
class ReplayConfig:
    """How a run looks in Rerun (lengths in m, forces in N)."""

    arrow_scale: float = 0.3          # m of arrow per N of disturbance force
    torque_arrow_scale: float = 2.0   # m of arrow per N·m of disturbance torque
    arrow_threshold: float = 1e-6     # N or N·m; smaller disturbances draw no arrow
    axis_length: float = 1.2          # m, body axes (drawn larger than the 0.5 m airframe to be seen in a 20 m scene)
    body_half_size: tuple[float, float, float] = (0.35, 0.35, 0.06)   # m, vehicle box
    point_radius: float = 0.08        # m, reference marker
    line_radius: float = 0.03         # m, path and trajectory lines


@dataclass(frozen=True)
class ConvertResult:
    """What convert() wrote."""

    rrd: str
    entities: tuple[str, ...]
    samples: int              # rows sent on the sim_time timeline
    read_seconds: float       # s reading + decoding the MCAP
    log_seconds: float        # s building and writing the Rerun recording
    success: bool
    message: str


COLORS = {'actual': (230, 120, 30), 'reference': (60, 130, 230), 'x': (220, 60, 60),
          'y': (60, 180, 75), 'z': (60, 100, 230), 'path': (40, 200, 120),
          'trajectory': (255, 150, 40), 'arrow': (255, 40, 200), 'torque_arrow': (40, 230, 230),
          'thrust': (200, 200, 200)}


def _columns(rr, t: np.ndarray, log_ns: np.ndarray):
    return [rr.TimeColumn(SIM_TIME, duration=t), rr.TimeColumn(LOG_TIME, timestamp=log_ns * 1e-9)]


def vehicle_entity(entity: str, vehicle: str) -> str:
    """Where a vehicle's entity goes in a recording of several: its scene objects under
    ``/world/<vehicle>/``, its plots and events one level below their single-vehicle path
    (``/plots/position/x/actual/<vehicle>``), so the replay layout's views show every vehicle."""
    if not vehicle or entity in ('/world', '/logs') or entity.startswith('/world/obstacles'):
        return entity
    if entity.startswith('/world/'):
        return f'/world/{vehicle}/' + entity[len('/world/'):]
    return f'{entity}/{vehicle}'


def log_run(run: RunData, recording, config: ReplayConfig = ReplayConfig(), vehicle: str = '',
            shared: bool = True) -> list[str]:
    """Send `run` to a Rerun RecordingStream with send_columns; returns the entity paths.

    ``vehicle``: the run is one vehicle of several (its entities at :func:`vehicle_entity`, its
    series named after it); ``shared``: also log what all vehicles share (the world's axes, the
    obstacles, the node logs), once per recording.
    """
    import rerun as rr

    entities: list[str] = []
    at = lambda entity: vehicle_entity(entity, vehicle)   # noqa: E731
    tag = f' ({vehicle})' if vehicle else ''

    def static(entity: str, *archetypes) -> None:
        entity = at(entity)
        for archetype in archetypes:
            recording.log(entity, archetype, static=True)
        entities.append(entity)

    def scalars(entity: str, series: Series, values: np.ndarray, name: str, color) -> None:
        static(entity, rr.SeriesLines(names=name + tag, colors=[color], widths=1.5))
        rr.send_columns(at(entity), indexes=_columns(rr, series.t, series.log_time),
                        columns=rr.Scalars.columns(scalars=values.astype(np.float64)),
                        recording=recording)

    if shared:
        static('/world', rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    by_kind: dict[str, list[Shape]] = {}
    for shape in run.obstacles if shared else ():
        by_kind.setdefault(shape.kind, []).append(shape)
    for kind, shapes in by_kind.items():
        centers = np.array([s.center for s in shapes])
        quats = np.array([s.quaternion for s in shapes])
        sizes = np.array([s.size for s in shapes])
        colors = (np.array([s.color for s in shapes]) * 255).astype(np.uint8)
        labels = [s.name for s in shapes]
        if kind == 'cylinder':
            archetype = rr.Cylinders3D(lengths=sizes[:, 2], radii=sizes[:, :2].mean(axis=1) / 2,
                                       centers=centers, quaternions=quats, colors=colors,
                                       fill_mode='solid')
        elif kind == 'sphere':
            archetype = rr.Ellipsoids3D(half_sizes=sizes / 2, centers=centers, quaternions=quats,
                                        colors=colors, fill_mode='solid')
        else:
            archetype = rr.Boxes3D(half_sizes=sizes / 2, centers=centers, quaternions=quats,
                                   colors=colors, fill_mode='solid')
        static(f'/world/obstacles/{kind}s', archetype)
        recording.log(f'/world/obstacles/{kind}s', rr.AnyValues(marker=labels), static=True)
    if run.path is not None and len(run.path) > 1:
        static('/world/path', rr.LineStrips3D([run.path], colors=[COLORS['path']],
                                              radii=config.line_radius))
    if run.reference is not None and len(run.reference):
        ref = run.reference
        static('/world/reference/line', rr.LineStrips3D([ref.values['position']],
                                                        colors=[COLORS['reference']],
                                                        radii=config.line_radius / 2))
        static('/world/reference', rr.Points3D.from_fields(colors=[COLORS['reference']],
                                                            radii=config.point_radius))
        rr.send_columns(at('/world/reference'), indexes=_columns(rr, ref.t, ref.log_time),
                        columns=rr.Points3D.columns(positions=ref.values['position']),
                        recording=recording)
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/position/{axis}/reference', ref, ref.values['position'][:, i],
                    f'{axis} reference', COLORS['reference'])
    if run.odom is not None and len(run.odom):
        od = run.odom
        static('/world/trajectory', rr.LineStrips3D([od.values['position']],
                                                    colors=[COLORS['trajectory']],
                                                    radii=config.line_radius))
        static('/world/vehicle', rr.TransformAxes3D(axis_length=config.axis_length))
        rr.send_columns(at('/world/vehicle'), indexes=_columns(rr, od.t, od.log_time),
                        columns=rr.Transform3D.columns(translation=od.values['position'],
                                                       quaternion=od.values['quaternion']),
                        recording=recording)
        static('/world/vehicle/body', rr.Boxes3D(half_sizes=[config.body_half_size],
                                                 colors=[(90, 90, 100)], fill_mode='solid'))
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/position/{axis}/actual', od, od.values['position'][:, i],
                    f'{axis} flown', COLORS['actual'])
    if run.tracking_error is not None and len(run.tracking_error):
        te = run.tracking_error
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/tracking_error/{axis}', te, te.values['error'][:, i], f'e{axis}', COLORS[axis])
        scalars('/plots/tracking_error/norm', te, np.linalg.norm(te.values['error'], axis=1),
                '|e|', (200, 200, 200))
    if run.cmd is not None and len(run.cmd):
        cm = run.cmd
        scalars('/plots/command/thrust', cm, cm.values['thrust'], 'thrust N', COLORS['thrust'])
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/command/torque/{axis}', cm, cm.values['torque'][:, i],
                    f'torque {axis} N·m', COLORS[axis])
    if run.disturbance is not None and len(run.disturbance):
        di = run.disturbance
        for i, axis in enumerate('xyz'):
            scalars(f'/plots/disturbance/force/{axis}', di, di.values['force'][:, i],
                    f'force {axis} N ({run.disturbance_frame})', COLORS[axis])
            scalars(f'/plots/disturbance/torque/{axis}', di, di.values['torque'][:, i],
                    f'torque {axis} N·m', COLORS[axis])
        entities += _log_disturbance_arrows(rr, run, recording, config, at)
    if run.status is not None and len(run.status):
        scalars('/plots/status/real_time_factor', run.status,
                run.status.values['real_time_factor'].astype(np.float64), 'real-time factor',
                (180, 180, 180))
    if run.switches:
        # Controller switches as a text log on simulated time, where the plots show their effect.
        sw = run.switches
        rr.send_columns(at('/events/controller_switch'),
                        indexes=[rr.TimeColumn(SIM_TIME, duration=np.array([s.t for s in sw])),
                                 rr.TimeColumn(LOG_TIME, timestamp=np.array([s.log_time for s in sw]) * 1e-9)],
                        columns=rr.TextLog.columns(text=[s.text() for s in sw], level=['INFO'] * len(sw)),
                        recording=recording)
        entities.append(at('/events/controller_switch'))
    if run.logs and shared:
        levels = {10: 'DEBUG', 20: 'INFO', 30: 'WARN', 40: 'ERROR', 50: 'FATAL'}
        log_ns = np.array([entry[0] for entry in run.logs], dtype=np.int64)
        rr.send_columns('/logs', indexes=[rr.TimeColumn(LOG_TIME, timestamp=log_ns * 1e-9)],
                        columns=rr.TextLog.columns(
                            text=[f'[{e[2]}] {e[3]}' for e in run.logs],
                            level=[levels.get(e[1], 'INFO') for e in run.logs]),
                        recording=recording)
        entities.append('/logs')
    return sorted(set(entities))


def _log_disturbance_arrows(rr, run: RunData, recording, config: ReplayConfig, at=lambda e: e) -> list[str]:
    """Force and torque arrows while a pulse acts; an empty row ends each pulse so it vanishes.

    Wrenches in base_link are drawn under the vehicle's transform (so in the body frame, from its
    centre); in any other frame they are taken as world vectors anchored at the vehicle position.
    """
    di = run.disturbance
    body_frame = run.disturbance_frame in ('body', '') or run.disturbance_frame.endswith('base_link')
    entities = []
    for part, scale, color in (('force', config.arrow_scale, COLORS['arrow']),
                               ('torque', config.torque_arrow_scale, COLORS['torque_arrow'])):
        vectors = di.values[part]
        active = np.linalg.norm(vectors, axis=1) > config.arrow_threshold
        if not active.any():
            continue
        # Rows sent: every active sample, the first sample and the first one after each pulse.
        edges = np.flatnonzero(np.diff(active.astype(np.int8)) != 0) + 1
        rows = np.union1d(np.flatnonzero(active), np.concatenate([[0], edges]))
        on = active[rows]
        shown = vectors[rows][on] * scale
        if body_frame:
            entity, origins = f'/world/vehicle/disturbance/{part}', np.zeros_like(shown)
        else:
            entity = f'/world/disturbance/{part}'
            origins = np.zeros_like(shown)
            if run.odom is not None and len(run.odom):
                idx = np.clip(np.searchsorted(run.odom.t, di.t[rows][on]), 0, len(run.odom) - 1)
                origins = run.odom.values['position'][idx]
        entity = at(entity)
        recording.log(entity, rr.Arrows3D.from_fields(colors=[color], radii=0.03), static=True)
        columns = rr.Arrows3D.columns(vectors=shown, origins=origins)
        rr.send_columns(entity, indexes=_columns(rr, di.t[rows], di.log_time[rows]),
                        columns=columns.partition(on.astype(np.int64)), recording=recording)
        entities.append(entity)
    return entities


#: Where a Rerun viewer listens for the SDK (rerun's default); a replay without a file streams there.
VIEWER_PORT = 9876


class ViewerUnavailable(RuntimeError):
    """No Rerun viewer could be reached to stream a recording to; the message says why."""


def viewer_listening(port: int = VIEWER_PORT) -> bool:
    """Whether something accepts connections on 127.0.0.1:``port`` (a running viewer)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(1.0)
        return s.connect_ex(('127.0.0.1', port)) == 0


def viewer_obstacle(port: int = VIEWER_PORT) -> str | None:
    """Why no viewer can be reached here, found without starting one; None when a viewer
    listens on ``port`` or one may be started (a display and the ``rerun`` executable)."""
    if viewer_listening(port):
        return None
    where = f'no Rerun viewer listens on 127.0.0.1:{port}'
    if sys.platform.startswith('linux') and not any(os.environ.get(v) for v in
                                                     ('DISPLAY', 'WAYLAND_DISPLAY', 'WAYLAND_SOCKET')):
        return f'{where} and there is no display to open one on (DISPLAY and WAYLAND_DISPLAY are unset)'
    if shutil.which('rerun') is None:
        return f'{where} and there is no `rerun` executable on PATH to start one'
    return None


def _connect_viewer(recording, port: int = VIEWER_PORT) -> None:
    """Stream ``recording`` to the viewer on ``port``, starting one if none listens;
    ViewerUnavailable instead of the SDK's gRPC errors seconds later, at the first flush."""
    problem = viewer_obstacle(port)
    if problem:
        raise ViewerUnavailable(problem)
    if not viewer_listening(port):
        recording.spawn(port=port, connect=False)   # returns once the viewer listens, or after ~6 s
        if not viewer_listening(port):
            raise ViewerUnavailable(f'the Rerun viewer started for this replay did not listen on 127.0.0.1:{port} '
                                    '(could it not open a window?)')
    recording.connect_grpc(f'rerun+http://127.0.0.1:{port}/proxy')


def _open_recording(application_id: str, mcap_path, rrd_path, spawn: bool, caller: str):
    """A recording stream named after the MCAP, saving to `rrd_path` or streaming to a viewer
    (started if none runs; ViewerUnavailable if none can be reached)."""
    import rerun as rr

    recording = rr.RecordingStream(application_id, recording_id=Path(mcap_path).stem)
    if rrd_path is not None:
        recording.save(str(rrd_path))
    elif spawn:
        _connect_viewer(recording)
    else:
        raise ValueError(f'{caller} needs rrd_path or spawn=True')
    return recording


def convert(mcap_path: str | Path, rrd_path: str | Path | None = None,
            config: ReplayConfig = ReplayConfig(), names: TopicNames = TopicNames(),
            spawn: bool = False, application_id: str = APPLICATION_ID,
            run: RunData | None = None) -> ConvertResult:
    """Convert a recording: to an .rrd file (with the replay blueprint embedded) or a viewer.

    Pass `run` (read_run of the same file) to skip reading the MCAP again.
    """
    started = time.perf_counter()
    if run is None:
        run = read_run(mcap_path, names)
    read_seconds = time.perf_counter() - started
    started = time.perf_counter()
    recording = _open_recording(application_id, mcap_path, rrd_path, spawn, 'convert')
    recording.send_blueprint(replay_blueprint(), make_active=True, make_default=True)
    entities = log_run(run, recording, config)
    recording.flush()
    samples = sum(len(s) for s in (run.odom, run.reference, run.tracking_error, run.cmd,
                                   run.disturbance, run.status) if s is not None)
    recording.disconnect()
    log_seconds = time.perf_counter() - started
    missing = [n for n, s in (('odometry', run.odom), ('reference', run.reference)) if s is None]
    message = '; '.join(run.notes + ([f'missing: {", ".join(missing)}'] if missing else [])) or 'ok'
    return ConvertResult(str(rrd_path) if rrd_path else '', tuple(entities), samples, read_seconds,
                         log_seconds, success=not missing, message=message)


def convert_vehicles(mcap_path: str | Path, rrd_path: str | Path, runs: dict[str, RunData],
                     config: ReplayConfig = ReplayConfig(), application_id: str = APPLICATION_ID) -> ConvertResult:
    """Convert a recording of several vehicles (``runs``: namespace -> its RunData, e.g.
    run_data.read_vehicle_runs) into one .rrd: every vehicle's entities beside the others'
    (:func:`vehicle_entity`), the shared scene once, the replay layout embedded."""
    started = time.perf_counter()
    recording = _open_recording(application_id, mcap_path, rrd_path, False, 'convert_vehicles')
    recording.send_blueprint(replay_blueprint(), make_active=True, make_default=True)
    entities: list[str] = []
    for index, (vehicle, run) in enumerate(runs.items()):
        entities += log_run(run, recording, config, vehicle=vehicle, shared=index == 0)
    recording.flush()
    recording.disconnect()
    samples = sum(len(s) for run in runs.values() for s in (run.odom, run.reference, run.tracking_error, run.cmd,
                                                             run.disturbance, run.status) if s is not None)
    missing = [f'{vehicle} {n}' for vehicle, run in runs.items()
               for n, s in (('odometry', run.odom), ('reference', run.reference)) if s is None]
    notes = [f'{vehicle}: {note}' for vehicle, run in runs.items() for note in run.notes]
    message = '; '.join(notes + ([f'missing: {", ".join(missing)}'] if missing else [])) or 'ok'
    return ConvertResult(str(rrd_path), tuple(sorted(set(entities))), samples, 0.0,
                         time.perf_counter() - started, success=not missing, message=message)


def rrd_entities(rrd_path: str | Path) -> dict[str, int]:
    """{entity path: rows} of the first recording in an .rrd (read back with rerun.chunk)."""
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for chunk in RrdReader(rrd_path).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows
