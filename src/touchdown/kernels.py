"""Compiled pieces shared by every numba kernel: motion, step-toward, cell scores, sums.

One module so that the MCTS searches (:mod:`touchdown.mcts.frozen` and the others on
:mod:`touchdown.mcts.tree`) and the batched episode engine (:mod:`touchdown.engine.batch`)
move, step and score exactly alike. Cells are row-major flat indices. Each piece has a plain
twin in the model (:mod:`touchdown.grid`, :mod:`touchdown.scores`, numpy's ``ndarray.sum``)
that a test holds it equal to.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from numba import njit

from touchdown import numba_cache
from touchdown.scores import cvar_coefficient, evar_coefficient

numba_cache.refresh()  # before anything below is compiled or loaded from the cache

#: ``njit`` without reference counting, for helpers that allocate no array: numba increments
#: and decrements the count of every array a call binds (atomic operations, ≈ 10 ns a pair),
#: which in a helper called per cell or per step can cost more than its arithmetic.
njit_plain = cast(Any, njit)(cache=True, _nrt=False)
#: :data:`njit_plain` with numpy's error model, for loops meant to compile to vector
#: instructions: Python's model checks every divisor for zero, a branch that keeps a loop
#: scalar. A loop compiled so must also index without sign (numba wraps a negative index).
njit_vector = cast(Any, njit)(cache=True, _nrt=False, error_model="numpy")

#: Action displacements in model §1 order: up, down, left, right, none.
DI = np.array([-1, 1, 0, 0, 0], dtype=np.int64)
DJ = np.array([0, 0, -1, 1, 0], dtype=np.int64)
NONE = 4

#: Compiled score kinds (model §4): ``mean``; ``cvar`` and ``evar`` (μ − k·σ); the entropic
#: family μ − (β/2)·σ_ref·σ with σ_ref the cell's own σ or the max / mean / min over R_t.
KIND_MEAN, KIND_LINEAR, KIND_ENTROPIC_CELL = 0, 1, 2
KIND_ENTROPIC_MAX, KIND_ENTROPIC_MEAN, KIND_ENTROPIC_MIN = 3, 4, 5

#: Compiled score kind of each built-in score of model §4 (the MCTS search and the engine).
SCORE_KINDS: dict[str, int] = {
    "mean": KIND_MEAN,
    "cvar": KIND_LINEAR,
    "evar": KIND_LINEAR,
    "entropic-cell": KIND_ENTROPIC_CELL,
    "entropic-max": KIND_ENTROPIC_MAX,
    "entropic-mean": KIND_ENTROPIC_MEAN,
    "entropic-min": KIND_ENTROPIC_MIN,
}


def linear_coefficient(name: str, alpha: float) -> float:
    """k(α) of a linear score μ − k·σ (``cvar``, ``evar``; model §4), 0 for the others."""
    if name == "cvar":
        return cvar_coefficient(alpha)
    if name == "evar":
        return evar_coefficient(alpha)
    return 0.0


#: numpy's pairwise-summation block (``PW_BLOCKSIZE`` of its float loops).
_PW_BLOCK = 128


@njit(cache=True)
def move(cell: int, action: int, rows: int, cols: int) -> int:
    """Motion model T on a flat cell, saturated at the grid edge (§1)."""
    i = min(max(cell // cols + DI[action], 0), rows - 1)
    j = min(max(cell % cols + DJ[action], 0), cols - 1)
    return i * cols + j


@njit(cache=True)
def step_toward(cell: int, target: int, rows: int, cols: int) -> int:
    """The action whose next cell is nearest (squared Euclidean) to ``target`` (§5).

    Closed form of that argmin with the tie rule of §5 (``none`` wins every tie it is part
    of, other ties in action order): on the target, ``none`` (a saturated move only ties it);
    off the target, the move along the axis of the larger offset (rows first on a tie:
    up/down precede left/right), which strictly beats ``none``.
    """
    return step_toward_offset(target // cols - cell // cols, target % cols - cell % cols)


@njit(cache=True, inline="always")
def step_toward_offset(di: int, dj: int) -> int:
    """:func:`step_toward` of a target at row offset ``di`` and column offset ``dj``."""
    if di == 0 and dj == 0:
        return NONE
    if abs(di) >= abs(dj):
        return 0 if di < 0 else 1
    return 2 if dj < 0 else 3


@njit(cache=True)
def cell_score(
    kind: int, mu: float, sigma: float, coef: float, half_beta: float, sigma_ref: float
) -> float:
    """ρ(μ, σ) of one cell (§4), in the same floating-point order as :mod:`touchdown.scores`.

    ``coef`` is k(α) of a linear score, ``half_beta`` β/2, ``sigma_ref`` the reachable-set
    σ_ref of ``entropic-max/mean/min`` (unused by the other kinds).
    """
    if kind == KIND_MEAN:
        return mu
    if kind == KIND_LINEAR:
        return mu - coef * sigma
    if kind == KIND_ENTROPIC_CELL:
        return mu - half_beta * sigma * sigma
    return mu - half_beta * sigma_ref * sigma


@njit(cache=True)
def pairwise_sum(values: np.ndarray, start: int, n: int) -> float:
    """Σ of ``values[start:start + n]``, bit-identical to numpy's ``ndarray.sum`` of that
    contiguous float64 vector: numpy's pairwise summation added to 0. Blocks of at most 128
    are summed with 8 accumulators; a longer run is split at ``n // 2`` rounded down to a
    multiple of 8 and its halves added. The split tree is walked with an explicit stack
    (numba's on-disk cache does not hold recursive functions).
    """
    if n <= _PW_BLOCK:
        return 0.0 + _pairwise_block(values, start, n)
    frame_lo = np.empty(64, dtype=np.int64)
    frame_n = np.empty(64, dtype=np.int64)
    frame_stage = np.zeros(64, dtype=np.int64)
    partial = np.empty(64, dtype=np.float64)
    top = 0
    n_partial = 0
    frame_lo[0] = start
    frame_n[0] = n
    frame_stage[0] = 0
    while top >= 0:
        lo = frame_lo[top]
        m = frame_n[top]
        if m <= _PW_BLOCK:
            partial[n_partial] = _pairwise_block(values, lo, m)
            n_partial += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        stage = frame_stage[top]
        if stage == 2:
            n_partial -= 1
            partial[n_partial - 1] = partial[n_partial - 1] + partial[n_partial]
            top -= 1
            continue
        frame_stage[top] = stage + 1
        top += 1
        frame_stage[top] = 0
        if stage == 0:
            frame_lo[top] = lo
            frame_n[top] = half
        else:
            frame_lo[top] = lo + half
            frame_n[top] = m - half
    return 0.0 + partial[0]


@njit(cache=True)
def _pairwise_block(a: np.ndarray, lo: int, n: int) -> float:
    """Numpy's pairwise sum of a run of at most 128 values (8 accumulators below that)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        k = lo + i
        r0 += a[k]
        r1 += a[k + 1]
        r2 += a[k + 2]
        r3 += a[k + 3]
        r4 += a[k + 4]
        r5 += a[k + 5]
        r6 += a[k + 6]
        r7 += a[k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit_plain
def frozen_target(score: np.ndarray, cell: int, alt: int, rows: int, cols: int, lam: float) -> int:
    """First row-major argmax over R(cell, alt) of score − λ·d (§5)."""
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = cell
    for i in range(max(ci - alt, 0), min(ci + alt, rows - 1) + 1):
        di = abs(i - ci)
        rem = alt - di
        base = i * cols
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            v = score[base + j] - lam * float(di + abs(j - cj))
            if v > best:
                best = v
                target = base + j
    return target


@njit(cache=True)
def row_bounds(score: np.ndarray, root: int, z: int, rows: int, cols: int) -> np.ndarray:
    """``[rows]`` max of ``score`` over each row of R(root, z)'s bounding window (−inf
    elsewhere): every (cell, alt) of a search from (root, z) targets inside that window.
    """
    ri = root // cols
    rj = root % cols
    j0 = max(rj - z, 0)
    j1 = min(rj + z, cols - 1)
    out = np.full(rows, -np.inf)
    for i in range(max(ri - z, 0), min(ri + z, rows - 1) + 1):
        m = -np.inf
        base = i * cols
        for j in range(j0, j1 + 1):
            v = score[base + j]
            if v > m:
                m = v
        out[i] = m
    return out


@cast(Any, njit)(cache=True, inline="always", _nrt=False)
def bounded_rows(
    row_bound: np.ndarray, ci: int, alt: int, rows: int, lam: float
) -> tuple[int, int, int]:
    """The rows ``i0 … i1`` of R(cell, alt) for a cell in row ``ci``, and the row whose bound
    ``row_bound[i] − λ·|i − ci|`` is highest (the first such, else ``ci``): the row a bounded
    argmax scans first, so that its best so far skips most other rows.
    """
    i0 = max(ci - alt, 0)
    i1 = min(ci + alt, rows - 1)
    seed = ci
    seed_bound = -np.inf
    for i in range(i0, i1 + 1):
        b = row_bound[i] - lam * float(abs(i - ci))
        if b > seed_bound:
            seed_bound = b
            seed = i
    return i0, i1, seed


@njit_plain
def bounded_target(
    score: np.ndarray, row_max: np.ndarray, cell: int, alt: int, rows: int, cols: int, lam: float
) -> int:
    """:func:`frozen_target` with rows skipped by a bound (λ ≥ 0): no cell of row i beats
    ``row_max[i] − λ·|i − ci|`` (the same rounded operations, monotone), so a row whose bound
    is below the best so far is skipped. The row of the highest bound is scanned first to
    start with a good best; ties then go to the first cell in row-major order, as there.
    """
    ci = cell // cols
    cj = cell % cols
    i0, i1, seed = bounded_rows(row_max, ci, alt, rows, lam)
    best = -np.inf
    target = cell
    for i in (seed, -1):
        lo, hi = (seed, seed) if i >= 0 else (i0, i1)
        for r in range(lo, hi + 1):
            di = abs(r - ci)
            if row_max[r] - lam * float(di) < best:
                continue
            rem = alt - di
            base = r * cols
            for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
                v = score[base + j] - lam * float(di + abs(j - cj))
                c = base + j
                if v > best or (v == best and best > -np.inf and c < target):
                    best = v
                    target = c
    return target
