"""``designed``: the paper's update of model §3, unchanged.

A look at altitude z sets σ ← min(σ, σ_noise·(1 − w(z))) and μ ← prior + w(z)·refinement on
the footprint. The belief is a designed proxy, not a posterior: μ and σ together reveal the
refinement (see the ``decode`` diagnostic, §11).
"""

from __future__ import annotations

import numpy as np

from touchdown.belief import Belief, designed_update, sigma_after
from touchdown.params import Params
from touchdown.sensors.base import Array, register_sensor
from touchdown.terrain import Terrain


@register_sensor("designed")
class DesignedSensor:
    """The designed update of §3; predicted σ after a look at z is min(σ, σ_new(z))."""

    silent_above_z_upd = True

    def __init__(self, params: Params):
        self.params = params
        self.sigma_new = np.array([sigma_after(z, params) for z in range(params.z0 + 1)])

    def sense(self, belief: Belief, terrain: Terrain, cell: tuple[int, int], z: int) -> None:
        """μ ← prior + w(z)·refinement, σ ← min(σ, σ_new(z)) on F(cell, z) (§3)."""
        designed_update(belief, terrain, cell, z, self.params)

    def predicted_sigma(self, sigma: Array, z: int) -> Array:
        """min(σ, σ_new(z)), so σ − σ' is the paper's max(0, σ − σ_new(z)) (§5)."""
        return np.minimum(sigma, self.sigma_new[z])
