"""A plain-Python ``pomcpow`` (model §12): small, readable and slow; the compiled search of
:mod:`touchdown.deployable.pomcpow` is tested against it.

The same algorithm (that module's docstring) with nothing optimised: every decision node
carries its whole belief (μ, σ²) as arrays, a look is the masked footprint of
:func:`touchdown.grid.footprint_window` updated by
:meth:`touchdown.deployable.predictive.LookLaw.posterior_var`, every rollout step re-plans
the greedy target over the whole reachable set, and the draws are
:func:`touchdown.mcts.rng.normal_at_plain`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from touchdown.deployable.pomcpow import Problem, l1_from, leaf_scores, make_problem
from touchdown.deployable.predictive import LookLaw, look_law
from touchdown.deployable.settings import POMCPOWSettings
from touchdown.grid import NONE, footprint_window
from touchdown.kernels import DI, DJ
from touchdown.mcts.rng import normal_at_plain
from touchdown.params import Params
from touchdown.sensing import Belief


@dataclass
class _Decision:
    """A decision node: cell, altitude and its whole belief, with its five action nodes."""

    cell: int
    z: int
    mu: np.ndarray
    var: np.ndarray
    actions: list[_Action] = field(default_factory=lambda: [_Action() for _ in range(5)])

    @property
    def total(self) -> int:
        return sum(a.visits for a in self.actions)


@dataclass
class _Action:
    """An action node: its outcome children in creation order, N, Q and V."""

    children: list[_Decision] = field(default_factory=list)
    deterministic: bool = False
    visits: int = 0
    q: float = 0.0
    v: float = 0.0


def _move(cell: int, action: int, rows: int, cols: int) -> int:
    i = min(max(cell // cols + int(DI[action]), 0), rows - 1)
    j = min(max(cell % cols + int(DJ[action]), 0), cols - 1)
    return i * cols + j


def _step_toward(cell: int, target: int, rows: int, cols: int) -> int:
    """§5's step toward ``target``: the smallest squared distance, ``none`` wins its ties."""
    ti, tj = divmod(target, cols)
    best = None
    chosen = NONE
    for a in (NONE, 0, 1, 2, 3):
        ni, nj = divmod(_move(cell, a, rows, cols), cols)
        d = (ni - ti) ** 2 + (nj - tj) ** 2
        if best is None or d < best:
            best = d
            chosen = a
    return chosen


class _Search:
    """One decision's search on the plain tree."""

    def __init__(
        self, pb: Problem, params: Params, law: LookLaw, settings: POMCPOWSettings, key: int
    ):
        self.pb = pb
        self.params = params
        self.law = law
        self.settings = settings
        self.key = key
        self.entropic = settings.objective == "entropic"
        self.half_beta = 0.5 * params.beta

    def score(self, mu: np.ndarray, var: np.ndarray, idx: int) -> float:
        return float(
            leaf_scores(mu[idx : idx + 1], var[idx : idx + 1], self.entropic, self.half_beta)[0]
        )

    def look(self, mu: np.ndarray, var: np.ndarray, cell: int, z: int, world: int) -> None:
        """The predictive look at (cell, z) in ``world``, in place (§12)."""
        pb = self.pb
        if pb.skip[z]:
            return
        rs, cs, mask = footprint_window(
            divmod(cell, pb.cols), z, self.params.theta, (pb.rows, pb.cols)
        )
        grid = np.arange(pb.rows * pb.cols).reshape(pb.rows, pb.cols)
        idx = grid[rs, cs][mask]
        v = var[idx]
        vn = self.law.posterior_var(v, z)
        changed = vn < v
        idx, v, vn = idx[changed], v[changed], vn[changed]
        xi = np.array([normal_at_plain(self.key, world, int(c), z) for c in idx])
        mu[idx] = mu[idx] + self.law.innovation_sd(v, vn) * xi
        var[idx] = vn

    def target(self, mu: np.ndarray, var: np.ndarray, cell: int, z: int) -> int:
        """§5's greedy target on the belief: first row-major argmax of score − c_move·d."""
        pb = self.pb
        d = l1_from(cell, pb.rows, pb.cols)
        obj = leaf_scores(mu, var, self.entropic, self.half_beta) - self.params.c_move * d
        obj[d > z] = -np.inf
        return int(np.argmax(obj))

    def rollout(self, node: _Decision, lateral: int, world: int) -> float:
        pb = self.pb
        mu, var = node.mu.copy(), node.var.copy()
        cell, z = node.cell, node.z
        while z > 0:
            a = _step_toward(cell, self.target(mu, var, cell, z), pb.rows, pb.cols)
            cell = _move(cell, a, pb.rows, pb.cols)
            lateral += a != NONE
            z -= 1
            if z > 0:
                self.look(mu, var, cell, z, world)
        return self.score(mu, var, cell) - self.params.c_move * lateral

    def select(self, node: _Decision) -> int:
        for a in range(5):
            if node.actions[a].visits == 0:
                return a
        log_n = math.log(float(node.total))
        best = -math.inf
        chosen = 0
        for a, act in enumerate(node.actions):
            u = act.v + self.pb.c_uct * math.sqrt(log_n / act.visits)
            if u > best:
                best, chosen = u, a
        return chosen

    def iterate(self, root: _Decision) -> None:
        pb, s, c_move = self.pb, self.settings, self.params.c_move
        node = root
        path: list[_Action] = []
        lateral = 0
        world = 0
        while True:
            a = self.select(node)
            act = node.actions[a]
            if not path:
                world = act.visits
            path.append(act)
            lateral += a != NONE
            nxt = _move(node.cell, a, pb.rows, pb.cols)
            if node.z == 1:
                g = self.score(node.mu, node.var, nxt) - c_move * lateral
                break
            widen = s.k_obs * (act.visits + 1.0) ** s.alpha_obs
            if not act.children or (not act.deterministic and len(act.children) < widen):
                child = _Decision(nxt, node.z - 1, node.mu.copy(), node.var.copy())
                self.look(child.mu, child.var, nxt, node.z - 1, world)
                if np.array_equal(child.var, node.var):
                    act.deterministic = True
                act.children.append(child)
                g = self.rollout(child, lateral, world)
                break
            if act.deterministic:
                node = act.children[0]
            else:  # least visited, ties to the oldest
                node = min(act.children, key=lambda c: c.total)
        u = math.exp(-self.params.beta * (g - pb.ref)) if self.entropic else g
        for act in path:
            act.visits += 1
            act.q += (u - act.q) / act.visits
            act.v = pb.ref - math.log(act.q) / self.params.beta if self.entropic else act.q


def reference_search(
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    settings: POMCPOWSettings,
    key: int,
) -> tuple[int, list[float], list[float], list[int]]:
    """(root action, V [5], Q [5], N [5]) of the plain search; equal to
    :meth:`touchdown.deployable.pomcpow.POMCPOWPolicy.search` with the same ``key``.
    """
    law = look_law(params, "pomcpow")
    pb = make_problem(belief, cell, z, params, law, settings)
    search = _Search(pb, params, law, settings, key)
    root = _Decision(pb.root, z, pb.mu.copy(), pb.var.copy())
    for _ in range(settings.iterations):
        search.iterate(root)
    chosen = -1
    best = -math.inf
    for a in (NONE, 0, 1, 2, 3):
        act = root.actions[a]
        if act.visits > 0 and (chosen < 0 or act.v > best):
            best, chosen = act.v, a
    acts = root.actions
    return chosen, [a.v for a in acts], [a.q for a in acts], [a.visits for a in acts]
