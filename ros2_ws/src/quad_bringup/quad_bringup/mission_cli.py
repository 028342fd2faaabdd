"""`ros2 run quad_bringup mission`: run the quadstack graph on a scenario, record every topic to
MCAP, and summarise the flight.

Starts plant, controller, recorder (and, for a planned mission, the planner) as separate
processes with `ros2 run` semantics on a ROS_DOMAIN_ID of its own, flies the scenario in
lockstep to its end in simulated time, stops every process and prints planning cost/length/time,
tracking MAE and maximum error per axis, simulated and wall time and the real-time factor. Each
flight's folder holds bag/ (the rosbag2 bag: metadata.yaml + MCAP), run.rrd (Rerun), the figures (PNG), metrics.json and the node
logs; summary.json collects the numbers.

Open the results with `rerun <folder>/run.rrd` (3D scene and time series on simulated time).
The raw MCAP opens in Rerun's own importer with the shipped layout:
`ros2 run quad_bringup replay <folder>/bag --importer --save run_mcap.rrd && rerun run_mcap.rrd`;
`ros2 bag info <folder>/bag` (a real rosbag2) describes the bag.

Exit codes: 0 every flight finished without a crash; 1 a flight failed or crashed; 2 an invalid
scenario or option (a number outside its range: nothing is started or created); 130 Ctrl-C.
"""
import argparse
import sys
import time
from pathlib import Path

from quad_bringup import scenario as scenarios
from quad_bringup.launch import MAX_DOMAIN_ID
from quad_util.cli import UINT32_MAX, integer, real


def build_parser() -> argparse.ArgumentParser:
    bundled = scenarios.available_scenarios()
    parser = argparse.ArgumentParser(prog='mission', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--scenario', default='planned_mission',
                        help=f"bundled scenario ({', '.join(bundled)}) or a scenario YAML path "
                             '(format: quad_bringup/scenario.py); default: planned_mission')
    parser.add_argument('--controller', default=None, choices=['pid', 'lqr', 'ladrc', 'all'],
                        help="flight controller; 'all' flies pid, lqr and ladrc in turn and prints a "
                             "Table-4-style comparison (default: the scenario's, ladrc)")
    parser.add_argument('--seed', type=integer(0, UINT32_MAX, 'the uint32 seed of PlanPath'), default=None,
                        help=f"planner seed for a planned mission, 0..{UINT32_MAX} (default: the scenario's); "
                             'same seed, same path')
    parser.add_argument('--duration', type=real(gt=0.0), default=None,
                        help='simulated seconds to fly, finite and > 0 (default: the whole reference)')
    parser.add_argument('--output', type=Path, default=None,
                        help='output folder (default: runs/<scenario>-<date-time> in the current directory); never '
                             'silently overwritten')
    parser.add_argument('--force', action='store_true', help='replace an existing output folder')
    parser.add_argument('--domain-id', type=integer(0, MAX_DOMAIN_ID, "ROS 2's valid domain IDs on Linux"),
                        default=None,
                        help=f'ROS_DOMAIN_ID to use, 0..{MAX_DOMAIN_ID} (the valid range on Linux; default: a free '
                             'one leased for this run)')
    parser.add_argument('--vehicles', type=integer(1), default=None, metavar='N',
                        help='fly N >= 1 vehicles uav1..uavN together in one world (quad_sim world: one clock, '
                             'lockstep), one controller each, one recording; a planned mission plans a path '
                             'per vehicle (seeds seed+0..N-1), a spiral is flown side by side. A scenario '
                             "may list its vehicles instead (vehicles: in quad_bringup/scenario.py)")
    parser.add_argument('--departure-spacing', type=real(ge=0.0), default=0.0, metavar='S',
                        help='with --vehicles on a planned mission: vehicle i hovers at its start until '
                             'i*S s of simulated time, then its path starts; finite, >= 0 (default 0: all at once)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        from quad_bringup import mission
        scenario = scenarios.load(args.scenario)
        if args.vehicles is not None:
            scenario = scenarios.numbered_vehicles(scenario, args.vehicles, args.departure_spacing)
        elif args.departure_spacing:
            raise scenarios.ScenarioError('--departure-spacing needs --vehicles N')
        if scenario.vehicles and args.controller == 'all':
            raise scenarios.ScenarioError("--controller all flies one vehicle per controller in turn; with "
                                          'several vehicles give each its controller (vehicles: in the scenario)')
        if scenario.vehicles and args.controller:
            scenario = scenarios.with_controller(scenario, args.controller)
        controllers = ['pid', 'lqr', 'ladrc'] if args.controller == 'all' else [args.controller or scenario.controller]
        output = args.output or Path('runs') / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
        mission.prepare_output(output, args.force)
        flying = (', '.join(controllers) if not scenario.vehicles else
                  f'{len(scenario.vehicles)} vehicles (' + ', '.join(f'{v.name}: {v.controller}' for v in scenario.vehicles)
                  + ')')
        print(f'quadstack: {scenario.name} with {flying} -> {output}', flush=True)
        results = mission.run(scenario, controllers, output, seed=args.seed, duration=args.duration,
                              domain_id=args.domain_id, progress=not args.no_progress)
    except scenarios.ScenarioError as exc:
        print(f'mission: invalid scenario: {exc}', file=sys.stderr)
        return 2
    except mission.Interrupted as exc:
        print(f'\nmission: {exc}; every node was stopped and the recording finalised', file=sys.stderr)
        return 130
    except mission.MissionError as exc:
        print(f'\nmission: FAILED: {exc}', file=sys.stderr)
        return 1
    print(mission.summary_text(scenario, results))
    return 0 if all(not r.crashed for r in results) else 1


if __name__ == '__main__':
    sys.exit(main())
