"""Matplotlib figures of a recorded run, in the manner of the paper's Figures 5-9 and 13-16.

make_figures(run) writes, beside the recording (headless, Agg backend):
  path_3d.png     obstacles, planned path, reference and flown trajectory in 3D   (Figs. 5, 7)
  top_view.png    the same seen from above                                        (Fig. 6)
  altitude.png    altitude against distance along the ground track                 (Fig. 9)
  tracking.png    position per axis against the reference over simulated time      (Figs. 13-15)
  errors.png      tracking error per axis, disturbance pulses shaded, MAE in the legend (Fig. 16)
  convergence.png best cost per iteration, when the planner's result is passed    (Fig. 8)
and metrics.json with the numbers the figures show (MAE/RMSE/max error/ITAE per axis over the
run and inside the pulse windows, per pulse peak deviation and recovery time, path lengths,
pulse intervals), so no figure goes without its numbers. For a recording of several vehicles,
vehicles_figure(runs) draws every vehicle's plan and flight in one top view
(vehicles_top_view.png), each vehicle's own figures coming from make_figures per vehicle.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from quad_bringup.rerun.run_data import RunData, Shape, read_run

FIGURES = ('path_3d', 'top_view', 'altitude', 'tracking', 'errors', 'convergence')
AXES = 'xyz'


@dataclass(frozen=True)
class FigureConfig:
    dpi: int = 120
    size: tuple[float, float] = (9.0, 6.0)        # inches
    pulse_threshold: float = 1e-6                  # N; |force| above this marks a pulse
    cylinder_facets: int = 32


@dataclass(frozen=True)
class FigureResult:
    """Files written by make_figures and the numbers behind them."""

    paths: dict[str, str]
    metrics: dict
    success: bool
    message: str


def tracking_metrics(run: RunData, pulses=None, threshold: float = 1e-6) -> dict:
    """The tracking metrics of the run, by quad_control.closed_loop.error_metrics (the one
    implementation the benchmark and the campaigns use): per axis MAE, RMSE, max |error| (m) and
    ITAE (m*s^2) over the run, MAE inside and outside the pulse windows, and per pulse (from the
    disturbance topic, or ``pulses``: objects with start and duration, s) the peak deviation,
    recovery time and in-window MAE. The error is the TRUE position against the reference when
    the plant published its pose every step (it does with delayed or noisy odometry), else the
    controller's tracking_error (exact odometry: the same), else odom vs reference by stamp;
    ``error_source`` says which."""
    from quad_control.closed_loop import error_metrics

    error = _errors(run)
    if error is None:
        return {}
    t, e, source = error
    if pulses is None:
        pulses = [_Window(a, b - a + _step(run)) for a, b in pulse_intervals(run, threshold)]
    # error_metrics takes position - reference; the recorded error is reference - position.
    m = error_metrics(t, -e, pulses)
    out = {'samples': int(len(t)), 'duration_s': float(t[-1] - t[0]) if len(t) else 0.0,
           'error_source': source}
    for i, axis in enumerate(AXES):
        out[axis] = {'mae': float(m.mae[i]), 'rmse': float(m.rmse[i]), 'max_abs': float(m.max_error[i]),
                     'itae': float(m.itae[i]), 'pulse_mae': _number(m.pulse_mae[i]),
                     'quiet_mae': _number(m.quiet_mae[i])}
    out['pulses'] = [{'start_s': r.start, 'end_s': r.end, 'window_end_s': r.window_end,
                      'band_m': r.baseline, 'recovered_within_m': r.band, 'peak_m': _number(r.max_error),
                      'recovery_s': _number(r.recovery_time), 'mae_m': [_number(v) for v in r.mae],
                      'mean_error_m': _number(r.mean_error)} for r in m.pulses]
    return out


class _Window:
    """A pulse as error_metrics takes it (start, duration in s)."""

    def __init__(self, start: float, duration: float) -> None:
        self.start, self.duration = start, duration


def _number(value: float):
    """JSON has no NaN: a missing value (no pulse, not recovered) is null."""
    return None if value is None or not np.isfinite(value) else float(value)


def _step(run: RunData) -> float:
    """s, the control period (the disturbance topic has one sample per step)."""
    t = run.disturbance.t if run.disturbance is not None and len(run.disturbance) > 1 else None
    return float(np.median(np.diff(t))) if t is not None else 0.0


def _errors(run: RunData):
    """(t, reference - position (n, 3) m, source) of the run, or None."""
    if run.pose is not None and run.reference is not None and len(run.reference):
        common, i, j = np.intersect1d(run.pose.t, run.reference.t, return_indices=True)
        if len(common) == len(run.reference.t):
            return common, run.reference.values['position'][j] - run.pose.values['position'][i], 'pose'
    if run.tracking_error is not None and len(run.tracking_error):
        return run.tracking_error.t, run.tracking_error.values['error'], 'tracking_error'
    if run.odom is not None and run.reference is not None:
        common, i, j = np.intersect1d(run.odom.t, run.reference.t, return_indices=True)
        if len(common):
            return common, run.reference.values['position'][j] - run.odom.values['position'][i], 'odom'
    return None


def pulse_intervals(run: RunData, threshold: float = 1e-6) -> list[tuple[float, float]]:
    """(start, end) simulated times, s, of the disturbance pulses seen on the disturbance topic."""
    if run.disturbance is None or not len(run.disturbance):
        return []
    t = run.disturbance.t
    active = np.linalg.norm(run.disturbance.values['force'], axis=1) > threshold
    active |= np.linalg.norm(run.disturbance.values['torque'], axis=1) > threshold
    edges = np.diff(np.concatenate([[0], active.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[s]), float(t[e])) for s, e in zip(starts, ends)]


def path_length(points: np.ndarray | None) -> float:
    if points is None or len(points) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _cylinder_surface(shape: Shape, facets: int):
    angle = np.linspace(0, 2 * np.pi, facets)
    r = shape.size[:2].mean() / 2
    z = shape.center[2] + np.array([-0.5, 0.5]) * shape.size[2]
    a, zz = np.meshgrid(angle, z)
    return shape.center[0] + r * np.cos(a), shape.center[1] + r * np.sin(a), zz


def _sphere_surface(shape: Shape, facets: int, ground: float = 0.0):
    # Obstacle spheres are half-buried domes: draw only what is above the ground plane.
    u = np.linspace(0, 2 * np.pi, facets)
    v = np.linspace(0, np.pi, facets // 2)
    uu, vv = np.meshgrid(u, v)
    half = shape.size / 2
    x = shape.center[0] + half[0] * np.cos(uu) * np.sin(vv)
    y = shape.center[1] + half[1] * np.sin(uu) * np.sin(vv)
    z = shape.center[2] + half[2] * np.cos(vv)
    return x, y, np.maximum(z, ground)


def _draw_obstacles_3d(ax, shapes: Sequence[Shape], config: FigureConfig) -> None:
    for s in shapes:
        color = tuple(s.color[:3])
        if s.kind == 'cylinder':
            ax.plot_surface(*_cylinder_surface(s, config.cylinder_facets), color=color, alpha=0.45,
                            linewidth=0)
        elif s.kind == 'sphere':
            ax.plot_surface(*_sphere_surface(s, config.cylinder_facets), color=color, alpha=0.45,
                            linewidth=0)
        else:
            lo, hi = s.center - s.size / 2, s.center + s.size / 2
            for z in (lo[2], hi[2]):
                ax.plot([lo[0], hi[0], hi[0], lo[0], lo[0]], [lo[1], lo[1], hi[1], hi[1], lo[1]],
                        [z] * 5, color=color)


def make_figures(run: RunData | str | Path, out_dir: str | Path | None = None,
                 convergence: Sequence[float] | Mapping[str, Sequence[float]] | None = None,
                 config: FigureConfig = FigureConfig(), prefix: str = '') -> FigureResult:
    """Write the figures of one run (see the module doc); `out_dir` defaults to the recording's
    folder. `convergence`: best cost per iteration, or {algorithm: curve} for several."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    if not isinstance(run, RunData):
        run = read_run(run)
    out = Path(out_dir) if out_dir is not None else Path(run.source).resolve().parent
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, str] = {}
    skipped: list[str] = []
    flown = run.odom.values['position'] if run.odom is not None else None
    reference = run.reference.values['position'] if run.reference is not None else None
    pulses = pulse_intervals(run, config.pulse_threshold)

    def save(fig, name: str) -> None:
        path = out / f'{prefix}{name}.png'
        fig.savefig(path, dpi=config.dpi, bbox_inches='tight')
        plt.close(fig)
        paths[name] = str(path)

    # Drawn in this order, so the dashed reference stays visible over the flown line.
    lines = [(run.path, 'planned path', '#2ca02c', '-'), (flown, 'flown', '#ff7f0e', '-'),
             (reference, 'reference', '#1f77b4', '--')]
    lines = [entry for entry in lines if entry[0] is not None and len(entry[0])]
    if lines or run.obstacles:
        fig = plt.figure(figsize=config.size)
        ax = fig.add_subplot(projection='3d')
        _draw_obstacles_3d(ax, run.obstacles, config)
        for pts, label, color, style in lines:
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], style, color=color, label=label, linewidth=1.5)
        ax.set(xlabel='x (m, east)', ylabel='y (m, north)', zlabel='z (m, up)',
               title='3D path: obstacles, plan and flight')
        ax.legend(loc='upper left')
        save(fig, 'path_3d')

        fig, ax = plt.subplots(figsize=config.size)
        for s in run.obstacles:
            ax.add_patch(plt.Circle(s.center[:2], s.size[:2].mean() / 2, color=tuple(s.color[:3]),
                                    alpha=0.5))
        for pts, label, color, style in lines:
            ax.plot(pts[:, 0], pts[:, 1], style, color=color, label=label, linewidth=1.5)
        ax.set(xlabel='x (m, east)', ylabel='y (m, north)', title='top view', aspect='equal')
        ax.autoscale_view()
        ax.legend()
        save(fig, 'top_view')

        fig, ax = plt.subplots(figsize=(config.size[0], config.size[1] * 0.6))
        for pts, label, color, style in lines:
            ground = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1))])
            ax.plot(ground, pts[:, 2], style, color=color, label=label)
        ax.set(xlabel='distance along the ground track (m)', ylabel='altitude z (m)',
               title='altitude profile')
        ax.grid(alpha=0.3)
        ax.legend()
        save(fig, 'altitude')
    else:
        skipped += ['path_3d', 'top_view', 'altitude']

    def shade(ax) -> None:
        for k, (a, b) in enumerate(pulses):
            ax.axvspan(a, b, color='#d62728', alpha=0.12, label='disturbance pulse' if k == 0 else None)

    if run.odom is not None and len(run.odom):
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=config.size)
        for i, (axis, ax) in enumerate(zip(AXES, axes)):
            ax.plot(run.odom.t, flown[:, i], color='#ff7f0e', label='flown', linewidth=2.0)
            if run.reference is not None:   # dashed on top: visible where the two coincide
                ax.plot(run.reference.t, reference[:, i], '--', color='#1f77b4', label='reference')
            shade(ax)
            ax.set_ylabel(f'{axis} (m)')
            ax.grid(alpha=0.3)
        axes[0].legend(loc='upper right')
        axes[0].set_title('position tracking')
        axes[-1].set_xlabel('simulated time (s)')
        save(fig, 'tracking')
    else:
        skipped.append('tracking')

    metrics = {'tracking': tracking_metrics(run), 'pulses_s': pulses,
               'planned_path_length_m': path_length(run.path), 'flown_length_m': path_length(flown),
               'duration_s': run.duration, 'topics': run.topics, 'notes': run.notes}
    errors = _errors(run)
    if errors is not None:
        t, e, _ = errors
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=config.size)
        for i, (axis, ax) in enumerate(zip(AXES, axes)):
            mae = metrics['tracking'][axis]['mae']
            ax.plot(t, e[:, i], color=('#d62728', '#2ca02c', '#1f77b4')[i],
                    label=f'e{axis}  (MAE {mae:.4f} m)')
            shade(ax)
            ax.set_ylabel(f'e{axis} (m)')
            ax.grid(alpha=0.3)
            ax.legend(loc='upper right')
        axes[0].set_title('tracking error (reference - flown)')
        axes[-1].set_xlabel('simulated time (s)')
        save(fig, 'errors')
    else:
        skipped.append('errors')

    if convergence is not None and len(convergence):
        curves = dict(convergence) if isinstance(convergence, Mapping) else {'planner': convergence}
        fig, ax = plt.subplots(figsize=(config.size[0], config.size[1] * 0.7))
        for name, curve in curves.items():
            curve = np.asarray(curve, dtype=np.float64)
            ax.plot(np.arange(1, len(curve) + 1), curve, label=name)
        ax.set(xlabel='iteration', ylabel='best cost', title='convergence')
        ax.grid(alpha=0.3)
        ax.legend()
        save(fig, 'convergence')
        metrics['convergence_final'] = {k: float(np.asarray(v)[-1]) for k, v in curves.items()}
    else:
        skipped.append('convergence')

    metrics_path = out / f'{prefix}metrics.json'
    metrics_path.write_text(json.dumps(metrics, indent=2))
    paths['metrics'] = str(metrics_path)
    message = f'skipped (no data): {", ".join(skipped)}' if skipped else 'ok'
    return FigureResult(paths, metrics, success=bool(set(paths) - {'metrics'}), message=message)


def vehicles_figure(runs: Mapping[str, RunData], out_dir: str | Path, config: FigureConfig = FigureConfig()) -> str:
    """Every vehicle of a world in one top view (world ENU, m): obstacles, each vehicle's planned
    path (thin) and flown trajectory (thick) in its own colour, its start marked; the file written."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=config.size)
    first = next(iter(runs.values()), None)
    for s in first.obstacles if first is not None else ():
        ax.add_patch(plt.Circle(s.center[:2], s.size[:2].mean() / 2, color=tuple(s.color[:3]), alpha=0.5))
    colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for k, (name, run) in enumerate(runs.items()):
        color = colors[k % len(colors)]
        if run.path is not None and len(run.path):
            ax.plot(run.path[:, 0], run.path[:, 1], ':', color=color, linewidth=1.0)
        if run.odom is not None and len(run.odom):
            flown = run.odom.values['position']
            ax.plot(flown[:, 0], flown[:, 1], '-', color=color, linewidth=2.0, label=name)
            ax.plot(flown[0, 0], flown[0, 1], 'o', color=color)
    ax.set(xlabel='x (m, east)', ylabel='y (m, north)', aspect='equal',
           title='every vehicle from above (dotted: plan, solid: flown, dot: start)')
    ax.autoscale_view()
    ax.legend()
    path = Path(out_dir) / 'vehicles_top_view.png'
    fig.savefig(path, dpi=config.dpi, bbox_inches='tight')
    plt.close(fig)
    return str(path)
