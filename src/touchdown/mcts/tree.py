"""The UCT tree the compiled searches share (model §6), in flat arrays indexed by node id.

A node is a (cell, altitude) reached by a sequence of actions from the root; node 0 is the
root. Per node and action: ``child`` (node id, −1 while untried), ``visits`` N(s, a) and
``q`` Q(s, a); per node: ``total`` N(s) = Σ_a N(s, a). At most one node is added per iteration,
so every array is preallocated with ``iterations + 1`` rows. Cells are row-major flat indices.

Selection, expansion, backpropagation, the root's choice and the greedy rollout step live here;
each search (:mod:`touchdown.mcts.frozen`, :mod:`touchdown.mcts.blackbox`,
:mod:`touchdown.mcts.blackbox_local`) is its own module on top of them, and all of them give
the same actions, visits and Q as :mod:`touchdown.mcts.reference`.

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

from touchdown.kernels import NONE as _NONE
from touchdown.kernels import move as _move
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.kernels import step_toward as _step_toward


@njit(cache=True)
def tree_capacity(iterations: int, z: int) -> int:
    """Rows to preallocate: one node per iteration plus the root, at most the full tree."""
    full = 1
    level = 1
    for _ in range(z):
        level *= 5
        full += level
        if full > iterations:
            return iterations + 1
    return min(full, iterations + 1)


class Tree(NamedTuple):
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
def new_tree(iterations: int, z: int, root: int) -> Tree:
    """A tree holding only the root (node 0) at (``root``, ``z``), with room for the search."""
    n_max = tree_capacity(iterations, z)
    tree = Tree(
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
def select(tree: Tree, node: int, c_uct: float) -> int:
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
def expand(tree: Tree, node: int, a: int, rows: int, cols: int) -> int:
    """Add the child of ``node`` by the untried action ``a`` to the tree; returns its id."""
    nxt = tree.size[0]
    tree.size[0] = nxt + 1
    tree.child[node, a] = nxt
    tree.cell[nxt] = _move(tree.cell[node], a, rows, cols)
    tree.alt[nxt] = tree.alt[node] - 1
    return nxt


@_njit_plain
def backpropagate(tree: Tree, depth: int, g: float) -> None:
    """Add the return ``g`` to the first ``depth`` steps of the path (incremental mean Q)."""
    for k in range(depth):
        n = tree.path_node[k]
        a = tree.path_action[k]
        tree.visits[n, a] += 1
        tree.total[n] += 1.0
        tree.q[n, a] += (g - tree.q[n, a]) / tree.visits[n, a]


@njit(cache=True)
def root_result(tree: Tree) -> tuple[int, np.ndarray, np.ndarray]:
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
def greedy_step(cell: int, target: int, rows: int, cols: int) -> tuple[int, int]:
    """One rollout step toward ``target`` (§5): (next cell, 1 if the step is lateral else 0)."""
    a = _step_toward(cell, target, rows, cols)
    return _move(cell, a, rows, cols), 0 if a == _NONE else 1
