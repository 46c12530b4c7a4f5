"""Stamping many round features (craters, rocks) into a DEM without a Python loop per feature.

Small features are grouped by the size of the square window they reach; each group is one
broadcast expression ``[features, window, window]`` scattered into the layer with
``np.add.at`` (craters, which superpose) or ``np.maximum.at`` (rocks, which stand on the
surface and hide each other). Large features (few, by the power laws) are stamped one by one
on their window clipped to the layer, which costs only the pixels they cover.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: Height (metres) at normalised radius s = r / R of the features whose indices (into the
#: ``centres`` / ``diameters`` passed to :func:`stamp`) are given, element by element, or of
#: one feature when the index is a scalar (0-d).
Profile = Callable[[Array, NDArray[np.int64]], Array]
#: Features whose window half-width exceeds this many pixels are stamped one by one.
_LARGE_HALF = 8


def _stamp_one(
    layer: Array,
    centre: Array,
    diameter: float,
    index: int,
    pixel: float,
    profile: Profile,
    reach: float,
    combine: str,
) -> None:
    """Stamp one feature on its window clipped to the layer (same geometry as the groups)."""
    rows, cols = layer.shape
    c = centre / pixel - 0.5
    h = int(np.ceil(reach * diameter / 2.0 / pixel)) + 1
    y0, x0 = int(np.rint(c[0])) - h, int(np.rint(c[1])) - h
    r0, r1 = max(y0, 0), min(y0 + 2 * h + 1, rows)
    c0, c1 = max(x0, 0), min(x0 + 2 * h + 1, cols)
    if r0 >= r1 or c0 >= c1:
        return
    ry = (np.arange(r0, r1) - c[0])[:, None]
    rx = (np.arange(c0, c1) - c[1])[None, :]
    s = np.hypot(ry, rx) / (diameter / 2.0 / pixel)
    heights = np.where(s < reach, profile(s, np.array(index, dtype=np.int64)), 0.0)
    window = layer[r0:r1, c0:c1]
    if combine == "add":
        window += heights
    else:
        np.maximum(window, np.where(s < reach, heights, -np.inf), out=window)


def stamp(
    layer: Array,
    centres: Array,
    diameters: Array,
    pixel: float,
    profile: Profile,
    reach: float,
    combine: str = "add",
) -> None:
    """Add (or max) round features into ``layer`` in place.

    Args:
        layer: ``[rows, cols]`` heights (metres); pixel (r, c) has its centre at
            ((r + 0.5)·pixel, (c + 0.5)·pixel) metres.
        centres: ``[n, 2]`` feature centres (y, x) in metres.
        diameters: ``[n]`` feature diameters D (metres).
        pixel: Pixel size (metres).
        profile: ``profile(s, n)`` height of feature n at normalised radius
            s = r / (D_n / 2), zero for s ≥ ``reach``.
        reach: The feature is zero beyond ``reach`` radii.
        combine: ``"add"`` or ``"max"``.

    """
    if len(diameters) == 0:
        return
    rows, cols = layer.shape
    half = np.ceil(reach * diameters / 2.0 / pixel).astype(np.int64) + 1
    large = half > _LARGE_HALF
    for n in np.flatnonzero(large):
        _stamp_one(layer, centres[n], float(diameters[n]), int(n), pixel, profile, reach, combine)
    # Window half-widths rounded up to powers of two: few groups, little waste.
    bucket = 2 ** np.ceil(np.log2(np.maximum(half, 1))).astype(np.int64)
    bucket[large] = 0
    for h in np.unique(bucket[~large]):
        pick = np.flatnonzero(bucket == h)
        c = centres[pick] / pixel - 0.5  # centre in pixel-index coordinates
        d = diameters[pick]
        offsets = np.arange(-h, h + 1)
        base = np.rint(c).astype(np.int64)
        iy = base[:, 0, None, None] + offsets[None, :, None]
        ix = base[:, 1, None, None] + offsets[None, None, :]
        ry = iy - c[:, 0, None, None]
        rx = ix - c[:, 1, None, None]
        radius_px = (d / 2.0 / pixel)[:, None, None]
        s = np.hypot(ry, rx) / radius_px
        inside = (s < reach) & (iy >= 0) & (iy < rows) & (ix >= 0) & (ix < cols)
        heights = profile(s, np.broadcast_to(pick[:, None, None], s.shape))
        flat = (iy * cols + ix)[inside]
        values = heights[inside]
        target = layer.reshape(-1)
        if combine == "add":
            np.add.at(target, flat, values)
        else:
            np.maximum.at(target, flat, values)
