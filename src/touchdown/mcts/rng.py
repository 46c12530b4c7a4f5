"""Counter-based normal draws for the sampling searches (model §11), compiled and plain.

``normal_at(key, it, idx, tag)`` is a standard normal that depends only on its four integers,
so a search can draw a cell's value lazily, only where an iteration needs it, and the same
(key, iteration, cell, tag) always gives the same number. A splitmix64 hash of the integers
picks one of :data:`TABLE_SIZE` equiprobable normal quantiles Φ⁻¹((m + ½)/TABLE_SIZE): a
stratified discrete normal (variance 1 − 2e-5, tails cut at ±4.32) that costs a hash and a
load instead of a logarithm and a cosine — the draws are the searches' inner loop. The plain
twin :func:`normal_at_plain` gives the same numbers for the reference search. ``key`` comes
from the policy's own stream (``--policy-seed``), never the terrain's or the world's noise.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.special import ndtri

_GOLDEN = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB
_A = 0xD1B54A32D192ED03
_B = 0xABC98388FB8FAC03
_MASK = (1 << 64) - 1
#: Number of quantiles in the table, and the shift that turns a hash into a table index.
TABLE_BITS = 16
TABLE_SIZE = 1 << TABLE_BITS
_SHIFT = 64 - TABLE_BITS
#: Φ⁻¹((m + ½)/TABLE_SIZE), m = 0 … TABLE_SIZE − 1: the standard normal's equiprobable quantiles.
NORMAL_TABLE = ndtri((np.arange(TABLE_SIZE, dtype=np.float64) + 0.5) / TABLE_SIZE)
NORMAL_TABLE.setflags(write=False)


@njit(cache=True, inline="always")
def _mix(x: np.uint64) -> np.uint64:
    """The splitmix64 finaliser of x + golden gamma."""
    z = x + np.uint64(_GOLDEN)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(_M1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(_M2)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def normal_at_inline(key: int, it: int, idx: int, tag: int) -> float:
    """:func:`normal_at` inlined into the caller, so that a loop of draws over consecutive
    cells can be compiled to vector instructions.
    """
    counter = np.uint64(it) * np.uint64(_A) + np.uint64(idx) * np.uint64(_B) + np.uint64(tag)
    h = _mix(np.uint64(key) ^ _mix(counter))
    return NORMAL_TABLE[h >> np.uint64(_SHIFT)]


@njit(cache=True)
def normal_at(key: int, it: int, idx: int, tag: int) -> float:
    """A standard normal determined by (key, it, idx, tag), all non-negative integers."""
    return normal_at_inline(key, it, idx, tag)


def _mix_plain(x: int) -> int:
    z = (x + _GOLDEN) & _MASK
    z = ((z ^ (z >> 30)) * _M1) & _MASK
    z = ((z ^ (z >> 27)) * _M2) & _MASK
    return z ^ (z >> 31)


def normal_at_plain(key: int, it: int, idx: int, tag: int) -> float:
    """:func:`normal_at` in plain Python integers (the reference's twin)."""
    counter = (it * _A + idx * _B + tag) & _MASK
    h = _mix_plain((key & _MASK) ^ _mix_plain(counter))
    return float(NORMAL_TABLE[h >> _SHIFT])
