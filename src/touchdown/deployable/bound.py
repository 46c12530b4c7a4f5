"""The bound for deployable planners (model §12): an information relaxation that keeps the
geometry of the low looks.

Fix ``keep`` = L. Tell the lander, before its first decision, the outcome o(z, c) of every
cell c at every altitude z ≥ L + 1 (a superset of what any look from there can show). Given
those outcomes R, every cell's posterior is N(μ_R(c), σ_R²) independently (§10), with

    1/σ_R² = 1/σ_noise² + Σ_{z=L+1}^{z0} 1/s(z)²,
    μ_R(c) = σ_R²·(prior(c)/σ_noise² + Σ_{z=L+1}^{z0} o(z, c)/s(z)²),

computed from the world's own truth and noise, so the bound is one value per world, paired
with the policies' landing values on the same worlds. The relaxed lander then picks the cell
s it stands on at altitude L (any s with L1 distance d(start, s) ≤ z0 − L, paying
c_move·d) and plays the real rest of the descent — the looks at z = L … 1 with their true
footprints — optimally. Its certainty equivalent given R is

    value = max_s [J(s) − c_move·d(start, s)],     J(s) = W(b_R, s, L),

    W(b, s', 0)  = μ(s') − (β/2)·σ(s')²                          (the landed cell's CE)
    W(b, s', z') = CE over the look at (s', z') of V(b', s', z'),  z' ≥ 1
    V(b, s, z)   = max_a [−c(a) + W(b, T(s, a), z − 1)]

with CE_o[X] = −(1/β)·log E[e^(−βX)] and the look's preposterior μ' = μ + √(σ² − σ'²)·ξ,
σ'² = σ²·s²/(σ² + s²), ξ ~ N(0, 1) per informative footprint cell. For exponential utility
with additive costs this dynamic programme is exact: E[e^(−β·v*) | R] = e^(−β·value) for the
relaxed optimum v*. Every deployable policy is a policy of the relaxed problem, so
E[e^(−β·v_π)] ≥ E[e^(−β·value)], and the CE over worlds of the ``value`` column bounds the
CE of every deployable policy (model §12, docs/model.md). ``objective="mean"`` drops the
risk: W(b, s', 0) = μ(s') and every CE is an expectation.

Expectations over a one-cell look use ``nodes`` Gauss–Hermite points, over a look of several
informative cells the product rule of ``multi_nodes`` points per cell. ``keep = 0`` is the
plain relaxation (value = max_c μ_all(c) − (β/2)·σ_all² − c_move·d); ``keep = z0`` reveals
nothing and is the exact Bayes-optimal CE of the real problem (tiny grids only).

Candidate cells are visited best first by a provable upper bound on J(s) (every low look
revealed too, then E[max] ≤ t + Σ E[(X − t)⁺]); the search stops when that bound cannot beat
the best J found. :mod:`touchdown.deployable.bound_reference` is the plain twin, without
pruning.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from touchdown.deployable.predictive import gauss_hermite, one_cell_looks
from touchdown.errors import TouchdownError
from touchdown.grid import footprint_offsets
from touchdown.kernels import njit_plain as _njit_plain
from touchdown.params import Params
from touchdown.sensors import measurement_variance
from touchdown.terrain import Terrain

Array = NDArray[np.float64]

#: ``keep_default`` never keeps more looks than this (the exact programme below the kept
#: altitude costs about (5·nodes)^keep terminal evaluations per candidate cell).
MAX_DEFAULT_KEEP = 3
#: Terminal evaluations per candidate cell above which a ``keep`` is refused.
MAX_WORK = 1e8
#: Objectives of the bound (§12): the metric's entropic utility, or the mean.
OBJECTIVES = ("entropic", "mean")
#: Worlds handed to the compiled search at once (bounds the memory of their μ_R maps).
_CHUNK = 256


def keep_default(params: Params) -> int:
    """The largest L ≤ z0 such that every altitude 1 … L has a one-cell footprint (§3):
    z·tan θ + 1e-9 < 1 (L = 2 at θ = π/8), at most :data:`MAX_DEFAULT_KEEP`.
    """
    return one_cell_looks(params, min(params.z0, MAX_DEFAULT_KEEP))


@dataclass(frozen=True)
class BoundProblem:
    """What the relaxed search reads besides a world's μ_R (§12).

    Attributes:
        params: The problem.
        keep: L, the looks z = L … 1 played for real.
        objective: ``entropic`` or ``mean``.
        variance: ``[z0 + 1]`` measurement variance s(z)² (§10; ``inf`` = no information).
        var_relaxed: σ_R², the posterior variance of every cell given the revealed looks.
        var_final: The variance of a cell looked at in every altitude L … 1 (the least a
            landed cell can have), for the pruning bound.
        nodes, weights: Gauss–Hermite points of a one-cell look (probabilists', weights sum
            to 1).
        multi_nodes, multi_weights: The same, per cell of a look of several cells.

    """

    params: Params
    keep: int
    objective: str
    variance: Array
    var_relaxed: float
    var_final: float
    nodes: Array
    weights: Array
    multi_nodes: Array
    multi_weights: Array

    @property
    def risk(self) -> float:
        """β/2 under the entropic objective (the landed cell's CE is μ − (β/2)·σ²), else 0."""
        return 0.5 * self.params.beta if self.objective == "entropic" else 0.0


def footprint_cells(params: Params, z: int) -> int:
    """The number of cells of an interior footprint F(·, z) (§3)."""
    cap = max(params.rows, params.cols) - 1
    ptr, _, _ = footprint_offsets(z, params.theta, cap)
    return int(ptr[z + 1] - ptr[z])


def bound_problem(
    params: Params,
    keep: int | None = None,
    nodes: int = 10,
    objective: str = "entropic",
    multi_nodes: int = 3,
) -> BoundProblem:
    """Check a request for the bound and fix what every world shares (§10, §12).

    Refused in one line: a sensor without a posterior (only ``gaussian`` has one), a ``keep``
    outside 0 … z0 or whose exact programme is too large (:data:`MAX_WORK`), bad node counts
    or an unknown objective.
    """
    if params.sensor != "gaussian":
        raise TouchdownError(
            f"the deployable bound needs a Bayesian posterior of the looks, which sensor "
            f"{params.sensor!r} does not give (its update is not a posterior); use "
            f"sensor='gaussian'"
        )
    if objective not in OBJECTIVES:
        raise TouchdownError(f"unknown objective {objective!r} (known: {', '.join(OBJECTIVES)})")
    if nodes < 1 or multi_nodes < 1:
        raise TouchdownError(f"nodes and multi_nodes must be >= 1, got {nodes}, {multi_nodes}")
    keep = keep_default(params) if keep is None else keep
    if isinstance(keep, bool) or not isinstance(keep, int | np.integer):
        raise TouchdownError(f"keep must be an integer, got {keep!r}")
    keep = int(keep)
    if not 0 <= keep <= params.z0:
        raise TouchdownError(f"keep must be in 0 … z0 = {params.z0}, got {keep}")
    variance = measurement_variance(params)
    informative = np.isfinite(variance) & (variance > 0)
    work = 1.0
    for z in range(1, keep + 1):
        cells = footprint_cells(params, z) if informative[z] else 0
        work *= 5.0 * float(nodes if cells == 1 else multi_nodes) ** cells
    if work > MAX_WORK:
        raise TouchdownError(
            f"keep={keep} needs about {work:.1e} terminal evaluations per cell (a look of "
            f"{max(footprint_cells(params, z) for z in range(1, keep + 1))} cells at z={keep}); "
            f"at most {MAX_WORK:.0e}: lower keep or multi_nodes"
        )
    if params.sigma_noise == 0:
        var_relaxed = var_final = 0.0
    else:
        precision = 1.0 / params.sigma_noise**2
        precision += float(np.sum(1.0 / variance[keep + 1 :][informative[keep + 1 :]]))
        var_relaxed = 1.0 / precision
        precision += float(np.sum(1.0 / variance[1 : keep + 1][informative[1 : keep + 1]]))
        var_final = 1.0 / precision
    x, w = gauss_hermite(nodes)
    xm, wm = gauss_hermite(multi_nodes)
    return BoundProblem(params, keep, objective, variance, var_relaxed, var_final, x, w, xm, wm)


def landing_classes(problem: BoundProblem) -> tuple[Array, Array]:
    """``(risk_d, spread_d)`` for d = 0 … L, the pruning bound's per-distance terms.

    Standing on s at altitude L before its look, the lander's look at altitude z is taken
    from a cell within L1 distance L − z of s, and its footprint reaches at most m(z) (the
    largest |di| + |dj| of F(·, z)) further; so a cell at distance d from s can be seen only
    by the looks with d ≤ L − z + m(z). Revealing exactly those looks of every such cell is
    still a relaxation, under which a cell at distance d lands with the variance
    var_d = 1/(1/σ_R² + Σ 1/s(z)²) over them: risk_d = (β/2)·var_d (0 under the mean) and
    spread_d = √(σ_R² − var_d), the sd of its revealed posterior mean about μ_R. A cell no
    low look can reach (d = L at θ = π/8, L = 2 or 3) is then known exactly: spread 0.
    """
    params, keep = problem.params, problem.keep
    cap = max(params.rows, params.cols) - 1
    ptr, di, dj = footprint_offsets(max(keep, 0), params.theta, cap)
    reach = [
        int(np.max(np.abs(di[ptr[z] : ptr[z + 1]]) + np.abs(dj[ptr[z] : ptr[z + 1]])))
        for z in range(keep + 1)
    ]
    risk = np.empty(keep + 1)
    spread = np.empty(keep + 1)
    for d in range(keep + 1):
        precision = 1.0 / problem.var_relaxed if problem.var_relaxed > 0 else math.inf
        for z in range(1, keep + 1):
            v = problem.variance[z]
            if d <= keep - z + reach[z] and math.isfinite(v):
                precision = math.inf if v <= 0 else precision + 1.0 / v
        var_d = 0.0 if math.isinf(precision) else 1.0 / precision
        risk[d] = problem.risk * var_d
        spread[d] = math.sqrt(max(problem.var_relaxed - var_d, 0.0))
    return risk, spread


def relaxed_mean(terrain: Terrain, problem: BoundProblem) -> Array:
    """μ_R, ``[rows, cols]``: the posterior mean of every cell given the outcomes of every
    look at z ≥ L + 1, from the world's truth and observation noise (§10, §12).
    """
    params = problem.params
    if terrain.shape != params.shape:
        raise TouchdownError(f"terrain shape {terrain.shape} does not match params {params.shape}")
    if params.sigma_noise == 0:
        return np.array(terrain.prior, dtype=np.float64)
    variance = problem.variance
    looks = [
        z
        for z in range(problem.keep + 1, params.z0 + 1)
        if math.isfinite(variance[z]) and variance[z] > 0
    ]
    total = terrain.prior / params.sigma_noise**2
    if looks:
        noise = terrain.observation_noise(params.z0)
        truth = terrain.truth
        for z in looks:
            total = total + (truth + math.sqrt(variance[z]) * noise[z - 1]) / variance[z]
    return np.asarray(problem.var_relaxed * total, dtype=np.float64)


def bound_values(
    terrains: Iterable[Terrain],
    params: Params,
    keep: int | None = None,
    nodes: int = 10,
    objective: str = "entropic",
    multi_nodes: int = 3,
    prune: bool = True,
) -> Array:
    """The bound's value of every world, ``[n_worlds]`` (§12; the module docstring).

    ``terrains`` may be a generator (the worlds are read once, in chunks, so their noise
    arrays need not all be held). The CE over worlds of the result (``touchdown.metrics
    .certainty_equivalent`` at β) bounds the CE of every deployable policy on those worlds;
    under ``objective="mean"`` its mean bounds their mean landing value.
    """
    problem = bound_problem(params, keep, nodes, objective, multi_nodes)
    out: list[Array] = []
    chunk: list[Array] = []
    for terrain in terrains:
        chunk.append(relaxed_mean(terrain, problem).ravel())
        if len(chunk) == _CHUNK:
            out.append(_solve(np.stack(chunk), problem, prune))
            chunk = []
    if chunk:
        out.append(_solve(np.stack(chunk), problem, prune))
    return np.concatenate(out) if out else np.empty(0)


def deployable_bound(
    terrain: Terrain,
    params: Params,
    keep: int | None = None,
    nodes: int = 10,
    objective: str = "entropic",
    multi_nodes: int = 3,
) -> float:
    """The bound's value on one world: max_s [J(s) − c_move·d(start, s)] (§12)."""
    return float(bound_values([terrain], params, keep, nodes, objective, multi_nodes)[0])


def _solve(mus: Array, problem: BoundProblem, prune: bool) -> Array:
    """The compiled search on worlds ``mus`` ``[n_worlds, rows·cols]``."""
    params = problem.params
    keep = problem.keep
    ptr, di, dj = footprint_offsets(keep, params.theta, max(params.rows, params.cols) - 1)
    width = int(np.max(np.diff(ptr))) if keep > 0 else 1
    i0, j0 = params.start_cell
    variance = np.ascontiguousarray(problem.variance[: keep + 1])
    # the last look in closed form when it sees the lander's cell alone (§3: r(1) < 1)
    closed = keep >= 1 and int(ptr[2] - ptr[1]) == 1
    risk_d, spread_d = landing_classes(problem)
    return np.asarray(
        _world_values(
            np.ascontiguousarray(mus),
            problem.var_relaxed,
            risk_d,
            spread_d,
            params.rows,
            params.cols,
            i0,
            j0,
            params.z0 - keep,
            keep,
            params.c_move,
            problem.risk,
            problem.objective == "entropic",
            params.beta,
            variance,
            ptr,
            di,
            dj,
            closed,
            problem.nodes,
            problem.weights,
            problem.multi_nodes,
            problem.multi_weights,
            width,
            prune,
        )
    )


# --- compiled search -------------------------------------------------------------------------
#
# The tree below the kept altitude is walked with an explicit stack, one frame per altitude:
# numba's on-disk cache cannot load a recursive function that another cached function calls.

_NONE = 4


@_njit_plain
def _belief(cell, mu, var, ov_cell, ov_mu, ov_var, n_ov):  # type: ignore[no-untyped-def]
    """(μ, σ²) of ``cell``: the newest override on the stack, else the relaxed belief."""
    for k in range(n_ov - 1, -1, -1):
        if ov_cell[k] == cell:
            return ov_mu[k], ov_var[k]
    return mu[cell], var


@_njit_plain
def _step(cell, a, rows, cols):  # type: ignore[no-untyped-def]
    """T(cell, a) (§1), or −1 for a saturated lateral move (it costs c_move ≥ 0 and leads
    where ``none`` does, so it never beats ``none``).
    """
    i = cell // cols
    j = cell - i * cols
    if a == 0:
        i -= 1
    elif a == 1:
        i += 1
    elif a == 2:
        j -= 1
    elif a == 3:
        j += 1
    if not (0 <= i < rows and 0 <= j < cols):
        return -1
    return i * cols + j


@_njit_plain
def _look(  # type: ignore[no-untyped-def]
    z, cell, mu, var, ov_cell, ov_mu, ov_var, n_ov, rows, cols, variance, ptr, di, dj,
    f_cell, f_mu, f_var, f_amp, f_idx,
):  # fmt: skip
    """Prepare the look at (cell, z) (§10): its informative footprint cells (σ² > 0, s(z)
    finite) into altitude z's scratch ``f_*[z]``, their posterior variances pushed at
    ``ov_*[n_ov:]`` (the means are set per quadrature point by :func:`_point`); returns how
    many cells.
    """
    s2 = variance[z]
    n_f = 0
    if s2 < np.inf:
        ci = cell // cols
        cj = cell - ci * cols
        for k in range(ptr[z], ptr[z + 1]):
            i = ci + di[k]
            j = cj + dj[k]
            if 0 <= i < rows and 0 <= j < cols:
                c = i * cols + j
                m, v = _belief(c, mu, var, ov_cell, ov_mu, ov_var, n_ov)
                if v > 0.0:
                    post = v * s2 / (v + s2)
                    f_cell[z, n_f] = c
                    f_mu[z, n_f] = m
                    f_var[z, n_f] = post
                    f_amp[z, n_f] = math.sqrt(max(v - post, 0.0))
                    n_f += 1
    for k in range(n_f):
        f_idx[z, k] = 0
        ov_cell[n_ov + k] = f_cell[z, k]
        ov_var[n_ov + k] = f_var[z, k]
    return n_f


@_njit_plain
def _point(z, n_f, n_ov, ov_mu, f_mu, f_amp, f_idx, xs, ws):  # type: ignore[no-untyped-def]
    """Write the means of the product rule's current point (μ + √(σ² − σ'²)·ξ per cell,
    §12) at ``ov_mu[n_ov:]``; returns its weight.
    """
    weight = 1.0
    for k in range(n_f):
        ov_mu[n_ov + k] = f_mu[z, k] + f_amp[z, k] * xs[f_idx[z, k]]
        weight *= ws[f_idx[z, k]]
    return weight


@_njit_plain
def _advance(z, n_f, f_idx, n_x):  # type: ignore[no-untyped-def]
    """Move to the product rule's next point (mixed radix over the cells); False after the
    last one.
    """
    for k in range(n_f):
        f_idx[z, k] += 1
        if f_idx[z, k] < n_x:
            return True
        f_idx[z, k] = 0
    return False


@_njit_plain
def _last_look(  # type: ignore[no-untyped-def]
    cell, mu, var, ov_cell, ov_mu, ov_var, n_ov, rows, cols, c_move, risk, entropic, beta, s2
):
    """W(b, cell, 1) in closed form when the last look sees ``cell`` alone (§12).

    After the look, ``none`` lands on X = μ' − (β/2)·σ'² with μ' = μ + a·ξ, a² = σ² − σ'²,
    and a lateral move on a neighbour n, worth B = max_n [μ(n) − (β/2)·σ(n)² − c_move], which
    the look does not change. So V = max(X, B) and, with t = (B − E X)/a,

        E[e^(−β·V)] = e^(−β·B)·Φ(t) + e^(−β·E X + β²a²/2)·Φ(−t − β·a),
        E[V]        = B + a·ψ(−t),   ψ(u) = φ(u) + u·Φ(u).
    """
    m, v = _belief(cell, mu, var, ov_cell, ov_mu, ov_var, n_ov)
    other = -np.inf
    for a in range(4):
        nxt = _step(cell, a, rows, cols)
        if nxt >= 0:
            mn, vn = _belief(nxt, mu, var, ov_cell, ov_mu, ov_var, n_ov)
            q = mn - risk * vn - c_move
            if q > other:
                other = q
    if v > 0.0 and s2 < np.inf:
        post = v * s2 / (v + s2)
        amp = math.sqrt(max(v - post, 0.0))
        stay = m - risk * post
    else:
        amp = 0.0
        stay = m - risk * v
    if amp == 0.0 or other == -np.inf:
        if other > stay:
            return other
        return stay - 0.5 * beta * amp * amp if entropic else stay
    t = (other - stay) / amp
    if not entropic:
        return other + amp * _phi_tail(-t)
    root2 = math.sqrt(2.0)
    low = 0.5 * math.erfc(-t / root2)
    high = 0.5 * math.erfc((t + beta * amp) / root2)
    l1 = -beta * other + math.log(low) if low > 0.0 else -np.inf
    l2 = -beta * stay + 0.5 * (beta * amp) ** 2 + math.log(high) if high > 0.0 else -np.inf
    top = max(l1, l2)
    return -(top + math.log(math.exp(l1 - top) + math.exp(l2 - top))) / beta


@_njit_plain
def _value(  # type: ignore[no-untyped-def]
    keep, root, mu, var, rows, cols, c_move, risk, entropic, beta, variance, ptr, di, dj,
    closed, x1, w1, xm, wm, ov_cell, ov_mu, ov_var, f_cell, f_mu, f_var, f_amp, f_idx,
    s_cell, s_nov, s_nf, s_act, s_best, s_acc, s_lo, s_w,
):  # fmt: skip
    """J(root) = W(b_R, root, L) (§12): at each altitude z = L … 1 the CE over the look's
    points of max_a [−c(a) + W(b', T(·, a), z − 1)], W(b, s, 0) = μ(s) − (β/2)·σ(s)².

    Frame z of the stack ``s_*[z]`` holds its cell, where its overrides start, its look's
    cell count, the action being tried, the best action value of the current point and the
    running CE (a log-sum-exp shifted by the least value so far, or a weighted sum).
    """
    if keep == 0:
        m, v = _belief(root, mu, var, ov_cell, ov_mu, ov_var, 0)
        return m - risk * v
    if keep == 1 and closed:
        return _last_look(root, mu, var, ov_cell, ov_mu, ov_var, 0, rows, cols, c_move, risk,
                          entropic, beta, variance[1])  # fmt: skip
    z = keep
    s_cell[z] = root
    s_nov[z] = 0
    n_f = _look(z, root, mu, var, ov_cell, ov_mu, ov_var, 0, rows, cols, variance, ptr, di, dj,
                f_cell, f_mu, f_var, f_amp, f_idx)  # fmt: skip
    s_nf[z] = n_f
    if n_f == 1:
        s_w[z] = _point(z, n_f, 0, ov_mu, f_mu, f_amp, f_idx, x1, w1)
    else:
        s_w[z] = _point(z, n_f, 0, ov_mu, f_mu, f_amp, f_idx, xm, wm)
    s_act[z] = -1
    s_best[z] = -np.inf
    s_acc[z] = 0.0
    s_lo[z] = np.inf
    while True:
        s_act[z] += 1
        a = s_act[z]
        if a < 5:
            nxt = _step(s_cell[z], a, rows, cols)
            if nxt < 0:
                continue
            cost = 0.0 if a == _NONE else c_move
            top = s_nov[z] + s_nf[z]
            if z == 1:
                m, v = _belief(nxt, mu, var, ov_cell, ov_mu, ov_var, top)
                q = m - risk * v - cost
                if q > s_best[z]:
                    s_best[z] = q
                continue
            if z == 2 and closed:
                q = _last_look(nxt, mu, var, ov_cell, ov_mu, ov_var, top, rows, cols, c_move,
                               risk, entropic, beta, variance[1]) - cost  # fmt: skip
                if q > s_best[z]:
                    s_best[z] = q
                continue
            z -= 1  # descend: the look at (nxt, z − 1)
            s_cell[z] = nxt
            s_nov[z] = top
            n_f = _look(z, nxt, mu, var, ov_cell, ov_mu, ov_var, top, rows, cols, variance,
                        ptr, di, dj, f_cell, f_mu, f_var, f_amp, f_idx)  # fmt: skip
            s_nf[z] = n_f
            if n_f == 1:
                s_w[z] = _point(z, n_f, top, ov_mu, f_mu, f_amp, f_idx, x1, w1)
            else:
                s_w[z] = _point(z, n_f, top, ov_mu, f_mu, f_amp, f_idx, xm, wm)
            s_act[z] = -1
            s_best[z] = -np.inf
            s_acc[z] = 0.0
            s_lo[z] = np.inf
            continue
        # every action of this point tried: fold its best value into the CE
        best = s_best[z]
        weight = s_w[z]
        if not entropic:
            s_acc[z] += weight * best
        elif best < s_lo[z]:
            if s_lo[z] < np.inf:
                s_acc[z] = s_acc[z] * math.exp(-beta * (s_lo[z] - best)) + weight
            else:
                s_acc[z] = weight
            s_lo[z] = best
        else:
            s_acc[z] += weight * math.exp(-beta * (best - s_lo[z]))
        n_f = s_nf[z]
        more = _advance(z, n_f, f_idx, x1.size if n_f == 1 else xm.size)
        if more:
            if n_f == 1:
                s_w[z] = _point(z, n_f, s_nov[z], ov_mu, f_mu, f_amp, f_idx, x1, w1)
            else:
                s_w[z] = _point(z, n_f, s_nov[z], ov_mu, f_mu, f_amp, f_idx, xm, wm)
            s_act[z] = -1
            s_best[z] = -np.inf
            continue
        result = s_lo[z] - math.log(s_acc[z]) / beta if entropic else s_acc[z]
        if z == keep:
            return result
        z += 1  # ascend: the child's W is the value of the parent's current action
        q = result - (0.0 if s_act[z] == _NONE else c_move)
        if q > s_best[z]:
            s_best[z] = q


@_njit_plain
def _phi_tail(u):  # type: ignore[no-untyped-def]
    """ψ(u) = φ(u) + u·Φ(u) = E[(ξ + u)⁺] for ξ ~ N(0, 1)."""
    return math.exp(-0.5 * u * u) / math.sqrt(2.0 * math.pi) + u * 0.5 * math.erfc(
        -u / math.sqrt(2.0)
    )


@_njit_plain
def _upper(cell, mu, rows, cols, keep, c_move, risk_d, spread_d):  # type: ignore[no-untyped-def]
    """A provable upper bound on J(cell) (module docstring): reveal every look at z ≤ L that
    can see a cell within L of ``cell`` (:func:`landing_classes`), so the lander lands on the
    best X(c) = μ_rev(c) − risk_d − c_move·d over d = d(cell, c) ≤ L, with μ_rev(c) ~
    N(μ_R(c), spread_d²); then CE ≤ E[max X] ≤ min over t of t + Σ E[(X − t)⁺].
    """
    ci = cell // cols
    cj = cell - ci * cols
    top = -np.inf
    wide = 0.0
    for i in range(max(ci - keep, 0), min(ci + keep + 1, rows)):
        for j in range(max(cj - keep, 0), min(cj + keep + 1, cols)):
            d = abs(i - ci) + abs(j - cj)
            if d <= keep:
                x = mu[i * cols + j] - c_move * d - risk_d[d]
                if x > top:
                    top = x
                if spread_d[d] > wide:
                    wide = spread_d[d]
    if wide <= 0.0:
        return top
    lo = top - 4.0 * wide
    hi = top + 6.0 * wide
    for _ in range(40):  # bisect f'(t) = 1 − Σ P(X > t) = 0 (any t is a valid bound)
        t = 0.5 * (lo + hi)
        mass = 0.0
        for i in range(max(ci - keep, 0), min(ci + keep + 1, rows)):
            for j in range(max(cj - keep, 0), min(cj + keep + 1, cols)):
                d = abs(i - ci) + abs(j - cj)
                if d <= keep:
                    m = mu[i * cols + j] - c_move * d - risk_d[d]
                    if spread_d[d] > 0.0:
                        u = (m - t) / spread_d[d]
                        mass += 0.5 * math.erfc(-u / math.sqrt(2.0))
                    elif m > t:
                        mass += 1.0
        if mass > 1.0:
            lo = t
        else:
            hi = t
    t = 0.5 * (lo + hi)
    total = t
    for i in range(max(ci - keep, 0), min(ci + keep + 1, rows)):
        for j in range(max(cj - keep, 0), min(cj + keep + 1, cols)):
            d = abs(i - ci) + abs(j - cj)
            if d <= keep:
                m = mu[i * cols + j] - c_move * d - risk_d[d]
                if spread_d[d] > 0.0:
                    total += spread_d[d] * _phi_tail((m - t) / spread_d[d])
                elif m > t:
                    total += m - t
    return total


@_njit_plain
def _upper_entropic(  # type: ignore[no-untyped-def]
    cell, mu, rows, cols, keep, c_move, beta, risk_d, spread_d, points
):
    """The tighter bound of :func:`_upper` under the entropic objective (no CE ≤ E step).

    The CE itself of M = max_c X(c), from F(x) = P(M ≤ x) = Π_c Φ((x − E X(c))/spread_d)
    (a step at E X(c) where spread_d = 0):

        E[e^(−βM)] = ∫ β·e^(−βx)·F(x) dx
                   ≥ Σ_k F(x_k)·(e^(−βx_k) − e^(−βx_{k+1})) + F(x_K)·e^(−βx_K)

    on a grid x_0 < … < x_K (F increases), so −(1/β)·log of the sum bounds CE[M] above.
    """
    ci = cell // cols
    cj = cell - ci * cols
    top = -np.inf
    wide = 0.0
    for i in range(max(ci - keep, 0), min(ci + keep + 1, rows)):
        for j in range(max(cj - keep, 0), min(cj + keep + 1, cols)):
            d = abs(i - ci) + abs(j - cj)
            if d <= keep:
                x = mu[i * cols + j] - c_move * d - risk_d[d]
                if x > top:
                    top = x
                if spread_d[d] > wide:
                    wide = spread_d[d]
    if wide <= 0.0:
        return top
    lo = top - 5.0 * wide
    step = 8.0 * wide / points
    root2 = math.sqrt(2.0)
    total = 0.0
    for k in range(points + 1):
        x = lo + k * step
        log_f = 0.0
        for i in range(max(ci - keep, 0), min(ci + keep + 1, rows)):
            for j in range(max(cj - keep, 0), min(cj + keep + 1, cols)):
                d = abs(i - ci) + abs(j - cj)
                if d <= keep:
                    m = mu[i * cols + j] - c_move * d - risk_d[d]
                    if spread_d[d] > 0.0:
                        u = (x - m) / spread_d[d]
                        log_f += math.log(max(0.5 * math.erfc(-u / root2), 1e-300))
                    elif x < m:
                        log_f = -np.inf
        if log_f == -np.inf:
            continue
        tail = math.exp(-beta * k * step)
        if k < points:
            total += math.exp(log_f) * (tail - math.exp(-beta * (k + 1) * step))
        else:
            total += math.exp(log_f) * tail
    if total <= 0.0:
        return np.inf
    return lo - math.log(total) / beta


@njit(cache=True)
def _world_values(  # type: ignore[no-untyped-def]
    mus,
    var_relaxed,
    risk_d,
    spread_d,
    rows,
    cols,
    i0,
    j0,
    budget,
    keep,
    c_move,
    risk,
    entropic,
    beta,
    variance,
    ptr,
    di,
    dj,
    closed,
    x1,
    w1,
    xm,
    wm,
    width,
    prune,
):
    """The value max over d(start, s) ≤ budget of J(s) − c_move·d of every world (§12)."""
    n_worlds = mus.shape[0]
    n = rows * cols
    out = np.empty(n_worlds)
    depth = keep + 1
    ov_cell = np.zeros(depth * width + 1, dtype=np.int64)
    ov_mu = np.zeros(depth * width + 1)
    ov_var = np.zeros(depth * width + 1)
    f_cell = np.zeros((depth, width), dtype=np.int64)
    f_mu = np.zeros((depth, width))
    f_var = np.zeros((depth, width))
    f_amp = np.zeros((depth, width))
    f_idx = np.zeros((depth, width), dtype=np.int64)
    s_cell = np.zeros(depth, dtype=np.int64)
    s_nov = np.zeros(depth, dtype=np.int64)
    s_nf = np.zeros(depth, dtype=np.int64)
    s_act = np.zeros(depth, dtype=np.int64)
    s_best = np.zeros(depth)
    s_acc = np.zeros(depth)
    s_lo = np.zeros(depth)
    s_w = np.zeros(depth)
    cand = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    n_c = 0
    for c in range(n):
        d = abs(c // cols - i0) + abs(c % cols - j0)
        if d <= budget:
            cand[n_c] = c
            dist[n_c] = d
            n_c += 1
    ub = np.empty(n_c)
    spread = 0.0
    for d in range(keep + 1):
        spread = max(spread, spread_d[d])
    for w in range(n_worlds):
        mu = mus[w]
        for k in range(n_c):
            if prune:
                ub[k] = (
                    _upper(cand[k], mu, rows, cols, keep, c_move, risk_d, spread_d)
                    - c_move * dist[k]
                )
            else:
                ub[k] = 0.0
        if prune and entropic and keep > 0 and spread > 0.0:
            # the CE bound is tighter than the mean one but costs more: order by it only the
            # cells the mean bound leaves within reach of the best of them
            floor = -np.inf
            for k in range(n_c):
                floor = max(floor, ub[k] - 2.0 * spread)
            for k in range(n_c):
                if ub[k] > floor:
                    tight = _upper_entropic(
                        cand[k], mu, rows, cols, keep, c_move, beta, risk_d, spread_d, 96
                    ) - c_move * dist[k]  # fmt: skip
                    ub[k] = min(ub[k], tight)
        order = np.argsort(-ub, kind="mergesort")
        best = -np.inf
        for r in range(n_c):
            k = order[r]
            if prune and ub[k] <= best:
                break
            j = _value(
                keep, cand[k], mu, var_relaxed, rows, cols, c_move, risk, entropic, beta,
                variance, ptr, di, dj, closed, x1, w1, xm, wm, ov_cell, ov_mu, ov_var,
                f_cell, f_mu, f_var, f_amp, f_idx,
                s_cell, s_nov, s_nf, s_act, s_best, s_acc, s_lo, s_w,
            ) - c_move * dist[k]  # fmt: skip
            if j > best:
                best = j
        out[w] = best
    return out
