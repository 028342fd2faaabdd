"""`ros2 run quad_bringup replay`: replay a quadstack recording in Rerun, and draw its figures.

The recording is a bag folder (what the recorder writes: metadata.yaml + MCAP) or an MCAP file.

  ros2 run quad_bringup replay runs/x/bag --save run.rrd      # full conversion to a Rerun recording
  ros2 run quad_bringup replay runs/x/bag                     # the same, straight into a viewer
  ros2 run quad_bringup replay runs/x/bag --importer --save run_mcap.rrd   # Rerun's own importer + layout
  ros2 run quad_bringup replay run.mcap --save run.rrd --figures --screenshot run.png

Exit codes: in EPILOG below (``--help`` shows them).
"""
import argparse
import json
import sys
from pathlib import Path

from quad_util.cli import real

#: Exit code when the recording was to be streamed to a viewer and none could be reached.
NO_VIEWER = 3

EPILOG = """\
exit codes: 0 done; 1 the recording lacks odometry or the reference; 2 bad arguments
(including a path that is no bag folder or MCAP file); 3 no --save and no Rerun viewer could
be reached (none listening on 127.0.0.1:9876, none could be started: no display, no rerun
executable): write a file with --save FILE.rrd instead"""


def _no_viewer(problem: str) -> int:
    print(f'replay: error: {problem}; write the recording to a file instead: --save FILE.rrd '
          '(then `rerun FILE.rrd` where there is a display)', file=sys.stderr)
    return NO_VIEWER


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='replay', description='Convert a quadstack recording (a bag folder '
                                'or an MCAP file) into a Rerun recording (3D scene, time series on '
                                'sim_time) and matplotlib figures.', epilog=EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('mcap', metavar='BAG', help='bag folder (or .mcap file) written by ros2 run quad_bringup recorder')
    p.add_argument('--save', metavar='RRD', help='write an .rrd instead of streaming to a Rerun viewer (the one '
                   'listening on 127.0.0.1:9876, else a new one: needs a display)')
    p.add_argument('--importer', action='store_true',
                   help="use Rerun's own MCAP importer (no quadstack decoding) with the shipped layout")
    p.add_argument('--figures', nargs='?', const='', metavar='DIR',
                   help='also write the matplotlib figures and metrics.json (default: beside the recording)')
    p.add_argument('--convergence', metavar='JSON',
                   help="planner convergence for the figures: a list of costs or {algorithm: list}")
    p.add_argument('--screenshot', metavar='PNG',
                   help='render the saved .rrd headless to PNG (needs --save and a Vulkan driver)')
    p.add_argument('--screenshot-time', type=real(ge=0.0), default=None, metavar='S',
                   help='simulated time shown in the screenshot, s >= 0 (default: 70%% of the run)')
    args = p.parse_args(argv)

    from quad_bringup.rerun.constants import IMPORTER_TIMELINE, SIM_TIME
    from quad_bringup.rerun.convert import ViewerUnavailable, convert, viewer_obstacle
    from quad_bringup.rerun.importer import import_with_rerun, screenshot
    from quad_bringup.rerun.run_data import read_run

    from quad_bringup.recorder.bag import BagError, storage_files

    try:
        storage_files(args.mcap)
    except BagError as exc:
        p.error(str(exc))
    if args.screenshot and not args.save:
        p.error('--screenshot needs --save')
    if args.save is None:
        problem = viewer_obstacle()       # before reading the recording: seen at once
        if problem:
            return _no_viewer(problem)
    try:
        if args.importer:
            result = import_with_rerun(args.mcap, args.save, spawn=args.save is None)
        else:
            result = convert(args.mcap, args.save, spawn=args.save is None)
    except ViewerUnavailable as exc:
        return _no_viewer(str(exc))
    except RuntimeError as exc:
        if args.save is None and 'gRPC' in str(exc):     # the viewer went away while streaming
            return _no_viewer(f'lost the Rerun viewer: {exc}')
        raise
    target = result.rrd or 'viewer'
    print(f'{args.mcap} -> {target}: {len(result.entities)} entities, {result.samples} samples, '
          f'read {result.read_seconds:.2f} s, log {result.log_seconds:.2f} s; {result.message}')
    if args.figures is not None:
        from quad_bringup.figures import make_figures

        convergence = json.loads(Path(args.convergence).read_text()) if args.convergence else None
        figures = make_figures(args.mcap, args.figures or None, convergence=convergence)
        for name, path in figures.paths.items():
            print(f'  {name}: {path}')
        print(f'  figures: {figures.message}')
    if args.screenshot:
        when = args.screenshot_time
        if when is None:
            when = 0.7 * read_run(args.mcap).duration
        problems = screenshot(args.save, args.screenshot, sim_time=when,
                              timeline=IMPORTER_TIMELINE if args.importer else SIM_TIME)
        print(f'  screenshot: {args.screenshot}' + (f' (view problems: {problems})' if problems else ''))
    return 0 if result.success else 1


if __name__ == '__main__':
    sys.exit(main())
