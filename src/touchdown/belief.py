"""The belief (μ, σ), the information-release schedule and the designed update (model §3).

This module sits below the sensor models (:mod:`touchdown.sensors`): they update a
:class:`Belief` and read :func:`schedule`, and nothing here imports them. What one look does
to the belief under ``Params.sensor`` is :func:`touchdown.sensing.sense`, one layer up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.grid import footprint_window
from touchdown.params import Params
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


def schedule(z: float, z_upd: float, k: float) -> float:
    """Information-release weight w(z) ∈ [0, 1] (§3): 0 above z_upd, 1 at touchdown."""
    if z > z_upd:
        return 0.0
    if k == 0:
        return 1.0 - z / z_upd
    # (e^(−kz/z_upd) − e^(−k)) / (1 − e^(−k)) written with expm1, exact also for tiny k.
    return (math.expm1(-k * z / z_upd) - math.expm1(-k)) / -math.expm1(-k)


def sigma_after(z: float, params: Params) -> float:
    """σ_new(z) = σ_noise·(1 − w(z)): the ambiguity a cell sensed at altitude z keeps (§3, §5)."""
    return params.sigma_noise * (1.0 - schedule(z, params.z_upd, params.k))


@dataclass
class Belief:
    """The lander's belief: per-cell mean ``mu`` and ambiguity ``sigma``, both ``[rows, cols]``.

    Mutable: ``sense`` updates it in place. Planners only read it.
    """

    mu: Array
    sigma: Array

    @classmethod
    def initial(cls, terrain: Terrain, params: Params) -> Belief:
        """μ = prior and σ = σ_noise everywhere (§3)."""
        return cls(
            mu=np.array(terrain.prior, dtype=np.float64),
            sigma=np.full(terrain.shape, float(params.sigma_noise)),
        )

    def copy(self) -> Belief:
        """An independent copy."""
        return Belief(self.mu.copy(), self.sigma.copy())


def designed_update(
    belief: Belief, terrain: Terrain, cell: tuple[int, int], z: int, params: Params
) -> None:
    """The paper's designed update at ``cell`` and altitude ``z`` (§3).

    In F: σ ← min(σ, σ_noise·(1 − w(z))) and μ ← prior + w(z)·refinement; outside F nothing
    changes. Only the footprint's bounding window is touched.
    """
    w = schedule(z, params.z_upd, params.k)
    rows, cols, inside = footprint_window(cell, z, params.theta, terrain.shape)
    sigma_win = belief.sigma[rows, cols]
    np.minimum(sigma_win, params.sigma_noise * (1.0 - w), out=sigma_win, where=inside)
    mu_win = belief.mu[rows, cols]
    refined = terrain.prior[rows, cols] + w * terrain.refinement[rows, cols]
    np.copyto(mu_win, refined, where=inside)


def touchdown(belief: Belief, terrain: Terrain, cell: tuple[int, int]) -> None:
    """At touchdown the landed cell is fully known: σ = 0, μ = Y (§3)."""
    belief.sigma[cell] = 0.0
    belief.mu[cell] = terrain.truth[cell]
