"""The observation a learned agent reads: the environment's flat vector (``FlatObservation``,
docs/environment.md) scaled to order one.

Layout as ``FlatObservation``: μ row-major, σ row-major, then i, j and z. μ is divided by the
prior's half-range (model §2, 10 by default), σ by σ_noise (model §3), i and j by the last
row and column, z by z0, so every entry of a fresh belief lies in about [−1.5, 1.5] whatever
the problem's units. The trainer wraps the environment in :class:`ScaledObservation`; the
``learned`` policy builds the same vector from (belief, cell, z) with :func:`features`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from touchdown.env import FlatObservation, SiteSelectionEnv
from touchdown.params import Params
from touchdown.sensing import Belief


def _scale(params: Params) -> NDArray[np.float64]:
    """``[2·rows·cols + 3]`` divisors of the flat observation's entries."""
    rows, cols = params.shape
    n = rows * cols
    half_range = max(abs(params.prior_min), abs(params.prior_max)) or 1.0
    return np.concatenate(
        [
            np.full(n, half_range),
            np.full(n, params.sigma_noise or 1.0),
            [max(rows - 1, 1), max(cols - 1, 1), max(params.z0, 1)],
        ]
    ).astype(np.float64)


def features(belief: Belief, cell: tuple[int, int], z: int, params: Params) -> NDArray[np.float32]:
    """The scaled flat observation of (belief, cell, z): what :class:`ScaledObservation`
    gives for the same decision.
    """
    flat = np.concatenate(
        [np.ravel(belief.mu), np.ravel(belief.sigma), [float(cell[0]), float(cell[1]), float(z)]]
    )
    return (flat / _scale(params)).astype(np.float32)


class ScaledObservation(gym.ObservationWrapper[NDArray[np.float32], np.int64, Any]):
    """``FlatObservation`` divided entry by entry by :func:`_scale` (float32, for the net)."""

    def __init__(self, env: gym.Env[Any, np.int64]):
        flat = env if isinstance(env, FlatObservation) else FlatObservation(env)
        super().__init__(flat)
        base = env.unwrapped
        assert isinstance(base, SiteSelectionEnv)
        self._divisor = _scale(base.params)
        size = self._divisor.size
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)

    def observation(self, observation: NDArray[np.float64]) -> NDArray[np.float32]:
        """Scale one flat observation."""
        return (observation / self._divisor).astype(np.float32)
