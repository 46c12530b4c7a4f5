"""``touchdown terrain``, ``episode``, ``compare`` and ``policies`` (model §9)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import click
import pandas as pd

from touchdown.cli.dem import dem_command, dem_options, pop_dem
from touchdown.cli.group import cli
from touchdown.cli.options import (
    draw_options,
    load_problem,
    policy_options,
    pop_policy,
    pop_problem,
    pop_terrains,
    problem_options,
    terrain_choice_options,
    terrain_option,
)
from touchdown.errors import TouchdownError
from touchdown.files import atomic_write, check_writable
from touchdown.params import Params
from touchdown.policies import (
    LABELS,
    POLICY_ALIASES,
    PolicySpec,
    build_policy,
    distinct_policies,
    expand_policies,
    policy_names,
)
from touchdown.sensing import Belief, sense
from touchdown.simulate import run_episode
from touchdown.sweep import summary_table, terrain_rows
from touchdown.terrain import (
    Terrain,
    make_terrain,
    save_terrain,
    terrain_label,
)

#: Figure formats ``compare --figure`` writes.
FIGURE_FORMATS = ("png", "pdf", "svg")


@cli.command()
@draw_options
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Output .npz file.")
@dem_options
@problem_options
def terrain(
    seed: int | None, grid: int, out: str, prior: str, refinement: str, **kwargs: Any
) -> None:
    """Draw one terrain (model §2), or build one from a DEM, and write it as a terrain file."""
    if Path(out).suffix.lower() != ".npz":
        raise TouchdownError(
            f"--out {out}: a terrain file is an .npz archive (model §2); name it "
            f"{Path(out).with_suffix('.npz').name}"
        )
    dem_args = pop_dem(kwargs)
    changes, explicit = pop_problem(kwargs)
    if dem_args.active:
        dem_command(dem_args, seed, grid, out, changes, explicit)
        return
    if seed is None:
        raise TouchdownError("--seed is required (unless --dem gives the terrain)")
    params = Params(**changes)
    drawn = make_terrain(params, seed, grid, prior=prior, refinement=refinement)
    save_terrain(
        Terrain(
            prior=drawn.prior,
            refinement=drawn.refinement,
            start=params.start if "start" in explicit else None,
            sigma_noise=params.sigma_noise,
            seed=seed,
            grid=grid,
        ),
        out,
    )
    click.echo(f"wrote {out} ({params.rows}x{params.cols}, seed {seed}, grid {grid})")


@cli.command()
@terrain_option
@policy_options
@problem_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (model §9).")
def episode(terrain_file: str, as_json: bool, **kwargs: Any) -> None:
    """Run one episode of one policy on a terrain file."""
    spec = pop_policy(kwargs)
    land, params = load_problem(terrain_file, kwargs)
    warm = warm_up(spec, land, params)
    record = run_episode(spec, land, params)
    if as_json:
        click.echo(json.dumps({**record.to_json(), "warmup_seconds": warm}))
        return
    click.echo(f"policy        {spec.label} ({spec.key})")
    click.echo(f"sensor        {record.sensor} (noise seed {list(record.noise_seed)})")
    click.echo(f"landing cell  {record.landing_cell}")
    click.echo(f"landing value {record.landing_value:.4f}")
    click.echo(f"lateral moves {record.lateral_moves}")
    click.echo(f"actions       {' '.join(record.action_names)}")


def warm_up(spec: PolicySpec, land: Terrain, params: Params) -> float:
    """Seconds to build a throwaway copy of the policy and take its first decision: lazy
    imports and compiled kernels load here, so the episode's ``step_seconds`` time decisions
    alone (the first one included). The episode itself builds its own policy afresh, so its
    result is the same with or without this.
    """
    t0 = time.perf_counter()
    agent = build_policy(spec, params, land)
    belief = Belief.initial(land, params)
    cell = params.start_cell
    for z in sorted({params.z0, min(params.z0, params.z_upd)}, reverse=True):
        look = belief.copy()
        sense(look, land, cell, z, params)
        agent.act(look, cell, z)
    return time.perf_counter() - t0


def parse_policies(text: str, params: Params) -> list[PolicySpec]:
    """A comma-separated list of policy specs; aliases (``heuristics``, …) expand in place.
    A policy listed twice under ``params`` is refused.
    """
    specs = expand_policies(text.split(","))
    if not specs:
        raise TouchdownError("no policies given")
    distinct_policies(specs, params)
    return specs


@cli.command()
@click.option(
    "--policies",
    default="heuristics,oracle-exact",
    show_default=True,
    help="Comma-separated policy specs, e.g. 'mean,cvar:explore:alpha=0.25'.",
)
@click.option(
    "--grids", type=click.IntRange(min=1), default=200, show_default=True, help="Number of grids N."
)
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Base seed of the grids.",
)
@click.option(
    "--figure", type=click.Path(dir_okay=False), help="Write the figure here (.png, .pdf or .svg)."
)
@click.option(
    "--csv", "csv_path", type=click.Path(dir_okay=False), help="Write the summary table (CSV) here."
)
@click.option(
    "--baseline",
    help="Also compare every policy with this one on the same grids (paired differences).",
)
@click.option(
    "--paired-csv",
    "paired_csv",
    type=click.Path(dir_okay=False),
    help="Write the paired table against --baseline (CSV) here.",
)
@terrain_choice_options
@problem_options
def compare(
    policies: str,
    grids: int,
    seed: int,
    figure: str | None,
    csv_path: str | None,
    baseline: str | None,
    paired_csv: str | None,
    **kwargs: Any,
) -> None:
    """Run N grids of one regime for several policies; print mean, P1, CE per policy."""
    changes, _ = pop_problem(kwargs)
    params = Params(**changes)
    specs = parse_policies(policies, params)
    if baseline is not None:
        key = PolicySpec.parse(baseline).key
        if key not in {s.key for s in specs}:
            raise TouchdownError(f"--baseline {baseline!r} is not among --policies")
    if paired_csv and baseline is None:
        raise TouchdownError("--paired-csv needs --baseline (the policy to pair against)")
    for path in (csv_path, paired_csv):
        if path:
            check_writable(path)
    if figure:
        check_figure_path(figure)
    terrains = pop_terrains(kwargs, params)
    rows = terrain_rows(params, specs, seed, range(grids), terrains)
    several = len(terrains) > 1  # one table per terrain, on the same grid numbers
    by = ("terrain", "policy") if several else ("policy",)
    table = summary_table(pd.DataFrame(rows), params.beta, by=by)
    own_sigma = all(name != "smooth" for name, _ in terrains)  # each terrain sets its own
    sigma = "each terrain's own" if own_sigma else f"{params.sigma_noise:g}"
    where = (
        ""
        if terrains == [("smooth", {})]
        else ", terrain "
        + ", ".join(terrain_label(name, options.items()) for name, options in terrains)
    )
    click.echo(
        f"k = {params.k:g}, sigma_noise = {sigma}, sensor {params.sensor}, "
        f"{grids} grids, seed {seed}{where}"
    )
    if several:
        for label, part in table.groupby("terrain", sort=False):
            click.echo(f"\nterrain {label}:")
            click.echo(format_summary(part))
    else:
        click.echo(format_summary(table))
    if baseline is not None:
        from touchdown.results import format_paired, paired_table

        frame = pd.DataFrame(rows).assign(seed=seed)
        click.echo(f"\npaired against {PolicySpec.parse(baseline).label} (policy − baseline):")
        versus = paired_table(frame, baseline, params.beta)
        click.echo(format_paired(versus))
        if paired_csv:
            atomic_write(paired_csv, lambda tmp: versus.to_csv(tmp, index=False))
    if csv_path:
        atomic_write(csv_path, lambda tmp: table.to_csv(tmp, index=False))
    if figure:
        from touchdown.plots import primary_figure

        title = (
            f"Landing value over {grids} grids, k = {params.k:g}, "
            f"σ_noise = {params.sigma_noise:g}, sensor {params.sensor} (95 % bootstrap intervals)"
        )
        fmt = Path(figure).suffix.lstrip(".").lower()
        atomic_write(
            figure, lambda tmp: primary_figure(table, tmp, title, fmt=fmt, beta=params.beta)
        )
        click.echo(f"wrote {figure}")


def check_figure_path(path: str) -> None:
    """Refuse a figure name matplotlib cannot write, before any episode runs."""
    check_writable(path)
    suffix = Path(path).suffix.lstrip(".").lower()
    if suffix not in FIGURE_FORMATS:
        raise TouchdownError(
            f"cannot write {path}: unknown figure type {suffix or '(none)'!r} "
            f"(use {', '.join(FIGURE_FORMATS)})"
        )


def format_summary(table: pd.DataFrame) -> str:
    """A plain-text table: every metric the table holds (mean, P1, CE, hazard rate, and any
    registered one) with its 95 % interval, and decision time.
    """
    from touchdown.metrics import METRICS

    shown = [m for m in METRICS.values() if f"{m.column}_lo" in table]
    head = f"{'policy':<22} " + " ".join(f"{m.label + ' [95% CI]':>24}" for m in shown)
    head += f" {'ms/step':>8}"
    lines = [head, "-" * len(head)]
    for row in table.to_dict("records"):
        cells = [
            f"{row[m.column]:8.3f} [{row[m.column + '_lo']:6.2f},{row[m.column + '_hi']:6.2f}]"
            for m in shown
        ]
        lines.append(
            f"{row['label']:<22} "
            + " ".join(f"{c:>24}" for c in cells)
            + f" {row['step_ms_mean']:8.3f}"
        )
    return "\n".join(lines)


@cli.command(name="policies")
def list_policies() -> None:
    """List every policy name with its label, then the aliases that stand for lists."""
    for name in policy_names():
        click.echo(f"{name:<20} {LABELS.get(name, name)}")
    click.echo("")
    click.echo("aliases (in --policies and experiment files):")
    for alias, members in POLICY_ALIASES.items():
        click.echo(f"{alias:<20} {', '.join(members)}")
