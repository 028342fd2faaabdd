"""numpy's float reductions as compiled scalar code, bit for bit.

numpy sums float arrays along their contiguous axis by *pairwise summation*
(8 interleaved accumulators up to 128 elements, halves above that) and
``np.add.reduceat`` adds the pairwise sum of a segment's tail to its first
element.  Compiled kernels that must reproduce numpy's numbers exactly
(:mod:`quad_planner.cost`, the swarm bookkeeping in
:mod:`quad_planner.optimizers.swarm_common`) sum with these.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["pairwise_sum", "segment_sum", "median"]


@njit(cache=True)
def _pairwise_leaf(a, lo, n):
    """numpy's pairwise_sum for ``n <= 128``: sequential below 8, else 8 interleaved accumulators."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_split(n):
    half = n // 2
    return half - half % 8


# Recursion levels as distinct functions: numba's on-disk cache cannot reload a recursive
# function, and an explicit stack costs heap allocations.  Level k handles up to 128, 248,
# 488, 968, 1928 elements (k = 1 .. 5; a split leaves halves of at most n / 2 + 8).
@njit(cache=True)
def _pairwise_2(a, lo, n):
    if n <= 128:
        return _pairwise_leaf(a, lo, n)
    half = _pairwise_split(n)
    return _pairwise_leaf(a, lo, half) + _pairwise_leaf(a, lo + half, n - half)


@njit(cache=True)
def _pairwise_3(a, lo, n):
    if n <= 128:
        return _pairwise_leaf(a, lo, n)
    half = _pairwise_split(n)
    return _pairwise_2(a, lo, half) + _pairwise_2(a, lo + half, n - half)


@njit(cache=True)
def _pairwise_4(a, lo, n):
    if n <= 128:
        return _pairwise_leaf(a, lo, n)
    half = _pairwise_split(n)
    return _pairwise_3(a, lo, half) + _pairwise_3(a, lo + half, n - half)


@njit(cache=True)
def _pairwise_5(a, lo, n):
    if n <= 128:
        return _pairwise_leaf(a, lo, n)
    half = _pairwise_split(n)
    return _pairwise_4(a, lo, half) + _pairwise_4(a, lo + half, n - half)


_LEVELS_MAX = 1928


@njit(cache=True)
def pairwise_sum(a, n):
    """``np.add.reduce(a[:n])`` bit for bit: numpy's pairwise summation.

    Above 128 elements numpy recurses on the two halves (the first a multiple of 8
    long) and adds their sums.  Up to 1928 elements that is done by the fixed levels
    above, beyond by an explicit stack.
    """
    if n <= 128:
        return _pairwise_leaf(a, 0, n)
    if n <= _LEVELS_MAX:
        return _pairwise_5(a, 0, n)
    # Frames of the recursion: first element, length, whether the left half is done, its sum.
    los = np.empty(64, dtype=np.int64)
    lens = np.empty(64, dtype=np.int64)
    left_done = np.zeros(64, dtype=np.bool_)
    left_sum = np.empty(64)
    depth = 0
    los[0], lens[0], left_done[0] = 0, n, False
    while True:
        if lens[depth] > 128:
            half = _pairwise_split(lens[depth])
            los[depth + 1], lens[depth + 1], left_done[depth + 1] = los[depth], half, False
            depth += 1
            continue
        value = _pairwise_leaf(a, los[depth], lens[depth])
        while True:  # hand the finished sum to the parents
            if depth == 0:
                return value
            depth -= 1
            if left_done[depth]:
                value = left_sum[depth] + value
                continue
            left_sum[depth], left_done[depth] = value, True
            half = _pairwise_split(lens[depth])
            los[depth + 1], lens[depth + 1], left_done[depth + 1] = los[depth] + half, lens[depth] - half, False
            depth += 1
            break


@njit(cache=True)
def segment_sum(a, lo, n):
    """``np.add.reduceat``'s sum of ``a[lo:lo + n]`` (``n >= 1``): the first element plus the
    pairwise sum of the others."""
    if n == 1:
        return a[lo]
    return a[lo] + pairwise_sum(a[lo + 1:lo + n], n - 1)


@njit(cache=True)
def median(a):
    """``np.median`` of a 1-D array of numbers (no NaN): the middle of the sorted values, or
    the mean of the two middle ones computed as numpy does, ``(low + high) / 2``."""
    s = np.sort(a)
    n = s.shape[0]
    if n % 2:
        return s[n // 2]
    return (s[n // 2 - 1] + s[n // 2]) / 2.0
