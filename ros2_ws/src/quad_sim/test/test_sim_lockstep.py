"""The world's lockstep barrier (quad_sim.lockstep): pure, no ROS."""
import itertools

import pytest

from quad_sim.lockstep import Verdict, WorldClock

T = 4_000_000


def test_a_step_completes_only_when_every_live_vehicle_answered_in_any_order():
    for order in itertools.permutations(range(3)):
        clock = WorldClock(3, T)
        done = [clock.arrive(v) for v in order]
        assert done == [False, False, True]
        clock.advance()
        assert clock.step == 1 and clock.missing() == [0, 1, 2]


def test_commands_are_classified_against_the_pending_step():
    clock = WorldClock(2, T)
    assert clock.classify(0, 0, 0) is Verdict.ACCEPT
    clock.arrive(0)
    assert clock.classify(0, 0, 0) is Verdict.REPEAT
    assert clock.classify(1, 0, 1) is Verdict.BAD_STAMP
    assert clock.classify(1, 3, 3 * T) is Verdict.AHEAD
    clock.arrive(1)
    clock.advance()
    assert clock.classify(1, 0, 0) is Verdict.STALE


def test_a_crashed_vehicle_is_no_longer_waited_for_unless_all_crashed():
    clock = WorldClock(3, T)
    clock.set_crashed(1, True)
    assert clock.missing() == [0, 2]
    assert clock.arrive(0) is False and clock.arrive(2) is True
    clock.advance()
    assert clock.classify(1, 0, 0) is Verdict.IGNORED
    for v in (0, 2):
        clock.set_crashed(v, True)
    assert clock.missing() == [0, 1, 2], 'a world of crashed vehicles keeps the lockstep with all'


def test_rewind_marks_answers_from_before_it():
    clock = WorldClock(1, T)
    for _ in range(5):
        clock.arrive(0)
        clock.advance()
    clock.rewind()
    assert clock.step == 0
    assert clock.classify(0, 3, 3 * T) is Verdict.BEFORE_RESET
    assert clock.classify(0, 6, 6 * T) is Verdict.AHEAD


@pytest.mark.parametrize('vehicles, period', [(0, T), (2, 0)])
def test_impossible_worlds_are_refused(vehicles, period):
    with pytest.raises(ValueError):
        WorldClock(vehicles, period)
