"""The simulated world of the look-sensing searches (models §3, §10, §11), shared by
:mod:`touchdown.mcts.blackbox` and :mod:`touchdown.mcts.blackbox_local`.

:class:`World` says what a simulated look reads (the truth, or a draw from the root belief,
under the designed or the gaussian sensor); :func:`look_span` is one look on one row span of a
footprint, in a loop compiled to vector instructions; :func:`footprint_overtaker` updates a
rollout's greedy target from the footprint alone (with a cell-local score only footprint cells
change their score); :func:`root_scores` and :func:`nth_best` keep the root belief's cell
scores in a partial heap so a target is found without scanning every cell.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from touchdown.kernels import cell_score as _cell_score
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.kernels import njit_vector as _njit_vector
from touchdown.mcts.rng import normal_at
from touchdown.mcts.rng import normal_at_inline as _normal_at


@_njit_plain
def ranks_before(score: np.ndarray, a: int, b: int) -> bool:
    """Whether cell ``a`` comes before ``b`` in decreasing score, ties by index, NaN scores
    last (the stable order of ``argsort(-score)``).
    """
    sa = score[a]
    sb = score[b]
    if sa != sa or sb != sb:  # a NaN: after every number, NaNs by index
        return sb != sb and (sa == sa or a < b)
    return sa > sb or (sa == sb and a < b)


@_njit_plain
def sift_down(heap: np.ndarray, n: int, i: int, score: np.ndarray) -> None:
    """Restore the heap property of ``heap[:n]`` below position ``i`` (best cell on top)."""
    while True:
        c = 2 * i + 1
        if c >= n:
            return
        if c + 1 < n and ranks_before(score, heap[c + 1], heap[c]):
            c += 1
        if not ranks_before(score, heap[c], heap[i]):
            return
        heap[i], heap[c] = heap[c], heap[i]
        i = c


@njit(cache=True)
def root_scores(
    kind: int, mu0: np.ndarray, sigma0: np.ndarray, coef: float, half_beta: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(score of every cell on the root belief, heap, order, state) of a cell-local score.

    The cells in decreasing score, ties by index, are produced lazily (:func:`nth_best`): a
    heap is built in linear time and ``order`` filled as far as the search reads it, so a
    decision on a large grid does not sort the whole grid. ``state`` is [cells in ``order``,
    cells left in the heap].
    """
    n = mu0.shape[0]
    root_score = np.empty(n, dtype=np.float64)
    for idx in range(n):
        root_score[idx] = _cell_score(kind, mu0[idx], sigma0[idx], coef, half_beta, 0.0)
    heap = np.arange(n)
    for i in range(n // 2 - 1, -1, -1):
        sift_down(heap, n, i, root_score)
    state = np.zeros(2, dtype=np.int64)
    state[1] = n
    return root_score, heap, np.empty(n, dtype=np.int64), state


@_njit_plain
def nth_best(
    score: np.ndarray, heap: np.ndarray, order: np.ndarray, state: np.ndarray, k: int
) -> int:
    """The ``k``-th cell (from 0, k < cells) in decreasing root score, ties by index, popping
    the heap of :func:`root_scores` as far as needed.
    """
    while state[0] <= k:
        n = state[1] - 1
        order[state[0]] = heap[0]
        heap[0] = heap[n]
        state[1] = n
        sift_down(heap, n, 0, score)
        state[0] += 1
    return order[k]


class World(NamedTuple):
    """The world a blackbox-style search simulates its looks on (arguments of
    :func:`touchdown.mcts.blackbox.search_blackbox`). With neither flag the search is the original
    ``mcts-blackbox`` of §6.

    Attributes:
        sampled: Draw a world Ỹ(c) ~ N(μ0(c), σ0(c)²) per iteration from the decision's
            belief (``mcts-belief``, §11) instead of reading the true Y.
        gaussian: Looks are the noisy measurements of the ``gaussian`` sensor (§10) with fresh
            simulated noise; otherwise the designed update of §3.
        key: The decision's key into :func:`touchdown.mcts.rng.normal_at`.
        variance: ``[z + 1]`` measurement variance s(alt)² of the gaussian sensor (inf: no
            information).

    """

    sampled: bool
    gaussian: bool
    key: int
    variance: np.ndarray


@njit(cache=True)
def world_value(
    world: World, truth: np.ndarray, mu0: np.ndarray, sigma0: np.ndarray, idx: int, it: int
) -> float:
    """Y(idx) of the iteration's world: the truth, or the draw μ0 + σ0·N of iteration ``it``."""
    if world.sampled:
        return mu0[idx] + sigma0[idx] * normal_at(world.key, it, idx, 0)
    return truth[idx]


@njit(cache=True, inline="always")
def kalman(mu: np.ndarray, sigma: np.ndarray, idx: int, obs: float, s2: float) -> None:
    """The gaussian sensor's update of cell ``idx`` by an observation ``obs`` of variance s²,
    in the floating-point order of :class:`touchdown.sensors.GaussianSensor` (inlined, so
    that the loops of :func:`look_span` stay vector loops).
    """
    var = sigma[idx] * sigma[idx]
    gain = var / (var + s2)
    mu[idx] = mu[idx] + gain * (obs - mu[idx])
    sigma[idx] = np.sqrt(var * (1.0 - gain))


@njit(cache=True, inline="always")
def clipped_span(
    cell: int,
    k: int,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    rows: int,
    cols: int,
) -> tuple[int, int, int]:
    """(row, first column, last column) of footprint span ``k`` around ``cell``, clipped to
    the grid; the last column is below the first when no cell of the span is on the grid.
    """
    i = cell // cols + span_di[k]
    if i < 0 or i >= rows:
        return i, 0, -1
    cj = cell % cols
    return i, max(cj + span_lo[k], 0), min(cj + span_hi[k], cols - 1)


@_njit_vector
def look_span(
    mu: np.ndarray,
    sigma: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    truth: np.ndarray,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    stamp: np.ndarray,
    first: int,
    last: int,
    sampled: bool,
    gaussian: bool,
    key: int,
    it: int,
    alt: int,
    w: float,
    s_new: float,
    s2: float,
) -> None:
    """The look of :func:`touchdown.mcts.blackbox._look` on the cells ``first … last`` of one row.

    One loop per kind of world, free of branches and indexed without sign so that it is
    compiled to vector instructions; the numpy error model (no check for a zero divisor; the
    measurement variance s² is positive wherever a look is not skipped) keeps the division
    in the vector. Every value is computed as the scalar formula gives it.
    """
    lo = np.uint64(first)
    hi = np.uint64(last + 1)
    if gaussian:
        sd = np.sqrt(s2)
        tag = 1 + alt
        if sampled:
            for idx in range(lo, hi):
                y = mu0[idx] + sigma0[idx] * _normal_at(key, it, idx, 0)
                kalman(mu, sigma, idx, y + sd * _normal_at(key, it, idx, tag), s2)
                stamp[idx] = it
        else:
            for idx in range(lo, hi):
                kalman(mu, sigma, idx, truth[idx] + sd * _normal_at(key, it, idx, tag), s2)
                stamp[idx] = it
    elif sampled:
        for idx in range(lo, hi):
            y = mu0[idx] + sigma0[idx] * _normal_at(key, it, idx, 0)
            mu[idx] = prior[idx] + w * (y - prior[idx])
            sigma[idx] = min(sigma[idx], s_new)
            stamp[idx] = it
    else:
        for idx in range(lo, hi):
            mu[idx] = prior[idx] + w * refinement[idx]
            sigma[idx] = min(sigma[idx], s_new)
            stamp[idx] = it


@_njit_vector
def span_beats(
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    first: int,
    last: int,
    dist: int,
    cj: int,
    col: int,
    alt: int,
    lam: float,
    coef: float,
    half_beta: float,
    tv: float,
    target: int,
) -> bool:
    """Whether a cell of the row cells ``first … last`` (columns from ``col``, row distance
    ``dist`` from the lander in column ``cj``) within R(cell, alt) beats the target: an
    objective ρ − λ·d above ``tv``, or equal to it at a lower index than ``target``.

    An or-reduction without branches, so that it is compiled to vector instructions.
    """
    hit = False
    for t in range(np.uint64(0), np.uint64(last - first + 1)):
        idx = np.uint64(first) + t
        d = dist + abs(col + np.int64(t) - cj)
        v = _cell_score(kind, mu[idx], sigma[idx], coef, half_beta, 0.0) - lam * float(d)
        hit |= bool((d <= alt) & ((v > tv) | ((v == tv) & (np.int64(idx) < target))))
    return hit


@_njit_plain
def footprint_overtaker(
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
    tv: float,
    target: int,
) -> int:
    """The cell that replaces the target (objective ``tv``) just after a look at (cell, alt)
    that did not lower the target's score; −1 when the target stays.

    Only the cells of F(cell, alt) ∩ R(cell, alt) can overtake it: every other cell's
    objective rose by at most λ, the target's by λ (the step went toward it) or by 0 (it
    stands on it and stays). Whether one beats it (ρ − λ·d above ``tv``, or equal at a lower
    index) is an or-reduction per span (:func:`span_beats`); only then is the best of them
    searched, ties (−inf included) to the lower index (the spans come in row-major order),
    NaN never.
    """
    cj = cell % cols
    hit = False
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i, lo, hi = clipped_span(cell, k, span_di, span_lo, span_hi, rows, cols)
        if lo <= hi and span_beats(
            kind, mu, sigma, i * cols + lo, i * cols + hi, abs(span_di[k]), cj, lo, alt, lam,
            coef, half_beta, tv, target,
        ):  # fmt: skip
            hit = True
            break
    if not hit:
        return -1
    best_idx = -1
    best = -np.inf
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i, lo, hi = clipped_span(cell, k, span_di, span_lo, span_hi, rows, cols)
        di = abs(span_di[k])
        row = i * cols
        for j in range(lo, hi + 1):
            d = di + abs(j - cj)
            if d > alt:
                continue
            idx = row + j
            v = _cell_score(kind, mu[idx], sigma[idx], coef, half_beta, 0.0) - lam * float(d)
            if v == v and (best_idx < 0 or v > best):
                best = v
                best_idx = idx
    return best_idx
