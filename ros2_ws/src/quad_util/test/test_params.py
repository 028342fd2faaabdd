"""quad_util.params: config dataclasses as ROS parameters of a real rclpy node in this process.

What the node answers to `ros2 param set` is what rclpy's parameter service gets from
node.set_parameters (the graph tests drive the service itself).
"""
import math
from dataclasses import dataclass

import pytest
import rclpy
from rclpy.parameter import Parameter

from quad_util.config import READ_ONLY, check_settings, setting
from quad_util.params import LiveParameters, ParameterError, descriptor


@dataclass(frozen=True)
class Gains:
    kp: float = setting(2.0, 'gain', '1/s', gt=0.0)
    ki: float = setting(0.5, 'integral gain', ge=0.0, le=10.0)
    low: float = setting(0.0, 'lower limit')
    high: float = setting(1.0, 'upper limit')

    def __post_init__(self):
        check_settings(self)
        if not self.low < self.high:
            raise ValueError(f'need low < high, got {self.low!r} and {self.high!r}')


@dataclass(frozen=True)
class Node:
    law: str = setting('pid', 'control law', choices=('pid', 'lqr'))
    rate_hz: float = setting(250.0, 'rate', 'Hz', ge=1.0, le=5000.0, change=READ_ONLY)
    steps: int = setting(3, 'steps', ge=1, le=10)
    topics: tuple = setting((), 'topics', items=str)

    def __post_init__(self):
        check_settings(self)


@pytest.fixture
def context():
    from quad_bringup.launch import DomainLease   # a domain of its own, like every graph test

    with DomainLease() as lease:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        yield context
        rclpy.try_shutdown(context=context)


def make(context, overrides=(), **hooks):
    node = rclpy.create_node('params_test', context=context, parameter_overrides=list(overrides),
                             start_parameter_services=False)
    return node, LiveParameters(node, {'': Node, 'pid': Gains}, **hooks)


def test_descriptors_show_range_choices_and_read_only():
    d = descriptor(Gains.__dataclass_fields__['kp'].metadata['setting'], 2.0)
    assert d.description == 'gain [1/s]'
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, math.inf)
    assert d.additional_constraints == '> 0.0' and not d.read_only
    d = descriptor(Node.__dataclass_fields__['steps'].metadata['setting'], 3)
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 10)
    d = descriptor(Node.__dataclass_fields__['law'].metadata['setting'], 'pid')
    assert d.additional_constraints == 'one of: pid, lqr'
    assert descriptor(Node.__dataclass_fields__['rate_hz'].metadata['setting'], 250.0).read_only


def test_declared_values_and_groups(context):
    node, params = make(context, [Parameter('pid.kp', value=4.0), Parameter('topics', value=['/a', '/b'])])
    assert params['pid'] == Gains(kp=4.0)
    assert params[''].topics == ('/a', '/b')
    assert node.describe_parameter('rate_hz').read_only
    node.destroy_node()


@pytest.mark.parametrize('name, value', [
    ('pid.kp', -5.0),       # outside the descriptor's range: rclpy's own reason
    ('pid.kp', 0.0),        # inside [0, inf] but not > 0: the setting's check
    ('law', 'mpc'),         # not a choice
    ('pid.low', 2.0),       # a cross-field rule of the dataclass
])
def test_a_refused_set_says_what_a_start_up_failure_says(context, name, value):
    node, _ = make(context)
    (result,) = node.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    with pytest.raises(ParameterError) as startup:
        make(context, [Parameter(name, value=value)])
    assert str(startup.value) == result.reason, (str(startup.value), result.reason)
    assert node.get_parameter(name).value != value, 'a refused value is not kept'
    node.destroy_node()


def test_read_only_refused_and_live_changes_applied(context):
    seen = []
    node, params = make(context, apply=seen.append)
    (result,) = node.set_parameters([Parameter('rate_hz', value=100.0)])
    assert not result.successful and 'read-only' in result.reason
    assert node.set_parameters([Parameter('pid.ki', value=1.5)])[0].successful
    assert params['pid'].ki == 1.5
    (change,) = seen[-1]
    assert (change.prefix, change.fields, change.old.ki, change.new.ki) == ('pid', ('ki',), 0.5, 1.5)
    node.destroy_node()


def test_the_node_hook_refuses_with_its_reason(context):
    def validate(configs):
        if configs[''].law == 'lqr' and configs['pid'].kp > 3.0:
            raise ValueError('lqr with kp > 3 cannot fly')

    node, params = make(context, validate=validate)
    assert node.set_parameters([Parameter('pid.kp', value=4.0)])[0].successful
    (result,) = node.set_parameters([Parameter('law', value='lqr')])
    assert (result.successful, result.reason) == (False, 'lqr with kp > 3 cannot fly')
    assert params[''].law == 'pid'
    params.record('law', 'lqr')            # what the node chose itself, shown without checks
    assert node.get_parameter('law').value == 'lqr' and params[''].law == 'lqr'
    node.destroy_node()


@dataclass(frozen=True)
class Named:
    algorithm: str = setting('pso', 'algorithm', choices=('ga', 'pso'), fold_case=True)
    backend: str = setting('numba', 'backend', choices=('numba', 'numpy'), fold_case=True, change=READ_ONLY)

    def __post_init__(self):
        check_settings(self)


def test_fold_case_choices_are_taken_in_any_case_and_kept_as_listed(context):
    """A set or a start-up override of 'GA' is accepted and the parameter holds 'ga' (what
    `ros2 param get` then reports); an unknown name is refused listing the valid ones."""
    seen = []
    node = rclpy.create_node('fold_case_test', context=context, start_parameter_services=False,
                             parameter_overrides=[Parameter('algorithm', value='GA'), Parameter('backend', value=' NumPy ')])
    params = LiveParameters(node, {'': Named}, apply=seen.append)
    assert (node.get_parameter('algorithm').value, params[''].algorithm) == ('ga', 'ga')
    assert (node.get_parameter('backend').value, params[''].backend) == ('numpy', 'numpy')
    assert node.describe_parameter('backend').read_only
    assert 'any letter case' in node.describe_parameter('algorithm').additional_constraints
    (result,) = node.set_parameters([Parameter('algorithm', value='PSO')])
    assert result.successful, result.reason
    assert node.get_parameter('algorithm').value == 'pso' == params[''].algorithm
    assert seen[-1][0].fields == ('algorithm',)
    (result,) = node.set_parameters([Parameter('algorithm', value='dijkstra')])
    assert not result.successful
    assert result.reason == "algorithm = 'dijkstra' is invalid: allowed values are one of 'ga', 'pso' (in any letter case)"
    assert node.get_parameter('algorithm').value == 'pso'
    assert not node.set_parameters([Parameter('backend', value='NUMBA')])[0].successful   # read-only all the same
    node.destroy_node()
    other = rclpy.create_node('fold_case_test_2', context=context, start_parameter_services=False,
                              parameter_overrides=[Parameter('algorithm', value='dijkstra')])
    with pytest.raises(ParameterError, match="algorithm = 'dijkstra' is invalid"):
        LiveParameters(other, {'': Named})
    other.destroy_node()
