"""`ros2 run quad_planner plan_client`: call the planner's `plan_path` service from another node.

An example of using the planner from your own node:

    ros2 run quad_planner plan_client --start 100 100 20 --goal 740 720 40 --algorithm pso --seed 3

Prints the outcome (error code name, cost, length, clearance, time) and exits 0 on success,
1 when the planner answered with an error, 2 when no planner answered or for a bad option (a
number outside its range: the seed and the budgets are uint32 fields, 0..4294967295; the
coordinates and the timeout finite). ``--json FILE`` also writes the whole response (path,
waypoints, convergence) for scripts.
"""
from __future__ import annotations

import argparse
import json
import sys

import rclpy
from geometry_msgs.msg import Point
from quad_msgs.srv import PlanPath
from quad_util.cli import UINT32_MAX, integer, real
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

ERROR_NAMES = {getattr(PlanPath.Response, n): n for n in dir(PlanPath.Response)
               if n.isupper() and isinstance(getattr(PlanPath.Response, n), int)}


def parse_args(argv: list[str]) -> argparse.Namespace:
    # Every number is checked here (argparse names the option and exits 2): the uint32 fields of
    # PlanPath.Request would otherwise overflow inside rclpy's serialiser, or wrap silently.
    uint32 = 'a uint32 field of PlanPath'
    parser = argparse.ArgumentParser(prog='plan_client', description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='exit codes: 0 success; 1 the planner answered with an error; 2 no '
                                            'planner answered, or a bad option')
    parser.add_argument('--start', nargs=3, type=real(), metavar=('X', 'Y', 'Z'), default=[100.0, 100.0, 20.0],
                        help='start, m, world ENU, finite (default: the default map start)')
    parser.add_argument('--goal', nargs=3, type=real(), metavar=('X', 'Y', 'Z'), default=[740.0, 720.0, 40.0],
                        help='goal, m, world ENU, finite (default: the default map goal)')
    parser.add_argument('--algorithm', default='', help='hamt_aisl_pso (default), pso, damt_pso, aisl_pso, ga, aco')
    parser.add_argument('--seed', type=integer(0, UINT32_MAX, uint32), default=0,
                        help=f'random seed, 0..{UINT32_MAX} (same seed, same path)')
    parser.add_argument('--max-iterations', type=integer(0, UINT32_MAX, uint32), default=0,
                        help=f'budget override, 0..{UINT32_MAX} (0: paper default; the planner refuses '
                             'more than its cap)')
    parser.add_argument('--population', type=integer(0, UINT32_MAX, uint32), default=0,
                        help=f'population override, 0..{UINT32_MAX} (0: paper default; the planner refuses '
                             'more than its cap)')
    parser.add_argument('--service', default='plan_path', help='service name (default: plan_path)')
    parser.add_argument('--timeout', type=real(gt=0.0), default=60.0,
                        help='s to wait for the service and the answer, finite and > 0 (default: 60)')
    parser.add_argument('--json', metavar='FILE', help='write the full response as JSON')
    return parser.parse_args(argv)


def request_from(args: argparse.Namespace) -> PlanPath.Request:
    request = PlanPath.Request()
    request.start = Point(x=args.start[0], y=args.start[1], z=args.start[2])
    request.goal = Point(x=args.goal[0], y=args.goal[1], z=args.goal[2])
    request.algorithm = args.algorithm
    request.seed = args.seed
    request.max_iterations = args.max_iterations
    request.population_size = args.population
    return request


def response_dict(response: PlanPath.Response) -> dict:
    return {
        'success': response.success, 'error_code': response.error_code,
        'error_name': ERROR_NAMES.get(response.error_code, str(response.error_code)),
        'message': response.message, 'cost': response.cost, 'length': response.length,
        'min_clearance': response.min_clearance, 'max_curvature': response.max_curvature,
        'evaluations': response.evaluations, 'planning_time': response.planning_time,
        'convergence': list(response.convergence),
        'waypoints': [[p.x, p.y, p.z] for p in response.waypoints],
        'path': [[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z] for ps in response.path.poses],
    }


def main(args=None):
    argv = rclpy.utilities.remove_ros_args(sys.argv if args is None else args)[1:]
    options = parse_args(argv)
    rclpy.init(args=args)
    node = Node('plan_client')
    code = 0
    try:
        client = node.create_client(PlanPath, options.service)
        if not client.wait_for_service(timeout_sec=options.timeout):
            print(f"no '{options.service}' service after {options.timeout:g} s: is `ros2 run quad_planner "
                  "planner` running on this ROS_DOMAIN_ID?", file=sys.stderr)
            return 2
        future = client.call_async(request_from(options))
        rclpy.spin_until_future_complete(node, future, timeout_sec=options.timeout)
        if not future.done():
            print(f'no answer within {options.timeout:g} s', file=sys.stderr)
            return 2
        result = response_dict(future.result())
        if result['success']:
            print(f"SUCCESS: cost {result['cost']:.4f}, length {result['length']:.1f} m, min clearance "
                  f"{result['min_clearance']:.1f} m, max curvature {result['max_curvature']:.4f} 1/m, "
                  f"{result['evaluations']} evaluations in {result['planning_time']:.3f} s")
        else:
            print(f"{result['error_name']}: {result['message']}", file=sys.stderr)
            code = 1
        if options.json:
            with open(options.json, 'w', encoding='utf-8') as fh:
                json.dump(result, fh, indent=1)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
