"""The terrains an agent trains on: the tuning grids of base seed 1 (model §2, §8), never the
evaluation grids of base seed 0.

Sub-environment ``i`` of ``n`` plays grids ``i, i + n, i + 2n, …`` of base seed
:data:`TUNING_SEED`, so ``n`` environments together play grids 0, 1, 2, … once each, whatever
the agent's own seed, and a resumed run continues with the grid each environment was on.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

#: Base seed of the tuning grids (model §8: different from the evaluation seed 0).
TUNING_SEED = 1


class TuningGrids(gym.Wrapper[Any, np.int64, Any, np.int64]):
    """Every reset draws the next grid of this environment's share of the tuning stream.

    Attributes:
        grid: The grid the current (or next, before the first reset) episode plays.
        stride: Grids between this environment's episodes (the number of environments).

    """

    def __init__(self, env: gym.Env[Any, np.int64], first: int, stride: int):
        super().__init__(env)
        self.grid = first
        self.stride = stride
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset onto the next tuning grid (a given seed is ignored: the terrain is fixed)."""
        if self._started:
            self.grid += self.stride
        self._started = True
        return self.env.reset(seed=TUNING_SEED, options={"grid": self.grid})
