"""Fuzzing every service and the parameters of the real nodes (issue #15): non-finite, huge,
empty and inconsistent requests, and `ros2 param set`-style sets (rcl_interfaces SetParameters)
with wrong types and values. Pass: every request is answered, what must be refused is refused
with a reason, the node stays up and still does its job afterwards. Derandomised hypothesis:
the same cases every run; the classes and counts are printed (run with -s).
"""
from __future__ import annotations

import math
from collections import Counter

import pytest
from quad_bringup.waiting import spin_until

hypothesis = pytest.importorskip('hypothesis')
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FUZZ = settings(derandomize=True, database=None, deadline=None, max_examples=40,
                phases=(Phase.explicit, Phase.generate), suppress_health_check=list(HealthCheck))
NUMBERS = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -1.0]),
                    st.floats(allow_nan=True, allow_infinity=True))


def call(node, client, request, timeout: float = 30.0):
    future = client.call_async(request)
    spin_until(node.executor, future.done, timeout, what=f'the answer of {client.srv_name}')
    return future.result()


def client_for(node, srv_type, name: str):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=30.0), f'service {name} did not appear'
    return client


def _print(title: str, counts: Counter) -> None:
    print(f'\n{title}')
    for name in sorted(counts):
        print(f'  {name:<40} {counts[name]:>5}')


# --- the plant's services ------------------------------------------------------------------------

def test_plant_services_answer_everything(launch, rclpy_node):
    from quad_msgs.srv import InjectDisturbance, ResetSim
    from std_srvs.srv import Trigger

    plant = launch('quad_sim', 'plant', '--ros-args', '-p', 'initial_position:=[0.0, 0.0, 2.0]',
                   '-p', 'autostart:=false')
    reset = client_for(rclpy_node, ResetSim, 'reset')
    inject = client_for(rclpy_node, InjectDisturbance, 'inject_disturbance')
    start = client_for(rclpy_node, Trigger, 'start')
    counts = Counter()

    @FUZZ
    @given(st.tuples(NUMBERS, NUMBERS, NUMBERS, NUMBERS), st.booleans())
    def resets(values, clear):
        request = ResetSim.Request(yaw=values[3], clear_disturbances=clear)
        request.position.x, request.position.y, request.position.z = values[:3]
        answer = call(rclpy_node, reset, request)
        finite = all(math.isfinite(v) for v in values)
        counts[f'reset {"finite" if finite else "non-finite"} -> {answer.success}'] += 1
        assert answer.message
        if not finite:
            assert not answer.success and 'finite' in answer.message

    @FUZZ
    @given(st.lists(NUMBERS, min_size=8, max_size=8))
    def pulses(values):
        request = InjectDisturbance.Request()
        p = request.pulse
        p.start, p.duration = values[:2]
        p.force.x, p.force.y, p.force.z = values[2:5]
        p.torque.x, p.torque.y, p.torque.z = values[5:]
        answer = call(rclpy_node, inject, request)
        valid = all(math.isfinite(v) for v in values) and values[1] > 0.0
        counts[f'inject {"valid" if valid else "invalid"} -> {answer.success}'] += 1
        assert answer.message
        if not valid:
            assert not answer.success, answer.message

    resets()
    pulses()
    for _ in range(3):
        assert call(rclpy_node, start, Trigger.Request()).success
        counts['start -> True'] += 1
    _print('plant services', counts)
    assert plant.alive(), plant.log_tail()
    request = ResetSim.Request()
    request.position.z = 1.0
    assert call(rclpy_node, reset, request).success       # still answering, and working


# --- the planner's service ------------------------------------------------------------------------

def plan_requests():
    from geometry_msgs.msg import Point
    from quad_msgs.msg import Obstacle
    from quad_msgs.srv import PlanPath

    inside = st.floats(-100.0, 1000.0)
    coordinate = st.one_of(inside, inside, inside, NUMBERS)       # mostly plannable numbers

    def point(values):
        return Point(x=values[0], y=values[1], z=values[2])

    points = st.tuples(coordinate, coordinate, coordinate).map(point)
    obstacle = st.builds(lambda t, c, r, h: Obstacle(type=t, center=c, radius=r, height=h),
                         st.integers(0, 255), points, NUMBERS, NUMBERS)

    def build(args):
        (start, goal, algorithm, seed, override, obstacles, low, high, iterations, population) = args
        return PlanPath.Request(start=start, goal=goal, algorithm=algorithm, seed=seed, override_map=override,
                                obstacles=obstacles, bounds_min=low, bounds_max=high,
                                max_iterations=iterations, population_size=population)

    budget = st.one_of(st.just(0), st.integers(1, 3), st.integers(1, 3), st.integers(10**6, 2**32 - 1))
    return st.tuples(points, points,
                     st.one_of(*[st.sampled_from(['', 'pso', 'ga', 'aco', 'damt_pso', 'aisl_pso', 'hamt_aisl_pso'])] * 4,
                               st.text(max_size=20)),
                     st.integers(0, 2**32 - 1), st.booleans(),
                     # Half without obstacles: with override_map false that is the only plannable request.
                     st.one_of(st.just([]), st.lists(obstacle, min_size=1, max_size=20)),
                     points, points, budget, st.one_of(st.just(0), st.integers(2, 6), st.integers(10**6, 2**32 - 1))
                     ).map(build)


def test_planner_answers_every_request(launch, rclpy_node):
    from quad_msgs.srv import PlanPath

    planner = launch('quad_planner', 'planner')
    client = client_for(rclpy_node, PlanPath, 'plan_path')
    codes = {v: k for k, v in vars(PlanPath.Response).items() if k.isupper() and isinstance(v, int)}
    counts = Counter()

    @FUZZ
    @given(plan_requests())
    def plans(request):
        if request.max_iterations == 0 or request.population_size == 0:
            # Keep an accepted request quick: the paper's default budget is the slow case.
            request.max_iterations = request.max_iterations or 2
            request.population_size = request.population_size or 4
        answer = call(rclpy_node, client, request, timeout=60.0)
        counts[codes.get(answer.error_code, f'code {answer.error_code}')] += 1
        assert answer.error_code in codes, answer
        assert answer.success == (answer.error_code == PlanPath.Response.SUCCESS)
        assert answer.success or answer.message
        coordinates = [request.start.x, request.start.y, request.start.z, request.goal.x, request.goal.y,
                       request.goal.z]
        if not all(math.isfinite(v) for v in coordinates):
            # The algorithm and the budget are checked first; the request never plans.
            assert codes[answer.error_code] in ('INVALID_REQUEST', 'UNKNOWN_ALGORITHM', 'BUDGET_EXCEEDED'), \
                answer.message
        assert codes[answer.error_code] != 'INTERNAL_ERROR', answer.message
        if request.obstacles and not request.override_map:
            # Obstacles count only with override_map: refused, never silently ignored.
            assert codes[answer.error_code] == 'INVALID_REQUEST' and 'override_map' in answer.message, answer.message

    plans()
    _print('planner plan_path error codes', counts)
    assert planner.alive(), planner.log_tail()
    from geometry_msgs.msg import Point
    good = PlanPath.Request(start=Point(x=100.0, y=100.0, z=20.0), goal=Point(x=740.0, y=720.0, z=40.0), seed=1)
    assert call(rclpy_node, client, good).success


# --- parameters of every node, as `ros2 param set` sends them -------------------------------------

def _wrong_values(descriptor, current):
    """(class, ParameterValue) pairs every one of which the node must refuse."""
    from rcl_interfaces.msg import ParameterType, ParameterValue

    kind = current.type
    others = {
        ParameterType.PARAMETER_BOOL: ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True),
        ParameterType.PARAMETER_INTEGER: ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=-7),
        ParameterType.PARAMETER_DOUBLE: ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.5),
        ParameterType.PARAMETER_STRING: ParameterValue(type=ParameterType.PARAMETER_STRING, string_value='fuzz'),
        ParameterType.PARAMETER_DOUBLE_ARRAY: ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                             double_array_value=[1.0, 2.0]),
        ParameterType.PARAMETER_STRING_ARRAY: ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY,
                                                             string_array_value=['a']),
        ParameterType.PARAMETER_BYTE_ARRAY: ParameterValue(type=ParameterType.PARAMETER_BYTE_ARRAY,
                                                           byte_array_value=[b'\x01']),
    }
    names = {v: k.replace('PARAMETER_', '').lower() for k, v in vars(ParameterType).items() if k.startswith('PARAMETER_')}
    cases = [(f'wrong type ({names[t]} for {names[kind]})', v) for t, v in others.items() if t != kind]
    if kind == ParameterType.PARAMETER_DOUBLE:
        for value in (math.nan, math.inf, -math.inf):
            cases.append(('non-finite', ParameterValue(type=kind, double_value=value)))
        for r in descriptor.floating_point_range:
            if math.isfinite(r.to_value):
                cases.append(('above range', ParameterValue(type=kind, double_value=r.to_value * 10 + 1e9)))
            if math.isfinite(r.from_value):
                cases.append(('below range', ParameterValue(type=kind, double_value=r.from_value - 1e9)))
    if kind == ParameterType.PARAMETER_DOUBLE_ARRAY:
        cases.append(('non-finite element', ParameterValue(type=kind, double_array_value=[0.0, math.nan, 0.0])))
    if kind == ParameterType.PARAMETER_STRING and descriptor.additional_constraints.startswith('one of'):
        cases.append(('not a choice', ParameterValue(type=kind, string_value='no-such-choice')))
    return cases


@pytest.mark.parametrize('node_name', ['plant', 'controller', 'planner', 'recorder'])
def test_parameter_sets_with_wrong_types_and_values_are_refused(node_name, launch, processes, rclpy_node, tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
    from quad_bringup.recorder.node import recorder_command

    if node_name == 'recorder':
        node = processes('recorder', recorder_command(tmp_path / 'params'))
    else:
        package = {'plant': 'quad_sim', 'controller': 'quad_control', 'planner': 'quad_planner'}[node_name]
        node = launch(package, node_name)
    prefix = f'/{node_name}/'
    listing = call(rclpy_node, client_for(rclpy_node, ListParameters, prefix + 'list_parameters'),
                   ListParameters.Request()).result.names
    names = [n for n in listing if n != 'use_sim_time'] + ['use_sim_time']
    describe = call(rclpy_node, client_for(rclpy_node, DescribeParameters, prefix + 'describe_parameters'),
                    DescribeParameters.Request(names=names)).descriptors
    get = client_for(rclpy_node, GetParameters, prefix + 'get_parameters')
    before = call(rclpy_node, get, GetParameters.Request(names=names)).values
    set_client = client_for(rclpy_node, SetParameters, prefix + 'set_parameters')
    counts = Counter()
    requests = []
    for name, descriptor, value in zip(names, describe, before):
        for what, wrong in _wrong_values(descriptor, value):
            requests.append((what, Parameter(name=name, value=wrong)))
    requests.append(('undeclared name', Parameter(name='no.such.parameter', value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=1.0))))
    for what, parameter in requests:
        (result,) = call(rclpy_node, set_client, SetParameters.Request(parameters=[parameter])).results
        counts[f'{what}: {"accepted" if result.successful else "refused"}'] += 1
        assert not result.successful, f'{node_name} accepted {what} for {parameter.name}'
        assert result.reason, f'{node_name} refused {what} for {parameter.name} without a reason'
    after = call(rclpy_node, get, GetParameters.Request(names=names)).values
    _print(f'{node_name} parameter sets ({len(names)} parameters)', counts)
    assert node.alive(), node.log_tail()
    assert [_plain(v) for v in after] == [_plain(v) for v in before]


def _plain(value):
    """A ParameterValue as comparable Python (NaN-free: every refused set left these)."""
    return (value.type, value.bool_value, value.integer_value, value.double_value, value.string_value,
            list(value.double_array_value), list(value.integer_array_value), list(value.string_array_value),
            list(value.bool_array_value), list(value.byte_array_value))
