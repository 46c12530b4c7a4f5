"""The lunar generator's building blocks at their edges (docs/terrain.md): the power law's
CDF, the fresh profile at the rim, the diffusion solver's operator and step against
independent forms, the degradation classes at their bounds, and double precision."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from touchdown.dem import powerlaw
from touchdown.dem.degradation import degraded_profile


def test_powerlaw_cdf_is_the_truncated_law_and_clips_outside_its_range():
    """F(D) = (d_min^−b − D^−b)/(d_min^−b − d_max^−b): b = 2 on [1, 2] gives F(√2) = 2/3,
    0 at and below d_min, 1 at and above d_max; the empirical CDF of :func:`sample` agrees."""
    got = powerlaw.cdf(np.array([0.5, 1.0, math.sqrt(2.0), 2.0, 3.0]), 2.0, 1.0, 2.0)
    np.testing.assert_allclose(got, [0.0, 0.0, 2.0 / 3.0, 1.0, 1.0], rtol=0, atol=1e-15)
    # b = 3 on [0.5, 4]: F(1) = (8 − 1)/(8 − 1/64)
    assert powerlaw.cdf(1.0, 3.0, 0.5, 4.0) == pytest.approx(7.0 / (8.0 - 1.0 / 64.0), rel=1e-14)
    draws = powerlaw.sample(np.random.default_rng(0), 20_000, 2.5, 0.2, 2.0)
    assert stats.kstest(draws, lambda d: powerlaw.cdf(d, 2.5, 0.2, 2.0)).pvalue > 0.01
    # single-precision input is evaluated in double precision
    d32 = np.array([0.3, 0.7, 1.3], dtype=np.float32)
    exact = powerlaw.cdf(d32.astype(np.float64), 2.5, 0.2, 2.0)
    assert powerlaw.cdf(d32, 2.5, 0.2, 2.0).dtype == np.float64
    np.testing.assert_array_equal(powerlaw.cdf(d32, 2.5, 0.2, 2.0), exact)


def test_unit_profile_in_double_precision_and_continuous_at_the_rim():
    """u(1) = ρ from the bowl (1 − 1 + ρ), the ejecta starts at ρ, and u(3) = 0 exactly."""
    from touchdown.dem.crater_shape import RIM_FRACTION, unit_profile

    assert unit_profile(1.0) == RIM_FRACTION and unit_profile(3.0) == 0.0
    s32 = np.array([0.25, 0.9, 1.7, 2.4], dtype=np.float32)
    out = unit_profile(s32)
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, unit_profile(s32.astype(np.float64)))


def test_radial_laplacian_of_s_squared_is_sixteen_on_every_row_but_the_boundary():
    """4·(1/s)·d/ds(s·dz/ds) of z = s² is 4·4 = 16, and finite volumes get it exactly (the
    fluxes of a quadratic are exact), at the origin too; the last row is the Dirichlet one."""
    from touchdown.dem.degradation import _DS, _laplacian_bands

    s = np.arange(0.0, 2.0 + _DS / 2, _DS)
    lower, main, upper = _laplacian_bands(s)
    z = s**2
    lz = main * z
    lz[:-1] += upper[:-1] * z[1:]
    lz[1:] += lower[1:] * z[:-1]
    np.testing.assert_allclose(lz[:-1], 16.0, rtol=1e-9)
    assert lz[-1] == 0.0 and main[-1] == lower[-1] == upper[-1] == 0.0


@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_a_diffusion_step_solves_the_theta_scheme_with_z_zero_at_the_far_end(theta):
    """(I − θΔτ L) z' = (I + (1 − θ)Δτ L) z with the last row z' = 0, against a dense solve."""
    from touchdown.dem.degradation import _DS, _laplacian_bands, _step

    s = np.arange(0.0, 0.3 + _DS / 2, _DS)
    n = len(s)
    bands = _laplacian_bands(s)
    lower, main, upper = bands
    dense = np.diag(main) + np.diag(upper[:-1], 1) + np.diag(lower[1:], -1)
    z = np.cos(3.0 * s) + 2.0  # non-zero up to the last point
    dt = 2e-4
    a = np.eye(n) - theta * dt * dense
    rhs = z + (1.0 - theta) * dt * dense @ z
    a[-1] = 0.0
    a[-1, -1] = 1.0
    rhs[-1] = 0.0
    want = np.linalg.solve(a, rhs)
    got = _step(z.copy(), dt, theta, bands)
    assert got[-1] == 0.0
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def test_degradation_classes_at_their_bounds_and_as_integers():
    """Fresh while the depth is ≥ 0.8 of fresh, degraded down to 0.4, heavily degraded below;
    the bounds hold whatever the precision of the fraction (float16's nearest 0.8 is below)."""
    from touchdown.dem.degradation import degradation_class

    got = degradation_class(np.array([1.0, 0.8, np.nextafter(0.8, 0), 0.4, 0.39, 0.0]))
    assert got.tolist() == [0, 0, 1, 1, 2, 2] and got.dtype == np.int64
    half = np.array([0.7998046875, 0.39990234375], dtype=np.float16)  # just below 0.8, 0.4
    assert degradation_class(half).tolist() == [1, 2]


def test_degraded_profile_interpolates_in_double_precision():
    """Single-precision radii and states give the double-precision interpolation."""
    s = np.array([0.13, 0.77, 1.05, 2.31, 3.2])
    tau = np.array([0.0013, 0.011, 0.037, 0.052, 0.12])
    want = degraded_profile(s, tau)
    for s_in, tau_in in ((s.astype(np.float32), tau), (s, tau.astype(np.float32))):
        got = degraded_profile(s_in, tau_in)
        exact = degraded_profile(s_in.astype(np.float64), tau_in.astype(np.float64))
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, exact)
    assert np.all(np.isfinite(want))
