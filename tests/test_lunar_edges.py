"""The ``lunar`` generator at its edges (docs/terrain.md): every refusal of its parameters in
its own words and at its boundary both ways, the settings they carry and the DEM they size,
the stream order, and which craters and rocks are drawn, at what depth and lifetime."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from touchdown import Params
from touchdown.dem.lunar import LunarParams, lunar_dem
from touchdown.errors import TouchdownError


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"pixel_m": "0.2"}, "lunar terrain: pixel_m must be a number, got '0.2'"),
        ({"hurst": True}, "lunar terrain: hurst must be a number, got True"),
        ({"pad_m": "4"}, "lunar terrain: pad_m must be a number, got '4'"),
        ({"rock_coefficient": -1e-4},
         "lunar terrain: rock_coefficient must be finite and >= 0, got -0.0001"),
        ({"rms_height_m": math.inf},
         "lunar terrain: rms_height_m must be finite and >= 0, got inf"),
        ({"rms_height_m": math.nan},
         "lunar terrain: rms_height_m must be finite and >= 0, got nan"),
        ({"pixel_m": 0.0}, "lunar terrain: pixel_m must be > 0"),
        ({"cell_m": 0.0}, "lunar terrain: cell_m must be > 0"),
        ({"rms_baseline_m": 0.0}, "lunar terrain: rms_baseline_m must be > 0"),
        ({"crater_d_min_m": 0.0}, "lunar terrain: crater_d_min_m must be > 0"),
        ({"rock_d_min_m": 0.0}, "lunar terrain: rock_d_min_m must be > 0"),
        ({"crater_exponent": 0.0}, "lunar terrain: crater_exponent must be > 0"),
        ({"rock_exponent": 0.0}, "lunar terrain: rock_exponent must be > 0"),
        ({"angle_of_repose_deg": 0.0}, "lunar terrain: angle_of_repose_deg must be > 0"),
        ({"slope_max_deg": 0.0}, "lunar terrain: slope_max_deg must be > 0"),
        ({"roughness_max_m": 0.0}, "lunar terrain: roughness_max_m must be > 0"),
        ({"hurst": 0.0}, "lunar terrain: hurst must be in (0, 1], got 0.0"),
        ({"hurst": 1.01}, "lunar terrain: hurst must be in (0, 1], got 1.01"),
        ({"crater_d_max_m": 2.0}, "lunar terrain: crater_d_max_m must exceed crater_d_min_m"),
        ({"rock_d_max_m": 0.2}, "lunar terrain: rock_d_max_m must exceed rock_d_min_m"),
        ({"crater_visible_fraction": 0.09},
         "lunar terrain: crater_visible_fraction must be in [0.1, 1], got 0.09"),
        ({"crater_visible_fraction": 1.01},
         "lunar terrain: crater_visible_fraction must be in [0.1, 1], got 1.01"),
        ({"angle_of_repose_deg": 90.0}, "lunar terrain: angle_of_repose_deg must be < 90"),
        ({"crater_depth_ratio": 0.0}, "lunar terrain: crater_depth_ratio must be in (0, 1]"),
        ({"crater_depth_ratio": 1.5}, "lunar terrain: crater_depth_ratio must be in (0, 1]"),
        ({"orbital_gsd_m": 0.1},
         "lunar terrain: orbital_gsd_m (0.1) must be at least pixel_m (0.2): the orbital map "
         "cannot be sharper than the DEM"),
        ({"craters": 3},
         "lunar terrain: unknown parameter 'craters' (known: angle_of_repose_deg, cell_m, "),
        ({"hurts": 0.5},
         "lunar terrain: unknown parameter 'hurts' (did you mean 'hurst'?) (known: "),
    ],
)  # fmt: skip
def test_lunar_parameters_are_refused_in_their_own_words(options, words):
    with pytest.raises(TouchdownError) as info:
        LunarParams.from_options(options)
    assert str(info.value).startswith(words), str(info.value)


def test_unknown_parameters_are_listed_sorted_under_the_callers_name():
    with pytest.raises(TouchdownError) as info:
        LunarParams.from_options({"x": 1}, where="study 's'")
    known = ", ".join(sorted(f.name for f in fields(LunarParams)))
    assert str(info.value) == f"study 's': unknown parameter 'x' (known: {known})"


@pytest.mark.parametrize(
    "options",
    [
        {"hurst": 1.0},
        {"crater_visible_fraction": 0.1},
        {"crater_visible_fraction": 1.0},
        {"crater_depth_ratio": 1.0},
        {"crater_depth_ratio": None, "pad_m": None},
        {"angle_of_repose_deg": 89.9},
        {"orbital_gsd_m": 0.2},  # as sharp as the DEM: allowed
        {"crater_d_max_m": 2.01, "rock_d_max_m": 0.21},
        {"rock_coefficient": 0.0, "crater_coefficient": 0, "rms_height_m": 0.0},
        {"pad_m": 6},
    ],
)
def test_lunar_parameters_at_their_boundaries_are_accepted(options):
    lunar = LunarParams.from_options(options)
    for key, value in options.items():
        assert getattr(lunar, key) == value


def test_lunar_parameters_carry_their_assessment_and_size_the_dem():
    lunar = LunarParams(
        pixel_m=0.5, cell_m=3.0, pad_m=2.5, orbital_gsd_m=1.5, slope_max_deg=12.0,
        roughness_max_m=0.2, value="linear",
    )  # fmt: skip
    h = lunar.hazard
    assert (h.cell_m, h.pad_m, h.orbital_gsd_m, h.slope_max_deg, h.roughness_max_m, h.value) == (
        3.0, 2.5, 1.5, 12.0, 0.2, "linear",
    )  # fmt: skip
    assert lunar.dem_shape(Params(rows=5, cols=7)) == (30, 42)
    # 10.5 pixels a cell: the whole grid's pixels rounded to the nearest (half to even)
    half = LunarParams(pixel_m=0.25, cell_m=2.625, orbital_gsd_m=1.0)
    assert half.dem_shape(Params(rows=3, cols=1)) == (32, 10)


def test_the_base_surface_rms_scales_with_the_dem_extent_to_the_hurst_power():
    """Craters and rocks off: the DEM is the fractal base alone, of RMS height
    rms_height_m·(L / rms_baseline_m)^H with L the side of the DEM."""
    off = {"crater_coefficient": 0.0, "rock_coefficient": 0.0}
    lunar = LunarParams(rms_height_m=0.8, rms_baseline_m=120.0, hurst=0.7, **off)
    params = Params(rows=10, cols=10)  # 200 × 200 pixels of 0.2 m: L = 40 m
    dem = lunar_dem(np.random.default_rng(0), params, lunar)
    assert dem.shape == (200, 200)
    rms = float(np.sqrt(np.mean((dem - dem.mean()) ** 2)))
    assert rms == pytest.approx(0.8 * (40.0 / 120.0) ** 0.7, rel=1e-9)
    flat = lunar_dem(np.random.default_rng(0), params, LunarParams(rms_height_m=0.0, **off))
    assert np.all(flat == 0.0)


def test_a_rock_is_a_half_ellipsoid_and_nothing_beyond_its_rim():
    from touchdown.dem.rocks import Rocks

    rocks = Rocks(np.zeros((2, 2)), np.array([2.0, 0.5]), 0.5)
    s = np.array([0.0, 0.6, 1.0, 1.5, 3.0])
    np.testing.assert_allclose(rocks.height(s, np.int64(0)), [1.0, 0.8, 0.0, 0.0, 0.0])
    both = rocks.height(np.array([0.0, 0.0, 2.0]), np.array([0, 1, 1]))
    np.testing.assert_allclose(both, [1.0, 0.25, 0.0])


def test_a_lunar_dem_draws_base_craters_then_rocks_over_its_own_extent():
    """Model §2's stream order on a grid that is not square (10 × 20 cells of 4 m at 0.2 m:
    200 × 400 pixels, 40 m × 80 m): the base surface of RMS 0.8·(√(40·80) / 120)^H, the
    craters, then the rocks, each over the DEM's own extent."""
    from touchdown.dem.craters import add_craters, draw_craters
    from touchdown.dem.rocks import add_rocks, draw_rocks
    from touchdown.dem.surface import fractal_surface

    lunar = LunarParams(crater_depth_ratio=0.05, crater_coefficient=0.05, rock_coefficient=0.01)
    got = lunar_dem(np.random.default_rng(4), Params(rows=10, cols=20), lunar)
    rng = np.random.default_rng(4)
    extent = (40.0, 80.0)
    want = fractal_surface(rng, (200, 400), 0.8 * (math.sqrt(40.0 * 80.0) / 120.0) ** 0.9, 0.9)
    craters = draw_craters(rng, extent, 0.05, 2.0, 2.0, 40.0, 32.0, 0.2, 0.05)
    assert len(craters.diameters) > 10 and np.all(craters.fresh_ratio == 0.05)
    add_craters(want, 0.2, craters)
    add_rocks(want, 0.2, draw_rocks(rng, extent, 0.01, 2.482, 0.2, 2.0, 0.5))
    np.testing.assert_array_equal(got, want)


def test_rock_count_is_poisson_over_the_dem_widened_by_half_the_largest_rock():
    """The stream's first draw is the count, Poisson of mean K·(d_min^−b − d_max^−b) times
    the area (L_y + d_max)·(L_x + d_max)."""
    from touchdown.dem.rocks import draw_rocks

    extent, k, b, d_min, d_max = (30.0, 70.0), 0.05, 2.5, 0.3, 4.0
    mean = k * (d_min**-b - d_max**-b) * (30.0 + d_max) * (70.0 + d_max)
    rocks = draw_rocks(np.random.default_rng(6), extent, k, b, d_min, d_max, 0.5)
    assert len(rocks.diameters) == np.random.default_rng(6).poisson(mean)
    assert mean > 1000  # a count that tells the areas apart
    lo, hi = rocks.centres.min(axis=0), rocks.centres.max(axis=0)
    assert np.all(lo >= -d_max / 2) and np.all(hi <= np.array(extent) + d_max / 2)
    assert hi[0] > 30.0 and hi[1] > 70.0  # spread over the widened rectangle, not a square


def test_the_fractal_surface_keeps_its_shape_and_a_single_pixel_is_flat():
    from touchdown.dem.surface import fractal_surface

    odd = fractal_surface(np.random.default_rng(1), (31, 33), 1.5, 0.8)
    assert odd.shape == (31, 33)
    assert float(np.sqrt(np.mean(odd**2))) == pytest.approx(1.5, rel=1e-12)
    assert abs(float(odd.mean())) < 1e-12
    one = fractal_surface(np.random.default_rng(1), (1, 1), 1.5, 0.8)
    assert one.shape == (1, 1) and one[0, 0] == 0.0


def test_fresh_depth_classes_are_open_below_and_closed_above():
    """Stopar's classes: D of exactly 10, 40, 100, 200 or 400 m is in the class below it."""
    from touchdown.dem.crater_shape import fresh_depth_ratio

    d = np.array([10.0, 10.01, 40.0, 40.01, 100.0, 100.01, 200.0, 200.01, 400.0, 400.01])
    steep = [0.10, 0.11, 0.11, 0.13, 0.13, 0.15, 0.15, 0.17, 0.17, 0.21]  # cap tan 60°/4 = 0.43
    np.testing.assert_allclose(fresh_depth_ratio(d, 60.0), steep, rtol=1e-15)
    capped = np.minimum(steep, math.tan(math.radians(32.0)) / 4.0)
    np.testing.assert_allclose(fresh_depth_ratio(d, 32.0), capped, rtol=1e-15)


def test_lifetime_at_its_ends_and_its_refusal():
    from touchdown.dem.degradation import TAU_MAX, diffusion_table, lifetime

    depth = diffusion_table()[3]
    assert lifetime(1.0) == 0.0 and lifetime(1.5) == 0.0  # every crater fresh
    assert lifetime(float(depth[-1])) == pytest.approx(TAU_MAX, rel=1e-12)  # the table's end
    between = 0.5 * float(depth[-1] + depth[-2])
    assert TAU_MAX * 0.98 < lifetime(between) < TAU_MAX
    with pytest.raises(ValueError) as info:
        lifetime(0.05)
    assert str(info.value) == f"visible fraction 0.05 is below the table's {depth[-1]:.3f}"


def test_the_craters_kept_are_exactly_those_reaching_the_dem():
    """Small craters (0.1–0.3 m) on a 6 m × 10 m DEM: the stream draws the count (Poisson over
    the DEM widened by 3.5·d_max / 2), the diameters, the centres, the states; a crater is
    kept when its centre lies within 3.5 radii of the DEM's rectangle, every one centred on
    it included."""
    from touchdown.dem import powerlaw
    from touchdown.dem.craters import draw_craters

    extent, a, b, d_min, d_max = (6.0, 10.0), 0.5, 2.0, 0.1, 0.3
    craters = draw_craters(np.random.default_rng(3), extent, a, b, d_min, d_max, 32.0, 0.2)
    rng = np.random.default_rng(3)
    margin = 3.5 * d_max / 2
    mean = a * (d_min**-b - d_max**-b) * (6.0 + 2 * margin) * (10.0 + 2 * margin)
    n = rng.poisson(mean)
    diameters = powerlaw.sample(rng, n, b, d_min, d_max)
    centres = powerlaw.centres(rng, n, extent, margin)
    nearest = np.clip(centres, 0.0, np.array(extent))
    reach = np.hypot(*(centres - nearest).T) < 3.5 * diameters / 2
    inside = np.all((centres >= 0) & (centres <= np.array(extent)), axis=1)
    assert n > 500 and inside.sum() > 400 and 0 < (reach & ~inside).sum()
    np.testing.assert_array_equal(craters.diameters, diameters[reach])
    np.testing.assert_array_equal(craters.centres, centres[reach])


def test_a_crater_has_no_height_beyond_its_reach():
    from touchdown.dem.craters import Craters

    craters = Craters(np.zeros((1, 2)), np.array([10.0]), np.array([0.1]), np.array([0.02]))
    s = np.array([0.0, 3.4, 3.5, 4.0, 9.0])
    one = craters.height(s, np.int64(0))
    assert one[0] < 0 and np.all(one[2:] == 0.0)
    many = craters.height(s, np.zeros(5, dtype=np.int64))
    np.testing.assert_allclose(many, one, rtol=1e-12, atol=1e-15)
