"""One DEM file as a study's terrains: its windows, start cells and noise seeds (model §2).

The ``dem`` whole-terrain generator reads a GeoTIFF once (:func:`touchdown.dem.geotiff.read_dem`),
assesses it and maps it to landing values over its whole extent
(:func:`touchdown.dem.build.terrain_from_dem`), and cuts that map into **windows** of the
grid's ``rows × cols`` cells. Grid g of a study is

- window ``g mod W`` of the W windows, in row-major order of their first cells: the windows
  start every ``stride`` cells (default: the grid's size, so they tile the DEM without
  overlap; cells past the last whole window are left out);
- start cell ``(g div W) mod S`` of the S cells of ``starts`` (a list of ``[i, j]``, within the
  window), or a start drawn uniformly from grid g's stream (``starts = "random"``), or the
  problem's ``start`` (``starts`` not given);
- with its own observation noise, seeded by (seed, g) as every grid's is (model §10).

So ``grids = W × S × n`` runs every (window, start) pair n times, each time under other
observation noise (under the ``designed`` sensor, which has none, the n runs are one episode).
Each window's σ_noise is the standard deviation of its refinement, as for a DEM of the grid's
size. The rows of a study record the window (``window_i``, ``window_j``: its first cell in
the DEM's grid of cells) and the start cell (``start_i``, ``start_j``).
"""

from __future__ import annotations

import dataclasses
import os
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from touchdown.dem.build import HazardSettings, degenerate, terrain_from_dem
from touchdown.dem.geotiff import read_dem
from touchdown.errors import TouchdownError, did_you_mean
from touchdown.params import Params
from touchdown.terrain import Terrain, register_generator

#: The hazard settings a site's options may set (:class:`HazardSettings`'s fields).
_HAZARD_KEYS = tuple(f.name for f in dataclasses.fields(HazardSettings))


@dataclass(frozen=True)
class SiteOptions:
    """The options of the ``dem`` generator (a study's ``terrain_params``).

    Attributes:
        path: The GeoTIFF DEM (heights in metres unless ``z_scale`` or its tags say).
        band: Its band of heights (needed when it has several).
        z_scale: Metres per stored height unit (integer heights without scale tags).
        pixel_size: Pixel size (m) of a file without a geotransform.
        stride: Cells between the first cells of neighbouring windows, ``[rows, cols]`` or
            one number for both; default the grid's size (windows tile the DEM).
        starts: ``[[i, j], …]`` start cells within a window, ``"random"``, or ``None`` (the
            problem's start).
        allow_degenerate: Keep windows whose every cell is hazardous or whose σ_noise is 0.
        hazard: How the DEM is assessed (cell size, pad, orbital GSD, value mapping).

    """

    path: str
    band: int | None = None
    z_scale: float | None = None
    pixel_size: float | None = None
    stride: tuple[int, int] | None = None
    starts: tuple[tuple[int, int], ...] | str | None = None
    allow_degenerate: bool = False
    hazard: HazardSettings = HazardSettings()

    @classmethod
    def from_options(cls, options: Mapping[str, Any], where: str = "dem terrain") -> SiteOptions:
        """Check ``options`` (one :class:`TouchdownError` line each) and build them."""
        known = [f.name for f in dataclasses.fields(cls) if f.name != "hazard"]
        known += list(_HAZARD_KEYS)
        for key in options:
            if key not in known:
                raise TouchdownError(
                    f"{where} takes no option {key!r}{did_you_mean(key, known)} "
                    f"(its options: {', '.join(known)})"
                )
        if "path" not in options:
            raise TouchdownError(f'{where} needs path, the DEM file (e.g. path = "site.tif")')
        path = options["path"]
        if not isinstance(path, str | os.PathLike) or not str(path):
            raise TouchdownError(f"{where}: path must be a file name, got {path!r}")
        hazard = {key: options[key] for key in _HAZARD_KEYS if key in options}
        try:
            settings = HazardSettings(**hazard)
        except TypeError as exc:
            raise TouchdownError(f"{where}: bad hazard setting ({exc})") from None
        band = options.get("band")
        if band is not None and (isinstance(band, bool) or not isinstance(band, int) or band < 1):
            raise TouchdownError(f"{where}: band must be an integer >= 1, got {band!r}")
        numbers = {}
        for key in ("z_scale", "pixel_size"):
            value = options.get(key)
            if value is not None and (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not np.isfinite(value)
                or value <= 0
            ):
                raise TouchdownError(f"{where}: {key} must be a number > 0, got {value!r}")
            numbers[key] = None if value is None else float(value)
        allow = options.get("allow_degenerate", False)
        if not isinstance(allow, bool):
            raise TouchdownError(f"{where}: allow_degenerate must be true or false")
        return cls(
            path=str(path),
            band=band,
            stride=_stride(options.get("stride"), where),
            starts=_starts(options.get("starts"), where),
            allow_degenerate=allow,
            hazard=settings,
            **numbers,
        )


def _stride(value: Any, where: str) -> tuple[int, int] | None:
    if value is None:
        return None
    items = value if isinstance(value, list | tuple) else [value, value]
    if len(items) != 2 or not all(
        isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in items
    ):
        raise TouchdownError(
            f"{where}: stride must be a whole number of cells >= 1 or [rows, cols], got {value!r}"
        )
    return (int(items[0]), int(items[1]))


def _starts(value: Any, where: str) -> tuple[tuple[int, int], ...] | str | None:
    if value is None or value == "random":
        return value
    bad = TouchdownError(
        f'{where}: starts must be a list of [i, j] cells or "random", got {value!r}'
    )
    if not isinstance(value, list | tuple) or not value:
        raise bad
    cells = []
    for cell in value:
        if (
            not isinstance(cell, list | tuple)
            or len(cell) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in cell)
        ):
            raise bad
        if tuple(cell) in cells:
            raise TouchdownError(f"{where}: start {list(cell)} is listed twice")
        cells.append((int(cell[0]), int(cell[1])))
    return tuple(cells)


@dataclass(frozen=True)
class Site:
    """A DEM assessed over its whole extent: the full terrain and where its windows start."""

    whole: Terrain
    options: SiteOptions

    def windows(self, params: Params) -> list[tuple[int, int]]:
        """The first cell of every window of ``params.rows × params.cols`` cells, row-major."""
        rows, cols = self.whole.shape
        if params.rows > rows or params.cols > cols:
            raise TouchdownError(
                f"DEM {self.options.path} covers {rows}x{cols} cells of "
                f"{self.options.hazard.cell_m:g} m; a {params.rows}x{params.cols} grid does "
                "not fit (use smaller --rows/--cols or a smaller cell_m)"
            )
        step_r, step_c = self.options.stride or (params.rows, params.cols)
        return [
            (i, j)
            for i in range(0, rows - params.rows + 1, step_r)
            for j in range(0, cols - params.cols + 1, step_c)
        ]

    def window(self, params: Params, first: tuple[int, int]) -> Terrain:
        """The terrain of the window whose first cell is ``first`` (no start set)."""
        i, j = first
        cut = (slice(i, i + params.rows), slice(j, j + params.cols))
        layers = {
            name: None if getattr(self.whole, name) is None else getattr(self.whole, name)[cut]
            for name in ("slope_deg", "roughness_m")
        }
        refinement = self.whole.refinement[cut]
        return Terrain(
            prior=self.whole.prior[cut],
            refinement=refinement,
            sigma_noise=float(np.std(refinement)),
            generator="dem",
            window=(i, j),
            **layers,
        )

    def check(self, params: Params) -> None:
        """Refuse a grid that does not fit, a start outside the window, and (unless
        ``allow_degenerate``) a window with no decision in it, each in one line.
        """
        firsts = self.windows(params)
        starts = self.options.starts
        if isinstance(starts, tuple):
            for cell in starts:
                if not (cell[0] < params.rows and cell[1] < params.cols):
                    raise TouchdownError(
                        f"dem terrain: start {list(cell)} is outside the "
                        f"{params.rows}x{params.cols} window"
                    )
        if self.options.allow_degenerate:
            return
        for first in firsts:
            land = self.window(params, first)
            reason = degenerate(land, float(land.sigma_noise or 0.0))
            if reason is not None:
                raise TouchdownError(
                    f"dem terrain {self.options.path}: the window at cell {list(first)} is "
                    f"refused: {reason}; set allow_degenerate (--allow-degenerate) to keep it"
                )


#: Sites read in this process (a DEM is read and assessed once per process), newest last.
_SITES: OrderedDict[tuple[Any, ...], Site] = OrderedDict()
_KEEP_SITES = 2


def load_site(options: SiteOptions) -> Site:
    """The site of ``options``, read and assessed on first use (kept per process)."""
    path = Path(options.path)
    if not path.is_file():
        raise TouchdownError(f"DEM file {path} does not exist")
    stat = path.stat()
    key = (
        str(path.resolve()),
        stat.st_mtime_ns,
        stat.st_size,
        options.band,
        options.z_scale,
        options.pixel_size,
        options.hazard,
    )
    site = _SITES.get(key)
    if site is None:
        dem, pixel = read_dem(path, options.pixel_size, band=options.band, z_scale=options.z_scale)
        whole, _ = terrain_from_dem(dem, pixel, options.hazard, generator="dem", keep_dem=False)
        site = Site(whole, options)
        _SITES[key] = site
        while len(_SITES) > _KEEP_SITES:
            _SITES.popitem(last=False)
    else:
        _SITES.move_to_end(key)
        site = dataclasses.replace(site, options=options)
    return site


def check_site(options: dict[str, Any], params: Params | None = None) -> SiteOptions:
    """The ``dem`` generator's options check: the keys always; with ``params``, also the DEM
    itself (readable, the grid fits, the starts lie in a window, no degenerate window).
    """
    site_options = SiteOptions.from_options(options)
    if params is not None:
        load_site(site_options).check(params)
    return site_options


@register_generator("dem", reads=("rows", "cols"), check=check_site, indexed=True)
def site_terrain(
    rng: np.random.Generator, params: Params, grid: int = 0, **options: Any
) -> Terrain:
    """Grid ``grid`` of a site: its window and start cell (module docstring)."""
    site_options = SiteOptions.from_options(options)
    site = load_site(site_options)
    firsts = site.windows(params)
    land = site.window(params, firsts[grid % len(firsts)])
    starts = site_options.starts
    if starts == "random":
        start = (int(rng.integers(params.rows)), int(rng.integers(params.cols)))
    elif isinstance(starts, tuple):
        start = starts[(grid // len(firsts)) % len(starts)]
    else:
        return land
    return dataclasses.replace(land, start=start)
