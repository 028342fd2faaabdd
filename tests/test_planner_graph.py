"""The planner service answers another process, including every kind of bad request."""
from __future__ import annotations

import math
import subprocess

import pytest
from quad_bringup.waiting import spin_until, wait_for

DEFAULT_START = (100.0, 100.0, 20.0)
DEFAULT_GOAL = (740.0, 720.0, 40.0)


@pytest.fixture
def planner(launch, rclpy_node):
    from quad_msgs.srv import PlanPath

    process = launch('quad_planner', 'planner')
    client = rclpy_node.create_client(PlanPath, 'plan_path')
    assert client.wait_for_service(timeout_sec=30.0), process.log_tail()
    return process, client


def request(start=DEFAULT_START, goal=DEFAULT_GOAL, algorithm='', seed=0, **fields):
    from geometry_msgs.msg import Point
    from quad_msgs.srv import PlanPath

    r = PlanPath.Request(start=Point(x=start[0], y=start[1], z=start[2]),
                         goal=Point(x=goal[0], y=goal[1], z=goal[2]), algorithm=algorithm, seed=seed)
    for key, value in fields.items():
        setattr(r, key, value)
    return r


def call(node, client, req, timeout=60.0):
    future = client.call_async(req)
    spin_until(node.executor, future.done, timeout, what='the plan_path answer')
    return future.result()


def test_plan_path_returns_a_smoothed_collision_free_path(planner, rclpy_node):
    from quad_msgs.srv import PlanPath

    _, client = planner
    answer = call(rclpy_node, client, request(seed=4))
    assert answer.success, answer.message
    assert answer.error_code == PlanPath.Response.SUCCESS
    assert answer.path.header.frame_id == 'world' and len(answer.path.poses) == 200
    first, last = answer.path.poses[0].pose.position, answer.path.poses[-1].pose.position
    assert (first.x, first.y, first.z) == pytest.approx(DEFAULT_START)
    assert (last.x, last.y, last.z) == pytest.approx(DEFAULT_GOAL)
    assert len(answer.waypoints) == 12
    assert answer.min_clearance > 0.0 and answer.length >= math.dist(DEFAULT_START, DEFAULT_GOAL)
    assert len(answer.convergence) == 50 and answer.evaluations > 0 and answer.planning_time > 0.0
    assert list(answer.convergence) == sorted(answer.convergence, reverse=True)
    again = call(rclpy_node, client, request(seed=4))
    assert [(p.x, p.y, p.z) for p in again.waypoints] == [(p.x, p.y, p.z) for p in answer.waypoints]


def _obstacle(kind, center, radius, height=0.0):
    from geometry_msgs.msg import Point
    from quad_msgs.msg import Obstacle
    return Obstacle(type=kind, center=Point(x=center[0], y=center[1], z=center[2]), radius=radius, height=height)


def bad_requests():
    from geometry_msgs.msg import Point
    from quad_msgs.msg import Obstacle
    from quad_msgs.srv import PlanPath as P

    R = P.Response
    box = dict(bounds_min=Point(x=0.0, y=0.0, z=0.0), bounds_max=Point(x=100.0, y=100.0, z=50.0))
    return [
        ('start inside an obstacle', request(start=(382.0, 312.0, 20.0)), R.START_OCCUPIED),
        ('goal inside an obstacle', request(goal=(382.0, 312.0, 20.0)), R.GOAL_OCCUPIED),
        ('start out of bounds', request(start=(-50.0, 100.0, 20.0)), R.START_OUT_OF_BOUNDS),
        ('goal out of bounds', request(goal=(740.0, 720.0, 900.0)), R.GOAL_OUT_OF_BOUNDS),
        ('start equals goal', request(goal=DEFAULT_START), R.INVALID_REQUEST),
        ('NaN', request(start=(math.nan, 100.0, 20.0)), R.INVALID_REQUEST),
        ('unknown algorithm', request(algorithm='dijkstra'), R.UNKNOWN_ALGORITHM),
        ('budget beyond the cap', request(max_iterations=10**6), R.BUDGET_EXCEEDED),
        ('empty map override', request(start=(10.0, 10.0, 10.0), goal=(90.0, 90.0, 20.0), override_map=True,
                                       **box), R.EMPTY_MAP),
        ('unknown obstacle type', request(start=(10.0, 10.0, 10.0), goal=(90.0, 90.0, 20.0), override_map=True,
                                          obstacles=[_obstacle(7, (50.0, 50.0, 0.0), 10.0)], **box),
         R.INVALID_REQUEST),
        ('obstacles without override_map', request(obstacles=[_obstacle(Obstacle.CYLINDER, (50.0, 50.0, 0.0), 10.0,
                                                                    30.0)]), R.INVALID_REQUEST),
        ('override with a real obstacle', request(start=(10.0, 10.0, 10.0), goal=(90.0, 90.0, 20.0),
                                                  override_map=True, obstacles=[
                                                      _obstacle(Obstacle.CYLINDER, (50.0, 50.0, 0.0), 10.0, 30.0)],
                                                  **box), R.SUCCESS),
    ]


def test_every_bad_request_gets_its_code_and_the_node_stays_up(planner, rclpy_node):
    process, client = planner
    for what, req, code in bad_requests():
        answer = call(rclpy_node, client, req)
        assert answer.error_code == code, f'{what}: {answer.error_code} {answer.message!r}'
        assert answer.success == (code == 0), what
        assert answer.message, f'{what}: an error without a message'
        assert process.alive(), f'planner died on {what}:\n{process.log_tail()}'
    assert call(rclpy_node, client, request(seed=1)).success


def test_obstacles_without_override_map_are_refused_not_ignored(planner, rclpy_node):
    """Obstacles in a request with override_map false were dropped without a word (the plan was
    in the node's map): now INVALID_REQUEST saying where obstacles count."""
    from geometry_msgs.msg import Point
    from quad_msgs.msg import Obstacle
    from quad_msgs.srv import PlanPath

    _, client = planner
    wall = [_obstacle(Obstacle.CYLINDER, (50.0, 50.0, 0.0), 10.0, 30.0)]
    answer = call(rclpy_node, client, request(start=(10.0, 10.0, 10.0), goal=(90.0, 90.0, 20.0), obstacles=wall))
    assert (answer.success, answer.error_code) == (False, PlanPath.Response.INVALID_REQUEST), answer.message
    assert 'obstacles are only used with override_map true' in answer.message
    # The same obstacles with override_map true are planned around.
    box = dict(bounds_min=Point(x=0.0, y=0.0, z=0.0), bounds_max=Point(x=100.0, y=100.0, z=50.0))
    answer = call(rclpy_node, client, request(start=(10.0, 10.0, 10.0), goal=(90.0, 90.0, 20.0), obstacles=wall,
                                              override_map=True, **box))
    assert answer.success, answer.message


def test_latched_obstacles_and_path_reach_a_late_subscriber(planner, rclpy_node):
    from nav_msgs.msg import Path
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    _, client = planner
    assert call(rclpy_node, client, request(seed=2)).success
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = {}
    rclpy_node.create_subscription(MarkerArray, 'obstacles', lambda m: got.setdefault('obstacles', m), latched)
    rclpy_node.create_subscription(Path, 'path', lambda m: got.setdefault('path', m), latched)
    spin_until(rclpy_node.executor, lambda: len(got) == 2, 30.0, what='latched obstacles and path')
    assert len(got['path'].poses) == 200
    assert len(got['obstacles'].markers) > 24  # DELETEALL + a marker per hemisphere, two per dome-cylinder


def test_plan_client_calls_the_service_from_another_process(planner, ros_env, tmp_path):
    out = tmp_path / 'plan.json'
    result = subprocess.run(['ros2', 'run', 'quad_planner', 'plan_client', '--algorithm', 'pso', '--seed', '3',
                             '--json', str(out)], capture_output=True, text=True, env=ros_env, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith('SUCCESS: cost ')
    assert '"path"' in out.read_text()
    bad = subprocess.run(['ros2', 'run', 'quad_planner', 'plan_client', '--algorithm', 'nope'],
                         capture_output=True, text=True, env=ros_env, timeout=120)
    assert bad.returncode != 0 and 'UNKNOWN_ALGORITHM' in bad.stderr


def test_plan_client_refuses_numbers_outside_their_fields(planner, ros_env):
    """The seed and the budgets are uint32 fields of PlanPath.Request, the coordinates and the timeout
    must be finite: anything else is an argparse error naming the option and its range (exit 2),
    before any call; not rclpy's OverflowError traceback, nor a seed silently wrapped to 0."""
    process, _ = planner
    quick = ['--algorithm', 'pso', '--max-iterations', '2', '--population', '4']
    uint32 = 'allowed 0..4294967295 (a uint32 field of PlanPath)'
    cases = [(['--seed', '-1'], '--seed', uint32), (['--seed', '4294967296'], '--seed', uint32),
             (['--max-iterations', '-5'], '--max-iterations', uint32),
             (['--population', '4294967296'], '--population', uint32),
             (['--seed', '1.5'], '--seed', 'expected an integer in 0..4294967295'),
             (['--start', 'nan', '100', '20'], '--start', 'not a finite number'),
             (['--goal', '740', 'inf', '40'], '--goal', 'not a finite number'),
             (['--timeout', '0'], '--timeout', 'allowed > 0'), (['--timeout', 'nan'], '--timeout', 'not a finite number')]
    for extra, option, why in cases:
        done = subprocess.run(['ros2', 'run', 'quad_planner', 'plan_client', *quick, *extra], capture_output=True,
                              text=True, env=ros_env, timeout=120)
        assert done.returncode == 2, (extra, done.returncode, done.stdout, done.stderr)
        assert f'plan_client: error: argument {option}: ' in done.stderr and why in done.stderr, (extra, done.stderr)
        assert 'Traceback' not in done.stderr, extra
    assert 'pso seed' not in process.log_tail(200), 'a refused option still reached the planner'
    # The top of the range is a request like any other, its seed unchanged (a tiny budget may
    # find no valid path: exit 1 is an answer too).
    edge = subprocess.run(['ros2', 'run', 'quad_planner', 'plan_client', *quick, '--seed', '4294967295'],
                          capture_output=True, text=True, env=ros_env, timeout=120)
    assert edge.returncode in (0, 1) and 'Traceback' not in edge.stderr, edge.stderr
    wait_for(lambda: 'pso seed 4294967295: ' in process.log_tail(200), 10.0, what="the planner's log of the request")


def test_a_long_plan_does_not_block_parameter_calls(planner, rclpy_node):
    from rcl_interfaces.srv import ListParameters

    _, client = planner
    params = rclpy_node.create_client(ListParameters, '/planner/list_parameters')
    assert params.wait_for_service(timeout_sec=20.0)
    future = client.call_async(request(seed=5, max_iterations=400, population_size=400))
    answer = call(rclpy_node, params, ListParameters.Request(), timeout=10.0)
    assert 'map' in answer.result.names
    assert not future.done(), 'the long plan should still be running while parameters answer'
    spin_until(rclpy_node.executor, future.done, 180.0, what='the long plan')
    assert future.result().success


def test_map_parameter_takes_every_map_spec(launch, rclpy_node):
    """A generated held-out map by spec: the node plans on the same map this process resolves."""
    from quad_msgs.srv import PlanPath
    from quad_planner.maps import resolve_map

    spec = 'generated/test/0'
    problem = resolve_map(spec)
    process = launch('quad_planner', 'planner', '--ros-args', '-p', f'map:={spec}')
    client = rclpy_node.create_client(PlanPath, 'plan_path')
    assert client.wait_for_service(timeout_sec=30.0), process.log_tail()
    answer = call(rclpy_node, client, request(start=tuple(problem.start), goal=tuple(problem.goal), seed=1))
    assert answer.success, answer.message
    assert f"map '{spec}' with {len(problem.obstacles)} obstacles" in process.log_tail(40)
    # A point inside the map's first obstacle is occupied there (and only there).
    inside = problem.obstacles[0].center + [0.0, 0.0, problem.z_min]
    assert call(rclpy_node, client, request(start=tuple(inside), goal=tuple(problem.goal))).error_code == \
        PlanPath.Response.START_OCCUPIED


def test_unknown_map_spec_fails_at_start_naming_it(launch):
    planner = launch('quad_planner', 'planner', '--ros-args', '-p', 'map:=generated/train/999')
    wait_for(lambda: planner.poll() is not None, 30.0, what='the planner to refuse its map')
    assert planner.poll() != 0
    assert "parameter 'map' = 'generated/train/999'" in planner.log_tail() and 'out of range' in planner.log_tail()


def test_a_map_path_that_is_no_map_file_fails_at_start_saying_what_it_is(launch, tmp_path):
    """`-p map:=/tmp` once said "map file '/tmp' not found" of a directory that exists."""
    noise = tmp_path / 'noise.yaml'
    noise.write_bytes(bytes(range(128, 256)))
    for spec, said in ((str(tmp_path), 'is a directory, not a scenario YAML file'),
                       (str(noise), 'is not a valid map: not UTF-8 text')):
        planner = launch('quad_planner', 'planner', '--ros-args', '-p', f'map:={spec}')
        wait_for(lambda: planner.poll() is not None, 30.0, what='the planner to refuse its map')
        assert planner.poll() != 0
        assert f"parameter 'map' = {spec!r}: map file {spec!r} {said}" in planner.log_tail(), planner.log_tail()


def test_default_algorithm_takes_any_letter_case_like_a_request_and_keeps_the_registry_name(launch, rclpy_node):
    """A request's algorithm was taken in any case, `ros2 param set /planner default_algorithm PSO`
    refused: both take it now, and the parameter keeps (and reports) 'pso'."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
    from quad_msgs.srv import PlanPath

    process = launch('quad_planner', 'planner', '--ros-args', '-p', 'default_algorithm:=PSO')
    plan_client = rclpy_node.create_client(PlanPath, 'plan_path')
    assert plan_client.wait_for_service(timeout_sec=30.0), process.log_tail()
    get, put, describe = (rclpy_node.create_client(kind, f'/planner/{name}') for kind, name in (
        (GetParameters, 'get_parameters'), (SetParameters, 'set_parameters'), (DescribeParameters, 'describe_parameters')))
    for client in (get, put, describe):
        assert client.wait_for_service(timeout_sec=20.0)

    def current() -> str:
        return call(rclpy_node, get, GetParameters.Request(names=['default_algorithm'])).values[0].string_value

    def set_to(text: str):
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)
        request = SetParameters.Request(parameters=[Parameter(name='default_algorithm', value=value)])
        return call(rclpy_node, put, request).results[0]

    assert current() == 'pso', 'a start-up override keeps the registry name'
    assert 'default algorithm pso' in process.log_tail(40)
    result = set_to('GA')
    assert result.successful, result.reason
    assert current() == 'ga'
    result = set_to(' Hamt_AISL_PSO ')
    assert result.successful and current() == 'hamt_aisl_pso', result.reason
    result = set_to('dijkstra')
    assert not result.successful and current() == 'hamt_aisl_pso'
    assert "default_algorithm = 'dijkstra' is invalid: allowed values are one of 'aco', 'aisl_pso'" in result.reason
    (described,) = call(rclpy_node, describe, DescribeParameters.Request(names=['default_algorithm'])).descriptors
    assert 'any letter case' in described.additional_constraints
    # Requests the same way: 'PSO' plans with pso, an empty one with the default, each logged by its name.
    assert set_to('Ga').successful
    quick = dict(max_iterations=2, population_size=4)
    for algorithm, seed, logged in (('PSO', 11, 'pso seed 11: '), ('', 12, 'ga seed 12: ')):
        answer = call(rclpy_node, plan_client, request(algorithm=algorithm, seed=seed, **quick))
        assert answer.error_code != PlanPath.Response.UNKNOWN_ALGORITHM, answer.message
        wait_for(lambda: logged in process.log_tail(60), 10.0, what=f'the log line {logged!r}')
