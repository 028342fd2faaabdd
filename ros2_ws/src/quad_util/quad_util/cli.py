"""argparse types for the command lines: numbers checked where they are parsed.

    parser.add_argument('--seed', type=integer(0, UINT32_MAX, 'PlanPath.seed is a uint32'))
    parser.add_argument('--timeout', type=real(gt=0.0))

A value outside its range is refused by argparse itself, which names the option and exits 2
(``plan_client: error: argument --seed: -1 is out of range: allowed 0..4294967295 (PlanPath.seed
is a uint32)``), before anything starts, instead of surfacing later as an overflow deep inside a
message or a DDS port calculation. Pure Python (no ROS).
"""
from __future__ import annotations

import argparse
import math

__all__ = ['UINT32_MAX', 'integer', 'real']

#: The largest value of a ``uint32`` message field.
UINT32_MAX = 2 ** 32 - 1


def _note(why: str) -> str:
    return f' ({why})' if why else ''


def integer(low: int | None = None, high: int | None = None, why: str = ''):
    """A type for an integer option within ``low..high`` (inclusive; None: unbounded on that side).
    ``why`` says where the range comes from, in the error."""
    if low is not None and high is not None:
        allowed = f'{low}..{high}'
    elif low is not None:
        allowed = f'>= {low}'
    elif high is not None:
        allowed = f'<= {high}'
    else:
        allowed = ''

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            expected = f'an integer in {allowed}' if '..' in allowed else f'an integer {allowed}'.rstrip()
            raise argparse.ArgumentTypeError(f'expected {expected}{_note(why)}, got {text!r}') from None
        if low is not None and value < low or high is not None and value > high:
            raise argparse.ArgumentTypeError(f'{value} is out of range: allowed {allowed}{_note(why)}')
        return value

    parse.__name__ = 'integer'
    return parse


def real(*, ge: float | None = None, gt: float | None = None, le: float | None = None,
         lt: float | None = None, why: str = ''):
    """A type for a finite float option, with optional bounds (``ge``/``le`` inclusive, ``gt``/``lt``
    exclusive). NaN and infinities are always refused."""
    bounds = ' and '.join(f'{op} {bound:g}' for op, bound in (('>=', ge), ('>', gt), ('<=', le), ('<', lt))
                          if bound is not None)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected a finite number{" " + bounds if bounds else ""}'
                                             f'{_note(why)}, got {text!r}') from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f'{text} is not a finite number'
                                             f'{"; allowed " + bounds if bounds else ""}{_note(why)}')
        if (ge is not None and value < ge or gt is not None and value <= gt
                or le is not None and value > le or lt is not None and value >= lt):
            raise argparse.ArgumentTypeError(f'{value:g} is out of range: allowed {bounds}{_note(why)}')
        return value

    parse.__name__ = 'real'
    return parse
