"""Picks on tuning grids (model §8): a claim about "the best heuristic" or "the best α" picks
it on the tuning grids (base seed 1) of the regime in question and tests it on the evaluation
grids, never on the grids it was picked on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from touchdown.experiments.report.base import (
    HEADLINE,
    Rows,
    aligned,
    label,
    metrics,
    regime_text,
    seeds_text,
)
from touchdown.experiments.report.claims import as_evaluated

#: Summary statistics a pick can maximise, by index of :func:`metrics`.
STAT_NAMES = ("mean", "P1", "CE")


def tuned_pick(
    rows: Rows, candidates: Sequence[str], stat: int, where: tuple[float, float] = HEADLINE
) -> tuple[str, str]:
    """The candidate (an evaluated policy key) with the best summary ``stat`` (0 mean, 1 P1,
    2 CE) on the tuning grids of regime ``where`` (k, σ_noise) — where the tuning studies ran
    it under any equivalent key — over the tuning grids every candidate with tuning rows ran;
    and a note saying so. ("", what is missing) without tuning rows of any candidate.
    """
    at = f"at {regime_text(*where)}"
    tuning = rows.regime(*where, tuning=True)
    if tuning.empty:
        return "", f"no tuning rows {at} to pick from"
    mapped = as_evaluated(tuning, candidates, rows.params)
    have = [c for c in candidates if c in set(mapped["policy"])]
    values = aligned(mapped, have) if have else np.empty((0, 0))
    if len(values) == 0:
        return "", f"no tuning rows of {', '.join(candidates)} {at} to pick from"
    scores = [metrics(values[:, j], rows.beta)[stat] for j in range(len(have))]
    best = have[int(np.argmax(scores))]
    note = (
        f"picked by {STAT_NAMES[stat]} on {len(values)} tuning grids ({seeds_text(mapped)}) "
        f"among {', '.join(label(c) for c in have)}: {label(best)}; tested on the evaluation "
        "grids"
    )
    return best, note
