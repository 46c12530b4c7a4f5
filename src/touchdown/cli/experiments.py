"""``touchdown run``, ``report`` and ``reproduce`` (model §8)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from touchdown.cli.group import cli
from touchdown.cli.options import pop_problem, problem_options
from touchdown.errors import TouchdownError
from touchdown.experiments.config import PRESETS, load_experiment
from touchdown.experiments.runner import (
    EXECUTORS,
    PILOT_GRIDS,
    Task,
    check_out,
    estimate_seconds,
    pending_tasks,
    pilot_grid_runs,
    plan_tasks,
    run_experiment,
    worth_a_pilot,
)

F = TypeVar("F", bound=Callable[..., Any])


def _count(n: int, word: str, words: str | None = None) -> str:
    """``n`` and the word, singular for one."""
    return f"{n} {word if n == 1 else (words or word + 's')}"


_executor = click.option(
    "--executor",
    type=click.Choice(EXECUTORS),
    default="processes",
    show_default=True,
    help="serial, processes (all cores), or dask (dask.distributed).",
)
_workers = click.option(
    "--workers", type=click.IntRange(min=1), help="Worker processes [all cores]."
)
_resume = click.option("--resume", is_flag=True, help="Skip shards already finished in OUT.")
_address = click.option(
    "--address", help="Dask scheduler to join, e.g. tcp://host:8786 [start a local cluster]."
)
_grids = click.option(
    "--grids", type=click.IntRange(min=1), help="Grids per regime for every study."
)
_grid_scale = click.option(
    "--grid-scale",
    type=click.FloatRange(min=0, min_open=True),
    help="Multiply every study's grids per regime by this factor (after --grids).",
)
_out = click.option(
    "--out", type=click.Path(file_okay=False), required=True, help="Output folder OUT."
)


def format_duration(seconds: float) -> str:
    """``42 s``, ``3.5 min`` or ``2.1 h``."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def _run_options(fn: F) -> F:
    """The options shared by ``run`` and ``reproduce``, the problem options included."""
    fn = problem_options(fn)
    for option in (_address, _resume, _workers, _executor, _grid_scale, _grids, _out):
        fn = option(fn)
    return fn


def _run(
    source: str,
    out: str,
    grids: int | None,
    grid_scale: float | None,
    executor: str,
    workers: int | None,
    resume: bool,
    address: str | None,
    **problem: Any,
) -> None:
    """Load an experiment (preset or file), print its size and estimated time, and run it.

    Problem options override the experiment's parameters; ``--k`` and ``--sigma-noise``
    replace every study's regimes.
    """
    experiment = load_experiment(source)
    changes, _ = pop_problem(problem)
    if changes:
        experiment = experiment.with_params(changes)
    if grids:
        experiment = experiment.with_grids(grids)
    if grid_scale:
        experiment = experiment.scale_grids(grid_scale)
    if address is not None and executor != "dask":
        raise TouchdownError("--address needs --executor dask")
    n_workers = 1 if executor == "serial" else (workers or os.cpu_count() or 1)
    check_out(experiment, out, resume)  # refuse before spending time on an estimate
    tasks = pending_tasks(experiment, out) if resume else plan_tasks(experiment)
    episodes = sum(t.episodes for t in tasks)
    click.echo(
        f"{experiment.name}: {_count(len(experiment.studies), 'study', 'studies')}, "
        f"{_count(len(tasks), 'task')} to run, {_count(episodes, 'episode')}, "
        f"{_count(n_workers, 'worker')} ({executor})",
        err=True,
    )

    def estimate(tasks: list[Task]) -> None:
        if not worth_a_pilot(tasks, n_workers):
            pilot, run = pilot_grid_runs(tasks)
            click.echo(
                f"estimated time: not estimated: the run ({_count(run, 'grid')} of its policy "
                f"sets) is shorter than its timed pilot would be ({pilot})",
                err=True,
            )
            return
        timings: dict[str, float] = {}
        seconds = estimate_seconds(tasks, n_workers, timings=timings)
        warm = timings.get("warmup", 0.0)
        loading = f", after a {warm:.1f} s warm-up loading compiled code" if warm >= 1 else ""
        click.echo(
            f"estimated time: {format_duration(seconds)} (timed pilot on 1 and {PILOT_GRIDS} "
            f"grids per policy set and regime, {timings.get('pilot', 0.0):.1f} s{loading})",
            err=True,
        )

    run_experiment(
        experiment, out, executor=executor, workers=n_workers, resume=resume, address=address,
        before=estimate,
    )  # fmt: skip


@cli.command()
@click.argument("experiment")
@_run_options
def run(experiment: str, **options: Any) -> None:
    """Run EXPERIMENT (a preset name or a TOML file) into OUT/episodes."""
    _run(experiment, **options)


_no_studies_option = click.option(
    "--no-studies",
    is_flag=True,
    help="Leave out the per-study section of the report (one table and figure per study and "
    "regime; slow at 20,000 grids per regime).",
)


@cli.command()
@click.argument("out", type=click.Path(file_okay=False))
@click.option(
    "--baseline",
    help="Compare every policy with this one on the same grids (paired), per study and regime "
    "[each study's baseline, else mean, else its first policy].",
)
@click.option(
    "--readme",
    type=click.Path(dir_okay=False, exists=True),
    help="Rewrite this README's headline block from the report's tables.",
)
@_no_studies_option
def report(out: str, baseline: str | None, readme: str | None, no_studies: bool) -> None:
    """Write OUT/REPORT.md with figures and tables from the stored rows only."""
    from touchdown.experiments.report import write_report

    if not Path(out).is_dir():
        raise TouchdownError(f"{out} is not a folder of results")
    if readme:
        from touchdown.experiments.report.readme import readme_block

        readme_block(readme)  # refuse a README without markers before the report runs
    click.echo(f"wrote {write_report(out, baseline=baseline, per_study=not no_studies)}")
    if readme:
        from touchdown.experiments.report.readme import update_readme

        changed = update_readme(readme, out)
        click.echo(f"{'updated' if changed else 'unchanged'}: headline block of {readme}")


@cli.command()
@click.option(
    "--preset",
    type=click.Choice(PRESETS),
    default="quick",
    show_default=True,
    help="Which preset to reproduce.",
)
@_run_options
@_no_studies_option
def reproduce(preset: str, out: str, no_studies: bool, **options: Any) -> None:
    """Run a preset and write its report: the paper's figures and tables in one command."""
    from touchdown.cli.run import format_summary
    from touchdown.experiments.report import headline_table, write_report

    _run(preset, out, **options)
    path = write_report(out, per_study=not no_studies)
    table = headline_table(out)
    if table is not None:
        click.echo("k = 15, sigma_noise = 5:")
        click.echo(format_summary(table))
    click.echo(f"wrote {path} (figures in {Path(out) / 'figures'})")
