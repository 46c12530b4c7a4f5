"""``touchdown view``: an episode viewer or a results index as one offline HTML page."""

from __future__ import annotations

from typing import Any

import click

from touchdown.cli.dem import DemArgs, dem_source_options, dem_terrain, pop_dem
from touchdown.cli.group import cli
from touchdown.cli.options import draw_options, fit_terrain_file, pop_problem, problem_options
from touchdown.errors import TouchdownError
from touchdown.files import check_writable
from touchdown.params import Params
from touchdown.terrain import (
    Terrain,
    make_terrain,
)


def _terrain(
    terrain_file: str | None,
    seed: int | None,
    grid: int,
    prior: str,
    refinement: str,
    dem: DemArgs,
    kwargs: dict[str, Any],
) -> tuple[Terrain, Params]:
    """The terrain of ``--terrain``, ``--seed`` (with a generator) or ``--dem``, and the
    problem fitted to it (§9: options given override a file's ``start`` and ``sigma_noise``).
    """
    changes, explicit = pop_problem(kwargs)
    sources = [
        name
        for name, given in (
            ("--terrain", terrain_file is not None),
            ("--seed", seed is not None and dem.dem is None),
            ("--dem", dem.dem is not None),
        )
        if given
    ]
    if not sources:
        raise TouchdownError("give the terrain: --terrain FILE.npz, --seed S or --dem FILE.tif")
    if len(sources) > 1:
        raise TouchdownError(f"give one terrain source, not {' and '.join(sources)}")
    if terrain_file is not None:
        if dem.active:
            raise TouchdownError("--generator and the DEM options do not apply to --terrain")
        return fit_terrain_file(terrain_file, changes, explicit)
    if dem.active:  # a DEM file or a whole-terrain generator (it refuses a DEM option alone)
        land, _, _, _, _ = dem_terrain(dem, seed, grid, changes, explicit)
        return land, land.params_for(
            Params(**{**changes, "rows": land.shape[0], "cols": land.shape[1]}), explicit
        )
    assert seed is not None
    params = Params(**changes)
    return make_terrain(params, seed, grid, prior=prior, refinement=refinement), params


@cli.command()
@click.argument("results", required=False, type=click.Path(file_okay=False))
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    required=True,
    help="HTML file to write (self-contained: opens offline, from file://).",
)
@click.option(
    "--terrain", "terrain_file", type=click.Path(dir_okay=False), help="Terrain file (.npz)."
)
@draw_options
@dem_source_options
@click.option(
    "--policies",
    default="mean,cvar:explore:alpha=0.25",
    show_default=True,
    help="Comma-separated policy specs shown side by side on the same grid and noise, e.g. "
    "'mean,cvar:explore:alpha=0.25,mcts-belief'.",
)
@click.option("--title", help="Heading of the page [the policies' names].")
@click.option(
    "--pair",
    metavar="A,B",
    help="Results index: the two policies compared per study [each study's first two].",
)
@click.option(
    "--top",
    type=click.IntRange(min=0),
    default=5,
    show_default=True,
    help="Results index: grids per study written as episode pages beside the index.",
)
@click.option(
    "--listed",
    type=click.IntRange(min=1),
    default=10,
    show_default=True,
    help="Results index: grids per study listed.",
)
@problem_options
def view(
    results: str | None,
    out: str,
    terrain_file: str | None,
    seed: int | None,
    grid: int,
    prior: str,
    refinement: str,
    policies: str,
    title: str | None,
    pair: str | None,
    top: int,
    listed: int,
    **kwargs: Any,
) -> None:
    """Write an interactive viewer as one self-contained HTML file.

    With a terrain (--terrain, --seed or --dem): every policy of --policies descends on it
    (the same grid and noise, §2, §10), frame by frame: belief μ and σ, the policy's score,
    the look's footprint, the reachable set, its target and path, and at touchdown (or with
    "reveal") the truth, the landing values and the oracle-exact site (§6). With RESULTS (an
    experiment's output folder): an index of its tables, figures and, per study, the grids
    where two policies differ most, the first --top opening in the viewer.
    """
    from touchdown.viewer import episode_view, parse_policy_list, view_results

    check_writable(out)
    args = pop_dem(kwargs)
    if results is not None:
        given = {
            "--terrain": terrain_file,
            "--seed": seed,
            "--dem": args.dem,
            "--generator": args.generator,
            "--title": title,
        }
        for flag, value in given.items():
            if value is not None:
                raise TouchdownError(f"{flag} is for the episode viewer, not a results index")
        if pop_problem(kwargs)[0]:
            raise TouchdownError("problem options do not apply to a results index (its rows say)")
        two = None
        if pair is not None:
            names = [p.strip() for p in pair.split(",")]
            if len(names) != 2 or not all(names):
                raise TouchdownError(f"--pair takes two policies A,B, got {pair!r}")
            two = (names[0], names[1])
        page = view_results(results, index=out, pair=two, top=top, listed=listed)
        page.save(out)
        click.echo(f"wrote {out} ({page.nbytes / 1e6:.2f} MB)")
        return
    if pair is not None:
        raise TouchdownError("--pair is for a results index (touchdown view RESULTS --out ...)")
    specs = parse_policy_list(policies)
    land, params = _terrain(terrain_file, seed, grid, prior, refinement, args, kwargs)
    page, runs = episode_view(land, params, specs, title=title)
    page.save(out)
    landed = "; ".join(f"{r.spec.label} v = {r.record.landing_value:.4f}" for r in runs)
    click.echo(f"wrote {out} ({page.nbytes / 1e6:.2f} MB; {landed})")
