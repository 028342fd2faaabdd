"""quad_util.params: parameter tables, their descriptors and the dataclass round trip."""
import dataclasses
import math

import pytest

from quad_util.params import Param, ParameterError, dataclass_from_params, dataclass_params


def test_check_names_the_parameter_and_its_range():
    rate = Param('control_rate_hz', 250.0, 'Hz', min=1.0, max=5000.0)
    rate.check(250.0)
    with pytest.raises(ParameterError, match=r"'control_rate_hz' = 0.5 is out of range: allowed in \[1.0, 5000.0\]"):
        rate.check(0.5)
    with pytest.raises(ParameterError, match='not finite'):
        rate.check(math.nan)
    kind = Param('controller_type', 'ladrc', 'law', choices=('ladrc', 'lqr', 'pid'))
    with pytest.raises(ParameterError, match="allowed values are one of 'ladrc', 'lqr', 'pid'"):
        kind.check('mpc')
    Param('center', [0.0, 0.0], 'm', min=-1.0, max=1.0).check([0.5, -0.5])
    with pytest.raises(ParameterError):
        Param('center', [0.0, 0.0], 'm', min=-1.0, max=1.0).check([0.5, 2.0])


def test_descriptor_carries_ranges_and_choices():
    d = Param('gain', 1.0, 'a gain [1/s]', min=0.0).descriptor()
    assert d.description == 'a gain [1/s]' and not d.read_only
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, math.inf)
    d = Param('steps', 3, 'count', min=1, max=10).descriptor()
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 10)
    d = Param('kind', 'a', 'choice', choices=('a', 'b')).descriptor()
    assert d.additional_constraints == 'one of: a, b'
    assert Param('flag', True, 'bool', read_only=True).descriptor().read_only


@dataclasses.dataclass(frozen=True)
class Gains:
    kp: float = 2.0
    limits: tuple = (1.0, 2.0)
    unset: float | None = None


def test_dataclass_params_round_trip():
    table = dataclass_params('pid', Gains(), ranges={'kp': (0.0, 10.0)}, descriptions={'kp': 'gain'})
    assert [(p.name, p.default, p.min, p.max) for p in table] == [
        ('pid.kp', 2.0, 0.0, 10.0), ('pid.limits', [1.0, 2.0], None, None)]
    assert table[0].description == 'gain' and table[1].description == 'limits'
    values = {'pid.kp': 3.0, 'pid.limits': [0.5, 4.0], 'lqr.kp': 9.0}
    assert dataclass_from_params(Gains, 'pid', values) == Gains(kp=3.0, limits=(0.5, 4.0))
