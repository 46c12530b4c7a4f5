"""Compiled UCT search over a deterministic descent (model §6), in flat arrays indexed by node id.

A node is a (cell, altitude) reached by a sequence of actions from the root; node 0 is the
root. Per node and action: ``child`` (node id, −1 while untried), ``visits`` N(s, a) and
``q`` Q(s, a); per node: ``total`` N(s) = Σ_a N(s, a). At most one node is added per iteration,
so every array is preallocated with ``iterations + 1`` rows. Cells are row-major flat indices.

Three kernels share the tree code (:class:`_Tree`: selection, expansion, backpropagation,
the root's choice) and the greedy rollout step:

- :func:`search_frozen` — the score is a fixed ``[rows * cols]`` array for the whole search
  (``mcts-mean``, ``mcts-cvar``, ``mcts-entropic-max`` on the frozen belief; ``mcts-oracle``
  on Y). The greedy target of §5 then never changes while the rollout walks toward it (its
  objective rises by λ_travel per step and no other cell's rises more), so a rollout is one
  argmax over the reachable set, memoised per (cell, altitude).
- :func:`search_blackbox` — the belief is sensed (§3, with the true refinement) after every
  simulated step; a working copy of the root belief is edited in place: a look writes its
  whole footprint row span by row span, in loops compiled to vector instructions, and the
  rows' column hulls written in an iteration are reset to the root belief when it ends.
  With a cell-local score only footprint cells change their score, so the rollout target is
  updated from the footprint alone (:func:`_footprint_overtaker`).
- :func:`search_blackbox_local` — the same search for a cell-local score on a descent, where
  a sensed cell's belief is fixed by the lowest altitude that sensed it: the belief is kept
  lazily as one altitude tag per cell (no undo log), the footprint's best cell is cached per
  (cell, altitude), and rollouts that start on the root belief (above z_upd) are memoised.

All three give the same actions, visits and Q as :mod:`touchdown.mcts.reference`.

Everything is compiled with ``numba.njit(cache=True)``; nothing recompiles on a second run.
Helpers called per step or per cell that allocate nothing are compiled with ``_nrt=False``
(no reference counting) and take arrays, never tuples of arrays, where they can: numba
increments and decrements the count of every array a call binds (atomic operations, ≈ 10 ns
a pair), which had cost ``mcts-belief`` more than half of its decision time.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from touchdown.kernels import (  # noqa: F401  (KIND_* are the kinds callers pass)
    KIND_ENTROPIC_CELL,
    KIND_ENTROPIC_MAX,
    KIND_ENTROPIC_MEAN,
    KIND_ENTROPIC_MIN,
    KIND_LINEAR,
    KIND_MEAN,
)
from touchdown.kernels import NONE as _NONE
from touchdown.kernels import bounded_target as _bounded_target
from touchdown.kernels import cell_score as _cell_score
from touchdown.kernels import frozen_target as _frozen_target
from touchdown.kernels import move as _move
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.kernels import njit_vector as _njit_vector
from touchdown.kernels import row_bounds as _row_bounds
from touchdown.kernels import step_toward as _step_toward
from touchdown.mcts.rng import NORMAL_TABLE, normal_at
from touchdown.mcts.rng import normal_at_inline as _normal_at

#: The largest draw of :func:`touchdown.mcts.rng.normal_at`, for bounds.
NORMAL_MAX = float(NORMAL_TABLE.max())


@njit(cache=True)
def _tree_capacity(iterations: int, z: int) -> int:
    """Rows to preallocate: one node per iteration plus the root, at most the full tree."""
    full = 1
    level = 1
    for _ in range(z):
        level *= 5
        full += level
        if full > iterations:
            return iterations + 1
    return min(full, iterations + 1)


class _Tree(NamedTuple):
    """The flat tree of the module docstring, with the path of the current iteration.

    Attributes:
        child: ``[n_max, 5]`` child node id per action, −1 while untried.
        visits: ``[n_max, 5]`` N(s, a).
        q: ``[n_max, 5]`` Q(s, a).
        total: ``[n_max]`` N(s) = Σ_a N(s, a).
        cell: ``[n_max]`` flat cell of each node.
        alt: ``[n_max]`` altitude of each node.
        size: ``[1]`` nodes in use.
        path_node: ``[z + 1]`` the nodes the iteration walked through, root first.
        path_action: ``[z + 1]`` the action taken at each of them.

    """

    child: np.ndarray
    visits: np.ndarray
    q: np.ndarray
    total: np.ndarray
    cell: np.ndarray
    alt: np.ndarray
    size: np.ndarray
    path_node: np.ndarray
    path_action: np.ndarray


@njit(cache=True)
def _new_tree(iterations: int, z: int, root: int) -> _Tree:
    """A tree holding only the root (node 0) at (``root``, ``z``), with room for the search."""
    n_max = _tree_capacity(iterations, z)
    tree = _Tree(
        np.full((n_max, 5), -1, dtype=np.int64),
        np.zeros((n_max, 5), dtype=np.int64),
        np.zeros((n_max, 5), dtype=np.float64),
        np.zeros(n_max, dtype=np.float64),
        np.empty(n_max, dtype=np.int64),
        np.empty(n_max, dtype=np.int64),
        np.ones(1, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
    )
    tree.cell[0] = root
    tree.alt[0] = z
    return tree


@_njit_plain
def _select(tree: _Tree, node: int, c_uct: float) -> int:
    """The first untried action, else the UCB maximiser (ties in action order)."""
    for a in range(5):
        if tree.child[node, a] < 0:
            return a
    log_n = np.log(tree.total[node])
    best = -np.inf
    chosen = 0
    for a in range(5):
        u = tree.q[node, a] + c_uct * np.sqrt(log_n / tree.visits[node, a])
        if u > best:
            best = u
            chosen = a
    return chosen


@_njit_plain
def _expand(tree: _Tree, node: int, a: int, rows: int, cols: int) -> int:
    """Add the child of ``node`` by the untried action ``a`` to the tree; returns its id."""
    nxt = tree.size[0]
    tree.size[0] = nxt + 1
    tree.child[node, a] = nxt
    tree.cell[nxt] = _move(tree.cell[node], a, rows, cols)
    tree.alt[nxt] = tree.alt[node] - 1
    return nxt


@_njit_plain
def _backpropagate(tree: _Tree, depth: int, g: float) -> None:
    """Add the return ``g`` to the first ``depth`` steps of the path (incremental mean Q)."""
    for k in range(depth):
        n = tree.path_node[k]
        a = tree.path_action[k]
        tree.visits[n, a] += 1
        tree.total[n] += 1.0
        tree.q[n, a] += (g - tree.q[n, a]) / tree.visits[n, a]


@njit(cache=True)
def _root_result(tree: _Tree) -> tuple[int, np.ndarray, np.ndarray]:
    """(root action, Q [5], N [5]): the highest mean Q among the tried actions, ties in
    action order.
    """
    best = -np.inf
    chosen = -1
    for a in range(5):
        if tree.visits[0, a] > 0 and (chosen < 0 or tree.q[0, a] > best):
            best = tree.q[0, a]
            chosen = a
    return chosen, tree.q[0].copy(), tree.visits[0].copy()


@njit(cache=True)
def _greedy_step(cell: int, target: int, rows: int, cols: int) -> tuple[int, int]:
    """One rollout step toward ``target`` (§5): (next cell, 1 if the step is lateral else 0)."""
    a = _step_toward(cell, target, rows, cols)
    return _move(cell, a, rows, cols), 0 if a == _NONE else 1


@njit(cache=True)
def _table_size(entries: int, dense: int) -> int:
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
def _slot(slot_key: np.ndarray, dense: bool, key: int) -> int:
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


class _RolloutMemo(NamedTuple):
    """Rollouts that start on the root belief, memoised per (cell, alt) for one search under the
    key ``alt * rows * cols + cell``, in a table sized to the search (:func:`_table_size`).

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
def _new_memo(z: int, n_cells: int, iterations: int) -> _RolloutMemo:
    """An empty rollout memo for a search from altitude ``z``: each iteration stores at most
    z + 1 states.
    """
    dense = (z + 1) * n_cells
    size = _table_size(iterations * (z + 1), dense)
    return _RolloutMemo(
        np.full(size, -1, dtype=np.int64),
        np.empty(size, dtype=np.int64),
        np.empty(size, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
        np.empty(z + 1, dtype=np.int64),
        size == dense,
    )


@_njit_plain
def _pend(memo: _RolloutMemo, n_pending: int, key: int, lateral: int) -> int:
    """Note that the rollout reached the state ``key`` on the root belief; returns the new count."""
    memo.key[n_pending] = key
    memo.start[n_pending] = lateral
    return n_pending + 1


@_njit_plain
def _recall(
    memo: _RolloutMemo, key: int, cell: int, alt: int, lateral: int
) -> tuple[int, int, int, int]:
    """Start a rollout at (cell, alt) = ``key`` on the root belief: (cell, alt, lateral, pending
    states).

    A memoised rollout lands at once: (landing cell, 0, lateral + its moves, 0); otherwise the
    state is the first pending one.
    """
    slot = _slot(memo.slot_key, memo.dense, key)
    if memo.slot_key[slot] == key:
        return memo.land[slot], 0, lateral + memo.lateral[slot], 0
    return cell, alt, lateral, _pend(memo, 0, key, lateral)


@_njit_plain
def _memorise(memo: _RolloutMemo, n_pending: int, cell: int, lateral: int) -> None:
    """Store the finished rollout (landing ``cell``, ``lateral`` moves in all) for every
    pending state.
    """
    for k in range(n_pending):
        key = memo.key[k]
        slot = _slot(memo.slot_key, memo.dense, key)
        memo.slot_key[slot] = key
        memo.land[slot] = cell
        memo.lateral[slot] = lateral - memo.start[k]


@njit(cache=True)
def search_frozen(
    score: np.ndarray,
    value: np.ndarray,
    rows: int,
    cols: int,
    root: int,
    z: int,
    iterations: int,
    c_uct: float,
    c_move: float,
    lam: float,
) -> tuple[int, np.ndarray, np.ndarray]:
    """UCT with a fixed rollout score; returns (root action, Q [5], N [5]).

    Args:
        score: ``[rows * cols]`` score the greedy rollouts target.
        value: ``[rows * cols]`` value of a landing cell (the score itself, or Y).
        rows: Grid rows.
        cols: Grid columns.
        root: Flat cell of the decision.
        z: Altitude of the decision (≥ 1): the tree's depth to touchdown.
        iterations: Simulations.
        c_uct: Exploration constant.
        c_move: Cost of each lateral action in the return.
        lam: λ_travel of the rollout targets.

    """
    # The walk, expansion and backpropagation are written out on local arrays here, not
    # through _expand / _backpropagate as in the other kernels: in this, the cheapest kernel,
    # those helpers measured ~5% slower per decision (benchmarks/mcts_time.py).
    tree = _new_tree(iterations, z, root)
    child, visits, q, total, node_cell, node_alt, _size, path_node, path_action = tree
    # greedy targets per (cell, alt), one lookup per iteration: sized to the search
    memo_size = _table_size(iterations + 1, (z + 1) * rows * cols)
    memo_dense = memo_size == (z + 1) * rows * cols
    memo_key = np.full(memo_size, -1, dtype=np.int64)
    memo_target = np.empty(memo_size, dtype=np.int64)
    bounded = lam >= 0.0 and z > 8  # row bounds pay off once the diamonds are large
    row_max = _row_bounds(score, root, z, rows, cols) if bounded else np.empty(0)
    n_nodes = 1
    for _ in range(iterations):
        node = 0
        depth = 0
        lateral = 0
        while node_alt[node] > 0:
            a = _select(tree, node, c_uct)
            path_node[depth] = node
            path_action[depth] = a
            depth += 1
            if a != _NONE:
                lateral += 1
            nxt = child[node, a]
            if nxt < 0:
                nxt = n_nodes
                n_nodes += 1
                child[node, a] = nxt
                node_cell[nxt] = _move(node_cell[node], a, rows, cols)
                node_alt[nxt] = node_alt[node] - 1
                node = nxt
                break
            node = nxt
        cell = node_cell[node]
        alt = node_alt[node]
        if alt > 0:
            key = alt * rows * cols + cell
            slot = _slot(memo_key, memo_dense, key)
            if memo_key[slot] == key:
                target = memo_target[slot]
            else:
                if bounded:
                    target = _bounded_target(score, row_max, cell, alt, rows, cols, lam)
                else:
                    target = _frozen_target(score, cell, alt, rows, cols, lam)
                memo_key[slot] = key
                memo_target[slot] = target
            # the walk to the target, then ``none`` on it (§5): one lateral move per step
            lateral += abs(target // cols - cell // cols) + abs(target % cols - cell % cols)
            cell = target
        g = value[cell] - c_move * lateral
        for k in range(depth):
            n = path_node[k]
            a = path_action[k]
            visits[n, a] += 1
            total[n] += 1.0
            q[n, a] += (g - q[n, a]) / visits[n, a]
    return _root_result(tree)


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


@_njit_plain
def _ranks_before(score: np.ndarray, a: int, b: int) -> bool:
    """Whether cell ``a`` comes before ``b`` in decreasing score, ties by index, NaN scores
    last (the stable order of ``argsort(-score)``).
    """
    sa = score[a]
    sb = score[b]
    if sa != sa or sb != sb:  # a NaN: after every number, NaNs by index
        return sb != sb and (sa == sa or a < b)
    return sa > sb or (sa == sb and a < b)


@_njit_plain
def _sift_down(heap: np.ndarray, n: int, i: int, score: np.ndarray) -> None:
    """Restore the heap property of ``heap[:n]`` below position ``i`` (best cell on top)."""
    while True:
        c = 2 * i + 1
        if c >= n:
            return
        if c + 1 < n and _ranks_before(score, heap[c + 1], heap[c]):
            c += 1
        if not _ranks_before(score, heap[c], heap[i]):
            return
        heap[i], heap[c] = heap[c], heap[i]
        i = c


@njit(cache=True)
def _root_scores(
    kind: int, mu0: np.ndarray, sigma0: np.ndarray, coef: float, half_beta: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(score of every cell on the root belief, heap, order, state) of a cell-local score.

    The cells in decreasing score, ties by index, are produced lazily (:func:`_nth_best`): a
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
        _sift_down(heap, n, i, root_score)
    state = np.zeros(2, dtype=np.int64)
    state[1] = n
    return root_score, heap, np.empty(n, dtype=np.int64), state


@_njit_plain
def _nth_best(
    score: np.ndarray, heap: np.ndarray, order: np.ndarray, state: np.ndarray, k: int
) -> int:
    """The ``k``-th cell (from 0, k < cells) in decreasing root score, ties by index, popping
    the heap of :func:`_root_scores` as far as needed.
    """
    while state[0] <= k:
        n = state[1] - 1
        order[state[0]] = heap[0]
        heap[0] = heap[n]
        state[1] = n
        _sift_down(heap, n, 0, score)
        state[0] += 1
    return order[k]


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
    decreasing root score (:func:`_nth_best`), stopping once a root score falls below the best
    objective (objective ≤ score since λ·d ≥ 0). A hull cell left at the root belief is
    scored twice, with the same value, which does not change the argmax (ties go to the lower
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


class _World(NamedTuple):
    """The world a blackbox-style search simulates its looks on (arguments of
    :func:`search_blackbox`). With neither flag the search is the original ``mcts-blackbox``
    of §6.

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
def _world_value(
    world: _World, truth: np.ndarray, mu0: np.ndarray, sigma0: np.ndarray, idx: int, it: int
) -> float:
    """Y(idx) of the iteration's world: the truth, or the draw μ0 + σ0·N of iteration ``it``."""
    if world.sampled:
        return mu0[idx] + sigma0[idx] * normal_at(world.key, it, idx, 0)
    return truth[idx]


@njit(cache=True, inline="always")
def _kalman(mu: np.ndarray, sigma: np.ndarray, idx: int, obs: float, s2: float) -> None:
    """The gaussian sensor's update of cell ``idx`` by an observation ``obs`` of variance s²,
    in the floating-point order of :class:`touchdown.sensors.GaussianSensor` (inlined, so
    that the loops of :func:`_look_span` stay vector loops).
    """
    var = sigma[idx] * sigma[idx]
    gain = var / (var + s2)
    mu[idx] = mu[idx] + gain * (obs - mu[idx])
    sigma[idx] = np.sqrt(var * (1.0 - gain))


@njit(cache=True, inline="always")
def _clipped_span(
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
def _look_span(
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
    """The look of :func:`_look` on the cells ``first … last`` of one row.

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
                _kalman(mu, sigma, idx, y + sd * _normal_at(key, it, idx, tag), s2)
                stamp[idx] = it
        else:
            for idx in range(lo, hi):
                _kalman(mu, sigma, idx, truth[idx] + sd * _normal_at(key, it, idx, tag), s2)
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


@_njit_vector
def _span_beats(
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
def _footprint_overtaker(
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
    index) is an or-reduction per span (:func:`_span_beats`); only then is the best of them
    searched, ties (−inf included) to the lower index (the spans come in row-major order),
    NaN never.
    """
    cj = cell % cols
    hit = False
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i, lo, hi = _clipped_span(cell, k, span_di, span_lo, span_hi, rows, cols)
        if lo <= hi and _span_beats(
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
        i, lo, hi = _clipped_span(cell, k, span_di, span_lo, span_hi, rows, cols)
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

    The world (``world``, :class:`_World`) is the truth under the designed update for
    ``mcts-blackbox`` (§6), the truth with noisy looks under the gaussian sensor, or a world
    drawn per iteration from the decision's belief for ``mcts-belief`` (§11); a landing is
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
        world: What the looks and the landing value read (:class:`_World`).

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
    w_a = w(a), s_a = σ_new(a), in the floating-point order of :func:`_look_span`:
    Δ is the true refinement ``ref_i``, or on a drawn world (``sampled``, mcts-belief)
    Ỹ − prior with Ỹ = μ0 + σ0·N. Scalars only, so a call costs no reference counting.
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
    """:func:`search_blackbox` for a cell-local score (mean, CVaR, EVaR, entropic-cell), the
    same search with a lazily sensed belief; returns (action, Q, N). The world is the truth
    (``mcts-blackbox``) or drawn per iteration from the root belief (``mcts-belief``, §11),
    with designed looks (§3) in both.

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
    (cell, alt) as in :func:`search_blackbox`. On a drawn world the footprint's best cell
    differs between iterations: it is scanned (:func:`_footprint_scan`) only where an upper
    bound of it, cached per (cell, alt) for the search, reaches the target's objective;
    nothing is memoised, and the bounds of :func:`_tagged_target` use the largest draw.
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
