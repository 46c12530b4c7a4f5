"""(h) Physical terrain: the paper's question on lunar DEMs (issue 10), with its claims.

The tables, the figure and the refinement's distance from model §2's white Gaussian noise are
:func:`touchdown.dem.report.physical_product`'s. The claims here are decided like every other
claim (:mod:`touchdown.experiments.report.claims`): paired differences on the same grids with
paired-bootstrap intervals, per (sensor, k) — a DEM terrain sets σ_noise per grid, so k and
the sensor are its regime — and "not tested: …" where rows are missing. The model's
invariant (every landing value at most the grid's oracle-exact value, model §6) is no claim
of the paper: it has its own small table (:func:`physical_invariants`), "not tested" where
the oracle values are absent.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from touchdown.experiments.report.base import Report, Rows
from touchdown.experiments.report.claims import (
    MARGIN,
    ClaimResult,
    Evidence,
    decide,
    difference,
    missing_policies,
    not_tested,
)

MEAN = "mean"
#: The paper's two best exploratory risk-averse heuristics (its headline).
RISK_AVERSE = ("entropic-max:explore", "cvar:explore:alpha=0.25")
BELIEF = "mcts-belief"
BLACKBOX = "mcts-blackbox"


def _paired(
    frame: pd.DataFrame,
    claim: str,
    pairs: Sequence[tuple[str, str, str, int, float]],
    beta: float,
    seed: int = 0,
) -> ClaimResult:
    """A claim resting on the paired differences (a − b, metric, expected sign, threshold) of
    ``pairs``.
    """
    needed = [p for a, b, *_ in pairs for p in (a, b)]
    missing = missing_policies(frame, needed, "here")
    if missing:
        return not_tested(claim, missing)
    evidence: list[Evidence] = [
        difference(frame, a, b, metric, beta, sign, threshold=threshold, seed=seed)
        for a, b, metric, sign, threshold in pairs
    ]
    return decide(claim, evidence)


def physical_claims(lunar: pd.DataFrame, beta: float, seed: int = 0) -> list[ClaimResult]:
    """The paper's claims and the sensing question on physical terrain, per (sensor, k)."""
    out: list[ClaimResult] = []
    for (terrain, sensor, k), frame in lunar.groupby(["terrain", "sensor", "k"], sort=True):
        tag = f"[{terrain}, {sensor}, k = {k:g}]"
        for policy in RISK_AVERSE:
            out.append(
                _paired(
                    frame,
                    f"{tag} {policy} beats Mean on P1 and CE",
                    [(policy, MEAN, "p1", 1, 0.0), (policy, MEAN, "ce", 1, 0.0)],
                    beta,
                    seed,
                )
            )
        out.append(
            _paired(
                frame,
                f"{tag} exploration hurts Mean's tail (Mean expl below Mean on P1)",
                [("mean:explore", MEAN, "p1", -1, 0.0)],
                beta,
                seed,
            )
        )
        out.append(
            _paired(
                frame,
                f"{tag} the best heuristic of the paper (Max σ expl) does at least as well as "
                f"the deployable search (mcts-belief) on CE (non-inferiority: Max σ expl − "
                f"mcts-belief > −{MARGIN:g})",
                [("entropic-max:explore", BELIEF, "ce", 1, -MARGIN)],
                beta,
                seed,
            )
        )
        out.append(
            _paired(
                frame,
                f"{tag} reading the truth pays: mcts-blackbox beats mcts-belief on CE",
                [(BLACKBOX, BELIEF, "ce", 1, 0.0)],
                beta,
                seed,
            )
        )
    return out


def physical_invariants(lunar: pd.DataFrame) -> pd.DataFrame:
    """Per (terrain, sensor, k): the model's bound v ≤ oracle-exact value (model §6), counted
    over the episodes that have an oracle value; "not tested" where none has.
    """
    out = []
    for (terrain, sensor, k), frame in lunar.groupby(["terrain", "sensor", "k"], sort=True):
        oracle = (
            frame["oracle_value"] if "oracle_value" in frame else pd.Series(np.nan, frame.index)
        )
        known = oracle.notna()
        over = frame["landing_value"][known] > oracle[known] + 1e-9
        if not known.any():
            verdict, numbers = "not tested: no oracle-exact values in the rows", ""
        else:
            verdict = "holds" if not over.any() else "does not hold"
            numbers = f"{int(over.sum())} of {int(known.sum())} episodes above it"
            if not known.all():
                numbers += f" ({int((~known).sum())} without an oracle value, not counted)"
        out.append(
            {
                "invariant": f"[{terrain}, {sensor}, k = {k:g}] every landing value is at most "
                "the grid's oracle-exact value",
                "numbers here": numbers,
                "verdict": verdict,
            }
        )
    return pd.DataFrame(out)


def physical_product(report: Report, rows: Rows) -> list[ClaimResult] | None:
    """(h): the section of :func:`touchdown.dem.report.physical_product` and its claims."""
    lunar = rows.all[(rows.all["terrain"] != "smooth") & (rows.all["role"] == "eval")]
    if lunar.empty:
        report.add("## (h) Physical terrain\n\nMissing: no physical-terrain rows were run.")
        return None
    from touchdown.dem.report import physical_product as section

    text = section(lunar, report.out, rows.params)
    report.add(text)
    invariants = physical_invariants(lunar)
    report.add(
        "Invariants of the model on these rows (not claims of the paper):\n\n"
        + report.table(invariants, "invariants_h")
    )
    return physical_claims(lunar, rows.beta, rows.seed)
