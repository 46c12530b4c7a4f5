"""``touchdown train`` and ``touchdown tune``: the learned baselines of issue 22
(docs/environment.md, "Training").
"""

from __future__ import annotations

from typing import Any

import click

from touchdown.cli.group import cli
from touchdown.cli.options import pop_problem, problem_options
from touchdown.learn.family import FAMILIES
from touchdown.learn.training import ALGORITHMS, DEFAULT_PROBLEM, NETWORKS, TrainSettings
from touchdown.params import Params


def _problem(kwargs: dict[str, Any]) -> Params:
    """The training problem: gaussian at (15, 5) unless the problem options say otherwise."""
    changes, _ = pop_problem(kwargs)
    return Params(**(DEFAULT_PROBLEM | changes))


@cli.command()
@click.option(
    "--algo",
    type=click.Choice(ALGORITHMS),
    default="ppo",
    show_default=True,
    help="Learning algorithm (stable-baselines3).",
)
@click.option(
    "--network",
    type=click.Choice(NETWORKS),
    default=TrainSettings.network,
    show_default=True,
    help="moves: a learned score softly maximised over each move's reachable cells; "
    "mlp: a multilayer perceptron on the flat observation.",
)
@click.option(
    "--steps", type=click.IntRange(min=1), required=True, help="Environment steps to train for."
)
@click.option(
    "--out", type=click.Path(dir_okay=False), required=True, help="Agent file to write (.zip)."
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="The agent's seed (the grids are the tuning grids, base seed 1).")  # fmt: skip
@click.option("--resume", is_flag=True, help="Continue from OUT.ckpt.zip if it exists.")
@click.option("--envs", "n_envs", type=click.IntRange(min=1), default=TrainSettings.n_envs,
              show_default=True, help="Environments stepped together.")  # fmt: skip
@click.option("--checkpoint-every", type=click.IntRange(min=1),
              default=TrainSettings.checkpoint_every, show_default=True,
              help="Environment steps between checkpoints.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@problem_options
def train(
    algo: str,
    network: str,
    steps: int,
    out: str,
    seed: int,
    resume: bool,
    n_envs: int,
    checkpoint_every: int,
    quiet: bool,
    **kwargs: Any,
) -> None:
    """Train an agent on the tuning grids (base seed 1) through the Gymnasium environment,
    under the gaussian sensor at (k, sigma_noise) = (15, 5) unless told otherwise; the agent
    is then the policy learned:path=OUT. Needs the extra: pip install -e '.[rl]'.
    """
    from touchdown.learn.training import train as run_training

    params = _problem(kwargs)
    settings = TrainSettings(
        algo=algo,
        network=network,
        steps=steps,
        seed=seed,
        n_envs=n_envs,
        checkpoint_every=checkpoint_every,
    )
    meta = run_training(out, settings, params, resume=resume, quiet=quiet)
    state = meta["state"]
    last = state["curve"][-1] if state["curve"] else {}
    click.echo(
        f"wrote {out}: {state['steps']} environment steps, {state['cpu_seconds'] / 60:.1f} "
        f"CPU-minutes; last rollout mean v {last.get('mean', float('nan')):.3f}, "
        f"CE {last.get('ce', float('nan')):.3f}; use it as --policy learned:path={out}"
    )


@cli.command()
@click.option("--family", type=click.Choice(list(FAMILIES)), default="linear",
              show_default=True, help="Score family to search.")  # fmt: skip
@click.option(
    "--out", type=click.Path(dir_okay=False), required=True, help="Score file to write (.json)."
)
@click.option("--grids", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Tuning grids (base seed 1) each member is scored on.")  # fmt: skip
@click.option("--generations", type=click.IntRange(min=1), default=30, show_default=True,
              help="CMA-ES generations.")  # fmt: skip
@click.option("--popsize", type=click.IntRange(min=2), default=8, show_default=True,
              help="CMA-ES members per generation.")  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True,
              help="CMA-ES's seed.")  # fmt: skip
@problem_options
def tune(
    family: str, out: str, grids: int, generations: int, popsize: int, seed: int, **kwargs: Any
) -> None:
    """Search the weights of a closed-form score family by CMA-ES on tuning grids (CE of
    model §7); the result is the policy searched:path=OUT.
    """
    from rich.progress import Progress

    from touchdown.learn.search import TuneSettings
    from touchdown.learn.search import tune as run_tune

    params = _problem(kwargs)
    settings = TuneSettings(family, grids, generations, popsize, seed)
    with Progress(transient=True) as bar:
        task = bar.add_task("tune", total=generations)
        result = run_tune(
            out,
            settings,
            params,
            progress=lambda g, ce: bar.update(task, completed=g, description=f"tune CE {ce:.3f}"),
        )
    weights = ", ".join(f"{k} = {v:.4g}" for k, v in result["weights"].items())
    click.echo(
        f"wrote {out}: {weights}; tuning CE {result['tuning_ce']:.4f} on {grids} grids "
        f"({result['cpu_seconds']:.1f} CPU-s); use it as --policy searched:path={out}"
    )
