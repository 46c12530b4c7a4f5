"""``touchdown terrain`` from a DEM: ``--dem FILE.tif`` or ``--generator lunar`` (model §2).

The options live here so that the ``terrain`` command in :mod:`touchdown.cli.run` only
gains one decorator and one branch.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import click

from touchdown.errors import TouchdownError
from touchdown.files import check_writable
from touchdown.params import Params
from touchdown.terrain import Terrain, save_terrain

F = TypeVar("F", bound=Callable[..., Any])
_KEYS = (
    "dem",
    "generator",
    "cell_size",
    "orbital_gsd",
    "pixel_size",
    "save_dem",
    "png",
    "band",
    "z_scale",
)


@dataclass(frozen=True)
class DemArgs:
    """The DEM options of ``touchdown terrain`` (``None`` = not given)."""

    dem: str | None = None
    generator: str | None = None
    cell_size: float | None = None
    orbital_gsd: float | None = None
    pixel_size: float | None = None
    save_dem: str | None = None
    png: str | None = None
    band: int | None = None
    z_scale: float | None = None
    allow_degenerate: bool = False

    @property
    def active(self) -> bool:
        """Whether any DEM option was given: the terrain then comes from a DEM or a
        whole-terrain generator, and an option that needs a DEM is refused without one.
        """
        return any(getattr(self, key) is not None for key in _KEYS)


def dem_options(fn: F) -> F:
    """Add :func:`dem_source_options` and ``--save-dem --png`` (``touchdown terrain``)."""
    options = [
        click.option(
            "--save-dem",
            type=click.Path(dir_okay=False),
            default=None,
            help="Also write the synthetic DEM as a GeoTIFF (with --generator lunar).",
        ),
        click.option(
            "--png",
            type=click.Path(dir_okay=False),
            default=None,
            help="Also write a preview: DEM, slope, roughness, prior and truth.",
        ),
    ]
    return dem_source_options(with_options(fn, options))


def dem_source_options(fn: F) -> F:
    """Add ``--dem --generator --cell-size --orbital-gsd --pixel-size`` and
    :func:`dem_input_options`: a terrain from a DEM file or a whole-terrain generator (every
    command that builds one; :func:`pop_dem` takes them out).
    """
    positive = click.FloatRange(min=0, min_open=True)
    options = [
        click.option(
            "--dem",
            type=click.Path(dir_okay=False),
            default=None,
            help="Build the terrain from this GeoTIFF DEM (heights in metres).",
        ),
        click.option(
            "--generator",
            default=None,
            help="Whole-terrain generator (smooth, lunar); lunar draws a synthetic DEM.",
        ),
        click.option(
            "--cell-size", type=positive, default=None, help="Grid cell size in metres [4]."
        ),
        click.option(
            "--orbital-gsd",
            type=positive,
            default=None,
            help="Orbital ground sample distance behind the prior, metres [1].",
        ),
        click.option(
            "--pixel-size",
            type=positive,
            default=None,
            help="DEM pixel size in metres: for --dem files without a geotransform; for "
            "lunar, the synthetic DEM's pixel [0.2].",
        ),
        *dem_input_options(),
    ]
    return with_options(fn, options)


def with_options(fn: F, options: Sequence[Callable[[Any], Any]]) -> F:
    """``fn`` with the click options, listed in ``--help`` in their order (every option
    group of the command line: :mod:`touchdown.cli.options` too).
    """
    for option in reversed(options):
        fn = option(fn)
    return fn


def dem_input_options() -> list[Callable[[F], F]]:
    """``--band --z-scale --allow-degenerate``: how a DEM file is read, and the override of
    the refusal of a terrain with no decision in it (every command that reads ``--dem``).
    """
    return [
        click.option(
            "--band",
            type=click.IntRange(min=1),
            default=None,
            help="Band of the DEM file that holds the heights (needed when it has several).",
        ),
        click.option(
            "--z-scale",
            type=click.FloatRange(min=0, min_open=True),
            default=None,
            help="Metres per stored height unit (needed for integer heights without "
            "scale/offset tags; e.g. 0.01 for centimetres).",
        ),
        click.option(
            "--allow-degenerate",
            is_flag=True,
            default=False,
            help="Keep a DEM terrain whose every cell is hazardous or whose sigma_noise is 0 "
            "(refused otherwise: usually heights in the wrong units).",
        ),
    ]


def pop_dem(kwargs: dict[str, Any]) -> DemArgs:
    """Take the DEM options out of a command's keyword arguments (those a command does not
    have, e.g. ``--save-dem`` beside :func:`dem_source_options` alone, are not given).
    """
    return DemArgs(
        **{key: kwargs.pop(key, None) for key in _KEYS},
        allow_degenerate=bool(kwargs.pop("allow_degenerate", False)),
    )


def check_degenerate(terrain: Terrain, sigma: float, source: str, allow: bool) -> None:
    """Refuse a DEM terrain with no decision in it (:func:`touchdown.dem.build.degenerate`)
    unless ``allow`` (``--allow-degenerate``).
    """
    from touchdown.dem.build import degenerate

    reason = degenerate(terrain, sigma)
    if reason is not None and not allow:
        raise TouchdownError(
            f"the terrain from {source} is refused: {reason}; give --allow-degenerate to "
            "keep it anyway"
        )


def dem_command(
    args: DemArgs,
    seed: int | None,
    grid: int,
    out: str,
    changes: dict[str, Any],
    explicit: frozenset[str],
) -> None:
    """Build the terrain the DEM options ask for and write it (and the extras); nothing is
    written unless every input is good.
    """
    from touchdown.dem.geotiff import write_dem

    if args.dem is not None and args.generator is not None:
        raise TouchdownError("give either --dem or --generator, not both")
    for path in (out, args.save_dem, args.png):
        if path is not None:
            check_writable(path)
    if args.png is not None and Path(args.png).suffix.lower() != ".png":
        raise TouchdownError(f"--png {args.png}: the preview is a .png file")
    terrain, source, nodata_cells, dem, pixel = dem_terrain(args, seed, grid, changes, explicit)
    if args.png is not None:
        from touchdown.dem.pictures import save_preview

        save_preview(terrain, args.png, title=f"{source}: ")
    if args.save_dem is not None and dem is not None and pixel is not None:
        write_dem(args.save_dem, dem, pixel)
    save_terrain(terrain, out)
    rows, cols = terrain.shape
    click.echo(
        f"wrote {out} ({rows}x{cols} cells from {source}; sigma_noise {terrain.sigma_noise:.3f})"
    )
    if args.dem is not None:
        click.echo(
            f"{nodata_cells} of {rows * cols} cells have no-data pixels under the pad (Y = -10)"
        )
    if args.png is not None:
        click.echo(f"wrote {args.png}")
    if args.save_dem is not None:
        click.echo(f"wrote {args.save_dem}")


def dem_terrain(
    args: DemArgs,
    seed: int | None,
    grid: int,
    changes: dict[str, Any],
    explicit: frozenset[str],
) -> tuple[Terrain, str, int, Any, float | None]:
    """The terrain the DEM options ask for (a GeoTIFF DEM, or a whole-terrain generator's
    draw): ``(terrain, source words, no-data cells, the DEM array or None, its pixel size)``.
    """
    from touchdown.dem.build import HazardSettings, terrain_from_dem
    from touchdown.dem.geotiff import read_dem
    from touchdown.dem.lunar import LunarParams, lunar_dem
    from touchdown.terrain import generator_named, grid_rng, make_terrain

    params = Params(**changes)
    nodata_cells = 0
    dem = None
    pixel = None
    if args.dem is not None:
        if args.save_dem is not None:
            raise TouchdownError("--save-dem is for --generator lunar (the DEM is already a file)")
        if seed is not None:
            raise TouchdownError("--seed does not apply to --dem (the DEM is the terrain)")
        for name in ("rows", "cols"):
            if name in explicit:
                raise TouchdownError(f"--{name} comes from the DEM with --dem; drop it")
        dem, pixel = read_dem(args.dem, args.pixel_size, band=args.band, z_scale=args.z_scale)
        settings = HazardSettings(
            cell_m=args.cell_size if args.cell_size is not None else HazardSettings.cell_m,
            orbital_gsd_m=(
                args.orbital_gsd if args.orbital_gsd is not None else HazardSettings.orbital_gsd_m
            ),
        )
        built, hazard = terrain_from_dem(dem, pixel, settings, generator="dem")
        nodata_cells = int(hazard.nodata.sum())
        source = f"DEM {args.dem} ({dem.shape[0]}x{dem.shape[1]} px of {pixel:g} m)"
    else:
        for flag, given in (("--band", args.band), ("--z-scale", args.z_scale)):
            if given is not None:
                raise TouchdownError(f"{flag} is for a DEM file (--dem)")
        generator = args.generator or "smooth"
        if seed is None:
            raise TouchdownError(f"--seed is required with --generator {generator}")
        generator_named("terrain", generator)
        if generator == "lunar":
            options: dict[str, Any] = {}
            if args.cell_size is not None:
                options["cell_m"] = args.cell_size
            if args.orbital_gsd is not None:
                options["orbital_gsd_m"] = args.orbital_gsd
            if args.pixel_size is not None:
                options["pixel_m"] = args.pixel_size
            lunar = LunarParams.from_options(options)
            dem = lunar_dem(grid_rng(seed, grid), params, lunar)
            pixel = lunar.pixel_m
            built, _ = terrain_from_dem(dem, pixel, lunar.hazard, generator="lunar")
            built = dataclasses.replace(built, seed=seed, grid=grid)
        else:
            for flag, value in (
                ("--cell-size", args.cell_size),
                ("--orbital-gsd", args.orbital_gsd),
                ("--pixel-size", args.pixel_size),
                ("--save-dem", args.save_dem),
            ):
                if value is not None:
                    raise TouchdownError(f"{flag} needs a DEM (--dem or --generator lunar)")
            built = make_terrain(params, seed, grid, generator=generator)
        source = f"generator {generator}, seed {seed}, grid {grid}"
    sigma = params.sigma_noise if "sigma_noise" in explicit else built.sigma_noise
    if sigma is None:
        sigma = params.sigma_noise
    if dem is not None:
        check_degenerate(built, sigma, source, args.allow_degenerate)
    start = params.start if "start" in explicit else None
    if start is not None and not (
        0 <= start[0] < built.shape[0] and 0 <= start[1] < built.shape[1]
    ):
        raise TouchdownError(f"--start {start[0]} {start[1]} is outside the {built.shape} grid")
    terrain = Terrain(
        prior=built.prior,
        refinement=built.refinement,
        start=start,
        sigma_noise=sigma,
        slope_deg=built.slope_deg,
        roughness_m=built.roughness_m,
        dem=built.dem,
        dem_pixel_m=built.dem_pixel_m,
        generator=built.generator,
        seed=built.seed,
        grid=built.grid,
    )
    return terrain, source, nodata_cells, dem, pixel
