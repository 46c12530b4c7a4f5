"""One-step planners of model §5 (greedy, exploratory) and the exact oracle of model §6.

A policy is a small object built once per episode; ``act(belief, cell, z)`` returns the index
of an action in :data:`touchdown.grid.ACTIONS` and leaves the chosen target (a row-major flat
index, which the built-in planners use, an (i, j) pair, or ``None``) in ``last_target``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from touchdown.grid import (
    ACTIONS,
    NONE,
    footprint_disk,
    footprint_window,
    l1_distance,
    l1_window,
    move,
    reachable_window,
    step_toward,
    step_toward_table,
    step_toward_window,
    unravel,
)
from touchdown.params import Params
from touchdown.scores import BUILTIN_SCORES, Score, get_score
from touchdown.sensing import Belief
from touchdown.sensors import Sensor, sensor_for
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


class Policy(Protocol):
    """What the episode runner needs of a policy."""

    last_target: int | None  # the runner also reads an (i, j) pair (a user's own policy)

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """The action (index into ACTIONS) to take at ``cell`` and altitude ``z``."""
        ...


def exploration_gain(
    belief: Belief, cell: tuple[int, int], z: int, params: Params, sensor: Sensor | None = None
) -> NDArray[np.float64]:
    """G_t(a) for every action a (§5), a ``[5]`` array in ACTIONS order.

    G_t(a) = Σ over c in F(T(s, a), z − 1) of (σ_t(c) − σ'_{z−1}(c))·μ_t(c), σ' the σ the
    sensor model predicts after one look at z − 1 (§10; for ``designed`` the paper's
    max(0, σ_t(c) − σ_new(z − 1))). Only the window holding the five footprints is read; each
    footprint is summed as :func:`touchdown.grid.footprint_sum` does.
    """
    sensor = sensor_for(params) if sensor is None else sensor
    gains = np.zeros(len(ACTIONS))
    z_next = z - 1
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    half, _, _ = footprint_disk(z_next, params.theta, max(shape) - 1)
    rows, cols = reachable_window(cell, half + 1, shape)  # holds F(T(s, a), z − 1) for all a
    sigma = belief.sigma[rows, cols]
    value = sigma - sensor.predicted_sigma(sigma, z_next)
    if not np.any(value):
        return gains  # the look would refine nothing: every gain is zero
    value *= belief.mu[rows, cols]
    seen: dict[tuple[int, int], float] = {}
    for a in range(len(ACTIONS)):
        nxt = move(cell, a, shape)
        if nxt not in seen:
            f_rows, f_cols, inside = footprint_window(nxt, z_next, params.theta, shape)
            local = value[
                f_rows.start - rows.start : f_rows.stop - rows.start,
                f_cols.start - cols.start : f_cols.stop - cols.start,
            ]
            seen[nxt] = float(local[inside].sum())
        gains[a] = seen[nxt]
    return gains


def window_objective(
    score: Score,
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    explore: bool,
    sensor: Sensor | None = None,
) -> tuple[Array, slice, slice]:
    """S_t(c) on the bounding window of R_t, −inf outside R_t (§5): ``(objective, rows, cols)``.

    S_t(c) = ρ(c) − λ_travel·d_t(c), plus λ_explore·G_t(a(c)) when exploring. The score sees
    the window's μ, σ and reachable mask, which hold every cell of R_t (a score of §4 is
    elementwise apart from its reductions over R_t), so the work is that of R_t, not the grid.
    """
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    rows, cols = reachable_window(cell, z, shape)
    dist = l1_window(cell, rows, cols)
    reachable = dist <= z
    mu = belief.mu[rows, cols]
    sigma = belief.sigma[rows, cols]
    values = score(mu, sigma, reachable, beta=params.beta, alpha=params.alpha)
    objective = values - params.travel_weight * dist
    if explore and params.lambda_explore != 0.0:
        gains = exploration_gain(belief, cell, z, params, sensor)
        if np.any(gains):
            toward = step_toward_window(cell, rows, cols)
            objective = objective + params.lambda_explore * gains[toward]
    return np.where(reachable, objective, -np.inf), rows, cols


def target_objective(
    score: Score,
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    explore: bool,
    sensor: Sensor | None = None,
) -> Array:
    """S_t(c) over the whole grid, −inf outside R_t (§5), for scores that need the grid.

    S_t(c) = ρ(c) − λ_travel·d_t(c), plus λ_explore·G_t(a(c)) when exploring. A score not
    built into §4 (e.g. one that returns a fixed map of the grid) is called on whole arrays.
    """
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    dist = l1_distance(cell, shape)
    reachable = dist <= z
    values = score(belief.mu, belief.sigma, reachable, beta=params.beta, alpha=params.alpha)
    objective = values - params.travel_weight * dist
    if explore and params.lambda_explore != 0.0:
        gains = exploration_gain(belief, cell, z, params, sensor)
        if np.any(gains):
            objective = objective + params.lambda_explore * gains[step_toward_table(cell, shape)]
    return np.where(reachable, objective, -np.inf)


class OneStepPlanner:
    """Greedy (``explore=False``) or exploratory (``explore=True``) one-step planner (§5).

    The target is the first row-major maximiser of the objective over R_t; the action is the
    step toward it. A built-in score of §4 is evaluated on R_t's bounding window only
    (:func:`window_objective`); any other score on the whole grid (:func:`target_objective`).
    """

    def __init__(self, params: Params, score: str | Score = "mean", explore: bool = False):
        self.params = params
        self.score: Score = get_score(score) if isinstance(score, str) else score
        self.windowed = self.score in BUILTIN_SCORES
        self.explore = explore
        self.sensor = sensor_for(params)
        self.last_target: int | None = None

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Target the best reachable cell and step toward it."""
        shape = (belief.mu.shape[0], belief.mu.shape[1])
        if self.windowed:
            objective, rows, cols = window_objective(
                self.score, belief, cell, z, self.params, self.explore, self.sensor
            )
            # the window is a rectangle of the grid: its row-major order is the grid's
            k = int(np.argmax(objective))
            width = cols.stop - cols.start
            target = (rows.start + k // width) * shape[1] + cols.start + k % width
        else:
            objective = target_objective(
                self.score, belief, cell, z, self.params, self.explore, self.sensor
            )
            target = int(np.argmax(objective))
        self.last_target = target
        return step_toward(cell, unravel(target, shape), shape)


def oracle_exact_target(terrain: Terrain, params: Params) -> tuple[int, float]:
    """The perfect-information optimum (§6): (flat cell, value) maximising Y(c) − c_move·d(c)
    over cells within L1 distance z0 of the start; first row-major cell on ties.
    """
    dist = l1_distance(params.start_cell, terrain.shape)
    objective = np.where(dist <= params.z0, terrain.truth - params.c_move * dist, -np.inf)
    flat = int(np.argmax(objective))
    return flat, float(objective.flat[flat])


class OracleExact:
    """``oracle-exact``: walk to the perfect-information optimum, then hold (§6).

    No search; its landing value is exactly the optimum, an upper bound for every policy.
    """

    def __init__(self, params: Params, terrain: Terrain):
        self.target, self.value = oracle_exact_target(terrain, params)
        self.last_target: int | None = self.target

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Step toward the optimum until there, then ``none``."""
        shape = (belief.mu.shape[0], belief.mu.shape[1])
        if cell == unravel(self.target, shape):
            return NONE
        return step_toward(cell, unravel(self.target, shape), shape)
