"""``decode``: the schedule-inversion diagnostic of model §11 (not a proposal).

Under the designed sensor (§3) a cell seen with w > 0 holds μ = prior + w·refinement and
σ = σ_noise·(1 − w), so w = 1 − σ/σ_noise and Y = prior + (μ − prior)/w are recovered exactly.
``decode`` recovers Y on every seen cell (the prior elsewhere) and runs the greedy planner of
§5 with the mean score on that map: it measures how much of the truth the designed update
leaks. Under any other sensor the inversion means nothing, and the policy is refused.
"""

from __future__ import annotations

import numpy as np

from touchdown.errors import TouchdownError
from touchdown.grid import reachable_window
from touchdown.params import Params
from touchdown.planners import Array, OneStepPlanner
from touchdown.sensing import Belief
from touchdown.terrain import Terrain


def decoded_map(belief: Belief, prior: Array, sigma_noise: float) -> Array:
    """Y recovered from a designed belief: prior + (μ − prior)/w where σ < σ_noise, with
    w = 1 − σ/σ_noise; the prior on cells never seen with w > 0.
    """
    out = np.array(prior, dtype=np.float64, copy=True)
    if sigma_noise <= 0:
        return out
    seen = belief.sigma < sigma_noise
    w = 1.0 - belief.sigma[seen] / sigma_noise
    out[seen] = prior[seen] + (belief.mu[seen] - prior[seen]) / w
    return out


class DecodePlanner:
    """Greedy on the mean of the decoded map (§11, §5); reads the public prior, not Y."""

    def __init__(self, params: Params, terrain: Terrain):
        if params.sensor != "designed":
            raise TouchdownError(
                f"decode inverts the designed update and applies only under sensor 'designed', "
                f"not {params.sensor!r}"
            )
        self.params = params
        self.prior = terrain.prior
        self.greedy = OneStepPlanner(params, score="mean")
        self.last_target: int | None = None
        self._decoded = np.array(terrain.prior, dtype=np.float64, copy=True)

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Decode the belief on R_t's bounding window (all the greedy mean planner reads of
        it), then step toward the greedy mean target.
        """
        if not self.greedy.windowed:  # a re-registered mean score may read the whole map
            decoded = Belief(decoded_map(belief, self.prior, self.params.sigma_noise), belief.sigma)
            action = self.greedy.act(decoded, cell, z)
            self.last_target = self.greedy.last_target
            return action
        rows, cols = reachable_window(cell, z, self.prior.shape)
        window = Belief(belief.mu[rows, cols], belief.sigma[rows, cols])
        self._decoded[rows, cols] = decoded_map(
            window, self.prior[rows, cols], self.params.sigma_noise
        )
        action = self.greedy.act(Belief(self._decoded, belief.sigma), cell, z)
        self.last_target = self.greedy.last_target
        return action
