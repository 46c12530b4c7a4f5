"""The ``lunar`` terrain generator: a synthetic DEM with craters and rocks, assessed (model §2).

Grid g of base seed s draws from model §2's stream ``grid_rng(s, g)``, in this order: the
fractal base surface, the crater population, the rock population. The DEM covers the grid
(``rows × cols`` cells of ``cell_m`` metres at ``pixel_m`` metres per pixel: 600 × 600
pixels by default) and becomes the terrain by :func:`touchdown.dem.build.terrain_from_dem`:
Y from the DEM, prior from its orbital view, refinement = Y − prior, σ_noise = std of the
refinement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from touchdown.dem.build import HazardSettings, terrain_from_dem
from touchdown.dem.craters import Craters, add_craters, draw_craters
from touchdown.dem.rocks import Rocks, add_rocks, draw_rocks
from touchdown.dem.surface import fractal_surface
from touchdown.errors import TouchdownError, did_you_mean
from touchdown.params import Params
from touchdown.terrain import Terrain, register_generator

Array = NDArray[np.float64]
#: Parameters whose ``None`` means "derived" (pad = cell; fresh d/D by size).
_OPTIONAL = ("pad_m", "crater_depth_ratio")


@dataclass(frozen=True)
class LunarParams:
    """Every parameter of the synthetic lunar DEM and its assessment.

    Attributes:
        pixel_m: DEM pixel size (metres).
        cell_m: Grid cell size (metres).
        pad_m: Lander pad diameter (metres); ``None`` means ``cell_m``.
        orbital_gsd_m: Ground sample distance of the orbital map behind the prior (metres).
        rms_height_m: RMS height of the fractal base surface over a square of side
            ``rms_baseline_m`` (metres); a DEM of another extent L (the square root of its
            area) gets rms_height_m·(L / rms_baseline_m)^H, as a fractal surface does, so the
            surface is equally rough at every grid size.
        rms_baseline_m: The side of the square ``rms_height_m`` refers to (metres).
        hurst: Hurst exponent of the base surface (power spectrum ∝ f^−(2H+2)), in (0, 1].
        crater_coefficient: Craters of diameter ≥ 1 m per square metre (a of N(D) = a·D^−b);
            the default 10^−1.6 is about a third of the lunar equilibrium density 10^−1.1.
        crater_exponent: Slope b of the cumulative crater size-frequency distribution.
        crater_d_min_m: Smallest crater diameter drawn (metres).
        crater_d_max_m: Largest crater diameter drawn (metres).
        crater_depth_ratio: Fresh rim-to-floor depth over diameter of every crater; ``None``
            means by size (Stopar et al. 2017, :mod:`touchdown.dem.crater_shape`).
        crater_visible_fraction: A crater is counted (belongs to the equilibrium population)
            until diffusion has reduced its depth to this fraction of fresh; in [0.1, 1], and
            1 makes every crater fresh (:mod:`touchdown.dem.degradation`).
        angle_of_repose_deg: No fresh wall is steeper: fresh d/D ≤ tan(angle) / 4 (degrees).
        rock_coefficient: Rocks of diameter ≥ 1 m per square metre (K of N(D) = K·D^−b; the
            lunar design environment's 3.0e-4, :mod:`touchdown.dem.rocks`).
        rock_exponent: Slope b of the cumulative rock size-frequency distribution.
        rock_d_min_m: Smallest rock diameter drawn (metres).
        rock_d_max_m: Largest rock diameter drawn (metres).
        rock_height_ratio: Rock height over its diameter.
        slope_max_deg: Slope at which a pad becomes hazardous (degrees).
        roughness_max_m: Roughness at which a pad becomes hazardous (metres).
        value: Hazard → value mapping (:mod:`touchdown.dem.value`).

    """

    pixel_m: float = 0.2
    cell_m: float = 4.0
    pad_m: float | None = None
    orbital_gsd_m: float = 1.0
    rms_height_m: float = 0.8
    rms_baseline_m: float = 120.0
    hurst: float = 0.9
    crater_coefficient: float = 10**-1.6
    crater_exponent: float = 2.0
    crater_d_min_m: float = 2.0
    crater_d_max_m: float = 40.0
    crater_depth_ratio: float | None = None
    crater_visible_fraction: float = 0.2
    angle_of_repose_deg: float = 32.0
    rock_coefficient: float = 3.0e-4
    rock_exponent: float = 2.482
    rock_d_min_m: float = 0.2
    rock_d_max_m: float = 2.0
    rock_height_ratio: float = 0.5
    slope_max_deg: float = 10.0
    roughness_max_m: float = 0.3
    value: str = "linear"

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "value" or (f.name in _OPTIONAL and value is None):
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TouchdownError(f"lunar terrain: {f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise TouchdownError(
                    f"lunar terrain: {f.name} must be finite and >= 0, got {value}"
                )
        for name in (
            "pixel_m",
            "cell_m",
            "rms_baseline_m",
            "orbital_gsd_m",
            "crater_d_min_m",
            "rock_d_min_m",
            "crater_exponent",
            "rock_exponent",
            "angle_of_repose_deg",
            "slope_max_deg",
            "roughness_max_m",
        ):
            if getattr(self, name) <= 0:
                raise TouchdownError(f"lunar terrain: {name} must be > 0")
        if not 0 < self.hurst <= 1:
            raise TouchdownError(f"lunar terrain: hurst must be in (0, 1], got {self.hurst}")
        if self.crater_d_max_m <= self.crater_d_min_m:
            raise TouchdownError("lunar terrain: crater_d_max_m must exceed crater_d_min_m")
        if self.rock_d_max_m <= self.rock_d_min_m:
            raise TouchdownError("lunar terrain: rock_d_max_m must exceed rock_d_min_m")
        if not 0.1 <= self.crater_visible_fraction <= 1:
            raise TouchdownError(
                "lunar terrain: crater_visible_fraction must be in [0.1, 1], "
                f"got {self.crater_visible_fraction}"
            )
        if self.angle_of_repose_deg >= 90:
            raise TouchdownError("lunar terrain: angle_of_repose_deg must be < 90")
        if self.crater_depth_ratio is not None and not 0 < self.crater_depth_ratio <= 1:
            raise TouchdownError("lunar terrain: crater_depth_ratio must be in (0, 1]")
        if self.orbital_gsd_m < self.pixel_m:
            raise TouchdownError(
                f"lunar terrain: orbital_gsd_m ({self.orbital_gsd_m:g}) must be at least "
                f"pixel_m ({self.pixel_m:g}): the orbital map cannot be sharper than the DEM"
            )

    @classmethod
    def from_options(cls, options: dict[str, Any], where: str = "lunar terrain") -> LunarParams:
        """Build from a mapping of field names; an unknown name is one error line."""
        known = {f.name for f in fields(cls)}
        for key in options:
            if key not in known:
                raise TouchdownError(
                    f"{where}: unknown parameter {key!r}{did_you_mean(key, known)} "
                    f"(known: {', '.join(sorted(known))})"
                )
        return cls(**options)

    @property
    def hazard(self) -> HazardSettings:
        """The assessment settings (cell, pad, orbital GSD, value mapping)."""
        return HazardSettings(
            cell_m=self.cell_m,
            pad_m=self.pad_m,
            orbital_gsd_m=self.orbital_gsd_m,
            slope_max_deg=self.slope_max_deg,
            roughness_max_m=self.roughness_max_m,
            value=self.value,
        )

    def dem_shape(self, params: Params) -> tuple[int, int]:
        """DEM pixels covering the ``params.rows × params.cols`` grid."""
        per_cell = self.cell_m / self.pixel_m
        return (int(round(params.rows * per_cell)), int(round(params.cols * per_cell)))


def lunar_craters(
    rng: np.random.Generator, extent: tuple[float, float], lunar: LunarParams
) -> Craters:
    """The crater population of a DEM of ``extent`` (y, x metres) under ``lunar``."""
    return draw_craters(
        rng,
        extent,
        lunar.crater_coefficient,
        lunar.crater_exponent,
        lunar.crater_d_min_m,
        lunar.crater_d_max_m,
        lunar.angle_of_repose_deg,
        lunar.crater_visible_fraction,
        lunar.crater_depth_ratio,
    )


def lunar_rocks(rng: np.random.Generator, extent: tuple[float, float], lunar: LunarParams) -> Rocks:
    """The rock population of a DEM of ``extent`` (y, x metres) under ``lunar``."""
    return draw_rocks(
        rng,
        extent,
        lunar.rock_coefficient,
        lunar.rock_exponent,
        lunar.rock_d_min_m,
        lunar.rock_d_max_m,
        lunar.rock_height_ratio,
    )


def lunar_dem(rng: np.random.Generator, params: Params, lunar: LunarParams) -> Array:
    """The synthetic DEM (metres) of one grid: fractal base, then craters, then rocks."""
    shape = lunar.dem_shape(params)
    extent = (shape[0] * lunar.pixel_m, shape[1] * lunar.pixel_m)
    side = float(np.sqrt(shape[0] * shape[1])) * lunar.pixel_m
    rms = lunar.rms_height_m * (side / lunar.rms_baseline_m) ** lunar.hurst
    dem = fractal_surface(rng, shape, rms, lunar.hurst)
    craters = lunar_craters(rng, extent, lunar)
    add_craters(dem, lunar.pixel_m, craters)
    rocks = lunar_rocks(rng, extent, lunar)
    add_rocks(dem, lunar.pixel_m, rocks)
    return dem


@register_generator("lunar", reads=("rows", "cols"), check=lambda o: LunarParams.from_options(o))
def lunar_terrain(rng: np.random.Generator, params: Params, **options: Any) -> Terrain:
    """A ``lunar`` terrain of the parameters' grid size; ``options`` are
    :class:`LunarParams` fields.
    """
    lunar = LunarParams.from_options(options)
    dem = lunar_dem(rng, params, lunar)
    terrain, _ = terrain_from_dem(dem, lunar.pixel_m, lunar.hazard, generator="lunar")
    return terrain
