"""The look-simulating UCT search of models §6 and §11 (``mcts-blackbox``, ``mcts-belief``).

The belief is sensed (§3, with the true refinement or a draw from the root belief) after every
simulated step; a working copy of the root belief is edited in place: a look writes its whole
footprint row span by row span (:func:`touchdown.mcts.world.look_span`), and the rows' column
hulls written in an iteration are reset to the root belief when it ends (:class:`_Edits`).
With a cell-local score only footprint cells change their score, so the rollout target is
updated from the footprint alone (:func:`touchdown.mcts.world.footprint_overtaker`). It gives
the same actions, visits and Q as :mod:`touchdown.mcts.reference`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from touchdown.kernels import (
    KIND_ENTROPIC_MAX,
    KIND_ENTROPIC_MEAN,
    KIND_ENTROPIC_MIN,
)
from touchdown.kernels import NONE as _NONE
from touchdown.kernels import cell_score as _cell_score
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.mcts.memo import memorise as _memorise
from touchdown.mcts.memo import new_memo as _new_memo
from touchdown.mcts.memo import pend as _pend
from touchdown.mcts.memo import recall as _recall
from touchdown.mcts.tree import backpropagate as _backpropagate
from touchdown.mcts.tree import expand as _expand
from touchdown.mcts.tree import greedy_step as _greedy_step
from touchdown.mcts.tree import new_tree as _new_tree
from touchdown.mcts.tree import root_result as _root_result
from touchdown.mcts.tree import select as _select
from touchdown.mcts.world import World as _World
from touchdown.mcts.world import clipped_span as _clipped_span
from touchdown.mcts.world import footprint_overtaker as _footprint_overtaker
from touchdown.mcts.world import look_span as _look_span
from touchdown.mcts.world import nth_best as _nth_best
from touchdown.mcts.world import root_scores as _root_scores
from touchdown.mcts.world import world_value as _world_value


@_njit_plain
def _sigma_ref(kind: int, sigma: np.ndarray, cell: int, alt: int, rows: int, cols: int) -> float:
    """σ_ref over R(cell, alt) for the reachable-set entropic scores (§4); 0 otherwise."""
    if kind < KIND_ENTROPIC_MAX:
        return 0.0
    ci = cell // cols
    cj = cell % cols
    acc = 0.0 if kind == KIND_ENTROPIC_MAX else (np.inf if kind == KIND_ENTROPIC_MIN else 0.0)
    count = 0
    for i in range(max(ci - alt, 0), min(ci + alt, rows - 1) + 1):
        rem = alt - abs(i - ci)
        base = i * cols
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            s = sigma[base + j]
            if kind == KIND_ENTROPIC_MAX:
                acc = max(acc, s)
            elif kind == KIND_ENTROPIC_MIN:
                acc = min(acc, s)
            else:
                acc += s
            count += 1
    if kind == KIND_ENTROPIC_MEAN:
        return acc / count
    return acc


@_njit_plain
def _belief_target(
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
) -> int:
    """First row-major argmax over R(cell, alt) of ρ(μ, σ) − λ·d on the current belief (§5)."""
    ref = _sigma_ref(kind, sigma, cell, alt, rows, cols)
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = cell
    for i in range(max(ci - alt, 0), min(ci + alt, rows - 1) + 1):
        di = abs(i - ci)
        rem = alt - di
        base = i * cols
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            idx = base + j
            s = _cell_score(kind, mu[idx], sigma[idx], coef, half_beta, ref)
            v = s - lam * float(di + abs(j - cj))
            if v > best:
                best = v
                target = idx
    return target


class _Sensor(NamedTuple):
    """What a simulated look reads, fixed for a search (arguments of :func:`search_blackbox`).

    Attributes:
        prior: ``[rows * cols]`` μ_init.
        refinement: ``[rows * cols]`` the true Δ.
        span_ptr: ``[z + 2]`` start of each altitude's footprint row spans in ``span_*``
            (:func:`touchdown.mcts.policies.footprint_spans`).
        span_di: Row offset of each span.
        span_lo: First column offset of each span.
        span_hi: Last column offset of each span.
        weight: ``[z + 1]`` w(altitude).
        sigma_new: ``[z + 1]`` σ_noise·(1 − w(altitude)).
        skip: ``[z + 1]`` bool, altitudes whose sensing is a no-op and is skipped.

    """

    prior: np.ndarray
    refinement: np.ndarray
    span_ptr: np.ndarray
    span_di: np.ndarray
    span_lo: np.ndarray
    span_hi: np.ndarray
    weight: np.ndarray
    sigma_new: np.ndarray
    skip: np.ndarray


class _Edits(NamedTuple):
    """What one iteration of :func:`search_blackbox` wrote into its working belief.

    A look writes every cell of its footprint, row span by row span, whether or not the value
    changes; so the cells written in an iteration lie, row by row, inside a column range (the
    row's hull, which may also hold cells left at the root belief).

    Attributes:
        stamp: ``[rows * cols]`` the last iteration that wrote each cell (−1: none).
        hull_lo: ``[rows]`` first column written in the row this iteration (``cols``: none).
        hull_hi: ``[rows]`` last column written in the row this iteration (−1: none).
        counter: ``[4]`` the iteration, the first and last row written in it, and whether a
            look of it wrote anything (1) or the belief is still the root belief (0).

    """

    stamp: np.ndarray
    hull_lo: np.ndarray
    hull_hi: np.ndarray
    counter: np.ndarray


@njit(cache=True)
def _new_edits(rows: int, cols: int) -> _Edits:
    """Edits with nothing written (:func:`_restore` leaves them so after every iteration)."""
    counter = np.zeros(4, dtype=np.int64)
    counter[1] = rows
    counter[2] = -1
    return _Edits(
        np.full(rows * cols, -1, dtype=np.int64),
        np.full(rows, cols, dtype=np.int64),
        np.full(rows, -1, dtype=np.int64),
        counter,
    )


@_njit_plain
def _sorted_target(
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    cell: int,
    alt: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
    root_score: np.ndarray,
    heap: np.ndarray,
    order: np.ndarray,
    state: np.ndarray,
    edits: _Edits,
) -> int:
    """:func:`_belief_target` for a cell-local score, without scanning the whole reachable set.

    The cells written in this iteration (the row hulls of ``edits``) are scored on the
    current belief; every other cell still has its root score, and those are visited in
    decreasing root score (:func:`touchdown.mcts.world.nth_best`), stopping once a root score falls
    below the best objective (objective ≤ score since λ·d ≥ 0). A hull cell left at the root belief
    is scored twice, with the same value, which does not change the argmax (ties go to the lower
    index).
    """
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = -1
    counter = edits.counter
    for i in range(max(counter[1], ci - alt), min(counter[2], ci + alt) + 1):
        rem = alt - abs(i - ci)
        row = i * cols
        for j in range(max(edits.hull_lo[i], cj - rem), min(edits.hull_hi[i], cj + rem) + 1):
            idx = row + j
            d = abs(i - ci) + abs(j - cj)
            v = _cell_score(kind, mu[idx], sigma[idx], coef, half_beta, 0.0) - lam * float(d)
            if v > best or (v == best and idx < target):
                best = v
                target = idx
    it = counter[0]
    for k in range(order.shape[0]):
        idx = _nth_best(root_score, heap, order, state, k)
        if root_score[idx] < best:
            break
        if edits.stamp[idx] == it:
            continue
        d = abs(idx // cols - ci) + abs(idx % cols - cj)
        if d > alt:
            continue
        v = root_score[idx] - lam * float(d)
        if v > best or (v == best and idx < target):
            best = v
            target = idx
    if target < 0:
        return cell
    return target


@_njit_plain
def _restore(
    mu: np.ndarray,
    sigma: np.ndarray,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    edits: _Edits,
    rows: int,
    cols: int,
) -> None:
    """Put the rows' hulls back to the root belief (μ0, σ0) and empty them."""
    counter = edits.counter
    for i in range(counter[1], counter[2] + 1):
        lo = edits.hull_lo[i]
        hi = edits.hull_hi[i]
        if lo <= hi:
            row = i * cols
            for idx in range(np.uint64(row + lo), np.uint64(row + hi + 1)):
                mu[idx] = mu0[idx]
                sigma[idx] = sigma0[idx]
        edits.hull_lo[i] = cols
        edits.hull_hi[i] = -1
    counter[1] = rows
    counter[2] = -1
    counter[3] = 0


@_njit_plain
def _look(
    mu: np.ndarray,
    sigma: np.ndarray,
    sensor: _Sensor,
    world: _World,
    truth: np.ndarray,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    edits: _Edits,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
) -> bool:
    """A simulated look at (cell, alt) on the iteration's world; returns whether it wrote.

    It writes every cell of F(cell, alt) (stamped, and noted in its row's hull in ``edits``):
    designed (§3): μ ← prior + w·Δ on the true world, μ ← prior + w·(Ỹ − prior) on a drawn
    one, σ ← min(σ, σ_new); gaussian (§10): o = Ỹ + s·ε with ε drawn fresh for (iteration,
    cell, alt), then the Kalman update in the floating-point order of
    :class:`touchdown.sensors.GaussianSensor`. Ỹ of a drawn world is the counter-based draw
    of (iteration, cell), the same at every look of the iteration.
    """
    if sensor.skip[alt]:
        return False
    counter = edits.counter
    it = counter[0]
    w = sensor.weight[alt]
    s_new = sensor.sigma_new[alt]
    s2 = world.variance[alt]
    for k in range(sensor.span_ptr[alt], sensor.span_ptr[alt + 1]):
        i, lo, hi = _clipped_span(
            cell, k, sensor.span_di, sensor.span_lo, sensor.span_hi, rows, cols
        )
        if lo > hi:
            continue
        edits.hull_lo[i] = min(edits.hull_lo[i], lo)
        edits.hull_hi[i] = max(edits.hull_hi[i], hi)
        counter[1] = min(counter[1], i)
        counter[2] = max(counter[2], i)
        _look_span(
            mu, sigma, sensor.prior, sensor.refinement, truth, mu0, sigma0, edits.stamp,
            i * cols + lo, i * cols + hi, world.sampled, world.gaussian, world.key, it, alt, w,
            s_new, s2,
        )  # fmt: skip
    counter[3] = 1
    return True


@njit(cache=True)
def search_blackbox(
    mu0: np.ndarray,
    sigma0: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    truth: np.ndarray,
    rows: int,
    cols: int,
    root: int,
    z: int,
    iterations: int,
    c_uct: float,
    c_move: float,
    lam: float,
    kind: int,
    coef: float,
    half_beta: float,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    skip: np.ndarray,
    world: _World,
) -> tuple[int, np.ndarray, np.ndarray]:
    """UCT whose simulated belief is sensed on a simulated world; returns (action, Q, N).

    The world (``world``, :class:`touchdown.mcts.world.World`) is the truth under the designed
    update for ``mcts-blackbox`` (§6), the truth with noisy looks under the gaussian sensor, or a
    world drawn per iteration from the decision's belief for ``mcts-belief`` (§11); a landing is
    valued by that world's Y.

    Args:
        mu0: ``[rows * cols]`` belief mean of the decision (already sensed at the root).
        sigma0: ``[rows * cols]`` belief ambiguity of the decision.
        prior: ``[rows * cols]`` μ_init.
        refinement: ``[rows * cols]`` the true Δ.
        truth: ``[rows * cols]`` Y, the value of a landing cell.
        rows: Grid rows.
        cols: Grid columns.
        root: Flat cell of the decision.
        z: Altitude of the decision (≥ 1).
        iterations: Simulations.
        c_uct: Exploration constant.
        c_move: Cost of each lateral action in the return.
        lam: λ_travel of the rollout targets.
        kind: Compiled score kind (``KIND_*``).
        coef: k(α) of a linear score μ − k·σ (CVaR, EVaR).
        half_beta: β/2 of the entropic scores.
        span_ptr: ``[z + 2]`` start of each altitude's footprint row spans in ``span_*``
            (:func:`touchdown.mcts.policies.footprint_spans`).
        span_di: Row offset of each span.
        span_lo: First column offset of each span.
        span_hi: Last column offset of each span.
        weight: ``[z + 1]`` w(altitude) of §3.
        sigma_new: ``[z + 1]`` σ_noise·(1 − w(altitude)).
        skip: ``[z + 1]`` bool, altitudes whose sensing is a no-op and is skipped: w = 0
            while the root belief is still the prior with σ ≤ σ_noise (altitudes only fall
            along a path, so such a sensing writes μ = prior and leaves σ as it is), or no
            information (gaussian).
        world: What the looks and the landing value read (:class:`touchdown.mcts.world.World`).

    On the true world under the designed update, a rollout that starts while the simulated
    belief is still the root belief (no look of the iteration so far wrote, e.g. every step
    above z_upd) is a deterministic function of its (cell, alt): its landing cell and lateral
    moves are memoised for the search. On other worlds the looks differ between iterations and
    nothing is memoised.

    """
    tree = _new_tree(iterations, z, root)
    sensor = _Sensor(
        prior, refinement, span_ptr, span_di, span_lo, span_hi, weight, sigma_new, skip
    )
    mu = mu0.copy()
    sigma = sigma0.copy()
    n_cells = rows * cols
    edits = _new_edits(rows, cols)
    local = kind < KIND_ENTROPIC_MAX
    root_score, heap, order, state = _root_scores(kind, mu0, sigma0, coef, half_beta)
    memo = _new_memo(z, n_cells, iterations)
    memoise = not world.sampled and not world.gaussian
    for it in range(iterations):
        node = 0
        depth = 0
        lateral = 0
        edits.counter[0] = it
        while tree.alt[node] > 0:
            a = _select(tree, node, c_uct)
            tree.path_node[depth] = node
            tree.path_action[depth] = a
            depth += 1
            if a != _NONE:
                lateral += 1
            nxt = tree.child[node, a]
            expanded = nxt < 0
            node = _expand(tree, node, a, rows, cols) if expanded else nxt
            if tree.alt[node] > 0:
                _look(
                    mu, sigma, sensor, world, truth, mu0, sigma0, edits, tree.cell[node],
                    tree.alt[node], rows, cols,
                )  # fmt: skip
            if expanded:
                break
        cell = tree.cell[node]
        alt = tree.alt[node]
        n_pre = 0
        if memoise and alt > 0 and edits.counter[3] == 0:
            cell, alt, lateral, n_pre = _recall(memo, alt * n_cells + cell, cell, alt, lateral)
        if alt > 0:
            if local:
                target = _sorted_target(
                    kind, mu, sigma, cell, alt, cols, lam, coef, half_beta, root_score,
                    heap, order, state, edits,
                )  # fmt: skip
            else:
                target = _belief_target(
                    kind, mu, sigma, cell, alt, rows, cols, lam, coef, half_beta
                )
            while alt > 0:
                cell, moved = _greedy_step(cell, target, rows, cols)
                lateral += moved
                alt -= 1
                if alt == 0:
                    break
                if local:
                    before = _cell_score(kind, mu[target], sigma[target], coef, half_beta, 0.0)
                wrote = _look(
                    mu, sigma, sensor, world, truth, mu0, sigma0, edits, cell, alt, rows, cols
                )
                if memoise and edits.counter[3] == 0:
                    # still the root belief: this state's rollout is a function of (cell, alt)
                    n_pre = _pend(memo, n_pre, alt * n_cells + cell, lateral)
                if local:
                    if not wrote:
                        continue  # nothing changed: the target stays the argmax
                    after = _cell_score(kind, mu[target], sigma[target], coef, half_beta, 0.0)
                    if after >= before:
                        # only the footprint's cells can overtake the target
                        d = abs(target // cols - cell // cols) + abs(target % cols - cell % cols)
                        tv = after - lam * float(d)
                        fi = _footprint_overtaker(
                            kind, mu, sigma, span_ptr, span_di, span_lo, span_hi, cell, alt,
                            rows, cols, lam, coef, half_beta, tv, target,
                        )  # fmt: skip
                        if fi >= 0:
                            target = fi
                    else:
                        target = _sorted_target(
                            kind, mu, sigma, cell, alt, cols, lam, coef, half_beta,
                            root_score, heap, order, state, edits,
                        )  # fmt: skip
                else:
                    target = _belief_target(
                        kind, mu, sigma, cell, alt, rows, cols, lam, coef, half_beta
                    )
        _memorise(memo, n_pre, cell, lateral)
        value = _world_value(world, truth, mu0, sigma0, cell, it)
        _backpropagate(tree, depth, value - c_move * lateral)
        _restore(mu, sigma, mu0, sigma0, edits, rows, cols)
    return _root_result(tree)
