"""The batched episode kernel: one closed-form policy over a block of grids (model §1–§6, §10, §11).

Every episode of the block runs the loop of :func:`touchdown.simulate.run_episode` — at
z = z0, …, 1 look (§3 / §10), decide (§5), move (§1); then land — with the belief kept in two
flat working arrays, the decision computed over R_t's diamond alone and every floating-point
expression written in the order the numpy code evaluates it, so that the landing cell, the
landing value and the lateral moves are bit-identical to the readable runner's. Policies:

- ``MODE_PLANNER``: greedy or exploratory (λ_explore > 0) one-step planner of §5 on a compiled
  score of §4 (``touchdown.kernels.KIND_*``);
- ``MODE_DECODE``: the ``decode`` diagnostic of §11 (greedy mean on the decoded map);
- ``MODE_ORACLE``: ``oracle-exact`` of §6 (walk to the perfect-information optimum, hold).

Sensors: ``SENSOR_DESIGNED`` (§3) and ``SENSOR_GAUSSIAN`` (§10, with the world's noise).
Footprints come as per-altitude offset lists (:func:`touchdown.grid.footprint_offsets`),
row-major, so a footprint is visited, and summed, in the grid's row-major order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from touchdown.kernels import (
    KIND_ENTROPIC_MAX,
    KIND_ENTROPIC_MEAN,
    KIND_ENTROPIC_MIN,
    NONE,
    bounded_target,
    cell_score,
    move,
    pairwise_sum,
    row_bounds,
    step_toward,
)

MODE_PLANNER, MODE_DECODE, MODE_ORACLE = 0, 1, 2
SENSOR_DESIGNED, SENSOR_GAUSSIAN = 0, 1


@njit(cache=True)
def oracle_target(truth: np.ndarray, rows: int, cols: int, start: int, z0: int, c_move: float):
    """(flat cell, value) of the perfect-information optimum of §6 on one grid: the first
    row-major argmax of Y(c) − c_move·d(c) over d(c) ≤ z0, as
    :func:`touchdown.planners.oracle_exact_target` finds it (a NaN wins, as in ``argmax``).
    """
    ci = start // cols
    cj = start % cols
    best = -np.inf
    target = -1
    for i in range(max(ci - z0, 0), min(ci + z0, rows - 1) + 1):
        di = abs(i - ci)
        rem = z0 - di
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            c = i * cols + j
            v = truth[c] - c_move * float(di + abs(j - cj))
            if v != v:
                return c, v
            if v > best:
                best = v
                target = c
    if target < 0:  # every objective is −inf: argmax of the grid is its first cell
        return 0, -np.inf
    return target, best


@njit(cache=True)
def oracle_values(
    truth: np.ndarray, rows: int, cols: int, start: int, z0: int, c_move: float
) -> np.ndarray:
    """``[G]`` oracle-exact values of a block of grids (``truth``: ``[G, rows * cols]``)."""
    out = np.empty(truth.shape[0], dtype=np.float64)
    for g in range(truth.shape[0]):
        out[g] = oracle_target(truth[g], rows, cols, start, z0, c_move)[1]
    return out


@njit(cache=True, inline="always")
def _on_grid(i: int, j: int, rows: int, cols: int) -> int:
    """Flat index of cell (i, j), or −1 off the grid (a footprint cell past an edge)."""
    if i < 0 or i >= rows or j < 0 or j >= cols:
        return -1
    return i * cols + j


@njit(cache=True)
def _sense(
    sensor: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    prior: np.ndarray,
    refinement: np.ndarray,
    truth: np.ndarray,
    noise: np.ndarray,
    cell: int,
    z: int,
    rows: int,
    cols: int,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    variance: np.ndarray,
    scale: np.ndarray,
) -> None:
    """One look at (cell, z) on F(cell, z): the designed update of §3 or the Kalman update of
    §10 (``noise``: ``[z0, rows * cols]`` of this grid), as :mod:`touchdown.sensors` writes it.
    """
    ci = cell // cols
    cj = cell % cols
    if sensor == SENSOR_DESIGNED:
        w = weight[z]
        s_new = sigma_new[z]
        for k in range(off_ptr[z], off_ptr[z + 1]):
            c = _on_grid(ci + off_di[k], cj + off_dj[k], rows, cols)
            if c < 0:
                continue
            sigma[c] = min(sigma[c], s_new)
            mu[c] = prior[c] + w * refinement[c]
        return
    s2 = variance[z]
    if math.isinf(s2):
        return  # no information at this altitude
    sc = scale[z]
    for k in range(off_ptr[z], off_ptr[z + 1]):
        c = _on_grid(ci + off_di[k], cj + off_dj[k], rows, cols)
        if c < 0:
            continue
        obs = truth[c] + sc * noise[z - 1, c]
        var = sigma[c] * sigma[c]
        gain = var / (var + s2)
        mu[c] = mu[c] + gain * (obs - mu[c])
        sigma[c] = math.sqrt(var * (1.0 - gain))


@njit(cache=True)
def _tally(
    mu: np.ndarray,
    sigma: np.ndarray,
    truth: np.ndarray,
    cell: int,
    z: int,
    z_upd: int,
    rows: int,
    cols: int,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    sigma_noise: float,
    z90: float,
    tally: np.ndarray,
) -> None:
    """The calibration count of :class:`touchdown.calibration.CoverageTally` just after the
    look at (cell, z), for 1 ≤ z < z_upd: ``tally[b]`` partly known footprint cells
    (0 < σ < σ_noise) of band b, ``tally[bands + b]`` those with |Y − μ| ≤ z90·σ.
    """
    if z < 1 or z >= z_upd:
        return
    bands = tally.shape[0] // 2
    band = min(bands - 1, bands * (z - 1) // z_upd)
    ci = cell // cols
    cj = cell % cols
    for k in range(off_ptr[z], off_ptr[z + 1]):
        c = _on_grid(ci + off_di[k], cj + off_dj[k], rows, cols)
        if c < 0:
            continue
        s = sigma[c]
        if 0.0 < s < sigma_noise:
            tally[band] += 1
            if abs(truth[c] - mu[c]) <= z90 * s:
                tally[bands + band] += 1


@njit(cache=True)
def _refinable(sensor: int, s: float, z: int, sigma_new: np.ndarray, variance: np.ndarray) -> float:
    """σ − σ'_z of one cell: what a look at z would remove from its σ (§5, §10)."""
    if sensor == SENSOR_DESIGNED:
        return s - min(s, sigma_new[z])
    s2 = variance[z]
    if math.isinf(s2):
        return s - s
    if s2 == 0.0:
        return s - 0.0
    var = s * s
    return s - math.sqrt(var * s2 / (var + s2))


@njit(cache=True)
def _gains(
    sensor: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    cell: int,
    z: int,
    rows: int,
    cols: int,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    half: np.ndarray,
    sigma_noise: float,
    sigma_new: np.ndarray,
    variance: np.ndarray,
    gains: np.ndarray,
    window: np.ndarray,
    buf: np.ndarray,
) -> bool:
    """G_t(a) of §5 into ``gains`` (``[5]``); whether any is nonzero.

    σ − σ' times μ is computed once on the window holding the five footprints (``half`` is
    the footprint half-width per altitude); each footprint F(T(s, a), z − 1) is then summed
    in row-major order by :func:`pairwise_sum`, as
    :func:`touchdown.planners.exploration_gain` sums it.
    """
    zn = z - 1
    if sensor == SENSOR_DESIGNED:
        if sigma_new[zn] >= sigma_noise:
            return False  # no σ exceeds σ_noise, so σ' = min(σ, σ_new) = σ: every gain is 0
    elif math.isinf(variance[zn]):
        return False  # no information: σ' = σ, every gain is exactly zero
    ci = cell // cols
    cj = cell % cols
    r = half[zn] + 1
    i0 = max(ci - r, 0)
    i1 = min(ci + r, rows - 1)
    j0 = max(cj - r, 0)
    j1 = min(cj + r, cols - 1)
    width = j1 - j0 + 1
    for i in range(i0, i1 + 1):
        row = i * cols
        out = (i - i0) * width - j0
        for j in range(j0, j1 + 1):
            c = row + j
            window[out + j] = _refinable(sensor, sigma[c], zn, sigma_new, variance) * mu[c]
    nxt_seen = np.empty(5, dtype=np.int64)
    any_gain = False
    for a in range(5):
        nxt = move(cell, a, rows, cols)
        nxt_seen[a] = nxt
        done = False
        for b in range(a):
            if nxt_seen[b] == nxt:
                gains[a] = gains[b]
                done = True
                break
        if done:
            continue
        ni = nxt // cols
        nj = nxt % cols
        n = 0
        for k in range(off_ptr[zn], off_ptr[zn + 1]):
            i = ni + off_di[k]
            j = nj + off_dj[k]
            if i < 0 or i >= rows or j < 0 or j >= cols:
                continue
            buf[n] = window[(i - i0) * width + (j - j0)]
            n += 1
        gains[a] = pairwise_sum(buf, 0, n)
        if gains[a] != 0.0:
            any_gain = True
    return any_gain


@njit(cache=True)
def _sigma_ref(kind: int, sigma: np.ndarray, cell: int, z: int, rows: int, cols: int, buf):
    """σ_ref over R_t of the reachable-set entropic scores (§4), as :mod:`touchdown.scores`
    reduces it (max from 0, min from inf, mean as numpy's pairwise sum / count); else 0.
    """
    if kind != KIND_ENTROPIC_MAX and kind != KIND_ENTROPIC_MEAN and kind != KIND_ENTROPIC_MIN:
        return 0.0
    ci = cell // cols
    cj = cell % cols
    acc = 0.0 if kind == KIND_ENTROPIC_MAX else np.inf
    n = 0
    for i in range(max(ci - z, 0), min(ci + z, rows - 1) + 1):
        rem = z - abs(i - ci)
        base = i * cols
        for j in range(max(cj - rem, 0), min(cj + rem, cols - 1) + 1):
            s = sigma[base + j]
            if kind == KIND_ENTROPIC_MAX:
                acc = max(acc, s)
            elif kind == KIND_ENTROPIC_MIN:
                acc = min(acc, s)
            else:
                buf[n] = s
                n += 1
    if kind == KIND_ENTROPIC_MEAN:
        return pairwise_sum(buf, 0, n) / n
    return acc


@njit(cache=True, inline="always")
def _scan(
    mode: int,
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    prior: np.ndarray,
    base: int,
    cj: int,
    adi: int,
    lo: int,
    hi: int,
    add: float,
    travel: float,
    coef: float,
    half_beta: float,
    ref: float,
    sigma_noise: float,
    best: float,
    target: int,
) -> tuple[float, int, bool]:
    """Scan cells ``lo..hi`` of one row (row offset ``adi``), objective + ``add``; returns the
    running (best, target, a NaN was met). ``add`` is λ_explore·G(a) of the segment's step
    (0 when not exploring: adding 0 changes no comparison).
    """
    for j in range(lo, hi + 1):
        c = base + j
        if mode == MODE_DECODE:
            s = prior[c]
            if sigma_noise > 0 and sigma[c] < sigma_noise:
                s = prior[c] + (mu[c] - prior[c]) / (1.0 - sigma[c] / sigma_noise)
        else:
            s = cell_score(kind, mu[c], sigma[c], coef, half_beta, ref)
        v = (s - travel * float(adi + abs(j - cj))) + add
        if v != v:
            return v, c, True  # argmax returns the first NaN
        if v > best:
            best = v
            target = c
    return best, target, False


@njit(cache=True)
def _pristine_sigma_ref(kind: int, sigma_noise: float) -> float:
    """σ_ref of entropic-max (max over R_t, at least 0) and -min on the pristine belief, where
    every σ is σ_noise; 0 for the other kinds (which do not read it).
    """
    if kind == KIND_ENTROPIC_MAX:
        return max(0.0, sigma_noise)
    if kind == KIND_ENTROPIC_MIN:
        return sigma_noise
    return 0.0


@njit(cache=True)
def _plan(
    mode: int,
    kind: int,
    mu: np.ndarray,
    sigma: np.ndarray,
    prior: np.ndarray,
    cell: int,
    z: int,
    rows: int,
    cols: int,
    travel: float,
    coef: float,
    half_beta: float,
    sigma_noise: float,
    pristine: bool,
    lam_explore: float,
    add_gain: bool,
    gains: np.ndarray,
    buf: np.ndarray,
) -> int:
    """The target of §5: first row-major argmax over R_t of ρ − λ_travel·d (+ λ_explore·G),
    with the ``decode`` map of §11 as ρ in ``MODE_DECODE``.

    Each row of the diamond is scanned in three segments by the step toward its cells (left,
    then up/down or none within |dj| ≤ |di|, then right), so the gain term is one constant per
    segment. On the ``pristine`` belief (no look yet: σ = σ_noise everywhere) σ_ref of
    entropic-max and -min is σ_noise without a pass.
    """
    ref = 0.0
    if mode == MODE_PLANNER:
        if pristine and (kind == KIND_ENTROPIC_MAX or kind == KIND_ENTROPIC_MIN):
            ref = _pristine_sigma_ref(kind, sigma_noise)
        else:
            ref = _sigma_ref(kind, sigma, cell, z, rows, cols, buf)
    add = np.zeros(5, dtype=np.float64)
    if add_gain:
        for a in range(5):
            add[a] = lam_explore * gains[a]
    ci = cell // cols
    cj = cell % cols
    best = -np.inf
    target = -1
    r0 = max(ci - z, 0)
    for i in range(r0, min(ci + z, rows - 1) + 1):
        di = i - ci
        adi = abs(di)
        rem = z - adi
        base = i * cols
        lo = max(cj - rem, 0)
        hi = min(cj + rem, cols - 1)
        vertical = NONE if di == 0 else (0 if di < 0 else 1)
        # left segment: dj < −|di| steps left; middle |dj| ≤ |di| vertical; right steps right
        m_lo = max(lo, cj - adi)
        m_hi = min(hi, cj + adi)
        if lo < m_lo:
            best, target, nan = _scan(
                mode, kind, mu, sigma, prior, base, cj, adi, lo, m_lo - 1, add[2], travel,
                coef, half_beta, ref, sigma_noise, best, target,
            )  # fmt: skip
            if nan:
                return target
        if m_lo <= m_hi:
            best, target, nan = _scan(
                mode, kind, mu, sigma, prior, base, cj, adi, m_lo, m_hi, add[vertical], travel,
                coef, half_beta, ref, sigma_noise, best, target,
            )  # fmt: skip
            if nan:
                return target
        if max(m_hi + 1, lo) <= hi:
            best, target, nan = _scan(
                mode, kind, mu, sigma, prior, base, cj, adi, max(m_hi + 1, lo), hi, add[3],
                travel, coef, half_beta, ref, sigma_noise, best, target,
            )  # fmt: skip
            if nan:
                return target
    if target < 0:  # every objective −inf: argmax of the window is its first cell
        return r0 * cols + max(cj - z, 0)
    return target


@njit(cache=True)
def _frozen_scores(
    kind: int,
    mu: np.ndarray,
    sigma_noise: float,
    coef: float,
    half_beta: float,
    frozen: np.ndarray,
) -> bool:
    """The pristine belief's score of every cell into ``frozen`` (σ = σ_noise, σ_ref as
    :func:`_plan` takes it there); whether every score is finite (else the plain scan
    decides, with its first-NaN rule).
    """
    ref = _pristine_sigma_ref(kind, sigma_noise)
    for c in range(mu.shape[0]):
        v = cell_score(kind, mu[c], sigma_noise, coef, half_beta, ref)
        if not math.isfinite(v):
            return False
        frozen[c] = v
    return True


@njit(cache=True)
def run_block(
    mode: int,
    kind: int,
    explore: bool,
    sensor: int,
    prior: np.ndarray,
    refinement: np.ndarray,
    truth: np.ndarray,
    noise: np.ndarray,
    rows: int,
    cols: int,
    z0: int,
    z_upd: int,
    start: int,
    c_move: float,
    travel: float,
    lam_explore: float,
    coef: float,
    half_beta: float,
    sigma_noise: float,
    off_ptr: np.ndarray,
    off_di: np.ndarray,
    off_dj: np.ndarray,
    weight: np.ndarray,
    sigma_new: np.ndarray,
    variance: np.ndarray,
    scale: np.ndarray,
    tally: np.ndarray,
    z90: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run one policy on G grids; returns (landing cell ``[G]``, landing value ``[G]``,
    lateral moves ``[G]``).

    Args:
        mode: ``MODE_PLANNER``, ``MODE_DECODE`` or ``MODE_ORACLE``.
        kind: Compiled score kind of ``MODE_PLANNER`` (``touchdown.kernels.KIND_*``).
        explore: Exploratory planner (its gain is added only when λ_explore ≠ 0).
        sensor: ``SENSOR_DESIGNED`` or ``SENSOR_GAUSSIAN``.
        prior: ``[G, rows * cols]`` μ_init of each grid.
        refinement: ``[G, rows * cols]`` Δ.
        truth: ``[G, rows * cols]`` Y (``Terrain.truth``).
        noise: ``[G, z0, rows * cols]`` observation noise ε (gaussian; any shape otherwise).
        rows: Grid rows.
        cols: Grid columns.
        z0: Starting altitude.
        z_upd: Altitude below which a look can inform (looks above it are skipped, as the
            runner skips them on the initial belief).
        start: Flat start cell.
        c_move: Cost of a lateral action.
        travel: λ_travel.
        lam_explore: λ_explore.
        coef: k(α) of a linear score.
        half_beta: β/2.
        sigma_noise: σ_noise (initial σ; the decode inversion).
        off_ptr: ``[z0 + 2]`` footprint offsets per altitude (:func:`footprint_offsets`).
        off_di: Row offsets.
        off_dj: Column offsets.
        weight: ``[z0 + 1]`` w(z).
        sigma_new: ``[z0 + 1]`` σ_noise·(1 − w(z)) (the designed σ after a look).
        variance: ``[z0 + 1]`` s(z)² of the gaussian sensor (inf: no information).
        scale: ``[z0 + 1]`` s(z).
        tally: ``[G, 2 · bands]`` int64, written with the calibration counts of each episode's
            looks (:func:`_tally`, every policy's looks, ``oracle-exact``'s too), or
            ``[G, 0]`` for none.
        z90: Half-width of the central 90 % interval in σ (:data:`touchdown.calibration.Z90`).

    """
    n_grids = prior.shape[0]
    calibrate = tally.shape[1] > 0
    n_cells = rows * cols
    land = np.empty(n_grids, dtype=np.int64)
    value = np.empty(n_grids, dtype=np.float64)
    lateral_moves = np.empty(n_grids, dtype=np.int64)
    mu = np.empty(n_cells, dtype=np.float64)
    sigma = np.empty(n_cells, dtype=np.float64)
    buf = np.empty(max(n_cells, off_ptr[-1]), dtype=np.float64)
    half = np.zeros(z0 + 1, dtype=np.int64)  # footprint half-width per altitude
    for z in range(z0 + 1):
        for k in range(off_ptr[z], off_ptr[z + 1]):
            half[z] = max(half[z], abs(off_di[k]))
    window = np.empty((2 * half.max() + 3) ** 2, dtype=np.float64)
    gains = np.zeros(5, dtype=np.float64)
    use_gain = explore and lam_explore != 0.0
    # Above z_upd the belief is the prior (σ = σ_noise) and no gain is added, so a planner
    # whose score does not depend on R_t (cell-local, or entropic-max/-min with σ_ref =
    # σ_noise there) targets by one fixed score map: scored once per episode, its targets
    # are found with rows skipped by their maxima (bounded_target, the same first row-major
    # argmax when every score is finite).
    frozen_ok = mode == MODE_PLANNER and kind != KIND_ENTROPIC_MEAN and travel >= 0.0
    frozen = np.empty(n_cells, dtype=np.float64)
    row_max = np.full(rows, -np.inf)
    for g in range(n_grids):
        cell = start
        lateral = 0
        if mode == MODE_ORACLE:
            goal = oracle_target(truth[g], rows, cols, start, z0, c_move)[0]
            if calibrate:
                mu[:] = prior[g]
                sigma[:] = sigma_noise
            for z in range(z0, 0, -1):
                if calibrate and z <= z_upd:  # the looks the oracle ignores, for the tallies
                    _sense(
                        sensor, mu, sigma, prior[g], refinement[g], truth[g], noise[g], cell, z,
                        rows, cols, off_ptr, off_di, off_dj, weight, sigma_new, variance, scale,
                    )  # fmt: skip
                    _tally(
                        mu, sigma, truth[g], cell, z, z_upd, rows, cols, off_ptr, off_di,
                        off_dj, sigma_noise, z90, tally[g],
                    )  # fmt: skip
                a = NONE if cell == goal else step_toward(cell, goal, rows, cols)
                if a != NONE:
                    lateral += 1
                cell = move(cell, a, rows, cols)
        else:
            mu[:] = prior[g]
            sigma[:] = sigma_noise
            pristine = True
            frozen_ready = frozen_ok and z0 > z_upd
            if frozen_ready:
                frozen_ready = _frozen_scores(kind, mu, sigma_noise, coef, half_beta, frozen)
            if frozen_ready:
                row_max = row_bounds(frozen, start, z0, rows, cols)
            for z in range(z0, 0, -1):
                if z <= z_upd:
                    pristine = False
                    _sense(
                        sensor, mu, sigma, prior[g], refinement[g], truth[g], noise[g], cell, z,
                        rows, cols, off_ptr, off_di, off_dj, weight, sigma_new, variance, scale,
                    )  # fmt: skip
                    if calibrate:
                        _tally(
                            mu, sigma, truth[g], cell, z, z_upd, rows, cols, off_ptr, off_di,
                            off_dj, sigma_noise, z90, tally[g],
                        )  # fmt: skip
                add_gain = False
                if use_gain:
                    add_gain = _gains(
                        sensor, mu, sigma, cell, z, rows, cols, off_ptr, off_di, off_dj, half,
                        sigma_noise, sigma_new, variance, gains, window, buf,
                    )  # fmt: skip
                if pristine and frozen_ready and not add_gain:
                    target = bounded_target(frozen, row_max, cell, z, rows, cols, travel)
                else:
                    target = _plan(
                        mode, kind, mu, sigma, prior[g], cell, z, rows, cols, travel, coef,
                        half_beta, sigma_noise, pristine, lam_explore, add_gain, gains, buf,
                    )  # fmt: skip
                a = step_toward(cell, target, rows, cols)
                if a != NONE:
                    lateral += 1
                cell = move(cell, a, rows, cols)
        land[g] = cell
        lateral_moves[g] = lateral
        value[g] = truth[g, cell] - c_move * lateral
    return land, value, lateral_moves
