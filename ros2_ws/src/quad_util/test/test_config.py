"""quad_util.config: typed settings, their checks and messages (pure Python)."""
import math
from dataclasses import dataclass

import pytest

from quad_util.config import (ON_RESET, READ_ONLY, Setting, SettingError, check_settings, setting,
                              settings_of)


@dataclass(frozen=True)
class Loop:
    gain: float = setting(2.0, 'loop gain', '1/s', gt=0.0)
    rate_hz: float = setting(250.0, 'loop rate', 'Hz', ge=1.0, le=5000.0, change=READ_ONLY)
    mode: str = setting('fast', 'mode', choices=('fast', 'exact'), change=ON_RESET)
    center: tuple = setting((0.0, 0.0), 'centre', 'm', length=2)
    unchecked: int = 3

    def __post_init__(self):
        check_settings(self)


def test_fields_carry_their_settings():
    specs = settings_of(Loop)
    assert list(specs) == ['gain', 'rate_hz', 'mode', 'center']
    assert specs['rate_hz'] == Setting('loop rate', 'Hz', ge=1.0, le=5000.0, change=READ_ONLY)
    assert specs['gain'].full_description() == 'loop gain [1/s]'
    assert specs['mode'].full_description() == 'mode (a change applies at the next reset)'
    assert specs['rate_hz'].full_description() == 'loop rate [Hz] (read-only: set at start-up)'
    assert (specs['gain'].low, specs['gain'].high) == (0.0, math.inf)


@pytest.mark.parametrize('changes, message', [
    ({'gain': 0.0}, r'^gain = 0.0 is out of range: allowed > 0.0$'),
    ({'gain': math.nan}, r'^gain = nan is not finite$'),
    ({'rate_hz': 0.5}, r'^rate_hz = 0.5 is out of range: allowed in \[1.0, 5000.0\]$'),
    ({'mode': 'slow'}, r"^mode = 'slow' is invalid: allowed values are one of 'fast', 'exact'$"),
    ({'center': (1.0, 2.0, 3.0)}, r'^center = \[1.0, 2.0, 3.0\] must have 2 elements, got 3$'),
    ({'center': (1.0, math.inf)}, r'not finite'),
])
def test_the_core_refuses_with_a_message_naming_the_field(changes, message):
    with pytest.raises(SettingError, match=message):
        Loop(**changes)


def test_bounds_and_their_words():
    assert Setting('x', gt=0.0, lt=1.0).allowed() == '> 0.0 and < 1.0'
    assert Setting('x', ge=0.0, lt=1.0).allowed() == 'in [0.0, 1.0)'
    assert Setting('x', ge=-1.0).allowed() == 'in [-1.0, inf]'
    Setting('x', ge=0.0, lt=1.0).check('x', 0.0)
    with pytest.raises(SettingError):
        Setting('x', ge=0.0, lt=1.0).check('x', 1.0)
    Setting('x').check('x', True)   # booleans and strings have no range
    with pytest.raises(ValueError, match='at most one lower'):
        Setting('x', ge=0.0, gt=0.0)
    with pytest.raises(TypeError, match='tuple default'):
        setting([1.0], 'a list')


@dataclass(frozen=True)
class Named:
    algorithm: str = setting('pso', 'algorithm', choices=('ga', 'pso'), fold_case=True)

    def __post_init__(self):
        check_settings(self)


def test_fold_case_choices_match_any_letter_case_and_keep_the_listed_name():
    assert Named('GA').algorithm == 'ga' and Named(' Pso ').algorithm == 'pso'
    assert Named() == Named('PSO')
    with pytest.raises(SettingError, match=r"^algorithm = 'dijkstra' is invalid: allowed values are one of 'ga', "
                                           r"'pso' \(in any letter case\)$"):
        Named('dijkstra')
    spec = settings_of(Named)['algorithm']
    assert (spec.canonical('GA'), spec.canonical('nope'), spec.canonical(3)) == ('ga', 'nope', 3)
    # Without fold_case the case matters, as before.
    with pytest.raises(SettingError):
        Loop(mode='FAST')
    with pytest.raises(ValueError, match='fold_case needs string choices'):
        setting('a', 'free text', fold_case=True)
