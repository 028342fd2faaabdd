"""Rerun blueprints (view layouts) for quadstack recordings, and the shipped quadstack.rbl.

Two layouts, because the two ways of opening a recording produce different entities:

- mcap_blueprint(): for what Rerun's own MCAP importer makes of a recording (entity = topic name;
  PoseStamped -> InstancePoses3D + CoordinateFrame, every other message -> one struct component
  ``<pkg>.msg.<Type>:message``; header stamps on the ``ros2_timestamp`` timeline). Component
  mappings with selectors pick struct fields: the 3D view draws the odometry as a trail growing
  with the time cursor and the planned path, the time series plot odometry, tracking error,
  commands and the disturbance. Shipped as quadstack.rbl (application id "quadstack"); a
  blueprint applies to recordings of the same application id, and rerun 0.41 does not apply an
  .rbl opened beside a .mcap (the .mcap is "imported", the .rbl goes to the viewer catalog), so:
      rerun mcap convert run_bag/run_bag_0.mcap --application-id quadstack -o run_mcap.rrd
      rerun run_mcap.rrd $(ros2 pkg prefix quad_bringup)/share/quad_bringup/rerun/quadstack.rbl
  or `ros2 run quad_bringup replay run_bag --importer --save run_mcap.rrd` (layout embedded).
- replay_blueprint(): for the recordings quad_bringup.rerun.convert writes (embedded in them).

The shipped file is share/quad_bringup/rerun/quadstack.rbl (quad_bringup.paths.rerun_layout());
regenerate it in the source tree:  python -m quad_bringup.rerun.blueprint  (see --help).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from quad_bringup.paths import rerun_layout, source_directory
from quad_bringup.rerun.constants import APPLICATION_ID, IMPORTER_TIMELINE, MCAP_APPLICATION_ID, SIM_TIME

SHIPPED_NAME = 'quadstack.rbl'
LAYOUTS = ('mcap', 'replay')

AXIS_COLORS = {'x': (220, 60, 60), 'y': (60, 180, 75), 'z': (60, 100, 230)}
ACTUAL, PATH = (230, 120, 30), (40, 200, 120)


def replay_blueprint():
    """3D scene beside position/error/command/disturbance plots, on the sim_time timeline."""
    import rerun.blueprint as rrb

    scene = rrb.Spatial3DView(name='scene (world ENU)', origin='/world',
                              contents=['+ /world/**'])
    position = [rrb.TimeSeriesView(name=f'{axis}: flown vs reference (m)',
                                   origin=f'/plots/position/{axis}') for axis in 'xyz']
    plots = rrb.Vertical(
        rrb.Horizontal(*position),
        rrb.Horizontal(
            rrb.TimeSeriesView(name='tracking error (m)', origin='/plots/tracking_error'),
            rrb.TimeSeriesView(name='thrust (N)', origin='/plots/command/thrust'),
            rrb.TimeSeriesView(name='torque command (N·m)', origin='/plots/command/torque')),
        rrb.Horizontal(
            rrb.TimeSeriesView(name='disturbance force (N)', origin='/plots/disturbance/force'),
            rrb.TimeSeriesView(name='disturbance torque (N·m)', origin='/plots/disturbance/torque'),
            rrb.Vertical(rrb.TextLogView(name='controller switches', origin='/events/controller_switch'),
                         rrb.TextLogView(name='logs', origin='/logs'))))
    return rrb.Blueprint(rrb.Horizontal(scene, plots, column_shares=[2, 3]),
                         rrb.TimePanel(timeline=SIM_TIME), rrb.SelectionPanel(state='collapsed'),
                         collapse_panels=False)


def _field_series(source_component: str, selector: str, name: str, color):
    import rerun as rr
    from rerun.blueprint.encodings import ComponentSourceKind, VisualizerComponentMapping

    mapping = VisualizerComponentMapping(target='Scalars:scalars',
                                         source_kind=ComponentSourceKind.SourceComponent,
                                         source_component=source_component, selector=selector)
    return rr.SeriesLines(names=name, colors=[color]).visualizer(mappings=[mapping])


def _trail(component: str, selector: str, color, radius: float):
    import rerun as rr
    from rerun.blueprint.encodings import ComponentSourceKind, VisualizerComponentMapping

    mapping = VisualizerComponentMapping(target='Points3D:positions',
                                         source_kind=ComponentSourceKind.SourceComponent,
                                         source_component=component, selector=selector)
    return rr.Points3D.from_fields(colors=[color], radii=radius).visualizer(mappings=[mapping])


_ODOM, _ERR = 'nav_msgs.msg.Odometry:message', 'geometry_msgs.msg.Vector3Stamped:message'
_CMD, _WRENCH = 'quad_msgs.msg.ThrustTorque:message', 'geometry_msgs.msg.WrenchStamped:message'
_PATH = 'nav_msgs.msg.Path:message'
# What the MCAP layout shows, as data so a test can check it against the importer's output.
# 3D points picked from struct fields (entity, component, selector, colour, radius m). Not from
# the PoseStamped topics: the importer turns those into InstancePoses3D, and the viewer draws
# every point of a trail at the *current* instance pose, which shifts the whole trail.
MCAP_TRAILS = (
    ('odom', _ODOM, 'pack(.pose.pose.position.x!, .pose.pose.position.y!, .pose.pose.position.z!)',
     ACTUAL, 0.05),
    ('path', _PATH, '.poses[] | pack(.pose.position.x!, .pose.position.y!, .pose.position.z!)',
     PATH, 0.06),
)
# Time series (view title, entity, struct component, field selector, label, colour).
MCAP_SERIES = (
    *[('odometry position (m)', 'odom', _ODOM, f'.pose.pose.position.{a}', a, AXIS_COLORS[a]) for a in 'xyz'],
    *[('tracking error (m)', 'tracking_error', _ERR, f'.vector.{a}', f'e{a}', AXIS_COLORS[a]) for a in 'xyz'],
    ('thrust (N) and torques (N·m)', 'cmd', _CMD, '.thrust', 'thrust', (200, 200, 200)),
    *[('thrust (N) and torques (N·m)', 'cmd', _CMD, f'.torque.{a}', f'torque {a}', AXIS_COLORS[a]) for a in 'xyz'],
    *[('disturbance (N, N·m; base_link)', 'disturbance', _WRENCH, f'.wrench.{kind}.{a}', f'{kind} {a}',
       AXIS_COLORS[a]) for kind in ('force', 'torque') for a in 'xyz'],
)


def mcap_blueprint(namespace: str = ''):
    """Views over Rerun's own import of a quadstack MCAP (topics under `namespace`, e.g. '/uav1')."""
    import rerun.blueprint as rrb

    ns = namespace.rstrip('/')
    # Everything from the start to the time cursor: the flown trail grows as time advances.
    trail = rrb.VisibleTimeRange(IMPORTER_TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.cursor_relative())
    scene = rrb.Spatial3DView(
        name='flown (odom) and planned path (m, world ENU)', origin='/',
        contents=[f'{ns}/{entity}' for entity, *_ in MCAP_TRAILS],
        overrides={f'{ns}/{entity}': [_trail(component, selector, color, radius)]
                   for entity, component, selector, color, radius in MCAP_TRAILS},
        time_ranges=trail)
    views: dict[str, dict[str, list]] = {}
    for title, entity, component, selector, label, color in MCAP_SERIES:
        views.setdefault(title, {}).setdefault(f'{ns}/{entity}', []).append(
            _field_series(component, selector, label, color))
    series = [rrb.TimeSeriesView(name=title, origin='/', contents=list(overrides), overrides=overrides)
              for title, overrides in views.items()]
    return rrb.Blueprint(rrb.Horizontal(scene, rrb.Vertical(*series), column_shares=[1, 1]),
                         rrb.TimePanel(timeline=IMPORTER_TIMELINE), collapse_panels=False)


def shipped_blueprint() -> Path:
    """The installed MCAP layout, share/quad_bringup/rerun/quadstack.rbl."""
    return rerun_layout(SHIPPED_NAME)


def write_blueprint(path: str | Path, layout: str = 'mcap',
                    application_id: str | None = None, namespace: str = '') -> Path:
    """Save a layout as an .rbl file; returns its path."""
    if layout not in LAYOUTS:
        raise ValueError(f'unknown layout {layout!r}; valid: {", ".join(LAYOUTS)}')
    if layout == 'mcap':
        blueprint, default_id = mcap_blueprint(namespace), MCAP_APPLICATION_ID
    else:
        blueprint, default_id = replay_blueprint(), APPLICATION_ID
    path = Path(path)
    blueprint.save(application_id or default_id, path)
    return path


def main(argv=None) -> int:
    source = source_directory()
    default = None if source is None else source / 'rerun' / SHIPPED_NAME
    p = argparse.ArgumentParser(prog='python -m quad_bringup.rerun.blueprint', description=__doc__.split('\n\n')[0])
    p.add_argument('-o', '--output', default=default, required=default is None,
                   help=f'.rbl to write (default: the source tree\'s shipped file, {default})')
    p.add_argument('--layout', choices=LAYOUTS, default='mcap',
                   help="'mcap': Rerun's own MCAP import (the shipped file); 'replay': the layout of ros2 run quad_bringup replay")
    p.add_argument('--application-id', default=None,
                   help=f'application id the blueprint applies to (default {MCAP_APPLICATION_ID!r} '
                        'for mcap, the replay id for replay)')
    p.add_argument('--namespace', default='', help='topic namespace of the graph, e.g. /uav1')
    args = p.parse_args(argv)
    print(write_blueprint(args.output, args.layout, args.application_id, args.namespace))
    return 0


if __name__ == '__main__':
    sys.exit(main())
