"""The look-simulating UCT search for a cell-local score on a descent (models §6, §11).

The same search as :mod:`touchdown.mcts.blackbox` where a sensed cell's belief is fixed by the
lowest altitude that sensed it: the belief is kept lazily as one altitude tag per cell (no undo
log), the footprint's best cell is cached per (cell, altitude), and rollouts that start on the
root belief (above z_upd) are memoised. It gives the same actions, visits and Q as
:mod:`touchdown.mcts.reference`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from touchdown.kernels import NONE as _NONE
from touchdown.kernels import cell_score as _cell_score
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.mcts.memo import memorise as _memorise
from touchdown.mcts.memo import new_memo as _new_memo
from touchdown.mcts.memo import pend as _pend
from touchdown.mcts.memo import recall as _recall
from touchdown.mcts.memo import slot_of as _slot
from touchdown.mcts.memo import table_size as _table_size
from touchdown.mcts.rng import NORMAL_TABLE, normal_at
from touchdown.mcts.tree import backpropagate as _backpropagate
from touchdown.mcts.tree import expand as _expand
from touchdown.mcts.tree import greedy_step as _greedy_step
from touchdown.mcts.tree import new_tree as _new_tree
from touchdown.mcts.tree import root_result as _root_result
from touchdown.mcts.tree import select as _select
from touchdown.mcts.world import World as _World
from touchdown.mcts.world import clipped_span as _clipped_span
from touchdown.mcts.world import nth_best as _nth_best
from touchdown.mcts.world import root_scores as _root_scores
from touchdown.mcts.world import world_value as _world_value

#: The largest draw of :func:`touchdown.mcts.rng.normal_at`, for bounds.
NORMAL_MAX = float(NORMAL_TABLE.max())


@_njit_plain
def _footprint_best(
    kind: int,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    w: float,
    s: float,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
    fb_idx: np.ndarray,
    fb_val: np.ndarray,
) -> int:
    """First row-major argmax over F(cell, alt) ∩ R(cell, alt) of ρ − λ·d just after sensing
    at (cell, alt), with w = w(alt) and s = σ_new(alt); memoised in ``fb_idx``/``fb_val``
    (key ``alt * rows * cols + cell``).

    Right after that sensing every footprint cell holds μ = prior + w(alt)·Δ and
    σ = σ_new(alt) whatever the path before (under the conditions of
    :func:`search_blackbox_local`), so for a cell-local score the footprint's best objective
    depends on (cell, alt) alone; the cache lives as long as the terrain. Returns the key.
    """
    key = alt * rows * cols + cell
    if fb_idx[key] >= 0:
        return key
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = cell
    for k in range(off_ptr[alt], off_ptr[alt + 1]):
        i = ci + off_di[k]
        j = cj + off_dj[k]
        if i < 0 or i >= rows or j < 0 or j >= cols:
            continue
        d = abs(off_di[k]) + abs(off_dj[k])
        if d > alt:
            continue
        idx = i * cols + j
        m = prior[idx] + w * refinement[idx]
        v = _cell_score(kind, m, s, coef, half_beta, 0.0) - lam * float(d)
        if v > best:
            best = v
            target = idx
    fb_idx[key] = target
    fb_val[key] = best
    return key


@njit(cache=True, inline="always")
def _tagged_score(
    kind: int,
    a: int,
    root_s: float,
    prior_i: float,
    ref_i: float,
    mu0_i: float,
    sigma0_i: float,
    w_a: float,
    s_a: float,
    sampled: bool,
    key: int,
    it: int,
    idx: int,
    coef: float,
    half_beta: float,
) -> float:
    """Score of cell ``idx`` on the lazily sensed belief of :func:`search_blackbox_local`.

    ``a`` is the altitude of the cell's lowest sensing in iteration ``it`` (0: none, the cell
    still has its root score ``root_s``); then μ = prior + w(a)·Δ and σ = σ_new(a), with
    w_a = w(a), s_a = σ_new(a), in the floating-point order of
    :func:`touchdown.mcts.world.look_span`: Δ is the true refinement ``ref_i``, or on a drawn world
    (``sampled``, mcts-belief) Ỹ − prior with Ỹ = μ0 + σ0·N. Scalars only, so a call costs no
    reference counting.
    """
    if a == 0:
        return root_s
    if sampled:
        y = mu0_i + sigma0_i * normal_at(key, it, idx, 0)
        delta = y - prior_i
    else:
        delta = ref_i
    return _cell_score(kind, prior_i + w_a * delta, s_a, coef, half_beta, 0.0)


@_njit_plain
def _cell_tagged_score(
    kind: int,
    idx: int,
    tag: np.ndarray,
    base: int,
    root_score: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    sampled: bool,
    key: int,
    it: int,
    coef: float,
    half_beta: float,
) -> float:
    """:func:`_tagged_score` of cell ``idx``, read off its tag (``base + alt`` when sensed
    in this iteration at ``alt``) and the arrays of :func:`search_blackbox_local`.
    """
    a = max(tag[idx] - base, 0)
    return _tagged_score(
        kind, a, root_score[idx], prior[idx], refinement[idx], mu0[idx], sigma0[idx],
        weight[a], sigma_new[a], sampled, key, it, idx, coef, half_beta,
    )  # fmt: skip


@_njit_plain
def _tag_footprint(
    tag: np.ndarray,
    code: int,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
) -> None:
    """Mark F(cell, alt) as last sensed at the altitude of ``code``, row span by row span."""
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i, lo, hi = _clipped_span(cell, k, span_di, span_lo, span_hi, rows, cols)
        row = i * cols
        for j in range(lo, hi + 1):
            tag[row + j] = code


@_njit_plain
def _tagged_target(
    kind: int,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
    tag: np.ndarray,
    base: int,
    root_score: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    heap: np.ndarray,
    order: np.ndarray,
    state: np.ndarray,
    bound: float,
    sampled: bool,
    key: int,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    it: int,
) -> int:
    """First row-major argmax over R(cell, alt) of ρ − λ·d on the lazily sensed belief (§5).

    No cell's score exceeds its root score by more than ``bound`` (``rise`` of
    :func:`search_blackbox_local`), so cells are visited in decreasing root score and the
    visit stops once a root score plus ``bound`` falls below the best objective (objective ≤
    score since λ·d ≥ 0). After |R(cell, alt)| visits the reachable set is scanned instead.
    """
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = -1
    limit = 2 * alt * (alt + 1) + 1
    n = order.shape[0]
    if limit < n:
        n = limit
    for k in range(n):
        idx = _nth_best(root_score, heap, order, state, k)
        if root_score[idx] + bound < best:
            if target < 0:
                return cell
            return target
        d = abs(idx // cols - ci) + abs(idx % cols - cj)
        if d > alt:
            continue
        s = _cell_tagged_score(
            kind, idx, tag, base, root_score, prior, refinement, mu0, sigma0, weight, sigma_new,
            sampled, key, it, coef, half_beta,
        )  # fmt: skip
        v = s - lam * float(d)
        if v > best or (v == best and idx < target):
            best = v
            target = idx
    if n == order.shape[0]:
        return cell if target < 0 else target
    best = -np.inf
    target = cell
    for i in range(max(ci - alt, 0), min(ci + alt, rows - 1) + 1):
        di = abs(i - ci)
        rem = alt - di
        row = i * cols
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            idx = row + j
            s = _cell_tagged_score(
                kind, idx, tag, base, root_score, prior, refinement, mu0, sigma0, weight,
                sigma_new, sampled, key, it, coef, half_beta,
            )  # fmt: skip
            v = s - lam * float(di + abs(j - cj))
            if v > best:
                best = v
                target = idx
    return target


@_njit_plain
def _footprint_scan(
    kind: int,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    prior: np.ndarray,
    w: float,
    s: float,
    key: int,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    it: int,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    coef: float,
    half_beta: float,
    bound: bool,
) -> tuple[int, float]:
    """(first row-major argmax, its objective) over F(cell, alt) ∩ R(cell, alt) of ρ − λ·d
    just after a look at (cell, alt) on iteration ``it``'s drawn world (key ``key``), where
    every footprint cell holds μ = prior + w·(Ỹ − prior), σ = s (w = w(alt), s = σ_new(alt)).

    With ``bound`` the draw is replaced by its largest value μ0 + σ0·max N, which gives an
    upper bound of every iteration's objective there (w ≥ 0 and the score rises with μ).
    """
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = cell
    for k in range(off_ptr[alt], off_ptr[alt + 1]):
        i = ci + off_di[k]
        j = cj + off_dj[k]
        if i < 0 or i >= rows or j < 0 or j >= cols:
            continue
        d = abs(off_di[k]) + abs(off_dj[k])
        if d > alt:
            continue
        idx = i * cols + j
        if bound:
            y = mu0[idx] + sigma0[idx] * NORMAL_MAX
        else:
            y = mu0[idx] + sigma0[idx] * normal_at(key, it, idx, 0)
        m = prior[idx] + w * (y - prior[idx])
        v = _cell_score(kind, m, s, coef, half_beta, 0.0) - lam * float(d)
        if v > best:
            best = v
            target = idx
    return target, best


@njit(cache=True)
def _rise_bounds(
    kind: int,
    mu0: np.ndarray,
    sigma0: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    root_score: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    skip: np.ndarray,
    z: int,
    sampled: bool,
    coef: float,
    half_beta: float,
) -> np.ndarray:
    """``[z + 1]``: rise[alt] bounds score − root score r of every cell once the lowest
    sensing of an iteration of :func:`search_blackbox_local` is at alt (0 above every sensing).

    A footprint sensed at a ≥ alt holds m = p + w(a)·δ and σ_new(a) (p prior, δ = Δ, or
    Ỹ − p on a drawn world, at most μ0 + σ0·max N − p), and a cell-local score is m − c(σ),
    so score − r = (1 − w)(p − r) + w(p + δ − r) − c(σ_new(a)) ≤ (1 − w)·max(p − r) +
    w·max(p + δ − r) − c(σ_new(a)) for w in [0, 1]: two maxima over the grid, not a pass per
    altitude. The relative margin covers the rounding.
    """
    low = -np.inf
    high = -np.inf
    scale = 0.0
    for idx in range(prior.shape[0]):
        p = prior[idx]
        r = root_score[idx]
        d = (mu0[idx] + sigma0[idx] * NORMAL_MAX) - p if sampled else refinement[idx]
        low = max(low, p - r)
        high = max(high, p + d - r)
        scale = max(scale, abs(p) + abs(d) + abs(r))
    rise = np.zeros(z + 1, dtype=np.float64)
    if not (np.isfinite(low) and np.isfinite(high) and np.isfinite(scale)):
        rise[:] = np.inf  # a non-finite belief or score: no bound, every search scans
        return rise
    top = 0.0
    for a in range(z - 1, 0, -1):
        if not skip[a]:
            w = weight[a]
            c_a = _cell_score(kind, 0.0, sigma_new[a], coef, half_beta, 0.0)
            top = max(top, (1.0 - w) * low + w * high + c_a)
            top = top + 1e-9 * (1.0 + top + scale)
        rise[a] = top
    return rise


@njit(cache=True)
def search_blackbox_local(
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
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    skip: np.ndarray,
    fb_idx: np.ndarray,
    fb_val: np.ndarray,
    world: _World,
) -> tuple[int, np.ndarray, np.ndarray]:
    """:func:`touchdown.mcts.blackbox.search_blackbox` for a cell-local score (mean, CVaR, EVaR,
    entropic-cell), the same search with a lazily sensed belief; returns (action, Q, N). The world
    is the truth (``mcts-blackbox``) or drawn per iteration from the root belief (``mcts-belief``,
    §11), with designed looks (§3) in both.

    Valid when every simulated sensing leaves its footprint at exactly μ = prior + w(alt)·Δ,
    σ = σ_new(alt): always for μ; for σ when σ0 ≥ σ_new(alt) at every simulated altitude
    and σ_new does not rise as the altitude falls (checked by the caller; true on a descent).
    Then a cell's simulated belief is fixed by the lowest altitude at which the iteration
    sensed it, kept as a tag (``iteration·(z + 1) + alt``; older tags mean the root belief):
    a sensing step writes one integer per footprint cell, row span by row span
    (``span_*``, :func:`touchdown.mcts.policies.footprint_spans`), and nothing is undone.

    After a sensing step that does not lower the target's score the new target is the better
    of the old one and the footprint's best cell, cached per (cell, alt) in ``fb_idx`` /
    ``fb_val`` across decisions (:func:`_footprint_best`); otherwise it is searched by
    :func:`_tagged_target`. Rollouts that start on the root belief are memoised per
    (cell, alt) as in :func:`touchdown.mcts.blackbox.search_blackbox`. On a drawn world the
    footprint's best cell differs between iterations: it is scanned (:func:`_footprint_scan`) only
    where an upper bound of it, cached per (cell, alt) for the search, reaches the target's
    objective; nothing is memoised, and the bounds of :func:`_tagged_target` use the largest draw.
    Other arguments as there.
    """
    sampled = world.sampled
    key = world.key
    tree = _new_tree(iterations, z, root)
    n_cells = rows * cols
    root_score, heap, order, state = _root_scores(kind, mu0, sigma0, coef, half_beta)
    rise = _rise_bounds(
        kind, mu0, sigma0, prior, refinement, root_score, weight, sigma_new, skip, z, sampled,
        coef, half_beta,
    )  # fmt: skip
    stride = z + 1
    tag = np.zeros(n_cells, dtype=np.int64)
    memo = _new_memo(z, n_cells, iterations)
    # footprint bounds of this root belief (drawn worlds), per (cell, alt) key, filled lazily
    # in a table sized to the looks of the search, as the memo is
    ub_slots = _table_size(iterations * z, (z + 1) * n_cells) if sampled else 1
    ub_key = np.full(ub_slots, -1, dtype=np.int64)
    ub_val = np.empty(ub_slots, dtype=np.float64)
    ub_dense = ub_slots == (z + 1) * n_cells
    for it in range(iterations):
        base = it * stride
        node = 0
        depth = 0
        lateral = 0
        dirty = False  # a sensing of this iteration may have changed the belief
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
            na = tree.alt[node]
            if na > 0 and not skip[na]:
                _tag_footprint(
                    tag, base + na, tree.cell[node], na, rows, cols, span_ptr, span_di, span_lo,
                    span_hi,
                )  # fmt: skip
                dirty = True
            if expanded:
                break
        cell = tree.cell[node]
        alt = tree.alt[node]
        n_pre = 0
        if alt > 0 and not dirty and not sampled:
            cell, alt, lateral, n_pre = _recall(memo, alt * n_cells + cell, cell, alt, lateral)
        if alt > 0:
            target = _tagged_target(
                kind, cell, alt, rows, cols, lam, coef, half_beta, tag, base, root_score, prior,
                refinement, weight, sigma_new, heap, order, state, rise[alt], sampled, key, mu0,
                sigma0, it,
            )  # fmt: skip
            while alt > 0:
                cell, moved = _greedy_step(cell, target, rows, cols)
                lateral += moved
                alt -= 1
                if alt == 0:
                    break
                if skip[alt]:
                    if not dirty and not sampled:
                        # still the root belief: this state's rollout is a function of (cell, alt)
                        n_pre = _pend(memo, n_pre, alt * n_cells + cell, lateral)
                    continue  # nothing changes: the target stays the argmax (as when frozen)
                before = _cell_tagged_score(
                    kind, target, tag, base, root_score, prior, refinement, mu0, sigma0, weight,
                    sigma_new, sampled, key, it, coef, half_beta,
                )  # fmt: skip
                _tag_footprint(
                    tag, base + alt, cell, alt, rows, cols, span_ptr, span_di, span_lo, span_hi
                )
                dirty = True
                after = _cell_tagged_score(
                    kind, target, tag, base, root_score, prior, refinement, mu0, sigma0, weight,
                    sigma_new, sampled, key, it, coef, half_beta,
                )  # fmt: skip
                if after >= before:
                    # only footprint cells can overtake it (as argued in _footprint_overtaker)
                    ci = cell // cols
                    cj = cell % cols
                    tv = after - lam * float(abs(target // cols - ci) + abs(target % cols - cj))
                    fkey = alt * n_cells + cell
                    if sampled:  # scan the footprint where its bound reaches the target
                        slot = _slot(ub_key, ub_dense, fkey)
                        if ub_key[slot] != fkey:
                            ub_key[slot] = fkey
                            ub_val[slot] = _footprint_scan(
                                kind, off_ptr, off_di, off_dj, prior, weight[alt],
                                sigma_new[alt], key, mu0, sigma0, it, cell, alt, rows, cols, lam,
                                coef, half_beta, True,
                            )[1]  # fmt: skip
                        if ub_val[slot] < tv:
                            continue
                        fi, fv = _footprint_scan(
                            kind, off_ptr, off_di, off_dj, prior, weight[alt], sigma_new[alt],
                            key, mu0, sigma0, it, cell, alt, rows, cols, lam, coef, half_beta,
                            False,
                        )  # fmt: skip
                    else:
                        _footprint_best(
                            kind, off_ptr, off_di, off_dj, prior, refinement, weight[alt],
                            sigma_new[alt], cell, alt, rows, cols, lam, coef, half_beta, fb_idx,
                            fb_val,
                        )  # fmt: skip
                        fi = fb_idx[fkey]
                        fv = fb_val[fkey]
                    if fv > tv or (fv == tv and fi < target):
                        target = fi
                else:
                    target = _tagged_target(
                        kind, cell, alt, rows, cols, lam, coef, half_beta, tag, base, root_score,
                        prior, refinement, weight, sigma_new, heap, order, state, rise[alt],
                        sampled, key, mu0, sigma0, it,
                    )  # fmt: skip
        _memorise(memo, n_pre, cell, lateral)
        value = _world_value(world, truth, mu0, sigma0, cell, it)
        _backpropagate(tree, depth, value - c_move * lateral)
    return _root_result(tree)
