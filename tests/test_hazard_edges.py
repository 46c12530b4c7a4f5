"""Hazard assessment of a DEM (docs/terrain.md) at its edges: how many whole cells a DEM
holds, the smallest DEM and pad accepted and the words of a refusal, a pad pixel exactly on
the pad's rim, a pad wider than the DEM, and single-precision input."""

from __future__ import annotations

import numpy as np
import pytest

from touchdown.dem.hazard import assess, grid_shape
from touchdown.errors import TouchdownError


def test_grid_shape_counts_whole_cells_despite_rounding():
    assert grid_shape((10, 20), 0.3, 3.0) == (1, 2)  # exactly 1 and 2 cells
    assert 7 * 0.7 / 4.9 < 1.0  # one cell, a rounding error short of it
    assert grid_shape((7, 21), 0.7, 4.9) == (1, 3)
    assert grid_shape((19, 41), 0.2, 4.0) == (0, 2)  # 0.95 and 2.05 cells


@pytest.mark.parametrize("shape", [(20, 60), (60, 20), (20, 20)])
def test_a_dem_of_one_cell_across_is_assessed(shape):
    hazard = assess(np.zeros(shape), 0.2, 4.0)
    assert hazard.slope_deg.shape == (shape[0] // 20, shape[1] // 20)
    assert np.all(hazard.slope_deg == 0.0) and np.all(hazard.roughness_m == 0.0)


@pytest.mark.parametrize("shape", [(3, 5), (5, 3), (19, 40), (40, 19)])
def test_a_dem_smaller_than_a_cell_either_way_is_refused_in_words(shape):
    pixel = 1.0 if shape[0] < 10 else 0.2
    with pytest.raises(TouchdownError) as info:
        assess(np.zeros(shape), pixel, 4.0)
    assert str(info.value) == (
        f"the DEM ({shape[0]}x{shape[1]} pixels of {pixel:g} m) is smaller than one 4 m cell"
    )


def test_the_smallest_pad_is_two_pixels_across():
    dem = np.zeros((40, 40))
    for pad in (1.0, 1.25):  # 2 and 2.5 pixels of 0.5 m: enough to fit a plane
        assert assess(dem, 0.5, 4.0, pad=pad).slope_deg.shape == (5, 5)
    with pytest.raises(TouchdownError) as info:
        assess(dem, 0.5, 4.0, pad=0.9)
    assert str(info.value) == (
        "the 0.9 m pad spans fewer than two 0.5 m pixels, too few to fit a plane "
        "(use a finer DEM or a larger cell)"
    )


def test_a_pixel_exactly_on_the_pad_rim_is_in_the_pad():
    """3-pixel cells centred on a pixel, a pad of radius 1 pixel: the pad is that pixel and
    its four neighbours, the two along each axis exactly on the rim. A spike on the left or
    the upper neighbour shows as roughness; one on a diagonal neighbour (√2 out) does not."""
    for spike, seen in (((4, 3), True), ((3, 4), True), ((3, 3), False), ((5, 5), False)):
        dem = np.zeros((9, 9))
        dem[spike] = 1.0
        hazard = assess(dem, 1.0, 3.0, pad=2.0)
        assert bool(hazard.roughness_m[1, 1] > 0.1) is seen, spike


def test_a_pad_wider_than_the_dem_uses_the_pixels_it_has():
    dem = np.add.outer(np.arange(3.0), np.zeros(3)) * 0.1  # a 0.1 m/m ramp along rows
    hazard = assess(dem, 1.0, 3.0, pad=20.0)
    assert hazard.slope_deg.shape == (1, 1) and not hazard.nodata.any()
    assert hazard.slope_deg[0, 0] == pytest.approx(np.degrees(np.arctan(0.1)), rel=1e-9)
    assert hazard.roughness_m[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_single_precision_dem_is_assessed_in_double_precision():
    rng = np.random.default_rng(3)
    dem = rng.normal(0.0, 0.3, (40, 40)).astype(np.float32)
    got = assess(dem, 0.2, 1.6)
    want = assess(dem.astype(np.float64), 0.2, 1.6)
    np.testing.assert_array_equal(got.slope_deg, want.slope_deg)
    np.testing.assert_array_equal(got.roughness_m, want.roughness_m)


def test_pads_of_three_pixels_fit_their_plane_exactly():
    """1.5-pixel cells and a 2-pixel pad: every pad holds exactly three pixel centres (the
    fourth is √1.125 px out), enough for a plane through them: the slope of a tilted plane,
    and no roughness."""
    y, x = np.indices((12, 12)) + 0.5
    dem = 0.2 * x + 0.1 * y
    hazard = assess(dem, 1.0, 1.5, pad=2.0)
    assert hazard.slope_deg.shape == (8, 8) and not hazard.nodata.any()
    want = np.degrees(np.arctan(np.hypot(0.2, 0.1)))
    np.testing.assert_allclose(hazard.slope_deg, want, rtol=1e-9)
    np.testing.assert_allclose(hazard.roughness_m, 0.0, atol=1e-9)


def test_nodata_is_a_boolean_mask_and_bands_do_not_change_the_assessment(monkeypatch):
    import touchdown.dem.hazard as hazard_module

    rng = np.random.default_rng(8)
    dem = rng.normal(0.0, 0.2, (60, 40))
    dem[13, 7] = np.nan
    whole = assess(dem, 0.2, 1.6)
    assert whole.nodata.dtype == np.bool_ and whole.nodata.sum() >= 1
    monkeypatch.setattr(hazard_module, "_BAND_PIXELS", 1)  # one grid row a band
    banded = assess(dem, 0.2, 1.6)
    np.testing.assert_allclose(banded.slope_deg, whole.slope_deg, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(banded.roughness_m, whole.roughness_m, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(banded.nodata, whole.nodata)
