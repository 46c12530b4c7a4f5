"""Rocks: the lunar cumulative size-frequency distribution and half-ellipsoid rocks.

The number of rocks of diameter ≥ D per square metre is N(D) = K·D^−b (D in metres), the
power law Shoemaker & Morris (1969) fitted to the Surveyor block counts and Cintala & McBride
(1995, NASA TM-104804) to Surveyor and Apollo surface photography. The defaults
K = 3.0·10^−4 m^−2 and b = 2.482 are the design environment of NASA's lunar landing and
roving missions (VIPER Environmental Specification, VIPER-MSE-SPEC-001, 2021, as NASA's
synthterrain implements it): 3.0·10^−4 rocks ≥ 1 m per m², 1.1·10^−3 ≥ 0.6 m. Rocks with
d_min ≤ D < d_max are drawn by :mod:`touchdown.dem.powerlaw`, centred on the DEM widened by
d_max / 2 (so a rock at the edge may be cut by it); together they cover the fraction
:func:`touchdown.dem.powerlaw.area_fraction` of the ground (0.18 % for 0.2–2 m). A rock of
diameter D is a half-ellipsoid of height ``height_ratio``·D (≈ 0.5 D: a hemisphere) standing
on the surface; where rocks overlap the taller one shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.dem import powerlaw
from touchdown.dem.stamp import stamp

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Rocks:
    """A drawn rock population: ``centres`` ``[n, 2]`` (y, x metres, possibly outside the
    DEM), ``diameters`` ``[n]`` (metres), ``height_ratio`` (height over D).
    """

    centres: Array
    diameters: Array
    height_ratio: float

    def height(self, s: Array, index: NDArray[np.int64]) -> Array:
        """Height (metres) of rock ``index`` at normalised radius s = r / R."""
        top = self.height_ratio * self.diameters[index]
        return np.where(s < 1.0, top * np.sqrt(np.clip(1.0 - s**2, 0.0, None)), 0.0)


def draw_rocks(
    rng: np.random.Generator,
    extent: tuple[float, float],
    coefficient: float,
    exponent: float,
    d_min: float,
    d_max: float,
    height_ratio: float,
) -> Rocks:
    """Draw the rocks on a DEM of ``extent`` (y, x metres); the stream draws the count, the
    diameters, then the centres.
    """
    margin = d_max / 2.0
    area = (extent[0] + 2.0 * margin) * (extent[1] + 2.0 * margin)
    mean = powerlaw.count_mean(area, coefficient, exponent, d_min, d_max) if coefficient else 0.0
    n = int(rng.poisson(mean))
    diameters = powerlaw.sample(rng, n, exponent, d_min, d_max)
    centres = powerlaw.centres(rng, n, extent, margin)
    return Rocks(centres, diameters, height_ratio)


def add_rocks(dem: Array, pixel: float, rocks: Rocks) -> Array:
    """Stand ``rocks`` on ``dem`` (metres, ``pixel`` metres per pixel) in place; returns it."""
    if len(rocks.diameters) == 0:
        return dem
    layer = np.zeros_like(dem)
    stamp(layer, rocks.centres, rocks.diameters, pixel, rocks.height, 1.0, combine="max")
    dem += layer
    return dem
