"""The ``paper-large`` preset, derived from ``paper`` (model §8; issue 9 item 5).

Every study of ``paper`` on the default terrain runs its closed-form heuristics (evaluation and
tuning studies alike) at :data:`HEURISTIC_GRIDS` grids per regime on the batched engine, and
its MCTS policies on the paper's grids, at most :data:`MCTS_GRIDS`. A study that mixes the two
(``sensing``) is split into its heuristic part, which keeps the name, and ``<name>-mcts``. A
calibration study keeps its tallies in a ``<name>-calibration`` copy on the paper's grids, so
that the calibration table is the ``paper`` preset's heuristics' (the batched engine counts
the tallies too, so the copy costs little; folding them into the 20,000-grid study would
only narrow that table's intervals). Studies on other terrains
(the lunar DEMs, about 40 ms per episode) and the ``timed`` studies (every decision timed alone
through ``run_episode``) keep the paper's grids. The studies ``paper`` takes from another preset
(its ``include`` key: product (i)'s ``deployable`` studies) are left out: their own preset and
``paper`` run them. Grids 0 … N − 1 of a seed
are drawn as model §2 says, so the first grids are the ``paper`` preset's.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # config loads this preset: the derivation needs only the two dataclasses
    from touchdown.experiments.config import Experiment, Study

#: The report products ``paper-large`` writes: the paper's (a)–(h) and the per-study section.
#: Products (i) and (j) stand on the ``deployable`` and ``learned`` studies, which this preset
#: leaves out; without the list the report would still compute product (i)'s bound, over the
#: ``sensing`` study's 20,000 gaussian grids (tests/test_large.py holds it equal to the
#: report's ``PAPER_PRODUCTS``).
PRODUCTS = ("a", "b", "c", "d", "lambda", "beta", "e", "f", "g", "h", "studies")
HEURISTIC_GRIDS = 20_000
MCTS_GRIDS = 1000
#: Grids per task (and shard) of the large heuristic studies.
HEURISTIC_BLOCK = 1000


def is_mcts(policy: str) -> bool:
    """Whether a policy key names an MCTS policy (model §6)."""
    return policy.startswith("mcts-")


def paper_large(paper: Experiment) -> Experiment:
    """``paper`` with its heuristic studies at 20,000 grids and its MCTS at ≤ 1000."""
    studies: list[Study] = []
    for study in paper.studies:
        if study.name in paper.included:
            continue  # another preset's studies (product (i), ``deployable``): not enlarged
        if getattr(study, "terrain", "smooth") != "smooth" or study.timed:
            studies.append(study)  # lunar terrain (≈ 40 ms per episode), decision timing
            continue
        heuristic = tuple(p for p in study.policies if not is_mcts(p.key))
        mcts = tuple(p for p in study.policies if is_mcts(p.key))
        if heuristic:
            studies.append(
                replace(
                    study,
                    policies=heuristic,
                    grids=HEURISTIC_GRIDS,
                    block=HEURISTIC_BLOCK,
                    calibration=False,
                )
            )
            if study.calibration:
                studies.append(replace(study, name=f"{study.name}-calibration", policies=heuristic))
        if mcts:
            grids = min(study.grids, MCTS_GRIDS)
            studies.append(
                replace(
                    study,
                    name=f"{study.name}-mcts" if heuristic else study.name,
                    policies=mcts,
                    grids=grids,
                    block=min(study.block, 50, grids),
                    calibration=False,
                )
            )
    return replace(
        paper,
        name="paper-large",
        products=PRODUCTS,
        studies=tuple(studies),
        included=(),
        description=(
            f"The paper preset with every heuristic study on the default terrain at "
            f"{HEURISTIC_GRIDS} grids per regime, MCTS policies on the paper's grids (at most "
            f"{MCTS_GRIDS}), calibration tallies and lunar-terrain studies on the paper's grids "
            "(tuning grids seed 1, evaluation grids seed 0)."
        ),
    )
