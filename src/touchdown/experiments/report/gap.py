"""(c) The gap to the high-information references, beside the paper's, and its claims (model §8)."""

from __future__ import annotations

import math

import pandas as pd

from touchdown.experiments.report import paper_tables
from touchdown.experiments.report.base import (
    GAP_REGIMES,
    HEADLINE,
    Report,
    Rows,
    is_reference,
    label,
    per_policy,
    regime,
    regime_text,
    regimes,
)
from touchdown.experiments.report.claims import (
    ClaimResult,
    Evidence,
    across_regimes,
    decide,
    not_tested,
)
from touchdown.experiments.report.picks import tuned_pick

#: Reference policy → its column name in the gap table.
REFERENCES = (("mcts-oracle", "Oracle"), ("mcts-blackbox", "Blackbox"), ("oracle-exact", "Exact"))
_METRICS = ("mean", "P1", "CE")
#: What a gap claim's note says about the policy each gap is measured from.
PICK_NOTE = "each regime's best lander policy picked by CE on its tuning grids"


def gap_regimes(evals: pd.DataFrame) -> list[tuple[float, float]]:
    """Regimes with gap rows: wherever an MCTS reference ran; if none did anywhere, wherever
    ``oracle-exact`` ran.
    """
    if evals.empty:
        return []
    mcts_refs = evals[evals["policy"].isin(["mcts-oracle", "mcts-blackbox"])]
    if not mcts_refs.empty:
        return regimes(mcts_refs)
    return regimes(evals[evals["policy"] == "oracle-exact"])


def lander_candidates(frame: pd.DataFrame) -> list[str]:
    """The policies of ``frame`` a gap is measured from (model §8 (c)): any policy of the
    lander — heuristic or MCTS on its own belief — but no high-information reference and no
    diagnostic such as ``decode``, among the policies run on every grid of ``frame``.
    """
    # only policies run on every grid of the regime: a CE over a subsample (a study run on
    # fewer grids) is not comparable with the others'
    grids = frame.groupby("policy")["grid"].nunique()
    full = grids[grids == grids.max()].index
    return [p for p in full if not is_reference(p) and not p.startswith("decode")]


def best_candidate(frame: pd.DataFrame, beta: float) -> str | None:
    """The lander candidate with the highest CE in ``frame`` (the grids it is then measured
    on: the gap table's fallback where a regime has no tuning rows).
    """
    candidates = lander_candidates(frame)
    if not candidates:
        return None
    stats = per_policy(frame[frame["policy"].isin(candidates)], beta)
    return max(candidates, key=lambda p: stats[p][2])


def gap_pick(rows: Rows, k: float, sigma: float) -> str:
    """The lander candidate of regime (k, σ) with the best CE on that regime's tuning grids
    (model §8: picked there, measured on the evaluation grids); "" without tuning rows of any.
    """
    candidates = lander_candidates(regime(rows.evals, k, sigma))
    return tuned_pick(rows, candidates, 2, (k, sigma))[0] if candidates else ""


def gap_rows(rows: Rows) -> pd.DataFrame:
    """(c) per regime: the best lander policy by CE (picked on the regime's tuning grids, or on
    its evaluation grids where it has none, as ``picked_on`` says) and its gaps to the
    references.
    """
    out = []
    for k, sigma in gap_regimes(rows.evals):
        frame = regime(rows.evals, k, sigma)
        best, where = gap_pick(rows, k, sigma), "tuning"
        if not best:
            best, where = best_candidate(frame, rows.beta) or "", "evaluation"
        if not best:
            continue
        stats = per_policy(frame, rows.beta)
        row: dict[str, object] = {
            "k": k, "sigma_noise": sigma, "best_by_CE": label(best), "picked_on": where,
        }  # fmt: skip
        for ref, name in REFERENCES:
            for n, metric in enumerate(_METRICS):
                row[f"{name} {metric}"] = (
                    stats[ref][n] - stats[best][n] if ref in stats else math.nan
                )
        out.append(row)
    return pd.DataFrame(out)


def gap_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """(c) The gap table and the paper's gap table beside it."""
    table = gap_rows(rows)
    heading = f"## (c) Gap to high-information references (sensor `{rows.sensor}`)"
    if table.empty:
        report.add(f"{heading}\n\nMissing: no regime with a reference policy and a candidate.")
        return []
    text = (
        f"{heading}\n\n"
        "Per regime, the non-reference policy (a heuristic or an MCTS on the lander's own "
        "belief, run on every grid of the regime) with the highest CE — picked on the regime's "
        "tuning grids (base seed 1) where it has them (`picked_on`), else on the evaluation "
        "grids — and (reference − best) on the evaluation grids for mean, P1 and CE; smaller "
        "is closer. `Exact` is `oracle-exact`, the true upper bound. "
        "NaN means that reference was not run in that regime.\n\n" + report.table(table, "gap")
    )
    versus = paper_versus(table)
    if not versus.empty:
        text += (
            "\n\nBeside the paper's Table `tab:gap_to_upperbounds` (here − paper; the paper's "
            "best may be another policy):\n\n" + report.table(versus, "gap_vs_paper")
        )
    report.add(text)
    return []


def paper_versus(table: pd.DataFrame) -> pd.DataFrame:
    """The paper's gaps, the ones measured here, and here − paper, per regime both have."""
    paper = paper_tables.gap()
    merged = paper.merge(table, on=["k", "sigma_noise"], how="inner", suffixes=(" paper", ""))
    if merged.empty:
        return merged
    out = pd.DataFrame(
        {
            "k": merged["k"],
            "sigma_noise": merged["sigma_noise"],
            "paper best": merged["paper best"].map(label),
            "best here": merged["best_by_CE"],
        }
    )
    for ref in ("Oracle", "Blackbox"):
        for metric in _METRICS:
            col = f"{ref} {metric}"
            out[f"{col} paper"] = merged[f"{col} paper"]
            out[f"{col} here"] = merged[col]
            out[f"{col} Δ"] = merged[col] - merged[f"{col} paper"]
    return out


def _gap_terms(
    rows: Rows, k: float, sigma: float, weight: float, ref: str = "mcts-oracle"
) -> list[tuple[float, float, float, str]] | None:
    """weight·(ref − best) in one regime, as terms of :func:`across_regimes`."""
    frame = regime(rows.evals, k, sigma)
    if frame.empty or ref not in set(frame["policy"]):
        return None
    best = gap_pick(rows, k, sigma)
    if not best:
        return None
    return [(weight, k, sigma, ref), (-weight, k, sigma, best)]


def _growth(rows: Rows, pairs: list[tuple[tuple[float, float], tuple[float, float]]],
            metric: str) -> tuple[list[Evidence], list[str]]:  # fmt: skip
    """Evidence that gap(high) − gap(low) > 0 for each (low, high) pair, and what is missing."""
    evidence: list[Evidence] = []
    missing: list[str] = []
    for low, high in pairs:
        lo_terms = _gap_terms(rows, *low, -1.0)
        hi_terms = _gap_terms(rows, *high, 1.0)
        if lo_terms is None or hi_terms is None:
            gone = [r for r, t in ((low, lo_terms), (high, hi_terms)) if t is None]
            missing.extend(regime_text(*r) for r in gone)
            continue
        item = across_regimes(
            rows.evals,
            [*hi_terms, *lo_terms],
            metric,
            rows.beta,
            what=f"gap {regime_text(*high)} − gap {regime_text(*low)} {metric.upper()}",
            seed=rows.seed,
        )
        if item is None:
            missing.extend([regime_text(*low), regime_text(*high)])
        else:
            evidence.append(item)
    return evidence, missing


def _missing(text: str, missing: list[str]) -> ClaimResult:
    where = ", ".join(m.removeprefix("(k, σ) = ") for m in dict.fromkeys(missing))
    return not_tested(
        text,
        f"no rows of mcts-oracle with a candidate picked on tuning grids at (k, σ) = {where}",
    )


def claim_gap_grows_with_k(rows: Rows) -> ClaimResult:
    """At each σ of the gap table, the CE gap to MCTS Oracle at k = 15 exceeds that at k = 0."""
    text = "The gap to MCTS Oracle grows with k at fixed σ (CE, k = 0 → 15)"
    pairs = [((0.0, s), (15.0, s)) for s in (0.5, 2.0, 5.0)]
    evidence, missing = _growth(rows, pairs, "ce")
    if missing:
        return _missing(text, missing)
    return decide(text, evidence, note=PICK_NOTE)


def claim_gap_grows_with_sigma(rows: Rows) -> ClaimResult:
    """At each k of the gap table, the CE gap at σ = 5 exceeds that at σ = 0.5."""
    text = "The gap to MCTS Oracle grows with σ_noise at fixed k (CE, σ = 0.5 → 5)"
    pairs = [((k, 0.5), (k, 5.0)) for k in (0.0, 4.0, 15.0)]
    evidence, missing = _growth(rows, pairs, "ce")
    if missing:
        return _missing(text, missing)
    return decide(text, evidence, note=PICK_NOTE)


def claim_largest_gap_headline(rows: Rows) -> ClaimResult:
    """The P1 gap to MCTS Oracle at (15, 5) exceeds that of every other gap regime."""
    text = f"The largest gap (P1, to MCTS Oracle) is at {regime_text(*HEADLINE)}"
    others = [r for r in GAP_REGIMES if r != HEADLINE]
    evidence, missing = _growth(rows, [(r, HEADLINE) for r in others], "p1")
    if missing:
        return _missing(text, missing)
    return decide(text, evidence, note=PICK_NOTE)


CLAIMS = (claim_gap_grows_with_k, claim_gap_grows_with_sigma, claim_largest_gap_headline)
