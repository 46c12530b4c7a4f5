"""A plain-Python UCT of model §6: small, readable and slow; the compiled search is tested
against it.

Nothing here is optimised: every rollout step re-plans with the §5 greedy planner
(:class:`touchdown.planners.OneStepPlanner`) and every simulated state carries its own belief.
The sampling searches (``belief`` of §11, and ``blackbox`` under a noisy sensor) build each
iteration's world as whole arrays from :func:`touchdown.mcts.rng.normal_at_plain` and look at
it with the package's own sensor model (:mod:`touchdown.sensors`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from touchdown.grid import ACTIONS, NONE, move, reachable_mask
from touchdown.mcts.rng import normal_at_plain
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


class _World:
    """The world of one iteration of a sampling search, shaped like a Terrain for the sensor:
    ``truth`` Ỹ, ``prior``, ``refinement`` = Ỹ − prior and the simulated observation noise.
    """

    def __init__(self, truth: np.ndarray, prior: np.ndarray, noise: np.ndarray):
        self.truth = truth
        self.prior = prior
        self.refinement = truth - prior
        self.shape = (truth.shape[0], truth.shape[1])
        self._noise = noise

    def observation_noise(self, z0: int) -> np.ndarray:
        return self._noise


def _draws(key: int, it: int, shape: tuple[int, int], tag: int) -> np.ndarray:
    n = shape[0] * shape[1]
    return np.array([normal_at_plain(key, it, idx, tag) for idx in range(n)]).reshape(shape)


def _world(
    key: int, it: int, belief: Belief, terrain: Terrain, params: Params, sampled: bool
) -> _World:
    """Iteration ``it``'s world: Ỹ drawn from ``belief`` (or the truth), noise drawn fresh."""
    shape = terrain.shape
    truth = belief.mu + belief.sigma * _draws(key, it, shape, 0) if sampled else terrain.truth
    noisy = params.sensor != "designed"
    noise = np.zeros((params.z0, *shape))
    if noisy:
        for alt in range(1, params.z0 + 1):
            noise[alt - 1] = _draws(key, it, shape, 1 + alt)
    return _World(np.asarray(truth, dtype=np.float64), terrain.prior, noise)


def reference_search(
    variant: str,
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    terrain: Terrain | None = None,
    settings: MCTSSettings | None = None,
    key: int = 0,
) -> tuple[int, list[float], list[int]]:
    """One decision's UCT search; returns (root action, Q per action, N per action).

    ``key`` is the decision's key of the draws of ``belief`` and of a noisy sensor's looks
    (the compiled policy's ``last_key``).
    """
    settings = MCTSSettings() if settings is None else settings
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    sensed = variant in ("blackbox", "belief")
    sampling = variant == "belief" or (variant == "blackbox" and params.sensor != "designed")
    world: Terrain | _World | None = terrain
    if variant in ("oracle", "blackbox", "belief"):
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
            assert world is not None
            b = node_belief.copy()
            sense(b, world, nxt, nz, params)  # type: ignore[arg-type]
        return _Node(nxt, nz, b)

    def rollout(c: tuple[int, int], zz: int, b: Belief) -> tuple[tuple[int, int], int]:
        lateral = 0
        while zz > 0:
            a = planner.act(b, c, zz)
            lateral += a != NONE
            nxt = step(c, zz, b, a)
            c, zz, b = nxt.cell, nxt.z, nxt.belief
        return c, lateral

    root = _Node(cell, z, belief)
    for it in range(settings.iterations):
        if sampling:
            assert terrain is not None
            world = _world(key, it, belief, terrain, params, variant == "belief")
            value = world.truth
        # a sampling search re-senses the path on this iteration's world (the beliefs stored in
        # the tree were made on earlier worlds); the others read the stored beliefs
        node, path, lateral, current = root, [], 0, belief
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
            expanded = child is None
            if sampling:
                fresh = step(node.cell, node.z, current, a)
                current = fresh.belief
                child = fresh if child is None else child
            elif child is None:
                child = step(node.cell, node.z, node.belief, a)
            if not sampling:
                current = child.belief
            node.children[a] = child
            node = child
            if expanded:
                break
        landing, rollout_lateral = rollout(node.cell, node.z, current)
        g = float(value[landing]) - params.c_move * (lateral + rollout_lateral)
        for n, a in path:
            n.visits[a] += 1
            n.q[a] += (g - n.q[a]) / n.visits[a]
    tried = [a for a in range(len(ACTIONS)) if root.visits[a] > 0]
    action = max(tried, key=lambda a: (root.q[a], -a))
    return action, list(root.q), list(root.visits)
