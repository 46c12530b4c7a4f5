"""``touchdown tune``: CMA-ES (the ``cma`` package) over a score family of
:mod:`touchdown.learn.family` on tuning grids, the result the policy
``searched:path=score.json`` (issue 22).

The objective is the certainty equivalent CE_β of the landing values (model §7) of the
member on ``grids`` tuning grids of base seed 1 (model §8), every member on the same grids
(common random numbers), run by the batched engine. CMA-ES draws from its own stream seeded
by ``seed``; with the same seed, grids and budget the search, and so the file it writes, is
the same.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from touchdown.engine import Block, batch_spec, run_batch
from touchdown.errors import TouchdownError
from touchdown.learn.family import FAMILIES, Member
from touchdown.learn.grids import TUNING_SEED
from touchdown.learn.training import DEFAULT_PROBLEM
from touchdown.metrics import certainty_equivalent
from touchdown.params import Params
from touchdown.planners import OneStepPlanner, Policy
from touchdown.policies import PolicySpec, spec_params
from touchdown.terrain import Terrain, make_terrain

#: What a score file says it is.
FORMAT = "touchdown-searched-score/1"


@dataclass(frozen=True)
class TuneSettings:
    """What ``touchdown tune`` is asked to do.

    Attributes:
        family: A name of :data:`touchdown.learn.family.FAMILIES`.
        grids: Tuning grids each member is scored on.
        generations: CMA-ES iterations.
        popsize: Members per generation.
        seed: CMA-ES's seed.

    """

    family: str = "linear"
    grids: int = 1000
    generations: int = 30
    popsize: int = 8
    seed: int = 1


def evaluate(member: Member, block: Block) -> float:
    """CE_β of the member's landing values on the block (model §7, the metric's β)."""
    plan = batch_spec(member.spec, member.params)
    assert plan is not None, "a family member is a built-in planner the engine runs"
    return float(certainty_equivalent(run_batch(plan, block).landing_value, member.params.beta))


def tune(
    out: str | Path,
    settings: TuneSettings,
    params: Params | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> dict[str, Any]:
    """Search the family's weights, write the score file ``out`` and return its contents."""
    try:
        import cma
    except ImportError:
        raise TouchdownError(
            "touchdown tune needs the cma package: pip install -e '.[rl]' (or pip install cma)"
        ) from None
    if settings.family not in FAMILIES:
        raise TouchdownError(
            f"unknown score family {settings.family!r} (known: {', '.join(FAMILIES)})"
        )
    family = FAMILIES[settings.family]
    params = params or Params(**DEFAULT_PROBLEM)
    started = time.process_time()
    block = Block.of([make_terrain(params, TUNING_SEED, g) for g in range(settings.grids)])
    history: list[dict[str, float]] = []
    es = cma.CMAEvolutionStrategy(
        list(family.x0),
        family.sigma0,
        {
            "seed": settings.seed + 1,
            "popsize": settings.popsize,
            "verbose": -9,
            "bounds": [[-6.0] * len(family.x0), [3.0] * len(family.x0)],
        },
    )  # fmt: skip  (cma's seed 0 means "from the clock": hence seed + 1)
    best_x, best_ce = list(family.x0), evaluate(family.member(family.x0, params), block)
    for generation in range(settings.generations):
        xs = es.ask()
        values = [evaluate(family.member(x, params), block) for x in xs]
        es.tell(xs, [-v for v in values])
        k = int(np.argmax(values))
        if values[k] > best_ce:
            best_x, best_ce = list(map(float, xs[k])), values[k]
        history.append(
            {"generation": generation, "best_ce": best_ce, "mean_ce": float(np.mean(values))}
        )
        if progress is not None:
            progress(generation + 1, best_ce)
    member = family.member(best_x, params)
    result = {
        "format": FORMAT,
        "family": settings.family,
        "weights": member.weights,
        "x": best_x,
        "tuning_ce": best_ce,
        "settings": asdict(settings),
        "params": params.to_dict(),
        "tuning_seed": TUNING_SEED,
        "episodes": settings.grids * (1 + settings.generations * settings.popsize),
        "cpu_seconds": time.process_time() - started,
        "history": history,
    }
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps(result, indent=1) + "\n")
    return result


def read_score(path: str | Path) -> dict[str, Any]:
    """A score file written by :func:`tune`; one clear line if it is missing or not one."""
    path = Path(path)
    if not path.is_file():
        raise TouchdownError(f"score file {str(path)!r} does not exist")
    try:
        raw = json.loads(path.read_text())
    except ValueError as exc:
        raise TouchdownError(f"score file {str(path)!r} is not JSON ({exc})") from None
    if (
        not isinstance(raw, dict)
        or raw.get("format") != FORMAT
        or raw.get("family") not in FAMILIES
    ):
        raise TouchdownError(f"{str(path)!r} is not a score file written by touchdown tune")
    return raw


def searched_member(path: str | Path, params: Params) -> Member:
    """The family member a score file holds, in the problem ``params``."""
    raw = read_score(path)
    x = raw.get("x")
    if not isinstance(x, list) or not all(
        isinstance(v, (int, float)) and math.isfinite(v) for v in x
    ):
        raise TouchdownError(f"score file {str(path)!r} has no valid weights 'x'")
    return FAMILIES[raw["family"]].member(x, params)


def build_searched(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Build ``searched:path=FILE``: the exploratory one-step planner with the searched weights."""
    path = str(spec.option("path"))
    if not path:
        raise TouchdownError("policy 'searched' needs the score file: searched:path=score.json")
    member = searched_member(path, params)
    return OneStepPlanner(
        spec_params(member.spec, member.params), score=member.spec.name, explore=member.spec.explore
    )


__all__ = ["TuneSettings", "build_searched", "read_score", "searched_member", "tune"]
