"""The ``paper-large`` preset, derived from ``paper`` (SPEC §8; issue 9 item 5).

Every study of ``paper`` whose policies are all closed-form heuristics (evaluation and
tuning alike) runs at :data:`HEURISTIC_GRIDS` grids per regime; MCTS policies run at
:data:`MCTS_GRIDS`. A study that mixes the two (the ``sensing`` study) is split into its
heuristic part, which keeps the name, and ``<name>-mcts``. Grids 0 … N − 1 of a study's
seed are drawn as SPEC §2 says, so the first 1000 grids are the ``paper`` preset's.
"""

from __future__ import annotations

from dataclasses import replace

from touchdown.experiments.config import Experiment, Study

HEURISTIC_GRIDS = 20_000
MCTS_GRIDS = 1000
#: Grids per task (and shard) of the large heuristic studies.
HEURISTIC_BLOCK = 1000


def is_mcts(policy: str) -> bool:
    """Whether a policy key names an MCTS policy (SPEC §6)."""
    return policy.startswith("mcts-")


def paper_large(paper: Experiment) -> Experiment:
    """``paper`` with its heuristic studies at 20,000 grids and its MCTS at 1000."""
    studies: list[Study] = []
    for study in paper.studies:
        heuristic = tuple(p for p in study.policies if not is_mcts(p.key))
        mcts = tuple(p for p in study.policies if is_mcts(p.key))
        if heuristic:
            studies.append(
                replace(
                    study,
                    policies=heuristic,
                    grids=HEURISTIC_GRIDS,
                    block=HEURISTIC_BLOCK,
                )
            )
        if mcts:
            name = f"{study.name}-mcts" if heuristic else study.name
            studies.append(
                replace(
                    study, name=name, policies=mcts, grids=MCTS_GRIDS, block=min(study.block, 50)
                )
            )
    return Experiment(
        name="paper-large",
        params=paper.params,
        studies=tuple(studies),
        description=(
            f"The paper preset with every heuristic study at {HEURISTIC_GRIDS} grids per "
            f"regime and every MCTS policy at {MCTS_GRIDS} (tuning grids seed 1, "
            "evaluation grids seed 0)."
        ),
    )
