"""``pomcpow``: UCT over an observation-branching belief tree (model §12), compiled.

The search is POMCPOW (Sunberg & Kochenderfer 2018) on the belief MDP of the descent, with an
exact Gaussian belief per node instead of a particle set:

- A *decision node* is a belief reached by a sequence of (action, look outcome) pairs from
  the root (node 0): its cell, altitude and belief = the root belief with the footprint
  updates along its path. A node stores only the cells its own look changed (a slice of the
  delta pool: cell, μ', σ'²); an iteration writes the deltas of its path into a working copy
  of the root belief and puts the touched cells back when it ends.
- An *action node* (node, a) moves to s' = T(s, a) at altitude alt − 1 and looks at
  F(s', alt − 1) with the predictive law of :mod:`touchdown.deployable.predictive`:
  σ'² = posterior_var(σ², alt − 1), μ' = μ + a·ξ, ξ ~ N(0, 1) per changed cell, a the law's
  ``innovation_sd``.
  Its outcome children are widened progressively: visited N times (this visit included) it
  adds a new outcome while it has fewer than k_obs·N^alpha_obs children, otherwise it descends
  into its least visited child (ties: the oldest), the stratified form of POMCPOW's choice in
  proportion to the children's counts. A look that changes no cell (every look at
  z ≥ z_upd under ``gaussian``) has one child and branches nothing. An action at altitude 1
  lands: it has no children.
- Worlds come from the root belief with common random numbers across root actions: the n-th
  simulation through root action a draws its outcomes from world n, ξ = normal_at(key, n, c, z)
  for cell c looked at from altitude z (:mod:`touchdown.mcts.rng`). The innovations of a
  Gaussian filter are independent N(0, 1), so these draws are, in law, a world Ỹ drawn from
  the root belief with its measurement noise; the root actions compare on the same worlds.
- Each iteration descends by UCB (untried actions first, in action order) until it lands or
  creates a node; from a new node it rolls out greedily to touchdown on its simulated belief:
  the target is the first row-major argmax over R(s, alt) of the leaf score minus c_move per
  L1 step (§5), the lander steps toward it, looks (same draws), and re-targets.
- The return is Rao–Blackwellised: a cell landed on with belief N(μ, σ²) is worth its
  certainty equivalent μ − (β/2)σ² under ``objective=entropic`` (the CE of Y under the
  utility −e^(−βv)), μ under ``mean``, minus c_move × the lateral actions from the root.
  Under ``entropic`` an action node keeps Q = mean of e^(−β(G − ref)) (ref: the best reachable
  leaf score of the root belief, for range) and its value V = ref − log(Q)/β, a certainty
  equivalent; under ``mean`` V = Q = mean G. UCB compares V + c·σ̄·√(log N / n) with σ̄ the
  root belief's RMS σ over the root's reachable set (c in units of the return's spread).
- The root action is the highest V among the tried actions; ties: ``none`` first, then action
  order.

:mod:`touchdown.deployable.pomcpow_reference` is the plain twin a test holds equal. The tree is
in flat preallocated arrays indexed by node id; everything is compiled with
``numba.njit(cache=True)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from touchdown.deployable.predictive import (
    LAW_DESIGNED,
    LookLaw,
    innovation_sd,
    look_law,
    posterior_var,
)
from touchdown.deployable.settings import POMCPOWSettings, _SpecLike, pomcpow_settings
from touchdown.grid import footprint_offsets
from touchdown.kernels import NONE as _NONE
from touchdown.kernels import bounded_rows as _bounded_rows
from touchdown.kernels import move as _move
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.kernels import njit_vector as _njit_vector
from touchdown.kernels import step_toward as _step_toward
from touchdown.mcts.policies import footprint_spans
from touchdown.mcts.rng import normal_at_inline as _normal_at
from touchdown.params import Params
from touchdown.sensing import Belief
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


@dataclass(frozen=True)
class POMCPOWResult:
    """One decision's search at the root.

    Attributes:
        action: The chosen action (highest V; ties ``none`` first, then action order).
        value: ``[5]`` V(root, a): the certainty equivalent (entropic) or mean (mean) of the
            return of each root action (0 where untried).
        q: ``[5]`` Q(root, a): mean of e^(−β(G − ref)) (entropic) or of G (mean).
        visits: ``[5]`` N(root, a).
        key: The decision's key into :func:`touchdown.mcts.rng.normal_at`.

    """

    action: int
    value: Array
    q: Array
    visits: NDArray[np.int64]
    key: int


@dataclass(frozen=True)
class Problem:
    """What one decision's search reads besides the tree settings (both twins build it here).

    Attributes:
        mu: ``[rows * cols]`` root belief μ.
        var: ``[rows * cols]`` root belief σ².
        rows, cols: Grid shape.
        root: Flat cell of the decision.
        z: Altitude of the decision (≥ 1).
        c_uct: Exploration constant times the root belief's σ scale.
        ref: Reference of the entropic utility (the best reachable leaf score at the root).
        skip: ``[z0 + 1]`` altitudes whose look provably changes nothing in this search.

    """

    mu: Array
    var: Array
    rows: int
    cols: int
    root: int
    z: int
    c_uct: float
    ref: float
    skip: NDArray[np.bool_]


def leaf_scores(mu: Array, var: Array, entropic: bool, half_beta: float) -> Array:
    """The leaf score of every cell: μ − (β/2)σ² (entropic) or μ (mean) (§12)."""
    return mu - half_beta * var if entropic else mu.copy()


def l1_from(cell: int, rows: int, cols: int) -> NDArray[np.int64]:
    """``[rows * cols]`` L1 distance of every cell from the flat ``cell``."""
    ii, jj = np.divmod(np.arange(rows * cols), cols)
    return np.abs(ii - cell // cols) + np.abs(jj - cell % cols)


def make_problem(
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    law: LookLaw,
    settings: POMCPOWSettings,
) -> Problem:
    """The root of a decision at (``cell``, ``z``) on ``belief`` (§12)."""
    if not 1 <= z <= params.z0:
        raise ValueError(f"altitude {z} outside 1 … z0 = {params.z0}")
    rows, cols = belief.mu.shape
    mu = np.ascontiguousarray(belief.mu, dtype=np.float64).ravel().copy()
    sigma = np.ascontiguousarray(belief.sigma, dtype=np.float64).ravel()
    var = sigma * sigma
    root = cell[0] * cols + cell[1]
    reach = l1_from(root, rows, cols) <= z
    scale = float(np.sqrt(np.mean(var[reach])))
    entropic = settings.objective == "entropic"
    ref = float(np.max(leaf_scores(mu, var, entropic, 0.5 * params.beta)[reach]))
    # σ never grows in a search, so a look whose σ' is σ for the largest σ² changes nothing
    top = float(var.max()) if var.size else 0.0
    skip = np.array([bool(law.posterior_var(top, a) >= top) for a in range(params.z0 + 1)])
    c_uct = settings.exploration_constant * scale
    return Problem(mu, var, rows, cols, root, z, c_uct, ref, skip)


@_njit_plain
def _score(entropic: bool, mu: np.ndarray, var: np.ndarray, idx: int, half_beta: float) -> float:
    """The leaf score of cell ``idx`` on the working belief (§12)."""
    if entropic:
        return mu[idx] - half_beta * var[idx]
    return mu[idx]


@_njit_plain
def _bounded_target(
    entropic: bool,
    mu: np.ndarray,
    var: np.ndarray,
    row_ub: np.ndarray,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    half_beta: float,
) -> int:
    """First row-major argmax over R(cell, alt) of score − λ·d on the working belief (§5), with
    rows skipped by ``row_ub``, an upper bound of each row's score on the working belief (as
    :func:`touchdown.kernels.bounded_target`): no cell of
    row i beats ``row_ub[i] − λ·|i − ci|`` (the same rounded operations, monotone). The row of
    the highest bound is scanned first; ties then go to the first cell in row-major order.
    """
    ci = cell // cols
    cj = cell % cols
    i0, i1, seed = _bounded_rows(row_ub, ci, alt, rows, lam)
    best = -np.inf
    target = cell
    for r in (seed, -1):
        lo, hi = (seed, seed) if r >= 0 else (i0, i1)
        for i in range(lo, hi + 1):
            di = abs(i - ci)
            if row_ub[i] - lam * float(di) < best:
                continue
            rem = alt - di
            base = i * cols
            for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
                idx = base + j
                v = _score(entropic, mu, var, idx, half_beta) - lam * float(di + abs(j - cj))
                if v > best or (v == best and best > -np.inf and idx < target):
                    best = v
                    target = idx
    return target


@_njit_plain
def _footprint_target(
    entropic: bool,
    mu: np.ndarray,
    var: np.ndarray,
    target: int,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    lam: float,
    half_beta: float,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
) -> int:
    """The greedy target after a step toward ``target`` and a look at (cell, alt) that did not
    lower the target's score: the better of the target and the reachable footprint cells.

    Stepping toward the target raises its objective by λ and no other cell's more, and the
    look changed only the footprint, so no other cell can overtake it (§5's argmax, ties to
    the lower index).
    """
    ci = cell // cols
    cj = cell % cols
    d = abs(target // cols - ci) + abs(target % cols - cj)
    best = _score(entropic, mu, var, target, half_beta) - lam * float(d)
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i = ci + span_di[k]
        if i < 0 or i >= rows:
            continue
        di = abs(i - ci)
        base = i * cols
        for j in range(max(cj + span_lo[k], 0), min(cj + span_hi[k], cols - 1) + 1):
            d = di + abs(j - cj)
            if d > alt:
                continue
            idx = base + j
            v = _score(entropic, mu, var, idx, half_beta) - lam * float(d)
            if v > best or (v == best and idx < target):
                best = v
                target = idx
    return target


@_njit_plain
def _widen_hull(hull: np.ndarray, i: int, lo: int, hi: int) -> None:
    """Note that this iteration wrote columns ``lo … hi`` of row ``i`` of the working belief.

    ``hull`` is ``[rows + 1, 2]``: each row's first and last written column, and in its last
    row the first and last row written.
    """
    rows = hull.shape[0] - 1
    hull[i, 0] = min(hull[i, 0], lo)
    hull[i, 1] = max(hull[i, 1], hi)
    hull[rows, 0] = min(hull[rows, 0], i)
    hull[rows, 1] = max(hull[rows, 1], i)


@_njit_plain
def _restore(
    mu: np.ndarray,
    var: np.ndarray,
    mu0: np.ndarray,
    var0: np.ndarray,
    hull: np.ndarray,
    row_ub: np.ndarray,
    row_max0: np.ndarray,
    cols: int,
) -> None:
    """Put the rows' hulls back to the root belief, their score bounds to the root's row
    maxima, and empty the hulls.
    """
    rows = hull.shape[0] - 1
    for i in range(hull[rows, 0], hull[rows, 1] + 1):
        row_ub[i] = row_max0[i]
        base = i * cols
        for idx in range(base + hull[i, 0], base + hull[i, 1] + 1):
            mu[idx] = mu0[idx]
            var[idx] = var0[idx]
        hull[i, 0] = cols
        hull[i, 1] = -1
    hull[rows, 0] = rows
    hull[rows, 1] = -1


@_njit_vector
def _look_span(
    mu: np.ndarray,
    var: np.ndarray,
    first: int,
    last: int,
    code: int,
    s2: float,
    sn2: float,
    key: int,
    world: int,
    alt: int,
) -> None:
    """A look's update of the cells ``first … last`` of one row, branch-free so that it is
    compiled to vector instructions: μ ← μ + a·ξ, σ² ← σ'² with a = σ − σ' (designed) or
    √(σ² − σ'²) (gaussian; an unchanged cell adds 0·ξ = 0). ``s2`` is finite and positive
    (gaussian) or ``sn2`` the designed σ_new².
    """
    lo = np.uint64(first)
    hi = np.uint64(last + 1)
    if code == LAW_DESIGNED:
        for idx in range(lo, hi):
            v = var[idx]
            vn = min(v, sn2)
            mu[idx] = mu[idx] + (np.sqrt(v) - np.sqrt(vn)) * _normal_at(key, world, idx, alt)
            var[idx] = vn
    else:
        for idx in range(lo, hi):
            v = var[idx]
            vn = v * s2 / (v + s2)
            mu[idx] = mu[idx] + np.sqrt(v - vn) * _normal_at(key, world, idx, alt)
            var[idx] = vn


@_njit_plain
def _look(
    mu: np.ndarray,
    var: np.ndarray,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    code: int,
    s2: float,
    sn2: float,
    key: int,
    world: int,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    hull: np.ndarray,
    row_ub: np.ndarray,
    entropic: bool,
    half_beta: float,
) -> None:
    """A rollout's simulated look at (cell, alt) in ``world``, written into the working
    belief span by span (the altitude is not skipped, so s² is finite under gaussian); each
    written row's score bound ``row_ub`` is raised to its new cells' scores.
    """
    ci = cell // cols
    cj = cell % cols
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i = ci + span_di[k]
        if i < 0 or i >= rows:
            continue
        lo = max(cj + span_lo[k], 0)
        hi = min(cj + span_hi[k], cols - 1)
        if lo > hi:
            continue
        _widen_hull(hull, i, lo, hi)
        _look_span(mu, var, i * cols + lo, i * cols + hi, code, s2, sn2, key, world, alt)
        m = row_ub[i]
        for idx in range(i * cols + lo, i * cols + hi + 1):
            m = max(m, _score(entropic, mu, var, idx, half_beta))
        row_ub[i] = m


@_njit_plain
def _select(
    a_visits: np.ndarray, a_v: np.ndarray, b_total: np.ndarray, node: int, c_uct: float
) -> int:
    """The first untried action, else the UCB maximiser V + c·√(log N / n) (ties in action
    order).
    """
    for a in range(5):
        if a_visits[node, a] == 0:
            return a
    log_n = np.log(b_total[node])
    best = -np.inf
    chosen = 0
    for a in range(5):
        u = a_v[node, a] + c_uct * np.sqrt(log_n / a_visits[node, a])
        if u > best:
            best = u
            chosen = a
    return chosen


@_njit_plain
def _outcome(
    mu: np.ndarray,
    var: np.ndarray,
    cell: int,
    alt: int,
    rows: int,
    cols: int,
    code: int,
    s2: float,
    sn2: float,
    key: int,
    world: int,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    d_cell: np.ndarray,
    d_mu: np.ndarray,
    d_var: np.ndarray,
    pool: int,
) -> int:
    """A new outcome of the look at (cell, alt) in ``world``: the cells it changes, with their
    μ' and σ'², appended to the delta pool from ``pool`` on; returns the pool's new end.
    """
    ci = cell // cols
    cj = cell % cols
    for k in range(span_ptr[alt], span_ptr[alt + 1]):
        i = ci + span_di[k]
        if i < 0 or i >= rows:
            continue
        base = i * cols
        for j in range(max(cj + span_lo[k], 0), min(cj + span_hi[k], cols - 1) + 1):
            idx = base + j
            v = var[idx]
            vn = posterior_var(code, v, s2, sn2)
            if vn < v:
                d_cell[pool] = idx
                d_mu[pool] = mu[idx] + innovation_sd(code, v, vn) * _normal_at(key, world, idx, alt)
                d_var[pool] = vn
                pool += 1
    return pool


@_njit_plain
def _rollout(
    entropic: bool,
    mu: np.ndarray,
    var: np.ndarray,
    row_ub: np.ndarray,
    cell: int,
    alt: int,
    lateral: int,
    rows: int,
    cols: int,
    lam: float,
    half_beta: float,
    code: int,
    variance: np.ndarray,
    sigma_new2: np.ndarray,
    skip: np.ndarray,
    key: int,
    world: int,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    hull: np.ndarray,
) -> tuple[int, int]:
    """The greedy rollout from (cell, alt) to touchdown on the working belief (§5, §12):
    step toward the target, look (in ``world``), re-target; returns (landing cell, lateral
    actions from the root).

    After a look that did not lower the target's score only the footprint can overtake it
    (:func:`_footprint_target`); otherwise the target is searched again.
    """
    target = _bounded_target(entropic, mu, var, row_ub, cell, alt, rows, cols, lam, half_beta)
    while True:
        step = _step_toward(cell, target, rows, cols)
        cell = _move(cell, step, rows, cols)
        if step != _NONE:
            lateral += 1
        alt -= 1
        if alt == 0:
            return cell, lateral
        if skip[alt]:
            continue
        before = _score(entropic, mu, var, target, half_beta)
        _look(
            mu, var, cell, alt, rows, cols, code, variance[alt], sigma_new2[alt], key, world,
            span_ptr, span_di, span_lo, span_hi, hull, row_ub, entropic, half_beta,
        )  # fmt: skip
        if _score(entropic, mu, var, target, half_beta) < before:
            target = _bounded_target(
                entropic, mu, var, row_ub, cell, alt, rows, cols, lam, half_beta
            )
        else:
            target = _footprint_target(
                entropic, mu, var, target, cell, alt, rows, cols, lam, half_beta, span_ptr,
                span_di, span_lo, span_hi,
            )  # fmt: skip


@njit(cache=True)
def search_pomcpow(
    mu0: np.ndarray,
    var0: np.ndarray,
    rows: int,
    cols: int,
    root: int,
    z: int,
    iterations: int,
    c_uct: float,
    k_obs: float,
    alpha_obs: float,
    entropic: bool,
    beta: float,
    c_move: float,
    ref: float,
    code: int,
    variance: np.ndarray,
    sigma_new2: np.ndarray,
    skip: np.ndarray,
    span_ptr: np.ndarray,
    span_di: np.ndarray,
    span_lo: np.ndarray,
    span_hi: np.ndarray,
    key: int,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """The search of the module docstring; returns (root action, V [5], Q [5], N [5]).

    Args:
        mu0: ``[rows * cols]`` root belief μ.
        var0: ``[rows * cols]`` root belief σ².
        rows: Grid rows.
        cols: Grid columns.
        root: Flat cell of the decision.
        z: Altitude of the decision (≥ 1).
        iterations: Simulations.
        c_uct: Exploration constant, already scaled to the return's spread.
        k_obs: Widening factor of outcome children.
        alpha_obs: Widening exponent of outcome children.
        entropic: Entropic utility (True) or mean (False).
        beta: β of the entropic utility.
        c_move: Cost of a lateral action, in the return and per L1 step of a rollout target.
        ref: Reference of the entropic utility.
        code: Law code of the sensor's predictive law.
        variance: ``[z0 + 1]`` measurement variance s(alt)² (gaussian).
        sigma_new2: ``[z0 + 1]`` σ_new(alt)² (designed).
        skip: ``[z0 + 1]`` altitudes whose looks change nothing.
        span_ptr: Footprint row spans (:func:`touchdown.mcts.policies.footprint_spans`).
        span_di: Row offset of each span.
        span_lo: First column offset of each span.
        span_hi: Last column offset of each span.
        key: The decision's key into the counter-based normals.

    """
    half_beta = 0.5 * beta
    lam = c_move
    n_cells = rows * cols
    # capacity: one decision node per iteration; one look's changed cells per node
    n_max = iterations + 1
    fp_max = 0
    for a in range(1, z):
        if not skip[a]:
            spans = span_ptr[a + 1] - span_ptr[a]  # a disc is no wider than it is tall
            fp_max = max(fp_max, min(n_cells, spans * spans))
    d_cell = np.empty(iterations * fp_max + 1, dtype=np.int64)
    d_mu = np.empty(iterations * fp_max + 1, dtype=np.float64)
    d_var = np.empty(iterations * fp_max + 1, dtype=np.float64)
    b_cell = np.empty(n_max, dtype=np.int64)
    b_alt = np.empty(n_max, dtype=np.int64)
    b_total = np.zeros(n_max, dtype=np.float64)
    b_next = np.full(n_max, -1, dtype=np.int64)
    b_dptr = np.zeros(n_max, dtype=np.int64)
    b_dlen = np.zeros(n_max, dtype=np.int64)
    a_visits = np.zeros((n_max, 5), dtype=np.int64)
    a_q = np.zeros((n_max, 5), dtype=np.float64)
    a_v = np.zeros((n_max, 5), dtype=np.float64)
    a_first = np.full((n_max, 5), -1, dtype=np.int64)
    a_nchild = np.zeros((n_max, 5), dtype=np.int64)
    a_det = np.zeros((n_max, 5), dtype=np.bool_)
    path_node = np.empty(z + 1, dtype=np.int64)
    path_action = np.empty(z + 1, dtype=np.int64)
    mu = mu0.copy()
    var = var0.copy()
    hull = np.empty((rows + 1, 2), dtype=np.int64)
    hull[:rows, 0] = cols
    hull[:rows, 1] = -1
    hull[rows, 0] = rows
    hull[rows, 1] = -1
    # each row's largest score: of the root belief, and a bound of the working belief's
    row_max0 = np.full(rows, -np.inf)
    for idx in range(n_cells):
        row_max0[idx // cols] = max(
            row_max0[idx // cols], _score(entropic, mu0, var0, idx, half_beta)
        )
    row_ub = row_max0.copy()
    b_cell[0] = root
    b_alt[0] = z
    size = 1
    pool = 0
    for _ in range(iterations):
        node = 0
        depth = 0
        lateral = 0
        world = 0
        g = 0.0
        while True:
            a = _select(a_visits, a_v, b_total, node, c_uct)
            if depth == 0:
                world = a_visits[0, a]
            path_node[depth] = node
            path_action[depth] = a
            depth += 1
            if a != _NONE:
                lateral += 1
            alt = b_alt[node]
            nxt = _move(b_cell[node], a, rows, cols)
            if alt == 1:  # landing: the CE (or mean) of the landed cell, no look
                g = _score(entropic, mu, var, nxt, half_beta) - c_move * lateral
                break
            la = alt - 1
            child = a_first[node, a]
            fresh = False
            widen = k_obs * (a_visits[node, a] + 1.0) ** alpha_obs
            if child < 0 or (not a_det[node, a] and a_nchild[node, a] < widen):
                # a new outcome of the look at (nxt, la), drawn in this iteration's world
                child = size
                size += 1
                b_cell[child] = nxt
                b_alt[child] = la
                b_dptr[child] = pool
                if not skip[la]:
                    pool = _outcome(
                        mu, var, nxt, la, rows, cols, code, variance[la], sigma_new2[la], key,
                        world, span_ptr, span_di, span_lo, span_hi, d_cell, d_mu, d_var, pool,
                    )  # fmt: skip
                b_dlen[child] = pool - b_dptr[child]
                if b_dlen[child] == 0:
                    a_det[node, a] = True
                b_next[child] = a_first[node, a]
                a_first[node, a] = child
                a_nchild[node, a] += 1
                fresh = True
            elif not a_det[node, a]:
                # widening is full: the least visited outcome, ties to the oldest
                c = a_first[node, a]
                low = np.inf
                while c >= 0:
                    if b_total[c] < low or (b_total[c] == low and c < child):
                        low = b_total[c]
                        child = c
                    c = b_next[c]
            for k in range(b_dptr[child], b_dptr[child] + b_dlen[child]):
                idx = d_cell[k]
                _widen_hull(hull, idx // cols, idx % cols, idx % cols)
                mu[idx] = d_mu[k]
                var[idx] = d_var[k]
                i = idx // cols
                row_ub[i] = max(row_ub[i], _score(entropic, mu, var, idx, half_beta))
            node = child
            if fresh:
                cell, lateral = _rollout(
                    entropic, mu, var, row_ub, nxt, la, lateral, rows, cols, lam, half_beta, code,
                    variance, sigma_new2, skip, key, world, span_ptr, span_di, span_lo, span_hi,
                    hull,
                )  # fmt: skip
                g = _score(entropic, mu, var, cell, half_beta) - c_move * lateral
                break
        # backpropagation in utility space (entropic) or of the return (mean)
        u = np.exp(-beta * (g - ref)) if entropic else g
        for k in range(depth):
            n = path_node[k]
            a = path_action[k]
            a_visits[n, a] += 1
            b_total[n] += 1.0
            a_q[n, a] += (u - a_q[n, a]) / a_visits[n, a]
            a_v[n, a] = ref - np.log(a_q[n, a]) / beta if entropic else a_q[n, a]
        _restore(mu, var, mu0, var0, hull, row_ub, row_max0, cols)
    # the root action: highest V among the tried actions, none first, then action order
    chosen = -1
    best = -np.inf
    for a in (4, 0, 1, 2, 3):
        if a_visits[0, a] > 0 and (chosen < 0 or a_v[0, a] > best):
            best = a_v[0, a]
            chosen = a
    return chosen, a_v[0].copy(), a_q[0].copy(), a_visits[0].copy()


#: Whether the compiled search is loaded (or compiled) in this process.
_LOADED: list[bool] = []


def load_kernels() -> None:
    """Load (or compile) the search once per process, on a 3 × 3 problem with the argument
    types of a real decision, so the load stays out of the first decision's wall time.
    """
    if _LOADED:
        return
    _LOADED.append(True)
    params = Params(rows=3, cols=3, z0=2, z_upd=2, sensor="gaussian")
    terrain = Terrain(prior=np.zeros((3, 3)), refinement=np.ones((3, 3)))
    policy = POMCPOWPolicy(params, POMCPOWSettings(iterations=3), load=False)
    policy.search(Belief.initial(terrain, params), params.start_cell, params.z0)


class POMCPOWPolicy:
    """``pomcpow`` (§12): a fresh observation-branching tree per decision, searched to
    touchdown (the module docstring). Reads only the belief, its cell and altitude, the
    problem parameters and the sensor's predictive law; its draws come from its own stream
    (``settings.seed``), one key per decision. ``last_result`` holds the last root statistics;
    ``last_target`` is always ``None`` (the search has no single target).
    """

    def __init__(self, params: Params, settings: POMCPOWSettings | None = None, load: bool = True):
        self.params = params
        self.settings = POMCPOWSettings() if settings is None else settings
        self.law = look_law(params, "pomcpow")
        self.last_target: int | None = None
        self.last_result: POMCPOWResult | None = None
        self._rng = np.random.default_rng(self.settings.seed)
        off = footprint_offsets(params.z0, params.theta, max(params.rows, params.cols) - 1)
        self._spans = footprint_spans(*off)
        self._variance = np.ascontiguousarray(self.law.variance, dtype=np.float64)
        self._sigma_new2 = np.ascontiguousarray(self.law.sigma_new**2, dtype=np.float64)
        if load:
            load_kernels()

    def next_key(self) -> int:
        """The next decision's key from the policy's own stream."""
        return int(self._rng.integers(0, 2**62))

    def search(
        self, belief: Belief, cell: tuple[int, int], z: int, key: int | None = None
    ) -> POMCPOWResult:
        """Run one decision's search (with ``key``, or the stream's next one)."""
        p = self.params
        s = self.settings
        key = self.next_key() if key is None else key
        pb = make_problem(belief, cell, z, p, self.law, s)
        action, value, q, visits = search_pomcpow(
            pb.mu, pb.var, pb.rows, pb.cols, pb.root, pb.z, s.iterations, pb.c_uct, s.k_obs,
            s.alpha_obs, s.objective == "entropic", p.beta, p.c_move, pb.ref, self.law.code,
            self._variance, self._sigma_new2, pb.skip, *self._spans, key,
        )  # fmt: skip
        return POMCPOWResult(int(action), value, q, visits, key)

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Search a fresh tree from (cell, z) and return its root action."""
        self.last_result = self.search(belief, cell, z)
        return self.last_result.action


def build_pomcpow(spec: _SpecLike, params: Params, terrain: Terrain) -> POMCPOWPolicy:
    """The policy builder registered for ``pomcpow`` (§12). ``terrain`` is not read: the
    search needs nothing of it beyond the belief it is handed.
    """
    del terrain
    return POMCPOWPolicy(params, pomcpow_settings(spec))
