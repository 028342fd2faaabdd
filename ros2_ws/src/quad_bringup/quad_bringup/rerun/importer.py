"""Rerun's own MCAP importer with the shipped layout, and headless screenshots of a recording."""
from __future__ import annotations

import time
from pathlib import Path

from quad_bringup.recorder.bag import storage_files
from quad_bringup.rerun.blueprint import mcap_blueprint
from quad_bringup.rerun.constants import MCAP_APPLICATION_ID, SIM_TIME
from quad_bringup.rerun.convert import ConvertResult, _open_recording, rrd_entities


def import_with_rerun(mcap_path: str | Path, rrd_path: str | Path | None = None,
                      spawn: bool = False, application_id: str = MCAP_APPLICATION_ID) -> ConvertResult:
    """Rerun's own MCAP importer on a bag folder's MCAP (or an .mcap file), nothing of ours, plus
    the MCAP blueprint embedded in the file
    (an .rbl opened beside a .mcap is not applied by rerun 0.41, see quad_bringup.rerun.blueprint)."""
    started = time.perf_counter()
    recording = _open_recording(application_id, mcap_path, rrd_path, spawn, 'import_with_rerun')
    recording.send_blueprint(mcap_blueprint(), make_active=True, make_default=True)
    for file in storage_files(mcap_path):     # a bag folder's MCAP files, or the .mcap itself
        recording.log_file_from_path(str(file))
    recording.flush()
    recording.disconnect()
    entities = tuple(sorted(rrd_entities(rrd_path))) if rrd_path is not None else ()
    return ConvertResult(str(rrd_path or ''), entities, 0, 0.0, time.perf_counter() - started,
                         True, 'rerun MCAP importer')


def screenshot(recording_path: str | Path, png_path: str | Path, *, window_size: str = '1600x900',
               sim_time: float | None = None, timeline: str = SIM_TIME, settle: float = 3.0,
               timeout: float = 90.0, blueprint: str | Path | None = None) -> list[str]:
    """Render a recording headless to a PNG; returns the problems the views report (empty: fine).

    Needs a Vulkan driver (Debian: mesa-vulkan-drivers, software llvmpipe is enough). Starts
    `rerun --headless` on 127.0.0.1 and a free port, opens the file, waits until it is loaded
    and `settle` s more (views fetch their chunks on demand), pauses at `sim_time` s on
    `timeline` ('sim_time' of a replay, 'ros2_timestamp' of Rerun's MCAP import) if given,
    saves the screenshot and stops the viewer.
    """
    import os
    import signal
    import socket
    import subprocess
    import tempfile

    from rerun.experimental import ViewerClient

    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    runtime = tempfile.mkdtemp(prefix='rerun-xdg-')
    # A config of its own with analytics off: the headless viewer sends nothing anywhere.
    config_home = Path(runtime) / 'config'
    (config_home / 'rerun').mkdir(parents=True)
    (config_home / 'rerun' / 'analytics.json').write_text('{"analytics_enabled": false}')
    env = dict(os.environ, WGPU_BACKEND=os.environ.get('WGPU_BACKEND', 'vulkan'),
               XDG_RUNTIME_DIR=runtime, XDG_CONFIG_HOME=str(config_home))
    command = ['rerun', '--headless', '--bind', '127.0.0.1', '--port', str(port),
               '--window-size', window_size, '--hide-welcome-screen']
    viewer = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        client = None
        while client is None:
            if viewer.poll() is not None:
                raise RuntimeError(f'rerun --headless exited with {viewer.returncode} '
                                   '(is a Vulkan driver installed? apt-get install mesa-vulkan-drivers)')
            if time.monotonic() > deadline:
                raise TimeoutError('headless viewer did not answer')
            try:
                client = ViewerClient.connect(f'rerun+http://127.0.0.1:{port}/proxy')
                client.get_state()
            except Exception:  # not listening yet
                client = None
                time.sleep(0.2)
        if blueprint is not None:
            client.open(str(Path(blueprint).resolve()), navigate=False)
        client.open(str(Path(recording_path).resolve()))
        while client.get_state().loading:
            if time.monotonic() > deadline:
                raise TimeoutError(f'{recording_path} did not finish loading')
            time.sleep(0.2)
        if sim_time is not None and timeline == SIM_TIME:
            client.set_time(timeline, duration=float(sim_time), play_state='paused')
        elif sim_time is not None:      # the importer's header-stamp timeline is a timestamp
            client.set_time(timeline, timestamp=float(sim_time), play_state='paused')
        else:
            client.set_time(play_state='paused')
        time.sleep(settle)
        problems = [f'{view.name}: {report.severity}: {report.summary}'
                    for view in client.get_state().views for report in view.reports]
        client.save_screenshot(str(Path(png_path).resolve()))
        return problems
    finally:
        with _suppress_process_errors():
            os.killpg(viewer.pid, signal.SIGTERM)
        try:
            viewer.wait(10)
        except subprocess.TimeoutExpired:
            with _suppress_process_errors():
                os.killpg(viewer.pid, signal.SIGKILL)
            viewer.wait(5)


def _suppress_process_errors():
    import contextlib

    return contextlib.suppress(ProcessLookupError, PermissionError)
