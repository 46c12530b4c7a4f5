"""Rocks: the Golombek–Rapp cumulative fractional-area model and half-ellipsoid rocks.

Golombek & Rapp (1997): the fraction of the surface covered by rocks of diameter ≥ D is
F(D) = k·exp(−q(k)·D), with q(k) = 1.79 + 0.152 / k and k the total rock abundance
(fraction of area covered). The number of rocks per square metre with diameter in
[D, D + dD] is −F'(D) / (π D² / 4) dD, so the cumulative number density is
N(D) = ∫_D^∞ k q e^(−q x) / (π x² / 4) dx. On an area A the number of rocks with
d_min ≤ D < d_max is Poisson with mean A·(N(d_min) − N(d_max)); diameters are drawn by
inverting the tabulated cumulative number. A rock of diameter D is a half-ellipsoid of
height ``height_ratio``·D (≈ 0.5 D: a hemisphere) standing on the surface.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from touchdown.dem.stamp import stamp

Array = NDArray[np.float64]
_TABLE_POINTS = 4097


def rock_q(abundance: float) -> float:
    """q(k) = 1.79 + 0.152 / k of the Golombek–Rapp model."""
    return 1.79 + 0.152 / abundance


def rock_cumulative_table(abundance: float, d_min: float, d_max: float) -> tuple[Array, Array]:
    """Diameters ``[m]`` (log-spaced over [d_min, d_max]) and the number density of rocks
    with d_min ≤ D' < D at each (per square metre), by the trapezoid rule on a log grid.
    """
    q = rock_q(abundance)
    d = np.geomspace(d_min, d_max, _TABLE_POINTS)
    density = abundance * q * np.exp(-q * d) / (np.pi * d**2 / 4.0)
    # Integrate in log D: dD = D dlogD.
    integrand = density * d
    steps = 0.5 * (integrand[1:] + integrand[:-1]) * np.diff(np.log(d))
    return d, np.concatenate([[0.0], np.cumsum(steps)])


def sample_rock_diameters(
    rng: np.random.Generator, n: int, abundance: float, d_min: float, d_max: float
) -> Array:
    """``n`` diameters (metres) from the Golombek–Rapp size distribution on [d_min, d_max]."""
    d, cumulative = rock_cumulative_table(abundance, d_min, d_max)
    u = rng.random(n) * cumulative[-1]
    # Interpolate in log D, where the table is smooth.
    return np.exp(np.interp(u, cumulative, np.log(d)))


def rock_profile(s: Array, d: Array, height_ratio: float) -> Array:
    """Height (metres) of a half-ellipsoid rock of diameter ``d`` at normalised radius s."""
    return np.where(s < 1.0, height_ratio * d * np.sqrt(np.clip(1.0 - s**2, 0.0, None)), 0.0)


def add_rocks(
    dem: Array,
    rng: np.random.Generator,
    pixel: float,
    abundance: float,
    d_min: float,
    d_max: float,
    height_ratio: float,
) -> Array:
    """Draw a rock population over the DEM's area and stand the rocks on ``dem`` in place.

    Returns:
        The ``[n, 3]`` rocks drawn: centre y, centre x, diameter (metres).

    """
    rows, cols = dem.shape
    if abundance <= 0.0:
        return np.zeros((0, 3))
    area = rows * cols * pixel**2
    _, cumulative = rock_cumulative_table(abundance, d_min, d_max)
    n = int(rng.poisson(area * cumulative[-1]))
    diameters = sample_rock_diameters(rng, n, abundance, d_min, d_max)
    centres = rng.random((n, 2)) * np.array([rows * pixel, cols * pixel])
    layer = np.zeros_like(dem)
    stamp(
        layer,
        centres,
        diameters,
        pixel,
        lambda s, d: rock_profile(s, d, height_ratio),
        1.0,
        combine="max",
    )
    dem += layer
    return np.column_stack([centres, diameters]) if n else np.zeros((0, 3))
