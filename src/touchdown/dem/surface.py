"""Fractal base surface by spectral synthesis (model §2, ``lunar`` generator).

A fractional Brownian surface of Hurst exponent H has a radially symmetric power spectrum
P(f) ∝ f^−(2H + 2); its amplitude spectrum is therefore f^−(H + 1). White Gaussian noise is
shaped by that amplitude in the Fourier domain, transformed back and scaled to the requested
RMS height. H near 1 gives smooth rolling terrain, H near 0 a rough one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def fractal_surface(
    rng: np.random.Generator, shape: tuple[int, int], rms_height: float, hurst: float
) -> Array:
    """A zero-mean fractal surface ``[rows, cols]`` (metres) of RMS height ``rms_height``.

    Args:
        rng: The random stream (one ``standard_normal(shape)`` draw).
        shape: Pixels (rows, cols).
        rms_height: Root-mean-square height of the surface (metres).
        hurst: Hurst exponent H in (0, 1]; power spectrum ∝ f^−(2H + 2).

    """
    noise = rng.standard_normal(shape)
    if rms_height == 0.0:
        return np.zeros(shape)
    spectrum = np.fft.rfft2(noise)
    fy = np.fft.fftfreq(shape[0])[:, None]
    fx = np.fft.rfftfreq(shape[1])[None, :]
    f = np.hypot(fy, fx)
    f[0, 0] = np.inf  # drop the mean
    spectrum *= f ** -(hurst + 1.0)
    surface = np.fft.irfft2(spectrum, s=shape)
    surface -= surface.mean()
    rms = float(np.sqrt(np.mean(surface**2)))
    if rms == 0.0:
        return np.zeros(shape)
    return surface * (rms_height / rms)
