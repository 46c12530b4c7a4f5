"""Rollout memoisation per (cell, altitude), shared by the compiled searches (model §6).

A rollout whose return depends only on where it starts (a frozen score, or the root belief
above z_upd) is computed once per (cell, altitude) key; the keys are slots of a dense array
when the key space is small and of an open-addressed hash table otherwise
(:func:`table_size`, :func:`slot_of`). Rollouts still running are kept pending and written when
their return is known (:func:`pend`, :func:`memorise`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from touchdown.kernels import njit_plain as _njit_plain


@njit(cache=True)
def table_size(entries: int, dense: int) -> int:
    """Slots of a memo that will hold at most ``entries`` keys out of ``dense`` possible
    ones: ``dense`` itself (keys index it directly) when that is no more than twice the
    entries, else a power of two at least twice the entries (an open-addressing table kept at
    most half full). So a memo costs the search, not the grid.
    """
    if dense <= 2 * entries:
        return dense
    size = 8
    while size < 2 * entries:
        size *= 2
    return size


@njit(cache=True, inline="always")
def slot_of(slot_key: np.ndarray, dense: bool, key: int) -> int:
    """The slot of ``key`` in a memo: the key itself when dense, else the slot holding it or
    the empty one (−1) where it goes (linear probing from a multiplicative hash).
    """
    if dense:
        return key
    mask = slot_key.shape[0] - 1
    h = key * -7046029254386353131  # 2^64 / golden ratio, as a signed 64-bit integer
    i = (h ^ (h >> 29)) & mask
    while True:
        k = slot_key[i]
        if k == key or k < 0:
            return i
        i = (i + 1) & mask


class RolloutMemo(NamedTuple):
    """Rollouts that start on the root belief, memoised per (cell, alt) for one search under the
    key ``alt * rows * cols + cell``, in a table sized to the search (:func:`table_size`).

    Attributes:
        slot_key: ``[size]`` the key held by each slot, −1 while empty.
        land: ``[size]`` landing cell per slot.
        lateral: ``[size]`` lateral moves from the slot's state to touchdown.
        key: ``[z + 1]`` keys of the current rollout's states that were still on the root belief.
        start: ``[z + 1]`` the lateral moves counted when the rollout reached each of them.
        dense: Whether keys index the slots directly.

    """

    slot_key: np.ndarray
    land: np.ndarray
    lateral: np.ndarray
    key: np.ndarray
    start: np.ndarray
    dense: bool


@njit(cache=True)
def new_memo(z: int, n_cells: int, iterations: int) -> RolloutMemo:
    """An empty rollout memo for a search from altitude ``z``: each iteration stores at most
    z + 1 states.
    """
    dense = (z + 1) * n_cells
    size = table_size(iterations * (z + 1), dense)
    return RolloutMemo(
        np.full(size, -1, dtype=np.int64),
        np.empty(size, dtype=np.int64),
        np.empty(size, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
        size == dense,
    )


@_njit_plain
def pend(memo: RolloutMemo, n_pending: int, key: int, lateral: int) -> int:
    """Note that the rollout reached the state ``key`` on the root belief; returns the new count."""
    memo.key[n_pending] = key
    memo.start[n_pending] = lateral
    return n_pending + 1


@_njit_plain
def recall(
    memo: RolloutMemo, key: int, cell: int, alt: int, lateral: int
) -> tuple[int, int, int, int]:
    """Start a rollout at (cell, alt) = ``key`` on the root belief: (cell, alt, lateral, pending
    states).

    A memoised rollout lands at once: (landing cell, 0, lateral + its moves, 0); otherwise the
    state is the first pending one.
    """
    slot = slot_of(memo.slot_key, memo.dense, key)
    if memo.slot_key[slot] == key:
        return memo.land[slot], 0, lateral + memo.lateral[slot], 0
    return cell, alt, lateral, pend(memo, 0, key, lateral)


@_njit_plain
def memorise(memo: RolloutMemo, n_pending: int, cell: int, lateral: int) -> None:
    """Store the finished rollout (landing ``cell``, ``lateral`` moves in all) for every
    pending state.
    """
    for k in range(n_pending):
        key = memo.key[k]
        slot = slot_of(memo.slot_key, memo.dense, key)
        memo.slot_key[slot] = key
        memo.land[slot] = cell
        memo.lateral[slot] = lateral - memo.start[k]
