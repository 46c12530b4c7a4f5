"""A plain-Python UCT of SPEC §6: small, readable and slow; the compiled search is tested
against it.

Nothing here is optimised: every rollout step re-plans with the §5 greedy planner
(:class:`touchdown.planners.OneStepPlanner`) and every simulated state carries its own belief.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from touchdown.grid import ACTIONS, NONE, move, reachable_mask
from touchdown.mcts.settings import MCTSSettings
from touchdown.params import Params
from touchdown.planners import OneStepPlanner
from touchdown.scores import Score, get_score
from touchdown.sensing import Belief, sense
from touchdown.terrain import Terrain


def _fixed_score(values: np.ndarray) -> Score:
    """A score that ignores the belief and returns ``values`` (a frozen score map)."""

    def score(mu, sigma, reachable, *, beta, alpha):  # type: ignore[no-untyped-def]
        return values

    return score


@dataclass
class _Node:
    cell: tuple[int, int]
    z: int
    belief: Belief
    children: list[_Node | None] = field(default_factory=lambda: [None] * len(ACTIONS))
    visits: list[int] = field(default_factory=lambda: [0] * len(ACTIONS))
    q: list[float] = field(default_factory=lambda: [0.0] * len(ACTIONS))


def reference_search(
    variant: str,
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    terrain: Terrain | None = None,
    settings: MCTSSettings | None = None,
) -> tuple[int, list[float], list[int]]:
    """One decision's UCT search; returns (root action, Q per action, N per action)."""
    settings = MCTSSettings() if settings is None else settings
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    sensed = variant == "blackbox"
    if variant in ("oracle", "blackbox"):
        assert terrain is not None
        value = terrain.truth
    else:
        fn = get_score(variant)
        reach = reachable_mask(cell, z, shape)
        value = fn(belief.mu, belief.sigma, reach, beta=params.beta, alpha=params.alpha)
    if sensed:
        planner = OneStepPlanner(params, score=settings.rollout_score)
    else:
        planner = OneStepPlanner(params, score=_fixed_score(value))

    def step(node_cell: tuple[int, int], node_z: int, node_belief: Belief, a: int) -> _Node:
        nxt, nz = move(node_cell, a, shape), node_z - 1
        b = node_belief
        if sensed and nz > 0:
            assert terrain is not None
            b = node_belief.copy()
            sense(b, terrain, nxt, nz, params)
        return _Node(nxt, nz, b)

    def rollout(node: _Node) -> tuple[tuple[int, int], int]:
        c, zz, b, lateral = node.cell, node.z, node.belief, 0
        while zz > 0:
            a = planner.act(b, c, zz)
            lateral += a != NONE
            nxt = step(c, zz, b, a)
            c, zz, b = nxt.cell, nxt.z, nxt.belief
        return c, lateral

    root = _Node(cell, z, belief)
    for _ in range(settings.iterations):
        node, path, lateral = root, [], 0
        while node.z > 0:
            untried = [a for a in range(len(ACTIONS)) if node.children[a] is None]
            if untried:
                a = untried[0]
            else:
                log_n = math.log(sum(node.visits))
                ucb = [
                    node.q[b] + settings.exploration_constant * math.sqrt(log_n / node.visits[b])
                    for b in range(len(ACTIONS))
                ]
                a = int(np.argmax(ucb))
            path.append((node, a))
            lateral += a != NONE
            child = node.children[a]
            if child is None:
                child = node.children[a] = step(node.cell, node.z, node.belief, a)
                node = child
                break
            node = child
        landing, rollout_lateral = rollout(node)
        g = float(value[landing]) - params.c_move * (lateral + rollout_lateral)
        for n, a in path:
            n.visits[a] += 1
            n.q[a] += (g - n.q[a]) / n.visits[a]
    tried = [a for a in range(len(ACTIONS)) if root.visits[a] > 0]
    action = max(tried, key=lambda a: (root.q[a], -a))
    return action, list(root.q), list(root.visits)
