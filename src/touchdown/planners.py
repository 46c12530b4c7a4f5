"""One-step planners of SPEC §5 (greedy, exploratory) and the exact oracle of SPEC §6.

A policy is a small object built once per episode; ``act(belief, cell, z)`` returns the index
of an action in :data:`touchdown.grid.ACTIONS` and leaves the chosen target (a row-major flat
index, or ``None``) in ``last_target``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from touchdown.grid import (
    ACTIONS,
    NONE,
    footprint_sum,
    l1_distance,
    move,
    step_toward_table,
    unravel,
)
from touchdown.params import Params
from touchdown.scores import Score, get_score
from touchdown.sensing import Belief
from touchdown.sensors import Sensor, sensor_for
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


class Policy(Protocol):
    """What the episode runner needs of a policy."""

    last_target: int | None

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """The action (index into ACTIONS) to take at ``cell`` and altitude ``z``."""
        ...


def exploration_gain(
    belief: Belief, cell: tuple[int, int], z: int, params: Params, sensor: Sensor | None = None
) -> NDArray[np.float64]:
    """G_t(a) for every action a (§5), a ``[5]`` array in ACTIONS order.

    G_t(a) = Σ over c in F(T(s, a), z − 1) of (σ_t(c) − σ'_{z−1}(c))·μ_t(c), σ' the σ the
    sensor model predicts after one look at z − 1 (§10; for ``designed`` the paper's
    max(0, σ_t(c) − σ_new(z − 1))).
    """
    sensor = sensor_for(params) if sensor is None else sensor
    gains = np.zeros(len(ACTIONS))
    z_next = z - 1
    value = belief.sigma - sensor.predicted_sigma(belief.sigma, z_next)
    if not np.any(value):
        return gains  # the look would refine nothing: every gain is zero
    value *= belief.mu
    shape = (belief.mu.shape[0], belief.mu.shape[1])
    seen: dict[tuple[int, int], float] = {}
    for a in range(len(ACTIONS)):
        nxt = move(cell, a, shape)
        if nxt not in seen:
            seen[nxt] = footprint_sum(value, nxt, z_next, params.theta)
        gains[a] = seen[nxt]
    return gains


def target_objective(
    score: Score,
    belief: Belief,
    cell: tuple[int, int],
    z: int,
    params: Params,
    explore: bool,
    sensor: Sensor | None = None,
) -> Array:
    """S_t(c) over the grid, −inf outside R_t (§5).

    S_t(c) = ρ(c) − λ_travel·d_t(c), plus λ_explore·G_t(a(c)) when exploring.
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

    The target is the first row-major maximiser of :func:`target_objective`; the action is
    the step toward it.
    """

    def __init__(self, params: Params, score: str | Score = "mean", explore: bool = False):
        self.params = params
        self.score: Score = get_score(score) if isinstance(score, str) else score
        self.explore = explore
        self.sensor = sensor_for(params)
        self.last_target: int | None = None

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Target the best reachable cell and step toward it."""
        objective = target_objective(
            self.score, belief, cell, z, self.params, self.explore, self.sensor
        )
        target = int(np.argmax(objective))
        self.last_target = target
        shape = (belief.mu.shape[0], belief.mu.shape[1])
        return int(step_toward_table(cell, shape).flat[target])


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
        return int(step_toward_table(cell, shape).flat[self.target])
