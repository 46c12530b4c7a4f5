"""``lookahead``: exact finite-horizon Bayesian lookahead over the next looks (model §12).

At a decision at cell s and altitude z (the look at (s, z) already in the belief), action a
is worth

    Q(a) = −c(a) + W(b, T(s, a), z − 1, d),

where W(b, s', z', d) is the certainty equivalent of standing at s' at altitude z' before
its look, with d looks left in the horizon:

    W(b, s', 0, d)  = μ(s') − (β/2)·σ(s')²                      (the landed cell's CE)
    W(b, s', z', 1) = CE over the look at (s', z') of max over c in R(s', z') of
                      μ'(c) − (β/2)·σ'(c)² − c_move·d(s', c)    (one-step knowledge gradient)
    W(b, s', z', d) = CE over the look at (s', z') of max over a' of
                      −c(a') + W(b', T(s', a'), z' − 1, d − 1)

with CE_o[X] = −(1/β)·log E[e^(−βX)], the look's predictive law of
:mod:`touchdown.deployable.predictive`, and d = ``depth`` at and below ``z_lookahead``, 1 above
it. Under ``objective=mean`` every CE is an expectation and a landed cell is worth μ. A look
that refines one cell is integrated by Gauss–Hermite quadrature, a look that refines several
by ``samples`` common-random-number draws (one block per tree level and one for the
knowledge gradient, drawn per decision from the policy's own stream and shared by every
action), and a look that refines nothing is no branch. ``depth >= z`` is the exact Bayesian
decision to touchdown (up to quadrature). The root's ties go to ``none``, then action order.

The compiled search walks the tree with an explicit stack (numba's on-disk cache holds no
recursive function); :mod:`touchdown.deployable.lookahead_reference` is its plain twin.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from touchdown import kernels
from touchdown.deployable.predictive import (
    LookLaw,
    gauss_hermite,
    innovation_sd,
    look_law,
    posterior_var,
)
from touchdown.deployable.settings import LookaheadSettings, _SpecLike, lookahead_settings
from touchdown.grid import footprint_offsets
from touchdown.params import Params
from touchdown.sensing import Belief
from touchdown.terrain import Terrain

Array = NDArray[np.float64]
njit_plain = kernels.njit_plain
_move = kernels.move
_NONE = kernels.NONE


@njit_plain
def _term(mu: float, var: float, half_beta: float) -> float:
    """A landed cell's value: its CE μ − (β/2)σ² (``half_beta`` 0 for the mean objective)."""
    return mu - half_beta * var


@njit_plain
def _collect(
    mu: np.ndarray, var: np.ndarray, s: int, zp: int, rows: int, cols: int,
    off_ptr: np.ndarray, off_di: np.ndarray, off_dj: np.ndarray,
    code: int, variance: np.ndarray, sigma_new: np.ndarray,
    idx: np.ndarray, shift: np.ndarray, varp: np.ndarray, reach: int,
) -> int:  # fmt: skip
    """The cells a look at (s, zp) refines, in footprint (row-major) order: their flat index,
    the sd of their mean's move (the law's ``innovation_sd``) and σ'². With ``reach`` ≥ 0
    only those within L1 distance ``reach`` of s (the knowledge gradient's R(s, zp)). Returns
    how many.
    """
    i0 = s // cols
    j0 = s % cols
    n = 0
    s2 = variance[zp]
    sn2 = sigma_new[zp] * sigma_new[zp]
    for k in range(off_ptr[zp], off_ptr[zp + 1]):
        i = i0 + off_di[k]
        j = j0 + off_dj[k]
        if i < 0 or i >= rows or j < 0 or j >= cols:
            continue
        if reach >= 0 and abs(off_di[k]) + abs(off_dj[k]) > reach:
            continue
        c = i * cols + j
        v = var[c]
        vp = posterior_var(code, v, s2, sn2)
        if vp < v:
            idx[n] = c
            shift[n] = innovation_sd(code, v, vp)
            varp[n] = vp
            n += 1
    return n


@njit_plain
def _ce_add(m: float, acc: float, value: float, weight: float, beta: float) -> tuple[float, float]:
    """Add weight·e^(−β·value) to the running Σ = acc·e^m held as (m, acc) (log-sum-exp)."""
    e = -beta * value + math.log(weight)
    if acc == 0.0:
        return e, 1.0
    if e > m:
        return e, acc * math.exp(m - e) + 1.0
    return m, acc + math.exp(e - m)


@njit_plain
def _knowledge_gradient(
    mu: np.ndarray, var: np.ndarray, s: int, zp: int, rows: int, cols: int,
    off_ptr: np.ndarray, off_di: np.ndarray, off_dj: np.ndarray,
    code: int, variance: np.ndarray, sigma_new: np.ndarray,
    c_move: float, beta: float, half_beta: float, entropic: bool,
    gh_x: np.ndarray, gh_w: np.ndarray, xi: np.ndarray,
    idx: np.ndarray, shift: np.ndarray, varp: np.ndarray, mark: np.ndarray, stamp: int,
) -> float:  # fmt: skip
    """W(b, s, zp, 1): the CE (or mean) over the look at (s, zp) of the best reachable
    landing value μ' − (β/2)σ'² − c_move·d(s, c), c in R(s, zp) (a refined cell beyond R, in
    a cone wider than its L1 ball, is no landing and no branch).
    """
    n = _collect(
        mu, var, s, zp, rows, cols, off_ptr, off_di, off_dj, code, variance, sigma_new,
        idx, shift, varp, zp,
    )  # fmt: skip
    for k in range(n):
        mark[idx[k]] = stamp
    i0 = s // cols
    j0 = s % cols
    base = -np.inf
    for i in range(max(i0 - zp, 0), min(i0 + zp, rows - 1) + 1):
        left = zp - abs(i - i0)
        for j in range(max(j0 - left, 0), min(j0 + left, cols - 1) + 1):
            c = i * cols + j
            if mark[c] != stamp:
                v = _term(mu[c], var[c], half_beta) - c_move * (abs(i - i0) + abs(j - j0))
                if v > base:
                    base = v
    if n == 0:
        return base
    if n == 1:
        c = idx[0]
        cost = c_move * (abs(c // cols - i0) + abs(c % cols - j0))
        nq = gh_x.shape[0]
        m = 0.0
        acc = 0.0
        total = 0.0
        for q in range(nq):
            v = max(base, _term(mu[c] + shift[0] * gh_x[q], varp[0], half_beta) - cost)
            if entropic:
                m, acc = _ce_add(m, acc, v, gh_w[q], beta)
            else:
                total += gh_w[q] * v
        return -(m + math.log(acc)) / beta if entropic else total
    samples = xi.shape[0]
    m = 0.0
    acc = 0.0
    total = 0.0
    weight = 1.0 / samples
    for t in range(samples):
        best = base
        for k in range(n):
            c = idx[k]
            cost = c_move * (abs(c // cols - i0) + abs(c % cols - j0))
            v = _term(mu[c] + shift[k] * xi[t, k], varp[k], half_beta) - cost
            if v > best:
                best = v
        if entropic:
            m, acc = _ce_add(m, acc, best, weight, beta)
        else:
            total += weight * best
    return -(m + math.log(acc)) / beta if entropic else total


@njit_plain
def _apply(
    mu: np.ndarray, var: np.ndarray, n: int, idx: np.ndarray, shift: np.ndarray,
    varp: np.ndarray, save_mu: np.ndarray, mode: int, q: int,
    gh_x: np.ndarray, xi: np.ndarray,
) -> None:  # fmt: skip
    """Write outcome ``q`` of a look (its refined cells) into the working belief."""
    for k in range(n):
        c = idx[k]
        draw = gh_x[q] if mode == 1 else xi[q, k]
        mu[c] = save_mu[k] + shift[k] * draw
        var[c] = varp[k]


@njit(cache=True)
def lookahead_value(
    mu: np.ndarray, var: np.ndarray, s: int, zp: int, d: int, rows: int, cols: int,
    off_ptr: np.ndarray, off_di: np.ndarray, off_dj: np.ndarray,
    code: int, variance: np.ndarray, sigma_new: np.ndarray,
    c_move: float, beta: float, entropic: bool,
    gh_x: np.ndarray, gh_w: np.ndarray, xi_tree: np.ndarray, xi_kg: np.ndarray,
    mark: np.ndarray, stamp: np.ndarray,
) -> float:  # fmt: skip
    """W(b, s, zp, d) of the module docstring; ``mu`` and ``var`` (σ²) are flat working
    copies of the belief, changed during the walk and restored on return. ``xi_tree`` is
    ``[levels, samples, cells]``, ``xi_kg`` ``[samples, cells]``; ``stamp`` a one-element
    counter for ``mark``.
    """
    half_beta = 0.5 * beta if entropic else 0.0
    width = 1
    for z in range(zp + 1):
        width = max(width, off_ptr[z + 1] - off_ptr[z])
    kg_idx = np.empty(width, dtype=np.int64)
    kg_shift = np.empty(width)
    kg_varp = np.empty(width)
    if zp == 0:
        return _term(mu[s], var[s], half_beta)
    if d == 1:
        stamp[0] += 1
        return _knowledge_gradient(
            mu, var, s, zp, rows, cols, off_ptr, off_di, off_dj, code, variance, sigma_new,
            c_move, beta, half_beta, entropic, gh_x, gh_w, xi_kg,
            kg_idx, kg_shift, kg_varp, mark, stamp[0],
        )  # fmt: skip
    levels = d - 1
    f_s = np.empty(levels, dtype=np.int64)
    f_zp = np.empty(levels, dtype=np.int64)
    f_d = np.empty(levels, dtype=np.int64)
    f_n = np.empty(levels, dtype=np.int64)
    f_mode = np.empty(levels, dtype=np.int64)
    f_nq = np.empty(levels, dtype=np.int64)
    f_q = np.empty(levels, dtype=np.int64)
    f_a = np.empty(levels, dtype=np.int64)
    f_best = np.empty(levels)
    f_m = np.empty(levels)
    f_acc = np.empty(levels)
    idx = np.empty((levels, width), dtype=np.int64)
    shift = np.empty((levels, width))
    varp = np.empty((levels, width))
    save_mu = np.empty((levels, width))
    save_var = np.empty((levels, width))
    samples = xi_kg.shape[0]
    nodes = gh_x.shape[0]

    # push the frame of W(s, zp, d) at level 0
    lv = 0
    f_s[0], f_zp[0], f_d[0] = s, zp, d
    push = True
    value = 0.0
    while True:
        if push:
            n = _collect(
                mu, var, f_s[lv], f_zp[lv], rows, cols, off_ptr, off_di, off_dj,
                code, variance, sigma_new, idx[lv], shift[lv], varp[lv], -1,
            )  # fmt: skip
            f_n[lv] = n
            for k in range(n):
                save_mu[lv, k] = mu[idx[lv, k]]
                save_var[lv, k] = var[idx[lv, k]]
            f_mode[lv] = 0 if n == 0 else (1 if n == 1 else 2)
            f_nq[lv] = 1 if n == 0 else (nodes if n == 1 else samples)
            f_q[lv] = 0
            f_a[lv] = 0
            f_best[lv] = -np.inf
            f_m[lv] = 0.0
            f_acc[lv] = 0.0
            if n > 0:
                _apply(
                    mu, var, n, idx[lv], shift[lv], varp[lv], save_mu[lv], f_mode[lv], 0,
                    gh_x, xi_tree[lv],
                )  # fmt: skip
            push = False
        # the child W(T(s, a), zp − 1, d − 1) of the frame's current outcome and action
        a = f_a[lv]
        s2 = _move(f_s[lv], a, rows, cols)
        zc = f_zp[lv] - 1
        dc = f_d[lv] - 1
        if zc == 0:
            child = _term(mu[s2], var[s2], half_beta)
        elif dc == 1:
            stamp[0] += 1
            child = _knowledge_gradient(
                mu, var, s2, zc, rows, cols, off_ptr, off_di, off_dj, code, variance,
                sigma_new, c_move, beta, half_beta, entropic, gh_x, gh_w, xi_kg,
                kg_idx, kg_shift, kg_varp, mark, stamp[0],
            )  # fmt: skip
        else:
            lv += 1
            f_s[lv], f_zp[lv], f_d[lv] = s2, zc, dc
            push = True
            continue
        # hand the child's value up through every frame it completes
        while True:
            cost = 0.0 if f_a[lv] == _NONE else c_move
            if child - cost > f_best[lv]:
                f_best[lv] = child - cost
            f_a[lv] += 1
            if f_a[lv] < 5:
                break
            q = f_q[lv]
            mode = f_mode[lv]
            weight = 1.0 if mode == 0 else (gh_w[q] if mode == 1 else 1.0 / samples)
            if entropic:
                f_m[lv], f_acc[lv] = _ce_add(f_m[lv], f_acc[lv], f_best[lv], weight, beta)
            else:
                f_m[lv] += weight * f_best[lv]
            f_q[lv] = q + 1
            f_a[lv] = 0
            f_best[lv] = -np.inf
            if f_q[lv] < f_nq[lv]:
                _apply(
                    mu, var, f_n[lv], idx[lv], shift[lv], varp[lv], save_mu[lv], mode, q + 1,
                    gh_x, xi_tree[lv],
                )  # fmt: skip
                break
            for k in range(f_n[lv]):  # the frame is done: restore what its look changed
                mu[idx[lv, k]] = save_mu[lv, k]
                var[idx[lv, k]] = save_var[lv, k]
            if entropic:
                value = -(f_m[lv] + math.log(f_acc[lv])) / beta
            else:
                value = f_m[lv]
            if lv == 0:
                return value
            lv -= 1
            child = value


@njit(cache=True)
def lookahead_search(
    mu: np.ndarray, var: np.ndarray, s: int, z: int, d: int, rows: int, cols: int,
    off_ptr: np.ndarray, off_di: np.ndarray, off_dj: np.ndarray,
    code: int, variance: np.ndarray, sigma_new: np.ndarray,
    c_move: float, beta: float, entropic: bool,
    gh_x: np.ndarray, gh_w: np.ndarray, xi_tree: np.ndarray, xi_kg: np.ndarray,
) -> tuple[int, np.ndarray]:  # fmt: skip
    """One decision: (action, ``[5]`` Q per action) at (s, z) with d looks of horizon."""
    mark = np.zeros(rows * cols, dtype=np.int64)
    stamp = np.zeros(1, dtype=np.int64)
    q = np.empty(5)
    for a in range(5):
        s2 = _move(s, a, rows, cols)
        cost = 0.0 if a == _NONE else c_move
        q[a] = -cost + lookahead_value(
            mu, var, s2, z - 1, d, rows, cols, off_ptr, off_di, off_dj, code, variance,
            sigma_new, c_move, beta, entropic, gh_x, gh_w, xi_tree, xi_kg, mark, stamp,
        )  # fmt: skip
    best = _NONE
    for a in range(4):
        if q[a] > q[best]:
            best = a
    return best, q


class LookaheadPolicy:
    """The ``lookahead`` policy (§12): reads the belief, its cell and altitude, never Y.

    ``last_q`` holds the last decision's ``[5]`` Q values; ``last_target`` the cell of best
    current certainty equivalent net of travel in R_t (first in row-major order).
    """

    def __init__(self, params: Params, settings: LookaheadSettings | None = None):
        self.params = params
        self.settings = LookaheadSettings() if settings is None else settings
        self.law: LookLaw = look_law(params, "lookahead")
        self._off_ptr, self._off_di, self._off_dj = footprint_offsets(
            params.z0, params.theta, max(params.rows, params.cols) - 1
        )
        self._gh_x, self._gh_w = gauss_hermite(self.settings.nodes)
        self._rng = np.random.default_rng(self.settings.seed)
        self.last_target: int | None = None
        self.last_q: Array | None = None

    def horizon(self, z: int) -> int:
        """Looks expanded at a decision at altitude ``z``: ``depth`` at and below
        ``z_lookahead``, else 1.
        """
        return self.settings.depth if z <= self.settings.z_lookahead else 1

    def draws(self, z: int) -> tuple[Array, Array]:
        """The decision's common random numbers ``(xi_tree, xi_kg)`` from the own stream."""
        d = self.horizon(z)
        width = int(np.max(np.diff(self._off_ptr[: max(z, 1) + 1]), initial=1))
        m = self.settings.samples
        xi_tree = self._rng.standard_normal((max(d - 1, 1), m, width))
        xi_kg = self._rng.standard_normal((m, width))
        return xi_tree, xi_kg

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """The action of best Q (ties: none, then action order)."""
        p = self.params
        rows, cols = belief.mu.shape
        mu = np.array(belief.mu, dtype=np.float64).ravel()
        var = np.square(np.asarray(belief.sigma, dtype=np.float64)).ravel()
        xi_tree, xi_kg = self.draws(z)
        action, q = lookahead_search(
            mu, var, cell[0] * cols + cell[1], z, self.horizon(z), rows, cols,
            self._off_ptr, self._off_di, self._off_dj,
            self.law.code, self.law.variance, self.law.sigma_new,
            p.c_move, p.beta, self.settings.objective == "entropic",
            self._gh_x, self._gh_w, xi_tree, xi_kg,
        )  # fmt: skip
        self.last_q = q
        self.last_target = best_reachable(mu, var, cell, z, (rows, cols), p, self.settings)
        return int(action)


def best_reachable(
    mu: Array, var: Array, cell: tuple[int, int], z: int, shape: tuple[int, int],
    params: Params, settings: LookaheadSettings,
) -> int:  # fmt: skip
    """The flat cell of R_t with the best landing value now, μ − (β/2)σ² − c_move·d."""
    rows, cols = shape
    ii, jj = np.divmod(np.arange(rows * cols), cols)
    dist = np.abs(ii - cell[0]) + np.abs(jj - cell[1])
    half_beta = 0.5 * params.beta if settings.objective == "entropic" else 0.0
    value = np.where(dist <= z, mu - half_beta * var - params.c_move * dist, -np.inf)
    return int(np.argmax(value))


def build_lookahead(spec: _SpecLike, params: Params, terrain: Terrain) -> LookaheadPolicy:
    """The builder registered for ``lookahead``: reads the spec and the problem, not Y."""
    del terrain  # a deployable planner never reads the world (§12)
    policy = LookaheadPolicy(params, lookahead_settings(spec))
    load_kernels()
    return policy


_LOADED: list[bool] = []


def load_kernels() -> None:
    """Load (or compile) the search once per process, so no decision's time includes it."""
    if _LOADED:
        return
    _LOADED.append(True)
    small = Params(rows=3, cols=3, z0=3, z_upd=3, sensor="gaussian")
    policy = LookaheadPolicy(small, LookaheadSettings(depth=2, z_lookahead=3, samples=2))
    land = Terrain(prior=np.zeros((3, 3)), refinement=np.zeros((3, 3)))
    belief = Belief.initial(land, small)
    policy.act(belief, (1, 1), 3)
    xi_tree, xi_kg = policy.draws(3)
    mu = belief.mu.ravel()
    two_look_values(
        mu, np.square(belief.sigma).ravel(), np.arange(2), 2, 3, 3,
        policy._off_ptr, policy._off_di, policy._off_dj,
        policy.law.code, policy.law.variance, policy.law.sigma_new,
        small.c_move, small.beta, True, policy._gh_x, policy._gh_w, xi_tree, xi_kg,
    )  # fmt: skip


@njit(cache=True)
def two_look_values(
    mu: np.ndarray, var: np.ndarray, cells: np.ndarray, zp: int, rows: int, cols: int,
    off_ptr: np.ndarray, off_di: np.ndarray, off_dj: np.ndarray,
    code: int, variance: np.ndarray, sigma_new: np.ndarray,
    c_move: float, beta: float, entropic: bool,
    gh_x: np.ndarray, gh_w: np.ndarray, xi_tree: np.ndarray, xi_kg: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """W(b, c, zp, zp) for each flat cell of ``cells``: the exact value of standing at c at
    altitude ``zp`` before its look and playing the last ``zp`` looks optimally (§12).
    """
    mark = np.zeros(rows * cols, dtype=np.int64)
    stamp = np.zeros(1, dtype=np.int64)
    out = np.empty(cells.shape[0])
    for k in range(cells.shape[0]):
        out[k] = lookahead_value(
            mu, var, cells[k], zp, zp, rows, cols, off_ptr, off_di, off_dj, code, variance,
            sigma_new, c_move, beta, entropic, gh_x, gh_w, xi_tree, xi_kg, mark, stamp,
        )  # fmt: skip
    return out
