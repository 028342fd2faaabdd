"""argparse types: a number outside its range is refused by argparse, naming the option and
the range, exit 2; what is inside comes back as the number."""
from __future__ import annotations

import argparse
import math

import pytest

from quad_util.cli import UINT32_MAX, integer, real


def _parser():
    p = argparse.ArgumentParser(prog='tool', exit_on_error=True)
    p.add_argument('--seed', type=integer(0, UINT32_MAX, 'a uint32 field'), default=0)
    p.add_argument('--count', type=integer(1))
    p.add_argument('--timeout', type=real(gt=0.0))
    p.add_argument('--x', type=real())
    return p


@pytest.mark.parametrize('argv, message', [
    (['--seed', '-1'], 'argument --seed: -1 is out of range: allowed 0..4294967295 (a uint32 field)'),
    (['--seed', str(2 ** 32)], 'argument --seed: 4294967296 is out of range: allowed 0..4294967295'),
    (['--seed', '1.5'], "argument --seed: expected an integer in 0..4294967295 (a uint32 field), got '1.5'"),
    (['--count', '0'], 'argument --count: 0 is out of range: allowed >= 1'),
    (['--timeout', '0'], 'argument --timeout: 0 is out of range: allowed > 0'),
    (['--timeout', 'inf'], 'argument --timeout: inf is not a finite number; allowed > 0'),
    (['--x', 'nan'], 'argument --x: nan is not a finite number'),
    (['--x', 'one'], "argument --x: expected a finite number, got 'one'"),
])
def test_out_of_range_is_an_argparse_error_naming_the_option(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        _parser().parse_args(argv)
    assert stop.value.code == 2
    assert f'tool: error: {message}' in capsys.readouterr().err


def test_values_in_range_come_back_as_numbers():
    args = _parser().parse_args(['--seed', str(UINT32_MAX), '--count', '3', '--timeout', '1e-3', '--x', '-7.5'])
    assert (args.seed, args.count, args.timeout, args.x) == (UINT32_MAX, 3, 1e-3, -7.5)
    assert _parser().parse_args(['--seed', '0']).seed == 0
    assert math.isclose(real(ge=0.0)('0'), 0.0)
