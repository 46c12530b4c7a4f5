"""(f) The claims table: every claim a product declares, decided by paired intervals (model §8).

A claim compares two policies (or groups of them) on the same grids. Its evidence is one or
more paired differences, each with a paired-bootstrap 95 % interval (grids resampled,
:mod:`touchdown.paired`) and the sign the claim expects. The verdict rule, the same for
every claim:

* a piece of evidence **holds** when its interval lies wholly on the expected side of the
  threshold (0 unless the claim names one), **fails** when it lies wholly on the other side,
  and is **unresolved** otherwise;
* the claim **holds** when every piece holds, **does not hold** when any piece fails, and
  is **not resolved at N grids** otherwise (N the fewest grids behind any piece);
* a claim whose rows are absent is **not tested: <what is missing>**, never "holds".
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from touchdown.experiments.report.base import CLAIM_BOOT, Report, Rows, aligned, label, regime
from touchdown.paired import Contrast, linear_contrast

HOLDS = "holds"
FAILS = "does not hold"


@dataclass(frozen=True)
class Evidence:
    """One paired difference a claim rests on.

    Attributes:
        what: What is compared, e.g. ``Max σ expl − Mean, CE``.
        contrast: The difference with its interval.
        sign: +1 if the claim expects it above ``threshold``, −1 if below.
        threshold: The value the claim compares with (0 for "better than").

    """

    what: str
    contrast: Contrast
    sign: int = 1
    threshold: float = 0.0

    @property
    def state(self) -> str:
        """``holds``, ``fails`` or ``unresolved`` (module docstring)."""
        lo = self.contrast.lo - self.threshold
        hi = self.contrast.hi - self.threshold
        if (self.sign > 0 and lo > 0) or (self.sign < 0 and hi < 0):
            return "holds"
        if (self.sign > 0 and hi < 0) or (self.sign < 0 and lo > 0):
            return "fails"
        return "unresolved"

    def text(self, digits: int = 2) -> str:
        """``what +0.52 [+0.31, +0.74]``."""
        c = self.contrast
        return f"{self.what} {c.value:+.{digits}f} [{c.lo:+.{digits}f}, {c.hi:+.{digits}f}]"


@dataclass(frozen=True)
class ClaimResult:
    """A claim, the numbers that test it here, and its verdict."""

    claim: str
    numbers: str
    verdict: str

    def to_dict(self) -> dict[str, str]:
        """A row of the claims table."""
        return {"claim": self.claim, "numbers here": self.numbers, "verdict": self.verdict}


def decide(
    claim: str, evidence: Sequence[Evidence], note: str = "", any_of: bool = False
) -> ClaimResult:
    """The verdict of ``claim`` from its evidence (module docstring). With ``any_of`` the
    claim needs only one piece: it holds when any piece holds and fails when every piece
    fails.
    """
    if not evidence:
        return not_tested(claim, "no paired evidence")
    states = [e.state for e in evidence]
    if any_of and "holds" in states:
        verdict = HOLDS
    elif any_of and all(s == "fails" for s in states):
        verdict = FAILS
    elif not any_of and "fails" in states:
        verdict = FAILS
    elif all(s == "holds" for s in states):
        verdict = HOLDS
    else:
        verdict = f"not resolved at {min(e.contrast.n for e in evidence)} grids"
    numbers = "; ".join(e.text() for e in evidence)
    return ClaimResult(claim, f"{note}{'; ' if note else ''}{numbers}", verdict)


def not_tested(claim: str, missing: str) -> ClaimResult:
    """A claim whose rows are absent."""
    return ClaimResult(claim, "", f"not tested: {missing}")


#: A claim is a function of the stored rows (it says itself which rows it needs).
Claim = Callable[[Rows], ClaimResult]


def evaluate(claims: Sequence[Claim], rows: Rows) -> list[ClaimResult]:
    """Every claim on ``rows``."""
    return [claim(rows) for claim in claims]


def claims_product(report: Report, results: Sequence[ClaimResult], rows: Rows) -> pd.DataFrame:
    """(f) The claims table."""
    table = pd.DataFrame([r.to_dict() for r in results])
    report.add(
        f"## (f) Claims of the paper, tested here (sensor `{rows.sensor}`)\n\n"
        "Each claim is decided by paired differences on the same grids, each with a "
        "paired-bootstrap 95 % interval (grids resampled): it holds where every interval "
        "lies on the claimed side, does not hold where one lies on the other side, and is "
        "not resolved otherwise; a claim without its rows is not tested. Numbers are "
        "differences `value [low, high]`. Defaults are the model's (docs/model.md); none "
        "was changed to make a claim hold.\n\n" + report.table(table, "claims")
    )
    return table


METRIC_NAMES = {"mean": "mean", "p1": "P1", "ce": "CE"}


def missing_policies(frame: pd.DataFrame, policies: Sequence[str], where: str) -> str | None:
    """What is missing for a claim on ``policies`` in ``frame`` (``where`` names the rows),
    or None when every policy has rows.
    """
    if frame.empty:
        return f"no rows {where}"
    present = set(frame["policy"])
    absent = [p for p in dict.fromkeys(policies) if p not in present]
    if absent:
        return f"no rows of {', '.join(absent)} {where}"
    return None


def difference(
    frame: pd.DataFrame,
    a: str,
    b: str,
    metric: str,
    beta: float,
    sign: int = 1,
    what: str | None = None,
) -> Evidence:
    """metric(a) − metric(b) on the grids both ran, with its paired interval."""
    values = aligned(frame, [a, b])
    if len(values) == 0:
        raise ValueError(f"no common grids of {a} and {b}")
    contrast = linear_contrast(values, [1.0, -1.0], metric, beta, n_boot=CLAIM_BOOT)
    name = what or f"{label(a)} − {label(b)} {METRIC_NAMES[metric]}"
    return Evidence(name, contrast, sign)


def across_regimes(
    frame: pd.DataFrame,
    terms: Sequence[tuple[float, float, float, str]],
    metric: str,
    beta: float,
    what: str,
    sign: int = 1,
) -> Evidence | None:
    """Σ weight·metric(policy in regime) over ``terms`` = (weight, k, σ, policy), on grid
    numbers every term ran (the same base seed), with a paired interval; None without rows.
    """
    columns = []
    for _, k, sigma, policy in terms:
        sub = regime(frame, k, sigma)
        sub = sub[sub["policy"] == policy]
        keys = [c for c in ("seed", "sensor", "terrain", "grid") if c in sub]
        columns.append(sub.set_index(keys)["landing_value"].rename(f"{k}|{sigma}|{policy}"))
    if any(c.empty for c in columns):
        return None
    table = pd.concat(columns, axis=1, join="inner")
    table = table.loc[:, ~table.columns.duplicated()]
    if table.empty:
        return None
    index = {name: n for n, name in enumerate(table.columns)}
    weights = np.zeros(len(index))
    for (weight, *_), column in zip(terms, columns, strict=True):
        weights[index[str(column.name)]] += weight
    contrast = linear_contrast(
        table.to_numpy(dtype=np.float64), weights, metric, beta, n_boot=CLAIM_BOOT
    )
    return Evidence(what, contrast, sign)
