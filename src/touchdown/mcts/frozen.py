"""The frozen-belief UCT search of model §6, compiled.

The score is a fixed ``[rows * cols]`` array for the whole search (``mcts-mean``,
``mcts-cvar``, ``mcts-entropic-max`` on the frozen belief; ``mcts-oracle`` on Y). The greedy
target of §5 then never changes while the rollout walks toward it (its objective rises by
λ_travel per step and no other cell's rises more), so a rollout is one argmax over the
reachable set, memoised per (cell, altitude) (:mod:`touchdown.mcts.memo`) — the reason 700
iterations cost a fraction of a millisecond. It gives the same actions, visits and Q as
:mod:`touchdown.mcts.reference`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from touchdown.kernels import NONE as _NONE
from touchdown.kernels import bounded_target as _bounded_target
from touchdown.kernels import frozen_target as _frozen_target
from touchdown.kernels import move as _move
from touchdown.kernels import row_bounds as _row_bounds
from touchdown.mcts.memo import slot_of as _slot
from touchdown.mcts.memo import table_size as _table_size
from touchdown.mcts.tree import new_tree as _new_tree
from touchdown.mcts.tree import root_result as _root_result
from touchdown.mcts.tree import select as _select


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
