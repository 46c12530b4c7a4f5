"""``touchdown show``: a picture of one episode (belief maps, footprint, path, final reveal)."""

from __future__ import annotations

from typing import Any

import click

from touchdown.cli import cli
from touchdown.cli.options import policy_options, pop_policy, pop_problem, problem_options
from touchdown.params import Params
from touchdown.simulate import run_episode
from touchdown.terrain import load_terrain


@cli.command()
@click.option(
    "--terrain",
    "terrain_file",
    type=click.Path(dir_okay=False),
    required=True,
    help="Terrain file (.npz) to land on.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    required=True,
    help="Picture to write: .png (summary of key altitudes) or .gif (every decision).",
)
@click.option(
    "--fps",
    type=click.FloatRange(min=0.1, max=50),
    default=3.0,
    show_default=True,
    help="Frames per second of a .gif.",
)
@policy_options
@problem_options
def show(terrain_file: str, out: str, fps: float, **kwargs: Any) -> None:
    """Run one episode on a terrain file and draw it (SPEC §3 belief, §5 targets, §6 oracle).

    Each frame shows the belief mean μ and ambiguity σ the policy acted on, the sensor
    footprint, the reachable set, the chosen target and the path so far; the last frame
    reveals the true terrain and the oracle-exact site.
    """
    from touchdown.render import check_picture_path, save_episode_picture

    check_picture_path(out)  # refuse a bad name before running anything
    spec = pop_policy(kwargs)
    changes, explicit = pop_problem(kwargs)
    land = load_terrain(terrain_file)
    params = land.params_for(
        Params(**{**changes, "rows": land.shape[0], "cols": land.shape[1]}), explicit
    )
    record = run_episode(spec, land, params)
    save_episode_picture(record, land, params, out, title=f"policy {spec.label}", fps=fps)
    click.echo(
        f"wrote {out} ({spec.label}: landed at {record.landing_cell}, "
        f"landing value {record.landing_value:.4f})"
    )
