"""Calibration of a belief: how often the truth lies in its central 90 % interval (model §10).

A :class:`CoverageTally` watches an episode (``run_episode(..., observe=tally)``): after every
look it counts, per altitude band, the footprint cells that are partly known
(0 < σ < σ_noise) and how many of them have |Y − μ| ≤ z₀.₉₅·σ. For the exact posterior of the
``gaussian`` sensor the fraction is 0.90 up to sampling error; for the ``designed`` proxy it
is whatever it is.
"""

from __future__ import annotations

import numpy as np

from touchdown.grid import footprint_window
from touchdown.params import Params
from touchdown.sensing import Belief
from touchdown.terrain import Terrain

#: Number of altitude bands below z_upd, and the half-width of the central 90 % interval.
BANDS = 4
Z90 = 1.6448536269514722


def altitude_band(z: int, z_upd: int) -> int:
    """Band b = min(3, 4·(z − 1) // z_upd) of an altitude 1 ≤ z < z_upd (0 is lowest)."""
    return min(BANDS - 1, BANDS * (z - 1) // z_upd)


def band_range(band: int, z_upd: int) -> tuple[int, int]:
    """(lowest, highest) altitude z in ``band``, for labels."""
    zs = [z for z in range(1, z_upd) if altitude_band(z, z_upd) == band]
    return (zs[0], zs[-1]) if zs else (0, -1)


class CoverageTally:
    """Counts of (look, cell) pairs and of those covered by the 90 % interval, per band.

    Attributes:
        looked: ``[4]`` partly known footprint cells after a look, per band.
        covered: ``[4]`` of those, the ones with |Y − μ| ≤ 1.645·σ.

    """

    def __init__(self, terrain: Terrain, params: Params):
        self.terrain = terrain
        self.params = params
        self.looked = np.zeros(BANDS, dtype=np.int64)
        self.covered = np.zeros(BANDS, dtype=np.int64)

    def __call__(self, belief: Belief, cell: tuple[int, int], z: int) -> None:
        """Tally the footprint F(cell, z) just after the look at altitude ``z``."""
        p = self.params
        if not 1 <= z < p.z_upd:
            return
        rows, cols, inside = footprint_window(cell, z, p.theta, self.terrain.shape)
        sigma = belief.sigma[rows, cols]
        partly = inside & (sigma > 0) & (sigma < p.sigma_noise)
        miss = np.abs(self.terrain.truth[rows, cols] - belief.mu[rows, cols])
        band = altitude_band(z, p.z_upd)
        self.looked[band] += int(np.count_nonzero(partly))
        self.covered[band] += int(np.count_nonzero(partly & (miss <= Z90 * sigma)))

    def columns(self) -> dict[str, int]:
        """The row columns ``cover_n_<b>`` and ``cover_hit_<b>`` of the tallies."""
        out = {f"cover_n_{b}": int(self.looked[b]) for b in range(BANDS)}
        out.update({f"cover_hit_{b}": int(self.covered[b]) for b in range(BANDS)})
        return out
