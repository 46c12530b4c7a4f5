"""The lunar generator's physics against the literature it cites (docs/terrain.md), not
against itself: every expected number below is written out from the source's formula.

Each test names the mutation of the generator it was checked to kill (issue 19)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize, stats

from touchdown import Params
from touchdown.dem import powerlaw
from touchdown.dem.craters import Craters, add_craters, draw_craters
from touchdown.dem.degradation import (
    CRATER_REACH,
    TAU_MAX,
    degraded_profile,
    degraded_row,
    diffusion_table,
    lifetime,
)
from touchdown.dem.lunar import LunarParams, lunar_dem
from touchdown.dem.rocks import Rocks, add_rocks, draw_rocks
from touchdown.dem.surface import fractal_surface

PIXEL = 0.05
PIKE_RIM = 0.036 / 0.196  # Pike (1977): rim 0.036 D, depth 0.196 D for fresh simple craters
STOPAR = {5.0: 0.10, 20.0: 0.11, 60.0: 0.13, 150.0: 0.15, 300.0: 0.17}  # fresh d/D by D


def one_crater(diameter, fresh, tau, pixel=PIXEL):
    """A crater stamped alone at the centre of a flat DEM; its radial coordinate s."""
    half = int(math.ceil(CRATER_REACH * diameter / 2 / pixel)) + 2
    side = 2 * half
    craters = Craters(
        np.array([[half * pixel, half * pixel]]), np.array([diameter]), np.array([fresh]),
        np.array([tau]),
    )  # fmt: skip
    dem = add_craters(np.zeros((side, side)), pixel, craters)
    y, x = (np.indices(dem.shape) + 0.5) * pixel - half * pixel
    return dem, np.hypot(y, x) / (diameter / 2), craters


def test_fresh_depth_follows_stopar_by_size_and_is_capped_at_the_angle_of_repose():
    # Mutations killed: one d/D for every size (0.2), the cap removed, the cap at tan θ / 2.
    from touchdown.dem.crater_shape import fresh_depth_ratio

    for d, ratio in STOPAR.items():
        want = min(ratio, math.tan(math.radians(32.0)) / 4)
        assert fresh_depth_ratio(np.array([d]), 32.0)[0] == pytest.approx(want)
    assert fresh_depth_ratio(np.array([1000.0]), 32.0)[0] == pytest.approx(0.15624, abs=1e-4)


@pytest.mark.parametrize(("diameter", "pixel"), [(4.0, 0.05), (20.0, 0.2)])
def test_a_fresh_crater_is_a_parabolic_bowl_with_pike_rim_and_inverse_cube_ejecta(diameter, pixel):
    # Mutations killed: conical bowl, rim height 0.04 D regardless of depth, ejecta s^-2
    # instead of s^-3, ejecta reaching 2 radii instead of 3.
    diffusion_table.cache_clear()  # the table's τ = 0 row is the fresh profile: build it here
    d = 0.11
    dem, s, craters = one_crater(diameter, d, 0.0, pixel)
    depth, rim = d * diameter, PIKE_RIM * d * diameter
    bowl = s <= 0.98
    np.testing.assert_allclose(dem[bowl], rim - depth + depth * s[bowl] ** 2, atol=2e-3 * depth)
    assert dem.max() == pytest.approx(rim, rel=0.02)
    assert dem.max() - dem.min() == pytest.approx(depth, rel=0.01)
    assert craters.depth_ratio[0] == pytest.approx(d) and craters.degradation_class[0] == 0
    assert craters.rim_height_m[0] == pytest.approx(rim, rel=1e-6)
    blanket = (s >= 1.02) & (s <= 2.98)
    ejecta = rim * (s[blanket] ** -3 - 3.0**-3) / (1 - 3.0**-3)
    np.testing.assert_allclose(dem[blanket], ejecta, atol=2e-3 * rim)
    assert np.all(dem[s >= 3.02] == 0.0)


def heat_kernel(diameter, fresh, tau, pixel=PIXEL):
    """The fresh crater (written out here) diffused by the 2-D heat kernel, by FFT:
    κt = τ D², a Gaussian of variance 2κt per axis."""
    half = int(math.ceil(6 * diameter / 2 / pixel))
    y, x = (np.indices((2 * half, 2 * half)) + 0.5 - half) * pixel
    s = np.hypot(y, x) / (diameter / 2)
    rim = PIKE_RIM * fresh * diameter
    z = np.where(s <= 1, rim - fresh * diameter * (1 - s**2), 0.0)
    z = np.where((s > 1) & (s <= 3), rim * (s**-3 - 3.0**-3) / (1 - 3.0**-3), z)
    k = 2 * np.pi * np.fft.fftfreq(2 * half, d=pixel)
    k2 = k[:, None] ** 2 + k[None, :] ** 2
    out = np.real(np.fft.ifft2(np.fft.fft2(z) * np.exp(-(tau * diameter**2) * k2)))
    return out, s


@pytest.mark.parametrize("tau", [0.004, 0.02, 0.06])
def test_a_degraded_crater_is_the_fresh_one_diffused(tau):
    # Mutations killed: diffusion 4x too fast or slow (the factor 4 of ∂z/∂τ = 4∇²_s z),
    # the 1/s term of the radial Laplacian dropped, a degraded crater's depth not reported
    # from its state.
    diffusion_table.cache_clear()  # solve it here (a forked mutation run inherits the cache)
    diameter, fresh = 8.0, 0.11
    dem, s, craters = one_crater(diameter, fresh, tau, pixel=0.05)
    want, _ = heat_kernel(diameter, fresh, tau, pixel=0.05)
    centre_want = want[want.shape[0] // 2, want.shape[1] // 2 :]
    centre_got = dem[dem.shape[0] // 2, dem.shape[1] // 2 :]
    n = min(len(centre_got), int(3.0 * diameter / 2 / 0.05))
    np.testing.assert_allclose(centre_got[:n], centre_want[:n], atol=0.01 * fresh * diameter)
    measured = (dem.max() - dem.min()) / diameter
    assert craters.depth_ratio[0] == pytest.approx(measured, rel=0.02)
    assert craters.rim_height_m[0] == pytest.approx(dem.max(), rel=0.03)
    fraction = measured / fresh
    assert craters.degradation_class[0] == int(fraction < 0.8) + int(fraction < 0.4)


def wall_slope_deg(dem, pixel):
    gy, gx = np.gradient(dem, pixel)
    return np.degrees(np.arctan(np.hypot(gy, gx)))


def test_no_crater_wall_is_steeper_than_the_angle_of_repose():
    # Mutations killed: d/D = 0.2 for all craters (38.7° walls), the repose cap removed
    # (a fresh 300 m crater at Stopar's 0.17 has 34° walls), diffusion steepening the rim.
    diffusion_table.cache_clear()
    for diameter, pixel in ((2.0, 0.02), (10.0, 0.1), (40.0, 0.2)):
        for tau in (0.0, 0.01, 0.05):
            dem, _, craters = one_crater(diameter, craters_fresh(diameter), tau, pixel)
            assert wall_slope_deg(dem, pixel).max() <= 32.0
    dem, _, _ = one_crater(300.0, craters_fresh(300.0), 0.0, pixel=2.0)
    assert 30.0 <= wall_slope_deg(dem, 2.0).max() <= 32.0
    # A whole crater field of the default population, superposed: 99.9 % of pixels at most
    # the angle of repose (where craters overlap, slopes add).
    lunar = LunarParams(rms_height_m=0.0, rock_coefficient=0.0)
    dem = lunar_dem(np.random.default_rng(3), Params(rows=30, cols=30), lunar)
    assert np.percentile(wall_slope_deg(dem, lunar.pixel_m), 99.9) <= 32.0


def craters_fresh(diameter):
    from touchdown.dem.crater_shape import fresh_depth_ratio

    return float(fresh_depth_ratio(np.array([diameter]), 32.0)[0])


def pooled_craters(draws, extent=(120.0, 120.0), **changes):
    """``draws`` DEMs' worth of craters in one draw: Poisson counts add, so a coefficient
    ``draws`` times larger is the pooled population of ``draws`` independent DEMs."""
    lunar = LunarParams(**changes)
    craters = draw_craters(
        np.random.default_rng(11), extent, draws * lunar.crater_coefficient,
        lunar.crater_exponent, lunar.crater_d_min_m, lunar.crater_d_max_m,
        lunar.angle_of_repose_deg, lunar.crater_visible_fraction, lunar.crater_depth_ratio,
    )  # fmt: skip
    return lunar, craters


def test_crater_counts_and_sizes_follow_the_equilibrium_sfd():
    # Mutations killed: crater count x 0.1 (or the area of the DEM only, not the widened one,
    # in the mean), the exponent of the sampled diameters off by 0.2.
    draws = 300
    _, craters = pooled_craters(draws)
    inside = (craters.centres >= 0).all(axis=1) & (craters.centres < 120.0).all(axis=1)
    a, b, lo, hi = 10**-1.6, 2.0, 2.0, 40.0  # N(>=D) = a D^-b per m^2 on [lo, hi)
    want = draws * 120.0**2 * a * (lo**-b - hi**-b)
    assert abs(inside.sum() - want) <= 4 * math.sqrt(want)
    d = craters.diameters[inside]

    def nll(beta):  # truncated power-law density b D^-(b+1) / (lo^-b - hi^-b)
        return -np.sum(np.log(beta) - (beta + 1) * np.log(d) - np.log(lo**-beta - hi**-beta))

    fitted = optimize.minimize_scalar(nll, bounds=(0.5, 4.0), method="bounded").x
    assert abs(fitted - b) <= 0.08


def test_an_equilibrium_population_is_mostly_degraded():
    # Mutations killed: every crater fresh (state 0), states drawn up to 4x the lifetime or
    # a quarter of it, the lifetime taken at another visible depth.
    diffusion_table.cache_clear()
    _, craters = pooled_craters(100)
    tau, classes = craters.tau, craters.degradation_class
    ratio, fresh = craters.depth_ratio, craters.fresh_ratio
    # Ages uniform over the lifetime: the state is uniform on [0, τ_life], and the
    # shallowest craters are at 0.2 of their fresh depth.
    assert stats.kstest(tau / lifetime(0.2), "uniform").pvalue > 1e-3
    assert (ratio / fresh).min() == pytest.approx(0.2, abs=0.01)
    assert np.mean(classes == 0) < 0.15 and np.mean(classes == 2) > 0.45
    assert 0.04 <= np.mean(ratio) <= 0.06  # fresh 0.10–0.11, most degraded


def coverage(points, centres, radii, reach):
    d = np.hypot(centres[None, :, 0] - points[:, None, 0], centres[None, :, 1] - points[:, None, 1])
    return (d < reach * radii[None, :]).sum(axis=1)


def test_the_edge_of_the_dem_sees_the_craters_and_rocks_its_middle_sees():
    # Mutations killed: crater or rock centres drawn inside the DEM only (no margin), a
    # margin of one radius, craters reaching the DEM dropped as if they did not.
    points = np.array([[0.05, 0.05], [0.05, 60.0], [60.0, 60.0], [119.95, 119.95]])
    _, craters = pooled_craters(2000)
    seen = coverage(points, craters.centres, craters.diameters / 2, CRATER_REACH)
    assert seen.min() > 0.9 * seen.max() and seen.min() > 2500
    # Rocks are small: pool 200 points along the edge and 200 along the middle line.
    lunar = LunarParams(rock_coefficient=3e-3)
    along = np.linspace(0.3, 39.7, 200)
    lines = [np.column_stack([np.full(200, y), along]) for y in (0.02, 20.0, 39.98)]
    rocks = draw_rocks(
        np.random.default_rng(5), (40.0, 40.0), 400 * lunar.rock_coefficient,
        lunar.rock_exponent, lunar.rock_d_min_m, lunar.rock_d_max_m, 0.5,
    )  # fmt: skip
    seen = np.zeros(3)
    for n, line in enumerate(lines):
        near = np.abs(rocks.centres[:, 0] - line[0, 0]) < 1.0  # rocks are at most 2 m wide
        seen[n] = coverage(line, rocks.centres[near], rocks.diameters[near] / 2, 1.0).sum()
    assert seen.min() > 0.9 * seen.max() and seen.min() > 1000


def test_rock_density_and_area_fraction_follow_the_lunar_design_environment():
    # Mutations killed: rock density / 4, the Golombek–Rapp Mars model back (10x fewer
    # metre-scale boulders), the rock exponent off by 0.3.
    lunar = LunarParams()
    spec_k, spec_b = 3.0e-4, 2.482  # VIPER-MSE-SPEC-001: N(>=D) = 3.0e-4 D^-2.482 per m^2
    rng = np.random.default_rng(6)
    extent, draws = (200.0, 200.0), 100
    pooled = [
        draw_rocks(rng, extent, lunar.rock_coefficient, lunar.rock_exponent, lunar.rock_d_min_m,
                   lunar.rock_d_max_m, lunar.rock_height_ratio).diameters
        for _ in range(draws)
    ]  # fmt: skip
    widened = (extent[0] + lunar.rock_d_max_m) * (extent[1] + lunar.rock_d_max_m) * draws
    d = np.concatenate(pooled)
    for size in (0.3, 0.6, 1.0):
        want = spec_k * size**-spec_b - spec_k * lunar.rock_d_max_m**-spec_b
        n = np.sum(d >= size)
        assert abs(n / widened - want) <= 4 * math.sqrt(n) / widened
    density = lambda x: (np.pi * x**2 / 4) * spec_k * spec_b * x ** (-spec_b - 1)  # noqa: E731
    area = integrate.quad(density, lunar.rock_d_min_m, lunar.rock_d_max_m)[0]
    assert np.sum(np.pi * d**2 / 4) / widened == pytest.approx(area, rel=0.05)
    assert powerlaw.area_fraction(spec_k, spec_b, 0.2, 2.0) == pytest.approx(area, rel=1e-9)


def test_stamped_rocks_cover_the_area_fraction_and_stand_half_their_diameter():
    # Mutations killed: rock height ratio ignored, rocks stamped at half their radius.
    rng = np.random.default_rng(7)
    k, b, lo, hi = 0.02, 2.482, 0.2, 2.0
    side = 800  # 40 m at 0.05 m
    rocks = draw_rocks(rng, (side * PIXEL, side * PIXEL), k, b, lo, hi, 0.5)
    dem = add_rocks(np.zeros((side, side)), PIXEL, rocks)
    assert np.mean(dem > 0) == pytest.approx(powerlaw.area_fraction(k, b, lo, hi), rel=0.15)
    big = int(np.argmax(rocks.diameters))
    r, c = (rocks.centres[big] / PIXEL).astype(int)
    if 0 <= r < side and 0 <= c < side:
        assert dem[r, c] == pytest.approx(0.5 * rocks.diameters[big], rel=0.02)
    one = Rocks(np.array([[1.0, 1.0]]), np.array([1.2]), 0.5)
    dem = add_rocks(np.zeros((40, 40)), PIXEL, one)
    assert dem.max() == pytest.approx(0.6, rel=0.01)
    assert np.sum(dem > 0) * PIXEL**2 == pytest.approx(np.pi * 0.6**2, rel=0.03)


def test_the_base_surface_has_its_rms_at_every_extent_and_its_hurst_scaling():
    # Mutations killed: RMS not scaled with extent, scaled by L^(2H) or L^(1/2), the power
    # spectrum's exponent f^-(H+1) of the amplitude changed to f^-(H+1/2).
    for rows, hurst in ((30, 0.9), (15, 0.9), (15, 0.6)):
        lunar = LunarParams(hurst=hurst, crater_coefficient=0.0, rock_coefficient=0.0)
        dem = lunar_dem(np.random.default_rng(rows), Params(rows=rows, cols=rows), lunar)
        side = rows * lunar.cell_m
        want = lunar.rms_height_m * (side / lunar.rms_baseline_m) ** hurst
        assert np.sqrt(np.mean(dem**2)) == pytest.approx(want, rel=1e-9)
    rng = np.random.default_rng(8)
    lags = np.array([1, 2, 4, 8, 16, 32])
    for hurst in (0.5, 0.9):
        slopes = []
        for _ in range(3):
            z = fractal_surface(rng, (512, 512), 1.0, hurst)
            variogram = [np.mean((z[:, lag:] - z[:, :-lag]) ** 2) for lag in lags]
            slopes.append(np.polyfit(np.log(lags), np.log(variogram), 1)[0] / 2)
        assert abs(np.mean(slopes) - hurst) <= 0.1  # E|z(x+h) - z(x)|^2 ∝ h^(2H)


def test_the_grouped_and_single_crater_profiles_agree_over_the_whole_table():
    # Mutations killed: the bilinear table lookup off by a row or a column at its ends, the
    # state clipped wrong, the profile not zero beyond the reach.
    s = np.linspace(0.0, CRATER_REACH + 0.5, 901)
    for tau in (0.0, 0.013, 0.5 * TAU_MAX, TAU_MAX, 2 * TAU_MAX):
        radii, row = degraded_row(tau)
        want = np.interp(s, radii, row, right=0.0)
        got = degraded_profile(s, np.full(s.shape, tau))
        np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all(degraded_profile(s[s >= CRATER_REACH], np.zeros(np.sum(s >= CRATER_REACH))) == 0)
    fresh = degraded_profile(s, np.zeros(s.shape))
    np.testing.assert_allclose(degraded_profile(s, np.full(s.shape, -1.0)), fresh, atol=1e-12)


def test_area_fraction_is_the_integral_of_the_plan_view_area_at_every_exponent():
    # Mutations killed: the b = 2 (logarithmic) branch and the general branch of
    # powerlaw.area_fraction.
    for b in (2.0, 2.482, 1.5, 3.0):
        density = lambda x, b=b: (np.pi * x**2 / 4) * 0.01 * b * x ** (-b - 1)  # noqa: E731
        want = integrate.quad(density, 0.3, 7.0)[0]
        assert powerlaw.area_fraction(0.01, b, 0.3, 7.0) == pytest.approx(want, rel=1e-9)
