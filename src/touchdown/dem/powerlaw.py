"""The truncated cumulative power law behind the crater and rock populations.

A population whose number of members of diameter ≥ D per square metre is N(D) = K·D^−b
(D in metres) has, on an area A, a Poisson number of members with d_min ≤ D < d_max, of mean
A·(N(d_min) − N(d_max)); their diameters follow the truncated law with CDF
F(D) = (d_min^−b − D^−b) / (d_min^−b − d_max^−b), drawn by inversion. Their plan-view area
per square metre is ∫ (π D² / 4)·K·b·D^−(b+1) dD over [d_min, d_max]
(:func:`area_fraction`). Craters (:mod:`touchdown.dem.craters`) and rocks
(:mod:`touchdown.dem.rocks`) are both drawn from it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def count_mean(
    area: float, coefficient: float, exponent: float, d_min: float, d_max: float
) -> float:
    """Expected number of members with d_min ≤ D < d_max on ``area`` square metres."""
    return area * coefficient * (d_min**-exponent - d_max**-exponent)


def cdf(d: Array, exponent: float, d_min: float, d_max: float) -> Array:
    """CDF of the truncated power law of diameters (what :func:`sample` draws)."""
    d = np.clip(np.asarray(d, dtype=np.float64), d_min, d_max)
    return (d_min**-exponent - d**-exponent) / (d_min**-exponent - d_max**-exponent)


def sample(rng: np.random.Generator, n: int, exponent: float, d_min: float, d_max: float) -> Array:
    """``n`` diameters (metres) from the truncated cumulative power law, by inversion."""
    u = rng.random(n)
    lo, hi = d_min**-exponent, d_max**-exponent
    return (lo - u * (lo - hi)) ** (-1.0 / exponent)


def area_fraction(coefficient: float, exponent: float, d_min: float, d_max: float) -> float:
    """Expected plan-view area of the members with d_min ≤ D < d_max per square metre:
    (π K b / 4)·(d_max^(2−b) − d_min^(2−b)) / (2 − b), or (π K b / 4)·ln(d_max / d_min) at b = 2.
    """
    scale = math.pi * coefficient * exponent / 4.0
    if abs(exponent - 2.0) < 1e-12:
        return scale * math.log(d_max / d_min)
    power = 2.0 - exponent
    return scale * (d_max**power - d_min**power) / power


def centres(rng: np.random.Generator, n: int, extent: tuple[float, float], margin: float) -> Array:
    """``[n, 2]`` centres (y, x, metres) uniform on the DEM of ``extent`` (y, x metres)
    widened by ``margin`` on every side, so that a feature reaching ``margin`` into the DEM
    is as likely at its edge as in its middle.
    """
    span = np.array([extent[0] + 2.0 * margin, extent[1] + 2.0 * margin])
    return rng.random((n, 2)) * span - margin
