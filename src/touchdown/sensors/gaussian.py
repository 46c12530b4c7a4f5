"""``gaussian``: noisy looks and the exact Bayesian belief (model §10).

Under the default terrain of §2, Y(c) ~ N(prior(c), σ_noise²) independently, so the initial
belief is the exact prior. The precision schedule π(z) = 1 / (σ_noise²·(1 − w(z))²) fixes the
measurement variance of a look at altitude z ≥ 1 as s(z)² = 1 / (π(z) − π(z + 1)); a look
there reads o(c) = Y(c) + s(z)·ε(z, c) on every footprint cell, with ε the world's observation
noise (:meth:`touchdown.terrain.Terrain.observation_noise`), and the belief is updated per cell
by the Kalman (conjugate normal) rule. A cell looked at in every altitude from z_upd down to z
then has σ = σ_noise·(1 − w(z)) exactly, the paper's σ_new(z).
"""

from __future__ import annotations

import math

import numpy as np

from touchdown.belief import Belief, schedule
from touchdown.grid import footprint_window
from touchdown.params import Params
from touchdown.sensors.base import Array, register_sensor
from touchdown.terrain import Terrain


def measurement_variance(params: Params) -> Array:
    """s(z)² for z = 0, …, z0: ``inf`` where a look carries no information (π(z) = π(z + 1),
    every z ≥ z_upd, and everywhere when σ_noise = 0), 0 at z = 0 (touchdown is exact).
    """
    out = np.full(params.z0 + 1, np.inf)
    if params.sigma_noise == 0:
        return out
    out[0] = 0.0

    def precision(z: int) -> float:
        keep = 1.0 - schedule(z, params.z_upd, params.k)
        return 1.0 / (params.sigma_noise**2 * keep * keep)

    for z in range(1, min(params.z0, params.z_upd - 1) + 1):
        gained = precision(z) - precision(z + 1)
        if gained > 0:
            out[z] = 1.0 / gained
    return out


@register_sensor("gaussian")
class GaussianSensor:
    """Noisy measurement o = Y + s(z)·ε with the per-cell Kalman update (§10)."""

    silent_above_z_upd = True

    def __init__(self, params: Params):
        self.params = params
        self.variance = measurement_variance(params)
        self.scale = np.sqrt(self.variance)

    def sense(self, belief: Belief, terrain: Terrain, cell: tuple[int, int], z: int) -> None:
        """K = σ²/(σ² + s²), μ ← μ + K·(o − μ), σ² ← σ²·(1 − K) on F(cell, z) (§10)."""
        if not 1 <= z <= self.params.z0:
            raise ValueError(f"a look is at an altitude 1 … z0 = {self.params.z0}, not {z}")
        s2 = float(self.variance[z])
        if math.isinf(s2):
            return  # no information at this altitude: the look changes nothing
        rows, cols, inside = footprint_window(cell, z, self.params.theta, terrain.shape)
        eps = terrain.observation_noise(self.params.z0)[z - 1, rows, cols]
        obs = terrain.truth[rows, cols] + self.scale[z] * eps
        mu_win = belief.mu[rows, cols]
        sigma_win = belief.sigma[rows, cols]
        var = sigma_win * sigma_win
        gain = var / (var + s2)
        np.copyto(mu_win, mu_win + gain * (obs - mu_win), where=inside)
        np.copyto(sigma_win, np.sqrt(var * (1.0 - gain)), where=inside)

    def predicted_sigma(self, sigma: Array, z: int) -> Array:
        """1/√(1/σ² + 1/s(z)²); σ itself where s = ∞, and 0 at z = 0 (§10)."""
        s2 = float(self.variance[z])
        if math.isinf(s2):
            return np.array(sigma, dtype=np.float64, copy=True)
        if s2 == 0.0:
            return np.zeros_like(sigma, dtype=np.float64)
        var = sigma * sigma
        return np.sqrt(var * s2 / (var + s2))
