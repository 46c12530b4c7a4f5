"""``touchdown show``: a picture of one episode (belief maps, footprint, path, final reveal)."""

from __future__ import annotations

from typing import Any

import click

from touchdown.cli.group import cli
from touchdown.cli.options import (
    load_problem,
    policy_options,
    pop_policy,
    problem_options,
    terrain_option,
)
from touchdown.simulate import run_episode


@cli.command()
@terrain_option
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
    """Run one episode on a terrain file and draw it (model §3 belief, §5 targets, §6 oracle).

    Each frame shows the belief mean μ and ambiguity σ the policy acted on, the sensor
    footprint, the reachable set, the chosen target and the path so far; the last frame
    reveals the true terrain and the oracle-exact site.
    """
    from touchdown.render import check_picture_path, save_episode_picture

    check_picture_path(out)  # refuse a bad name before running anything
    spec = pop_policy(kwargs)
    land, params = load_problem(terrain_file, kwargs)
    record = run_episode(spec, land, params)
    save_episode_picture(record, land, params, out, title=f"policy {spec.label}", fps=fps)
    click.echo(
        f"wrote {out} ({spec.label}: landed at {record.landing_cell}, "
        f"landing value {record.landing_value:.4f})"
    )
