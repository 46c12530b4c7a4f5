"""Hazard assessment of a DEM: slope and roughness under the lander pad of every grid cell.

For grid cell (i, j) of size ``cell`` metres, the pad is the disk of diameter ``pad``
(default: the cell size) centred on the cell centre ((i + ½)·cell, (j + ½)·cell); it covers
the DEM pixels whose centres ((r + ½)·pixel, (c + ½)·pixel) lie within pad / 2. The
least-squares plane z = a + b·x + c·y over those pixels gives the slope
atan(√(b² + c²)) in degrees, and the roughness is the largest absolute residual
max |z − (a + b·x + c·y)| in metres (the height of the worst rock or pit the pad would rest
on). A pad that holds a no-data (NaN) pixel, or fewer than three pixels, has no assessment:
its slope and roughness are NaN and the value mapping makes the cell hazardous.

Vectorised: the pad windows of a band of grid rows are gathered into one
``[band rows, cols, window, window]`` array, the pad's moments (Σ1, Σx, Σy, Σx², Σy², Σxy,
Σz, Σxz, Σyz) come from ``einsum`` against the per-axis pixel offsets, and the 3 × 3 normal
equations of every cell are solved at once; no Python loop runs per cell (the loop over bands
only bounds memory). Pixel offsets may differ from cell to cell (a cell size that is not a
whole number of pixels) and the pad may be larger than the cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.errors import TouchdownError

Array = NDArray[np.float64]
#: Grid rows assessed together (bounds the memory of the gathered windows).
_BAND_PIXELS = 2_000_000


@dataclass(frozen=True, eq=False)
class Hazard:
    """A hazard map: ``slope_deg`` and ``roughness_m``, both ``[rows, cols]``, NaN where the
    pad holds no-data pixels; ``nodata`` ``[rows, cols]`` bool marks those cells.
    """

    slope_deg: Array
    roughness_m: Array
    nodata: NDArray[np.bool_]


def grid_shape(dem_shape: tuple[int, int], pixel: float, cell: float) -> tuple[int, int]:
    """How many whole grid cells of ``cell`` metres the DEM covers (rows, cols)."""
    rows = int(np.floor(dem_shape[0] * pixel / cell + 1e-9))
    cols = int(np.floor(dem_shape[1] * pixel / cell + 1e-9))
    return rows, cols


def _axis(n_cells: int, n_pixels: int, pixel: float, cell: float, radius: float):
    """Per cell along one axis: window pixel indices ``[n, w]``, their offsets from the cell
    centre (metres) and whether they are inside the DEM.
    """
    centre = (np.arange(n_cells) + 0.5) * cell
    first = np.ceil((centre - radius) / pixel - 0.5 - 1e-9).astype(np.int64)
    width = int(np.ceil(2.0 * radius / pixel)) + 2
    index = first[:, None] + np.arange(width)[None, :]
    offset = (index + 0.5) * pixel - centre[:, None]
    inside = (index >= 0) & (index < n_pixels)
    return np.clip(index, 0, n_pixels - 1), offset, inside


def assess(dem: Array, pixel: float, cell: float, pad: float | None = None) -> Hazard:
    """Slope (degrees) and roughness (metres) of every grid cell (module docstring).

    Args:
        dem: ``[pixel rows, pixel cols]`` heights (metres); NaN is no-data.
        pixel: Pixel size (metres, square pixels).
        cell: Grid cell size (metres).
        pad: Lander pad diameter (metres); ``None`` means ``cell``.

    """
    dem = np.asarray(dem, dtype=np.float64)
    pad = cell if pad is None else pad
    rows, cols = grid_shape(dem.shape, pixel, cell)
    if rows < 1 or cols < 1:
        raise TouchdownError(
            f"the DEM ({dem.shape[0]}x{dem.shape[1]} pixels of {pixel:g} m) is smaller than "
            f"one {cell:g} m cell"
        )
    if pad < 2.0 * pixel:
        raise TouchdownError(
            f"the {pad:g} m pad spans fewer than two {pixel:g} m pixels, too few to fit a plane "
            "(use a finer DEM or a larger cell)"
        )
    radius = pad / 2.0
    yi, yo, yin = _axis(rows, dem.shape[0], pixel, cell, radius)
    xi, xo, xin = _axis(cols, dem.shape[1], pixel, cell, radius)
    w = yi.shape[1]
    slope = np.empty((rows, cols))
    rough = np.empty((rows, cols))
    nodata = np.zeros((rows, cols), dtype=bool)
    band = max(1, _BAND_PIXELS // max(1, cols * w * w))
    r2 = radius**2 + 1e-12
    for top in range(0, rows, band):
        sl = slice(top, min(top + band, rows))
        ys = yo[sl]  # [b, w] offsets of the window rows; xo [cols, w] of the window columns
        # [b, cols, w, w] windows of the DEM and of the pad mask.
        z = dem[yi[sl][:, None, :, None], xi[None, :, None, :]]
        m = (yin[sl][:, None, :, None] & xin[None, :, None, :]) & (
            ys[:, None, :, None] ** 2 + xo[None, :, None, :] ** 2 <= r2
        )
        holes = np.isnan(z)
        bad = (holes & m).any(axis=(2, 3)) | (m.sum(axis=(2, 3)) < 3)
        mf = m.astype(np.float64)
        zz = np.where(m & ~holes, z, 0.0)
        # Moments of the pad: sums over window columns with x, then over rows with y.
        mx = np.einsum("abij,bj->abi", mf, xo)
        my = mf.sum(axis=3)
        s1 = my.sum(axis=2)
        sx = mx.sum(axis=2)
        sy = np.einsum("abi,ai->ab", my, ys)
        sxx = np.einsum("abij,bj->ab", mf, xo * xo)
        syy = np.einsum("abi,ai->ab", my, ys * ys)
        sxy = np.einsum("abi,ai->ab", mx, ys)
        zr = zz.sum(axis=3)
        sz = zr.sum(axis=2)
        sxz = np.einsum("abij,bj->ab", zz, xo)
        syz = np.einsum("abi,ai->ab", zr, ys)
        a_mat = np.stack(
            [
                np.stack([s1, sx, sy], axis=-1),
                np.stack([sx, sxx, sxy], axis=-1),
                np.stack([sy, sxy, syy], axis=-1),
            ],
            axis=-2,
        )
        rhs = np.stack([sz, sxz, syz], axis=-1)
        # Degenerate pads (bad) get the identity so the batched solve never fails.
        a_mat[bad] = np.eye(3)
        rhs[bad] = 0.0
        coef = np.linalg.solve(a_mat, rhs[..., None])[..., 0]
        resid = zz - coef[..., 0, None, None]
        resid -= coef[..., 1, None, None] * xo[None, :, None, :]
        resid -= coef[..., 2, None, None] * ys[:, None, :, None]
        np.abs(resid, out=resid)
        resid[~m] = 0.0
        band_slope = np.degrees(np.arctan(np.hypot(coef[..., 1], coef[..., 2])))
        band_rough = resid.max(axis=(2, 3))
        band_slope[bad] = np.nan
        band_rough[bad] = np.nan
        slope[sl] = band_slope
        rough[sl] = band_rough
        nodata[sl] = bad
    return Hazard(slope_deg=slope, roughness_m=rough, nodata=nodata)
