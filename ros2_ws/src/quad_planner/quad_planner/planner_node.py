"""`ros2 run quad_planner planner`: the HAMT-AISL-PSO path-planning service.

Service ``plan_path`` (quad_msgs/srv/PlanPath): start, goal, algorithm (empty = hamt_aisl_pso),
seed, optional map override (obstacles given without ``override_map`` are refused with
INVALID_REQUEST, not ignored) and budget -> success, error_code (the srv constants), message,
the smoothed path (nav_msgs/Path in ``world``), raw waypoints, cost, length, clearance,
curvature, convergence curve, evaluations and planning time. Every request gets an answer;
bad input is an error code and a message, never a dead node.

Latched topics (transient-local, so late subscribers and recordings get them):
  obstacles  visualization_msgs/MarkerArray   the map being planned in
  path       nav_msgs/Path                    the last successful smoothed path

Parameters: ``default_algorithm`` and ``frame_id`` are live (checked like at start-up: an
unknown algorithm is refused listing the valid ones; a known one is taken in any letter case,
as in a request, and kept as the registry's lower-case name); ``map`` is read-only.

Planning runs in its own callback group on a multi-threaded executor, so a long plan never
blocks parameter services or other callbacks of the node.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from quad_msgs.srv import PlanPath
from quad_util.node import run_node
from quad_util.config import READ_ONLY, check_settings, setting
from quad_util.params import LiveParameters, ParameterError
from quad_util.qos import LATCHED_QOS
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from visualization_msgs.msg import Marker, MarkerArray

from .optimizers import OPTIMIZERS
from .planning import DEFAULT_ALGORITHM, PlannerOptions, plan, warm_up
from .maps import MAP_SPEC_HELP, resolve_map
from .problem import ErrorCode, Obstacle, PlanningError, PlanningProblem, available_maps

@dataclass(frozen=True)
class PlannerParameters:
    """The planner node's parameters (``ros2 param describe /planner <name>``)."""

    map: str = setting('default', f'map spec: {MAP_SPEC_HELP}; bundled maps: {", ".join(available_maps())}',
                       change=READ_ONLY)
    # Any letter case, like a request's algorithm; kept (and reported) as the registry's name.
    default_algorithm: str = setting(DEFAULT_ALGORITHM, 'algorithm used when a request leaves it empty',
                                     choices=tuple(sorted(OPTIMIZERS)), fold_case=True)
    frame_id: str = setting('world', 'frame of the published path and markers (a change re-publishes '
                            'the obstacles)')

    def __post_init__(self) -> None:
        check_settings(self)
        if not self.frame_id.strip():
            raise ValueError('frame_id must not be empty')


def obstacle_markers(problem: PlanningProblem, frame_id: str, stamp) -> MarkerArray:
    """Cylinders as CYLINDER + dome SPHERE markers, hemispheres as SPHERE markers centred on their base."""
    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers.markers.append(clear)
    for i, ob in enumerate(problem.obstacles):
        pieces = []
        if ob.kind == 'cylinder' and ob.height > 0.0:
            pieces.append((Marker.CYLINDER, ob.center[2] + 0.5 * ob.height, (2 * ob.radius, 2 * ob.radius, ob.height)))
        pieces.append((Marker.SPHERE, ob.center[2] + ob.height, (2 * ob.radius,) * 3))
        for j, (kind, z, scale) in enumerate(pieces):
            m = Marker()
            m.header.frame_id = frame_id
            m.header.stamp = stamp
            m.ns = f'obstacle/{ob.kind}'
            m.id = 2 * i + j
            m.type = kind
            m.action = Marker.ADD
            m.pose.position.x, m.pose.position.y, m.pose.position.z = float(ob.center[0]), float(ob.center[1]), float(z)
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = (float(s) for s in scale)
            m.color.r, m.color.g, m.color.b, m.color.a = (0.55, 0.55, 0.6, 0.8) if ob.kind == 'cylinder' \
                else (0.6, 0.5, 0.4, 0.8)
            markers.markers.append(m)
    return markers


def path_message(points: np.ndarray, frame_id: str, stamp) -> Path:
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    for i, p in enumerate(points):
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in p)
        # Orientation along the path tangent (yaw only), which viewers draw as heading.
        j = min(i + 1, len(points) - 1)
        d = points[j] - points[max(j - 1, 0)]
        yaw = math.atan2(d[1], d[0]) if np.hypot(d[0], d[1]) > 0 else 0.0
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
        msg.poses.append(pose)
    return msg


class PlannerNode(Node):
    def __init__(self, **kwargs):
        super().__init__('planner', **kwargs)
        self.params = LiveParameters(self, {'': PlannerParameters}, apply=self._apply)
        p = self.params['']
        try:
            self.problem = resolve_map(p.map)
        except (OSError, ValueError, PlanningError) as exc:
            raise ParameterError(f"parameter 'map' = {p.map!r}: {exc}") from None
        self.obstacles_pub = self.create_publisher(MarkerArray, 'obstacles', LATCHED_QOS)
        self.path_pub = self.create_publisher(Path, 'path', LATCHED_QOS)
        self.create_service(PlanPath, 'plan_path', self._on_plan,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.shown = self.problem   # the map the obstacles topic shows (a request may override it)
        self.obstacles_pub.publish(obstacle_markers(self.problem, p.frame_id, self.get_clock().now().to_msg()))
        # Compile the planner's kernels now (or load them from numba's cache), not in the first request.
        compile_time = warm_up()
        self.get_logger().info(f"planner ready: map '{self.problem.name}' with {len(self.problem.obstacles)} "
                               f"obstacles, default algorithm {p.default_algorithm} "
                               f"(kernels ready in {compile_time:.2f} s)")

    def _apply(self, changes) -> None:
        p = self.params['']
        for change in changes:
            if 'frame_id' in change.fields:
                self.obstacles_pub.publish(obstacle_markers(self.shown, p.frame_id,
                                                            self.get_clock().now().to_msg()))
            self.get_logger().info(', '.join(f'{f} = {getattr(p, f)!r}' for f in change.fields))

    def _problem_for(self, request: PlanPath.Request) -> tuple[PlanningProblem, bool]:
        start = [request.start.x, request.start.y, request.start.z]
        goal = [request.goal.x, request.goal.y, request.goal.z]
        if not request.override_map:
            if request.obstacles:
                # Planning in the node's map would drop them without a word: refuse instead.
                raise ValueError(f'{len(request.obstacles)} obstacle(s) given with override_map false: obstacles '
                                 'are only used with override_map true (set it to plan among them, or leave '
                                 "obstacles empty to plan in the planner's map)")
            return self.problem.replace(start=start, goal=goal), False
        obstacles = tuple(Obstacle.from_type_code(o.type, [o.center.x, o.center.y, o.center.z], o.radius, o.height)
                          for o in request.obstacles)
        bounds_min = [request.bounds_min.x, request.bounds_min.y, request.bounds_min.z]
        bounds_max = [request.bounds_max.x, request.bounds_max.y, request.bounds_max.z]
        return self.problem.replace(start=start, goal=goal, obstacles=obstacles, bounds_min=bounds_min,
                                    bounds_max=bounds_max, z_min=None, z_max=None, terrain=None,
                                    name='request override'), True

    def _on_plan(self, request: PlanPath.Request, response: PlanPath.Response):
        p = self.params['']
        algorithm = request.algorithm.strip().lower() or p.default_algorithm   # planning's own folding
        try:
            problem, override = self._problem_for(request)
            budget = {}
            if request.max_iterations:
                budget['max_iterations'] = request.max_iterations
            if request.population_size:
                budget['population_size'] = request.population_size
            result = plan(problem, algorithm, config=budget or None, seed=request.seed,
                          options=PlannerOptions(require_obstacles=override))
        except PlanningError as err:
            return self._error(response, err.code, err.message)
        except ValueError as exc:
            return self._error(response, ErrorCode.INVALID_REQUEST, str(exc))
        except Exception as exc:  # noqa: BLE001 - the service must answer whatever happened
            self.get_logger().error(f'planning failed unexpectedly: {exc!r}')
            return self._error(response, ErrorCode.INTERNAL_ERROR, f'internal error: {exc!r}')

        response.success = bool(result.success)
        response.error_code = int(result.error_code)
        response.message = result.message
        response.cost = float(result.cost)
        response.convergence = [float(c) for c in result.convergence]
        response.evaluations = int(result.nfev)
        response.planning_time = float(result.planning_time)
        if result.success:
            stamp = self.get_clock().now().to_msg()
            response.path = path_message(result.path, p.frame_id, stamp)
            response.waypoints = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in result.waypoints]
            response.length = float(result.length)
            response.min_clearance = float(result.min_clearance)
            response.max_curvature = float(result.max_curvature)
            if override:
                self.shown = problem
                self.obstacles_pub.publish(obstacle_markers(problem, p.frame_id, stamp))
            self.path_pub.publish(response.path)
        summary = f'{algorithm} seed {request.seed}: {ErrorCode(result.error_code).name} in {result.planning_time:.3f} s'
        # rclpy pins one severity per call site, hence two calls.
        if result.success:
            self.get_logger().info(f'{summary}, cost {result.cost:.4f}, length {result.length:.1f} m')
        else:
            self.get_logger().warn(f'{summary}: {result.message}')
        return response

    def _error(self, response: PlanPath.Response, code: ErrorCode, message: str):
        response.success = False
        response.error_code = int(code)
        response.message = message
        self.get_logger().warn(f'plan_path refused: {ErrorCode(code).name}: {message}')
        return response


def main(args=None):
    run_node(PlannerNode, 'planner', args, executor_factory=lambda node: MultiThreadedExecutor(num_threads=2))


if __name__ == '__main__':
    main()
