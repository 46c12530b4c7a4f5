"""A DEM becomes a terrain (model §2): truth from the DEM, prior from its orbital view.

Y = value(assess(DEM)) at the lander's resolution; prior = value(assess(orbital view)),
where the orbital view is the DEM block-averaged to the orbital ground sample distance and
interpolated (bilinearly) back to the DEM's pixels, so rocks and craters smaller than a few
orbital pixels are missing from it; refinement = Y − prior. The terrain's ``sigma_noise`` is
the standard deviation of the refinement over the grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.dem.hazard import Hazard, assess
from touchdown.dem.value import HAZARDOUS, landing_value
from touchdown.errors import TouchdownError
from touchdown.terrain import Terrain

Array = NDArray[np.float64]
#: A terrain keeps its DEM (as float32) when it has at most this many pixels.
DEM_KEEP_PIXELS = 4_000_000


@dataclass(frozen=True)
class HazardSettings:
    """How a DEM is assessed and valued.

    Attributes:
        cell_m: Grid cell size (metres).
        pad_m: Lander pad diameter (metres); ``None`` means the cell size.
        orbital_gsd_m: Ground sample distance of the orbital map the prior comes from
            (metres).
        slope_max_deg: Slope at which a pad becomes hazardous (degrees).
        roughness_max_m: Roughness at which a pad becomes hazardous (metres).
        value: Name of the hazard → value mapping (:mod:`touchdown.dem.value`).

    """

    cell_m: float = 4.0
    pad_m: float | None = None
    orbital_gsd_m: float = 1.0
    slope_max_deg: float = 10.0
    roughness_max_m: float = 0.3
    value: str = "linear"

    def __post_init__(self) -> None:
        for name in ("cell_m", "orbital_gsd_m", "slope_max_deg", "roughness_max_m"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise TouchdownError(f"{name} must be > 0, got {value}")
        if self.pad_m is not None and (not np.isfinite(self.pad_m) or self.pad_m <= 0):
            raise TouchdownError(f"pad_m must be > 0, got {self.pad_m}")


def orbital_view(dem: Array, pixel: float, gsd: float) -> Array:
    """The DEM as an orbital camera of ground sample distance ``gsd`` sees it, on the DEM's
    own pixels: area means over ``gsd``-sized blocks, bilinearly interpolated back. A block
    with any no-data pixel is no-data. ``gsd <= pixel`` returns the DEM unchanged.
    """
    if gsd <= pixel * (1 + 1e-9):
        return np.array(dem, dtype=np.float64)
    factor = gsd / pixel
    out_shape = []
    bins = []
    for n in dem.shape:
        b = np.floor((np.arange(n) + 0.5) / factor).astype(np.int64)
        bins.append(b)
        out_shape.append(int(b[-1]) + 1)
    flat = (bins[0][:, None] * out_shape[1] + bins[1][None, :]).ravel()
    size = out_shape[0] * out_shape[1]
    values = np.asarray(dem, dtype=np.float64).ravel()
    missing = np.isnan(values)
    sums = np.bincount(flat, weights=np.where(missing, 0.0, values), minlength=size)
    counts = np.bincount(flat, minlength=size)
    holes = np.bincount(flat, weights=missing.astype(np.float64), minlength=size)
    coarse = (sums / counts).reshape(out_shape)
    missing_coarse = (holes > 0).reshape(out_shape)
    coarse[missing_coarse] = 0.0
    # Bilinear interpolation is separable: one weight matrix per axis, two matrix products.
    wy = _linear_weights(dem.shape[0], out_shape[0], factor)
    wx = _linear_weights(dem.shape[1], out_shape[1], factor)
    fine = wy @ coarse @ wx.T
    if missing_coarse.any():
        fine[(wy @ missing_coarse.astype(np.float64) @ wx.T) > 0] = np.nan
    return fine


def _linear_weights(n_fine: int, n_coarse: int, factor: float) -> Array:
    """``[n_fine, n_coarse]`` linear-interpolation weights from coarse pixel centres
    ((b + ½)·factor, in fine pixels) to fine pixel centres, constant beyond the end centres.
    """
    pos = np.clip((np.arange(n_fine) + 0.5) / factor - 0.5, 0.0, n_coarse - 1.0)
    lo = np.minimum(np.floor(pos).astype(np.int64), max(n_coarse - 2, 0))
    frac = pos - lo
    w = np.zeros((n_fine, n_coarse))
    rows = np.arange(n_fine)
    w[rows, lo] += 1.0 - frac
    if n_coarse > 1:
        w[rows, lo + 1] += frac
    return w


def terrain_from_dem(
    dem: Array,
    pixel: float,
    settings: HazardSettings,
    generator: str,
    keep_dem: bool | None = None,
) -> tuple[Terrain, Hazard]:
    """Assess ``dem`` and its orbital view and build the terrain (module docstring).

    Args:
        dem: ``[pixel rows, pixel cols]`` heights (metres), NaN where no data.
        pixel: Pixel size (metres).
        settings: Cell size, pad, orbital GSD and value mapping.
        generator: The terrain's generator name (``"lunar"``, ``"dem"``).
        keep_dem: Keep the DEM in the terrain; ``None`` means when it has at most
            :data:`DEM_KEEP_PIXELS` pixels.

    Returns:
        The terrain and the full-resolution hazard map (with its no-data mask).

    """
    dem = np.asarray(dem, dtype=np.float64)
    if np.all(np.isnan(dem)):
        raise TouchdownError("the DEM holds no data (every pixel is no-data)")
    gsd = settings.orbital_gsd_m
    if gsd < pixel * (1 - 1e-9):
        raise TouchdownError(
            f"orbital GSD {gsd:g} m is finer than the DEM's {pixel:g} m pixels: the orbital map "
            "behind the prior cannot be sharper than the DEM"
        )
    extent = min(dem.shape) * pixel
    if gsd > extent:
        raise TouchdownError(
            f"orbital GSD {gsd:g} m is wider than the DEM ({extent:g} m across): the prior "
            "would be one flat block"
        )
    hazard = assess(dem, pixel, settings.cell_m, settings.pad_m)
    orbital = assess(
        orbital_view(dem, pixel, settings.orbital_gsd_m), pixel, settings.cell_m, settings.pad_m
    )
    values = (settings.slope_max_deg, settings.roughness_max_m, settings.value)
    truth = landing_value(hazard.slope_deg, hazard.roughness_m, *values)
    prior = landing_value(orbital.slope_deg, orbital.roughness_m, *values)
    refinement = truth - prior
    if keep_dem is None:
        keep_dem = dem.size <= DEM_KEEP_PIXELS
    rows, cols = truth.shape
    used = dem[
        : int(round(rows * settings.cell_m / pixel)), : int(round(cols * settings.cell_m / pixel))
    ]
    terrain = Terrain(
        prior=prior,
        refinement=refinement,
        sigma_noise=float(np.std(refinement)),
        slope_deg=hazard.slope_deg,
        roughness_m=hazard.roughness_m,
        dem=used.astype(np.float32) if keep_dem else None,
        dem_pixel_m=float(pixel) if keep_dem else None,
        generator=generator,
    )
    return terrain, hazard


def degenerate(terrain: Terrain, sigma_noise: float) -> str | None:
    """Why a terrain built from a DEM gives no decision to make, or ``None``: every cell at
    the hazardous value (a DEM in the wrong units, an image read as heights), or σ_noise = 0
    (the prior is already the truth). The words complete "the terrain is refused: …".
    """
    truth = terrain.truth
    if np.all(truth <= HAZARDOUS):
        return (
            f"every one of its {truth.size} cells is hazardous (Y = {HAZARDOUS:g}): no site to "
            "choose (are the heights in metres? see --z-scale)"
        )
    if sigma_noise == 0:
        return (
            "its sigma_noise is 0: the orbital prior already equals the truth, so there is "
            "nothing to learn on the descent (are the heights in metres? see --z-scale)"
        )
    return None
