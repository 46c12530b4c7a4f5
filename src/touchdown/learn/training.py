"""``touchdown train``: an agent trained on the tuning grids through the Gymnasium
environment (docs/environment.md, issue 22).

The agent is stable-baselines3's PPO on :class:`~touchdown.learn.observation.ScaledObservation`
of ``touchdown/SiteSelection-v0`` (the ``gaussian`` sensor at (k, σ_noise) = (15, 5) unless
told otherwise), ``n_envs`` environments in one process stepping the tuning grids of
:mod:`touchdown.learn.grids`. Rewards are the environment's, so a return is the landing value
v (model §1) and γ = 1 over the z0 decisions.

Determinism: PyTorch runs on one thread with deterministic kernels, and every rollout starts
from random streams reseeded from (seed, environment steps so far). A rollout is a whole
number of episodes (``n_steps`` = ``episodes_per_rollout`` · z0), so at a rollout boundary
every environment has just started a fresh grid. Checkpoints are written at rollout
boundaries; a run resumed from one therefore takes the same actions, on the same grids, with
the same minibatches as the run that was never interrupted.

Output: ``out`` is stable-baselines3's zip with one more member, ``touchdown.json``
(:data:`META_MEMBER`): the problem, the training settings, its cost (environment steps,
CPU seconds) and the learning curve (per rollout: steps, mean and CE of the landing values of
the episodes it finished). The checkpoint is ``out`` + ``.ckpt.zip``, the same format.
"""

from __future__ import annotations

import json
import os
import time
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from touchdown.errors import TouchdownError
from touchdown.learn.grids import TUNING_SEED, TuningGrids
from touchdown.metrics import certainty_equivalent
from touchdown.params import Params

#: The zip member holding touchdown's metadata of a saved agent.
META_MEMBER = "touchdown.json"
#: Algorithms ``touchdown train --algo`` knows (stable-baselines3 classes).
ALGORITHMS: tuple[str, ...] = ("ppo",)
#: Networks ``touchdown train --network`` knows: ``moves`` (:mod:`touchdown.learn.net`, the
#: default) and ``mlp``, stable-baselines3's multilayer perceptron on the flat observation.
NETWORKS: tuple[str, ...] = ("moves", "mlp")
#: The problem an agent is trained in by default (issue 22): gaussian sensor, k = 15, σ = 5.
DEFAULT_PROBLEM: dict[str, Any] = {"sensor": "gaussian", "k": 15.0, "sigma_noise": 5.0}


@dataclass(frozen=True)
class TrainSettings:
    """What ``touchdown train`` is asked to do.

    Attributes:
        algo: A name of :data:`ALGORITHMS`.
        steps: Environment steps (decisions) to train for in total.
        seed: The agent's seed (network, action sampling, minibatches); the grids are the
            tuning grids whatever it is.
        n_envs: Environments stepped together (one process).
        episodes_per_rollout: Episodes each environment plays per rollout (n_steps / z0).
        learning_rate: Adam step size.
        n_epochs: PPO epochs over each rollout.
        batch_size: PPO minibatch size; ``None`` means an eighth of a rollout (a rollout is
            n_envs · episodes_per_rollout · z0 steps, so eight minibatches per epoch).
        ent_coef: Entropy bonus weight.
        network: A name of :data:`NETWORKS`.
        net_arch: Hidden layer widths of the policy and value networks (``mlp`` only).
        checkpoint_every: Environment steps between checkpoints (rounded to rollouts).

    """

    algo: str = "ppo"
    steps: int = 100_000
    seed: int = 0
    n_envs: int = 8
    episodes_per_rollout: int = 8
    learning_rate: float = 3e-4
    n_epochs: int = 4
    batch_size: int | None = None
    ent_coef: float = 0.01
    network: str = "moves"
    net_arch: tuple[int, ...] = (128, 128)
    checkpoint_every: int = 50_000

    def resolved(self, z0: int) -> TrainSettings:
        """These settings with the minibatch size filled in for episodes of z0 decisions."""
        rollout = self.n_envs * self.episodes_per_rollout * z0
        batch = self.batch_size or max(rollout // 8, 1)
        return replace(self, batch_size=batch, net_arch=tuple(self.net_arch))


@dataclass
class TrainState:
    """What a checkpoint and the final agent carry besides the networks.

    Attributes:
        steps: Environment steps taken.
        cpu_seconds: CPU time spent training, over every resumed part.
        grids: The tuning grid each environment is on (the next one it plays).
        curve: One row per rollout: ``steps``, ``episodes``, ``mean`` and ``ce`` of the
            landing values it finished (stochastic policy), ``cpu_seconds``.

    """

    steps: int = 0
    cpu_seconds: float = 0.0
    grids: list[int] = field(default_factory=list)
    curve: list[dict[str, float]] = field(default_factory=list)


def checkpoint_path(out: str | Path) -> Path:
    """The checkpoint of a training run writing ``out``."""
    return Path(f"{out}.ckpt.zip")


def require_rl() -> None:
    """Refuse in one line when the ``[rl]`` extra is not installed."""
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise TouchdownError(
            f"training needs the optional extra: pip install -e '.[rl]' ({exc})"
        ) from None


def read_meta(path: str | Path) -> dict[str, Any]:
    """The metadata of a saved agent (or checkpoint); one clear line if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise TouchdownError(f"agent file {str(path)!r} does not exist")
    try:
        with zipfile.ZipFile(path) as archive:
            return dict(json.loads(archive.read(META_MEMBER)))
    except (zipfile.BadZipFile, KeyError, ValueError) as exc:
        raise TouchdownError(
            f"{str(path)!r} is not an agent written by touchdown train ({exc})"
        ) from None


def _write_meta(path: Path, meta: dict[str, Any]) -> None:
    with zipfile.ZipFile(path, "a") as archive:
        archive.writestr(META_MEMBER, json.dumps(meta, indent=1))


def _reseed(seed: int, steps: int) -> None:
    """Reseed every stream PPO draws from (torch: actions; numpy: minibatches)."""
    import random

    import torch

    entropy = np.random.SeedSequence([seed, steps]).generate_state(2)
    value = int(entropy[0]) << 32 | int(entropy[1])
    random.seed(value)
    np.random.seed(int(entropy[0]))
    torch.manual_seed(value)


def _make_vec_env(params: Params, grids: list[int]) -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from touchdown.env import SiteSelectionEnv
    from touchdown.learn.observation import ScaledObservation

    def make(first: int) -> Callable[[], Any]:
        def build() -> Any:
            env = SiteSelectionEnv(**params.to_dict())
            return TuningGrids(ScaledObservation(env), first, len(grids))

        return build

    return DummyVecEnv([make(g) for g in grids])


@contextmanager
def _progress(total: int, done: int, quiet: bool) -> Iterator[Callable[[int, str], None]]:
    """A rich progress bar over environment steps with the time remaining."""
    if quiet:
        yield lambda steps, text: None
        return
    from rich.console import Console

    console = Console(stderr=True)
    if not console.is_terminal:  # a log file: one plain line per tenth of the run
        started, first = time.monotonic(), done
        shown = [done * 10 // max(total, 1)]

        def line(steps: int, text: str) -> None:
            tenth = steps * 10 // max(total, 1)
            if tenth > shown[0] or steps >= total:
                shown[0] = tenth
                rate = (steps - first) / max(time.monotonic() - started, 1e-9)
                eta = (total - steps) / rate if rate > 0 else float("nan")
                console.print(
                    f"train {steps}/{total} steps, {rate:.0f} steps/s, "
                    f"eta {eta / 60:.1f} min, {text}"
                )

        yield line
        return
    from rich.progress import TextColumn

    from touchdown.progress import progress_bar

    with progress_bar("train", "steps", TextColumn("{task.fields[text]}"), console=console) as bar:
        task = bar.add_task("train", total=total, completed=done, text="")

        def update(steps: int, text: str) -> None:
            bar.update(task, completed=steps, text=text)

        yield update


def train(
    out: str | Path,
    settings: TrainSettings,
    params: Params | None = None,
    resume: bool = False,
    quiet: bool = False,
) -> dict[str, Any]:
    """Train (or, with ``resume``, continue training) an agent and write it to ``out``;
    returns its metadata (what :func:`read_meta` reads back).
    """
    require_rl()
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    if settings.algo not in ALGORITHMS:
        raise TouchdownError(
            f"unknown algorithm {settings.algo!r} (known: {', '.join(ALGORITHMS)})"
        )
    if settings.network not in NETWORKS:
        raise TouchdownError(f"unknown network {settings.network!r} (known: {', '.join(NETWORKS)})")
    if settings.steps < 1:
        raise TouchdownError(f"steps must be >= 1, got {settings.steps}")
    problem: Params = params or Params(**DEFAULT_PROBLEM)
    params = problem
    out = Path(out)
    ckpt = checkpoint_path(out)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    settings = settings.resolved(params.z0)
    assert settings.batch_size is not None
    n_steps = settings.episodes_per_rollout * params.z0
    rollout = n_steps * settings.n_envs
    if rollout % settings.batch_size:
        raise TouchdownError(
            f"batch size {settings.batch_size} must divide a rollout of {rollout} steps"
        )
    state = TrainState(grids=list(range(settings.n_envs)))
    model: Any
    if resume and ckpt.is_file():
        meta = read_meta(ckpt)
        saved = TrainSettings(**meta["settings"]).resolved(params.z0)
        if replace(saved, steps=settings.steps) != settings:
            raise TouchdownError(
                f"checkpoint {str(ckpt)!r} was written with other settings; train afresh "
                "without --resume, or give the same options"
            )
        if Params.from_dict(meta["params"]) != params:
            raise TouchdownError(f"checkpoint {str(ckpt)!r} was written for another problem")
        state = TrainState(**meta["state"])
        venv = _make_vec_env(params, state.grids)
        model = PPO.load(ckpt, env=venv, device="cpu")
    else:
        venv = _make_vec_env(params, state.grids)
        if settings.network == "moves":
            from touchdown.learn import net

            kwargs = net.policy_kwargs(params)
        else:
            kwargs = {"net_arch": list(settings.net_arch)}
        model = PPO(
            "MlpPolicy",
            venv,
            learning_rate=settings.learning_rate,
            n_steps=n_steps,
            batch_size=settings.batch_size,
            n_epochs=settings.n_epochs,
            gamma=1.0,
            gae_lambda=0.95,
            ent_coef=settings.ent_coef,
            policy_kwargs=kwargs,
            seed=settings.seed,
            device="cpu",
            verbose=0,
        )
        if settings.network == "moves":
            net.start_actor(model.policy)
    grids = venv.envs

    def meta_of() -> dict[str, Any]:
        return {
            "algo": settings.algo,
            "settings": asdict(settings) | {"net_arch": list(settings.net_arch)},
            "params": params.to_dict(),
            "tuning_seed": TUNING_SEED,
            "observation": "touchdown.learn.observation.features",
            "state": asdict(state),
        }

    def save(path: Path) -> None:
        tmp = path.with_name(path.name + ".tmp.zip")  # stable-baselines3 keeps a .zip name
        model.save(tmp)
        _write_meta(tmp, meta_of())
        os.replace(tmp, path)

    started = time.process_time()
    base_cpu = state.cpu_seconds

    total = -(-settings.steps // rollout) * rollout  # stable-baselines3 ends on a rollout
    with _progress(max(total, state.steps), state.steps, quiet) as update:

        class Hooks(BaseCallback):
            """Reseed and checkpoint at rollout starts; tally the finished episodes."""

            values: list[float] = []

            def _on_rollout_start(self) -> None:
                steps = int(self.model.num_timesteps)
                state.steps = steps
                state.cpu_seconds = base_cpu + time.process_time() - started
                state.grids = [int(env.grid) for env in grids]
                if (
                    steps
                    and steps % max(rollout, settings.checkpoint_every // rollout * rollout) == 0
                ):
                    save(ckpt)
                _reseed(settings.seed, steps)
                self.values = []

            def _on_step(self) -> bool:
                for info in self.locals.get("infos", ()):
                    if "landing_value" in info:
                        self.values.append(float(info["landing_value"]))
                return True

            def _on_rollout_end(self) -> None:
                steps = int(self.model.num_timesteps)
                v = np.asarray(self.values)
                row = {
                    "steps": steps,
                    "episodes": int(v.size),
                    "mean": float(v.mean()) if v.size else float("nan"),
                    "ce": float(certainty_equivalent(v, problem.beta)) if v.size else float("nan"),
                    "cpu_seconds": base_cpu + time.process_time() - started,
                }
                state.curve.append(row)
                update(steps, f"mean v {row['mean']:.2f}  CE {row['ce']:.2f}")

        remaining = settings.steps - state.steps
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=Hooks(),
                reset_num_timesteps=not resume or state.steps == 0,
            )
    state.steps = int(model.num_timesteps)
    state.cpu_seconds = base_cpu + time.process_time() - started
    state.grids = [int(env.grid) for env in grids]
    out.parent.mkdir(parents=True, exist_ok=True)
    save(out)
    save(ckpt)
    return meta_of()
