"""(h) Physical terrain: the paper's question on lunar DEMs (issue 10), with its claims.

The tables, the figure and the refinement's distance from model §2's white Gaussian noise are
:func:`touchdown.dem.report.physical_product`'s. The claims here are decided like every other
claim (:mod:`touchdown.experiments.report.claims`): paired differences on the same grids with
paired-bootstrap intervals, per (sensor, k) — a DEM terrain sets σ_noise per grid, so k and
the sensor are its regime — and "not tested: …" where rows are missing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pandas as pd

from touchdown.experiments.report.base import Report, Rows
from touchdown.experiments.report.claims import (
    ClaimResult,
    Evidence,
    decide,
    difference,
    missing_policies,
    not_tested,
)
from touchdown.params import Params

MEAN = "mean"
#: The paper's two best exploratory risk-averse heuristics (its headline).
RISK_AVERSE = ("entropic-max:explore", "cvar:explore:alpha=0.25")
BELIEF = "mcts-belief"
BLACKBOX = "mcts-blackbox"


def _params(manifest: dict[str, Any]) -> Params:
    raw = dict(manifest.get("params", {}))
    if raw.get("start") is not None:
        raw["start"] = tuple(raw["start"])
    return Params(**raw)


def _paired(
    frame: pd.DataFrame,
    claim: str,
    pairs: Sequence[tuple[str, str, str, int]],
    beta: float,
) -> ClaimResult:
    """A claim resting on the paired differences (a − b, metric, expected sign) of ``pairs``."""
    needed = [p for a, b, _, _ in pairs for p in (a, b)]
    missing = missing_policies(frame, needed, "here")
    if missing:
        return not_tested(claim, missing)
    evidence: list[Evidence] = [
        difference(frame, a, b, metric, beta, sign) for a, b, metric, sign in pairs
    ]
    return decide(claim, evidence)


def physical_claims(lunar: pd.DataFrame, beta: float) -> list[ClaimResult]:
    """The paper's claims and the sensing question on physical terrain, per (sensor, k)."""
    out: list[ClaimResult] = []
    for (terrain, sensor, k), frame in lunar.groupby(["terrain", "sensor", "k"], sort=True):
        tag = f"[{terrain}, {sensor}, k = {k:g}]"
        for policy in RISK_AVERSE:
            out.append(
                _paired(
                    frame,
                    f"{tag} {policy} beats Mean on P1 and CE",
                    [(policy, MEAN, "p1", 1), (policy, MEAN, "ce", 1)],
                    beta,
                )
            )
        out.append(
            _paired(
                frame,
                f"{tag} exploration hurts Mean's tail (Mean expl below Mean on P1)",
                [("mean:explore", MEAN, "p1", -1)],
                beta,
            )
        )
        out.append(
            _paired(
                frame,
                f"{tag} the best heuristic of the paper (Max σ expl) does at least as well as "
                "the deployable search (mcts-belief) on CE",
                [("entropic-max:explore", BELIEF, "ce", 1)],
                beta,
            )
        )
        out.append(
            _paired(
                frame,
                f"{tag} reading the truth pays: mcts-blackbox beats mcts-belief on CE",
                [(BLACKBOX, BELIEF, "ce", 1)],
                beta,
            )
        )
        over = frame["landing_value"] > frame["oracle_value"] + 1e-9
        out.append(
            ClaimResult(
                f"{tag} every landing value is at most the grid's oracle-exact value",
                f"{int(over.sum())} of {len(frame)} episodes above it",
                "holds" if not over.any() else "does not hold",
            )
        )
    return out


def physical_product(report: Report, rows: Rows) -> list[ClaimResult] | None:
    """(h): the section of :func:`touchdown.dem.report.physical_product` and its claims."""
    lunar = rows.all[(rows.all["terrain"] != "smooth") & (rows.all["role"] == "eval")]
    if lunar.empty:
        report.add("## (h) Physical terrain\n\nMissing: no physical-terrain rows were run.")
        return None
    from touchdown.dem.report import physical_product as section

    text = section(lunar, report.out, _params(rows.manifest))
    report.add(text)
    return physical_claims(lunar, rows.beta)
