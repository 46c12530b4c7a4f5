"""Craters: a power-law cumulative size-frequency distribution and the simple-crater profile.

Cumulative SFD (model §2, ``lunar`` generator): the number of craters of diameter ≥ D per
square metre is N(D) = a·D^−b (D in metres). On an area A the number of craters with
d_min ≤ D < d_max is Poisson with mean A·(N(d_min) − N(d_max)); their diameters follow the
truncated power law with CDF F(D) = (d_min^−b − D^−b) / (d_min^−b − d_max^−b), drawn by
inversion. Lunar small craters near equilibrium have b ≈ 2 and a ≈ 10^−1.1 (Trask, 1966).

Simple-crater profile (fresh bowl): with s = r / R (R = D/2), depth ratio d = depth / D and
rim-height ratio h = rim / D,
    s ≤ 1:      z = D·(h − d + d·s²)              (parabolic bowl, rim-to-floor depth d·D)
    1 < s ≤ 3:  z = D·h·(s^−3 − 3^−3) / (1 − 3^−3)  (ejecta blanket falling to 0 at 3 R)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from touchdown.dem.stamp import stamp

Array = NDArray[np.float64]
#: The profile is zero beyond this many radii.
CRATER_REACH = 3.0


def crater_count_mean(
    area: float, coefficient: float, exponent: float, d_min: float, d_max: float
) -> float:
    """Expected number of craters with d_min ≤ D < d_max on ``area`` square metres."""
    return area * coefficient * (d_min**-exponent - d_max**-exponent)


def crater_cdf(d: Array, exponent: float, d_min: float, d_max: float) -> Array:
    """CDF of the truncated power law of diameters (the distribution drawn by
    :func:`sample_crater_diameters`).
    """
    d = np.clip(np.asarray(d, dtype=np.float64), d_min, d_max)
    return (d_min**-exponent - d**-exponent) / (d_min**-exponent - d_max**-exponent)


def sample_crater_diameters(
    rng: np.random.Generator, n: int, exponent: float, d_min: float, d_max: float
) -> Array:
    """``n`` diameters (metres) from the truncated cumulative power law, by inversion."""
    u = rng.random(n)
    lo, hi = d_min**-exponent, d_max**-exponent
    return (lo - u * (lo - hi)) ** (-1.0 / exponent)


def crater_profile(s: Array, d: Array, depth_ratio: float, rim_ratio: float) -> Array:
    """Height (metres) of a simple crater of diameter ``d`` at normalised radius ``s``."""
    bowl = d * (rim_ratio - depth_ratio + depth_ratio * s**2)
    tail = 3.0**-3
    with np.errstate(divide="ignore"):
        ejecta = d * rim_ratio * (np.maximum(s, 1.0) ** -3 - tail) / (1.0 - tail)
    out = np.where(s <= 1.0, bowl, ejecta)
    return np.where(s <= CRATER_REACH, out, 0.0)


def add_craters(
    dem: Array,
    rng: np.random.Generator,
    pixel: float,
    coefficient: float,
    exponent: float,
    d_min: float,
    d_max: float,
    depth_ratio: float,
    rim_ratio: float,
) -> Array:
    """Draw a crater population over the DEM's area and add the craters to ``dem`` in place.

    Returns:
        The ``[n, 3]`` craters drawn: centre y, centre x, diameter (metres).

    """
    rows, cols = dem.shape
    area = rows * cols * pixel**2
    n = int(rng.poisson(crater_count_mean(area, coefficient, exponent, d_min, d_max)))
    diameters = sample_crater_diameters(rng, n, exponent, d_min, d_max)
    centres = rng.random((n, 2)) * np.array([rows * pixel, cols * pixel])
    stamp(
        dem,
        centres,
        diameters,
        pixel,
        lambda s, d: crater_profile(s, d, depth_ratio, rim_ratio),
        CRATER_REACH,
        combine="add",
    )
    return np.column_stack([centres, diameters]) if n else np.zeros((0, 3))
