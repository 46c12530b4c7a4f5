"""The crater population: its size-frequency distribution, where craters are centred, and
each crater's fresh depth and degradation state.

**Sizes.** The number of craters of diameter ≥ D per square metre is N(D) = a·D^−b (D in
metres), drawn by :mod:`touchdown.dem.powerlaw`. Lunar small craters near equilibrium have
b ≈ 2 and a ≈ 10^−1.1 (Trask 1966).

**Centres.** A crater changes the ground out to ``CRATER_REACH`` radii, so a crater centred
outside the DEM can still reach into it. Centres are uniform on the DEM widened by
``CRATER_REACH``·d_max / 2 on every side, their count Poisson with the mean of that widened
area, and the craters that cannot reach the DEM are then dropped: every pixel, at the edge as
in the middle, sees the same density of craters of every size.

**Shape.** Each crater has its fresh d/D by size
(:func:`touchdown.dem.crater_shape.fresh_depth_ratio`, Stopar et al. 2017) and a degradation
state τ uniform on [0, τ_life] (the equilibrium of :mod:`touchdown.dem.degradation`): its
height is D·d·U(s, τ), a diffused fresh crater.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.dem import powerlaw
from touchdown.dem.crater_shape import fresh_depth_ratio
from touchdown.dem.degradation import (
    CRATER_REACH,
    degradation_class,
    degraded_profile,
    degraded_row,
    depth_fraction,
    diffusion_table,
    lifetime,
)
from touchdown.dem.stamp import stamp

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Craters:
    """A drawn crater population (the craters that reach the DEM).

    Attributes:
        centres: ``[n, 2]`` centre (y, x) in metres from the DEM's corner; may lie outside it.
        diameters: ``[n]`` rim diameters D (metres).
        fresh_ratio: ``[n]`` fresh rim-to-floor depth over D.
        tau: ``[n]`` degradation state κt / D² (0 = fresh).

    """

    centres: Array
    diameters: Array
    fresh_ratio: Array
    tau: Array

    @property
    def depth_ratio(self) -> Array:
        """``[n]`` rim-to-floor depth over D now (fresh ratio × remaining fraction)."""
        return self.fresh_ratio * depth_fraction(self.tau)

    @property
    def rim_height_m(self) -> Array:
        """``[n]`` rim crest above the surroundings (metres)."""
        _, grid, profile, _ = diffusion_table()
        crest = np.interp(self.tau, grid, profile.max(axis=1))
        return self.diameters * self.fresh_ratio * crest

    @property
    def degradation_class(self) -> NDArray[np.int64]:
        """``[n]`` 0 fresh, 1 degraded, 2 heavily degraded (:mod:`touchdown.dem.degradation`)."""
        return degradation_class(depth_fraction(self.tau))

    def height(self, s: Array, index: NDArray[np.int64]) -> Array:
        """Height (metres) of crater ``index`` (one index, or one per element of ``s``) at
        normalised radius s = r / R.
        """
        d = self.diameters[index] * self.fresh_ratio[index]
        if np.ndim(index) == 0:  # one crater: interpolate its own radial profile
            radii, row = degraded_row(float(self.tau[index]))
            return d * np.interp(s, radii, row, right=0.0)
        return d * degraded_profile(s, self.tau[index])


def draw_craters(
    rng: np.random.Generator,
    extent: tuple[float, float],
    coefficient: float,
    exponent: float,
    d_min: float,
    d_max: float,
    repose_deg: float,
    visible: float,
    depth_ratio: float | None = None,
) -> Craters:
    """Draw the craters that reach a DEM of ``extent`` (y, x metres) (module docstring).

    The stream draws, in order: the count, the diameters, the centres, the states.
    ``depth_ratio`` fixes every crater's fresh d/D instead of the size-dependent one.
    """
    margin = CRATER_REACH * d_max / 2.0
    area = (extent[0] + 2.0 * margin) * (extent[1] + 2.0 * margin)
    n = int(rng.poisson(powerlaw.count_mean(area, coefficient, exponent, d_min, d_max)))
    diameters = powerlaw.sample(rng, n, exponent, d_min, d_max)
    centres = powerlaw.centres(rng, n, extent, margin)
    tau = rng.random(n) * lifetime(visible)
    # Distance from each centre to the DEM's rectangle: a crater reaches it when that is less
    # than its reach.
    below = np.maximum(0.0, np.maximum(-centres, centres - np.asarray(extent)))
    keep = np.hypot(below[:, 0], below[:, 1]) < CRATER_REACH * diameters / 2.0
    fresh = (
        fresh_depth_ratio(diameters[keep], repose_deg)
        if depth_ratio is None
        else np.full(int(keep.sum()), float(depth_ratio))
    )
    return Craters(centres[keep], diameters[keep], fresh, tau[keep])


def add_craters(dem: Array, pixel: float, craters: Craters) -> Array:
    """Add ``craters`` to ``dem`` (metres, ``pixel`` metres per pixel) in place; they
    superpose. Returns ``dem``.
    """
    stamp(dem, craters.centres, craters.diameters, pixel, craters.height, CRATER_REACH, "add")
    return dem
