"""The deployable bound of model §12 in plain numpy and Python: slow, short, the definition the
compiled search (:mod:`touchdown.deployable.bound`) is tested against.

It computes μ_R from the world's truth and noise by its own lines, then J(s) for every
candidate cell s (no pruning) by the recursion W/V of the bound's docstring, a belief being a
dict of the cells a look has changed over the relaxed map, a look integrated by the product
Gauss–Hermite rule over its informative footprint cells.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.stats import norm

from touchdown.deployable.bound import BoundProblem, bound_problem
from touchdown.grid import ACTIONS, NONE, footprint_mask, l1_distance, move
from touchdown.params import Params
from touchdown.terrain import Terrain

Belief = dict[tuple[int, int], tuple[float, float]]


def reference_relaxed(terrain: Terrain, problem: BoundProblem) -> tuple[np.ndarray, float]:
    """(μ_R ``[rows, cols]``, σ_R²): the posterior given every look at z ≥ L + 1 (§10)."""
    params = problem.params
    sigma2 = params.sigma_noise**2
    if sigma2 == 0:
        return np.array(terrain.prior, dtype=np.float64), 0.0
    precision = np.full(terrain.shape, 1.0 / sigma2)
    weighted = terrain.prior / sigma2
    noise = None
    for z in range(problem.keep + 1, params.z0 + 1):
        s2 = float(problem.variance[z])
        if math.isinf(s2) or s2 == 0:
            continue
        if noise is None:
            noise = terrain.observation_noise(params.z0)
        outcome = terrain.truth + math.sqrt(s2) * noise[z - 1]
        precision = precision + 1.0 / s2
        weighted = weighted + outcome / s2
    return weighted / precision, float(1.0 / precision.flat[0])


def reference_bound(
    terrain: Terrain,
    params: Params,
    keep: int | None = None,
    nodes: int = 10,
    objective: str = "entropic",
    multi_nodes: int = 3,
) -> float:
    """The value max over d(start, s) ≤ z0 − L of J(s) − c_move·d(start, s) (§12), every s
    evaluated.
    """
    problem = bound_problem(params, keep, nodes, objective, multi_nodes)
    mu, var = reference_relaxed(terrain, problem)
    return max(reference_cells(mu, var, problem).values())


def reference_cells(
    mu: np.ndarray, var: float, problem: BoundProblem
) -> dict[tuple[int, int], float]:
    """J(s) − c_move·d(start, s) of every candidate cell s on the relaxed belief (μ, var)."""
    params = problem.params
    distance = l1_distance(params.start_cell, params.shape)
    out = {}
    for i, j in zip(*np.nonzero(distance <= params.z0 - problem.keep), strict=True):
        cell = (int(i), int(j))
        out[cell] = _w(problem, mu, var, {}, cell, problem.keep) - params.c_move * distance[cell]
    return out


def _cell(mu: np.ndarray, var: float, over: Belief, cell: tuple[int, int]) -> tuple[float, float]:
    return over.get(cell, (float(mu[cell]), var))


def _w(
    problem: BoundProblem, mu: np.ndarray, var: float, over: Belief, cell: tuple[int, int], z: int
) -> float:
    """W(b, cell, z): the landed CE at z = 0, else the CE over the look of V (§12)."""
    if z == 0:
        m, v = _cell(mu, var, over, cell)
        return m - problem.risk * v
    s2 = float(problem.variance[z])
    if z == 1 and footprint_mask(cell, 1, problem.params.theta, problem.params.shape).sum() == 1:
        return _last_look(problem, mu, var, over, cell, s2)
    looked = []
    if not math.isinf(s2):
        mask = footprint_mask(cell, z, problem.params.theta, problem.params.shape)
        for c in zip(*np.nonzero(mask), strict=True):
            c = (int(c[0]), int(c[1]))
            m, v = _cell(mu, var, over, c)
            if v > 0:
                post = v * s2 / (v + s2)
                looked.append((c, m, post, math.sqrt(v - post)))
    if len(looked) == 1:
        xs, ws = problem.nodes, problem.weights
    else:
        xs, ws = problem.multi_nodes, problem.multi_weights
    values, weights = [], []
    for point in itertools.product(range(len(xs)), repeat=len(looked)):
        after = dict(over)
        weight = 1.0
        for (c, m, post, amp), k in zip(looked, point, strict=True):
            after[c] = (m + amp * float(xs[k]), post)
            weight *= float(ws[k])
        values.append(_v(problem, mu, var, after, cell, z))
        weights.append(weight)
    v_arr, w_arr = np.array(values), np.array(weights)
    if problem.objective == "mean":
        return float(w_arr @ v_arr)
    beta = problem.params.beta
    lo = float(v_arr.min())
    return lo - math.log(float(w_arr @ np.exp(-beta * (v_arr - lo)))) / beta


def _v(
    problem: BoundProblem, mu: np.ndarray, var: float, over: Belief, cell: tuple[int, int], z: int
) -> float:
    """V(b, cell, z) = max over every action a of −c(a) + W(b, T(cell, a), z − 1) (§1)."""
    params = problem.params
    return max(
        (0.0 if a == NONE else -params.c_move)
        + _w(problem, mu, var, over, move(cell, a, params.shape), z - 1)
        for a in range(len(ACTIONS))
    )


def _last_look(
    problem: BoundProblem,
    mu: np.ndarray,
    var: float,
    over: Belief,
    cell: tuple[int, int],
    s2: float,
) -> float:
    """W(b, cell, 1) when the last look sees ``cell`` alone: V = max(X, B), X ~ N(E X, a²) the
    value of landing here after the look, B the best neighbour's (unchanged by it), so
    E[e^(−βV)] = e^(−βB)·Φ((B − E X)/a) + E[e^(−βX); X > B] and E[V] = E X + E[(B − X)⁺].
    """
    params = problem.params
    beta, risk = params.beta, problem.risk
    m, v = _cell(mu, var, over, cell)
    post = v * s2 / (v + s2) if v > 0 and not math.isinf(s2) else v
    mean, amp = m - risk * post, math.sqrt(v - post)
    others = [
        _w(problem, mu, var, over, move(cell, a, params.shape), 0) - params.c_move
        for a in range(NONE)
        if move(cell, a, params.shape) != cell
    ]
    other = max(others, default=-math.inf)
    if amp == 0:
        return max(mean, other)
    if other == -math.inf:
        return mean - 0.5 * beta * amp**2 if problem.objective == "entropic" else mean
    t = (other - mean) / amp
    if problem.objective == "mean":
        return mean + amp * (float(norm.pdf(t)) + t * float(norm.cdf(t)))
    log_low = -beta * other + float(norm.logcdf(t))
    log_high = -beta * mean + 0.5 * (beta * amp) ** 2 + float(norm.logsf(t + beta * amp))
    return -float(np.logaddexp(log_low, log_high)) / beta
