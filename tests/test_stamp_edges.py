"""Stamping round features into a DEM (docs/terrain.md) against a per-pixel brute force:
features large and small, centred anywhere, cut by the layer's edge; superposed by default,
or the taller shown; and never a pixel at or beyond the feature's reach."""

from __future__ import annotations

import numpy as np

from touchdown.dem.stamp import stamp


def cone(diameters):
    """A test profile: height D·(1 − s) inside the rim, 0 beyond."""

    def profile(s, index):
        return np.where(s < 1.0, diameters[index] * (1.0 - s), 0.0)

    return profile


def brute(shape, pixel, centres, diameters, profile, reach, combine):
    layer = np.zeros(shape)
    y, x = (np.indices(shape) + 0.5) * pixel
    for n, (cy, cx) in enumerate(centres):
        s = np.hypot(y - cy, x - cx) / (diameters[n] / 2.0)
        h = np.where(s < reach, profile(s, np.full(shape, n)), 0.0)
        layer = layer + h if combine == "add" else np.maximum(layer, h)
    return layer


def test_stamped_features_equal_the_per_pixel_sum_large_and_small():
    rng = np.random.default_rng(5)
    pixel, shape = 0.25, (60, 70)
    diameters = np.r_[rng.uniform(0.3, 2.0, 20), rng.uniform(4.5, 9.0, 6)]  # grouped, single
    centres = rng.uniform([-2.0, -2.0], [shape[0] * pixel + 2.0, shape[1] * pixel + 2.0], (26, 2))
    # and one 8.9 pixels in radius, its centre 0.45 px past a pixel centre both ways: its
    # rim reaches 9 pixels out on the far side
    diameters = np.r_[diameters, 2 * 8.9 * pixel]
    centres = np.r_[centres, [[(20.45 + 0.5) * pixel, (30.45 + 0.5) * pixel]]]
    profile = cone(diameters)
    for combine in ("add", "max"):
        layer = np.zeros(shape)
        stamp(layer, centres, diameters, pixel, profile, 1.0, combine)
        want = brute(shape, pixel, centres, diameters, profile, 1.0, combine)
        np.testing.assert_allclose(layer, want, rtol=1e-12, atol=1e-12)
    default = np.zeros(shape)
    stamp(default, centres, diameters, pixel, profile, 1.0)  # superposed unless told
    np.testing.assert_allclose(
        default, brute(shape, pixel, centres, diameters, profile, 1.0, "add")
    )


def test_the_taller_feature_shows_and_nothing_at_or_beyond_the_reach_is_touched():
    """A layer at −1 m and features of height 0 at their rim: "max" raises only the pixels
    strictly inside the reach; a pixel exactly at the reach (8 px out of a 16-pixel-wide
    feature, or 3 px out of a 6-pixel one) keeps −1."""
    for diameter in (16.0, 6.0):  # stamped alone, and in a group
        layer = np.full((30, 30), -1.0)
        centre = np.array([[10.5, 10.5]])  # the centre of pixel (10, 10)
        stamp(layer, centre, np.array([diameter]), 1.0, cone(np.array([diameter])), 1.0, "max")
        r = int(diameter / 2)
        assert layer[10, 10 + r] == -1.0 and layer[10 - r, 10] == -1.0
        assert layer[10, 10 + r - 1] == diameter / r
        inside = np.hypot(*(np.indices((30, 30)) - 10.0)) < r
        assert np.all(layer[inside] >= 0.0) and np.all(layer[~inside] == -1.0)
