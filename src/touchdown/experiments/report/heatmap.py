"""(e) Heat maps over k × σ_noise, and the claims that range over regimes (model §8)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from touchdown.experiments.report.base import (
    HEADLINE,
    MEAN_POLICIES,
    PAPER_HEURISTICS,
    Report,
    Rows,
    metrics,
    regime,
    regime_text,
    regimes,
)
from touchdown.experiments.report.claims import (
    ClaimResult,
    across_regimes,
    decide,
    difference,
    not_tested,
)
from touchdown.policies import PolicySpec


def regime_grid(evals: pd.DataFrame, beta: float) -> pd.DataFrame:
    """Mean, P1, CE of every (k, σ_noise, policy) in the evaluation rows."""
    out = []
    for (k, sigma, policy), group in evals.groupby(["k", "sigma_noise", "policy"], sort=False):
        mean, tail, ce = metrics(group["landing_value"].to_numpy(), beta)
        out.append(
            {
                "k": k,
                "sigma_noise": sigma,
                "policy": policy,
                "label": group["label"].iloc[0],
                "mean": mean,
                "P1": tail,
                "CE": ce,
            }
        )
    return pd.DataFrame(out)


def heatmap_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """(e) The whole k × σ_noise grid as heat maps."""
    grid = regime_grid(rows.evals, rows.beta)
    if grid.empty or grid["k"].nunique() < 2 or grid["sigma_noise"].nunique() < 2:
        report.add("## (e) Heat maps over k × σ_noise\n\nMissing: fewer than 2×2 regimes.")
        return []
    ks = sorted(grid["k"].unique())
    sigmas = sorted(grid["sigma_noise"].unique())
    heuristics = [p for p in PAPER_HEURISTICS if p in set(grid["policy"])]
    risk_averse = [p for p in heuristics if p not in MEAN_POLICIES]
    present = set(grid["policy"])
    if not risk_averse or "mean" not in present or "oracle-exact" not in present:
        report.add(
            "## (e) Heat maps over k × σ_noise\n\nMissing: needs `mean`, `oracle-exact` and at "
            "least one of the paper's risk-averse heuristics in every regime."
        )
        return []
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), sharex=True, sharey=True)
    gaps = {}
    for policy in heuristics:
        sub = grid[grid["policy"] == policy].pivot(index="k", columns="sigma_noise", values="CE")
        exact = grid[grid["policy"] == "oracle-exact"].pivot(
            index="k", columns="sigma_noise", values="CE"
        )
        gaps[policy] = (exact - sub).reindex(index=ks, columns=sigmas)
    vmax = max(float(np.nanmax(g.to_numpy())) for g in gaps.values())
    image = None
    for ax, policy in zip(axes.flat, heuristics, strict=False):
        data = gaps[policy].to_numpy()
        image = ax.imshow(data, origin="lower", cmap="magma_r", vmin=0, vmax=vmax, aspect="auto")
        for (r, c), value in np.ndenumerate(data):
            ax.text(
                c,
                r,
                f"{value:.2f}",
                ha="center",
                va="center",
                fontsize=7,
                color="white" if value > 0.6 * vmax else "black",
            )
        ax.set_title(PolicySpec.parse(policy).label)
        ax.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
        ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
    for ax in axes[-1]:
        ax.set_xlabel("σ_noise")
    for ax in axes[:, 0]:
        ax.set_ylabel("k")
    if image is not None:
        fig.colorbar(image, ax=axes, label="CE gap to oracle-exact (lower is better)")
    fig.suptitle("CE gap to the exact optimum, per heuristic, over every (k, σ_noise)")
    gap_image = report.figure(fig, "heatmap_ce_gap")

    mean_rows = grid[grid["policy"] == "mean"].set_index(["k", "sigma_noise"])
    risk = grid[grid["policy"].isin(risk_averse)]
    best = risk.loc[risk.groupby(["k", "sigma_noise"])["CE"].idxmax()].set_index(
        ["k", "sigma_noise"]
    )
    gain = pd.DataFrame(
        {
            "CE gain": best["CE"] - mean_rows["CE"],
            "P1 gain": best["P1"] - mean_rows["P1"],
            "mean gain": best["mean"] - mean_rows["mean"],
            "best": best["label"],
        }
    ).reset_index()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, metric in zip(axes, ("CE gain", "P1 gain", "mean gain"), strict=True):
        pivot = gain.pivot(index="k", columns="sigma_noise", values=metric).reindex(
            index=ks, columns=sigmas
        )
        data = pivot.to_numpy(dtype=float)
        lim = float(np.nanmax(np.abs(data))) or 1.0
        im = ax.imshow(data, origin="lower", cmap="RdBu", vmin=-lim, vmax=lim, aspect="auto")
        for (r, c), value in np.ndenumerate(data):
            ax.text(c, r, f"{value:+.2f}", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
        ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
        ax.set_xlabel("σ_noise")
        ax.set_ylabel("k")
        ax.set_title(f"{metric}: best risk-averse (by CE) − Mean")
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle("Where risk-averse scoring helps: blue = better than greedy Mean")
    fig.tight_layout()
    gain_image = report.figure(fig, "heatmap_gain")
    report.add(
        "## (e) Heat maps over k × σ_noise\n\n"
        + gain_image
        + "\n\n"
        + gap_image
        + "\n\n"
        + report.table(gain, "regime_gain")
        + "\n\nEvery regime and policy:\n\n"
        + report.table(grid.drop(columns=["policy"]), "regime_grid")
    )
    return []


def claim_max_beats_cell_everywhere(rows: Rows) -> ClaimResult:
    """Max σ beats C-wise σ on CE, greedy and exploratory, in every regime with both."""
    text = "Max σ consistently outperforms C-wise σ (CE, greedy and exploratory, every regime)"
    pairs = (("entropic-max", "entropic-cell"), ("entropic-max:explore", "entropic-cell:explore"))
    evidence = []
    for k, sigma in regimes(rows.evals) if not rows.evals.empty else []:
        frame = regime(rows.evals, k, sigma)
        present = set(frame["policy"])
        for a, b in pairs:
            if a in present and b in present:
                what = f"{regime_text(k, sigma)} {PolicySpec.parse(a).label} − C-wise CE"
                evidence.append(difference(frame, a, b, "ce", rows.beta, what=what))
    if len(evidence) < 2:
        return not_tested(text, "Max σ and C-wise σ together in fewer than two (regime, mode)")
    result = decide(text, evidence)
    states = [e.state for e in evidence]
    summary = (
        f"Max σ ahead in {states.count('holds')}, behind in {states.count('fails')}, unresolved "
        f"in {states.count('unresolved')} of {len(evidence)} (regime, mode) pairs"
    )
    return type(result)(result.claim, f"{summary}; {result.numbers}", result.verdict)


def claim_gain_largest_headline(rows: Rows) -> ClaimResult:
    """The CE gain of the best risk-averse heuristic over Mean is largest at (15, 5)."""
    text = (
        "Risk-averse gains over Mean are largest when refinement is late and unresolved detail "
        f"large (the CE gain of the best risk-averse heuristic over Mean is largest at "
        f"{regime_text(*HEADLINE)})"
    )
    grid = regime_grid(rows.evals, rows.beta)
    risk = [p for p in PAPER_HEURISTICS if p not in MEAN_POLICIES]
    if grid.empty:
        return not_tested(text, "no evaluation rows")
    best: dict[tuple[float, float], str] = {}
    for (k, sigma), group in grid.groupby(["k", "sigma_noise"]):
        candidates = group[group["policy"].isin(risk)]
        if "mean" in set(group["policy"]) and not candidates.empty:
            best[(float(k), float(sigma))] = str(
                candidates.loc[candidates["CE"].idxmax(), "policy"]
            )
    if HEADLINE not in best or len(best) < 2:
        return not_tested(
            text,
            f"needs Mean and a risk-averse heuristic at {regime_text(*HEADLINE)} and in "
            "another regime",
        )
    evidence = []
    for other, policy in best.items():
        if other == HEADLINE:
            continue
        terms = [
            (1.0, *HEADLINE, best[HEADLINE]),
            (-1.0, *HEADLINE, "mean"),
            (-1.0, *other, policy),
            (1.0, *other, "mean"),
        ]
        item = across_regimes(
            rows.evals,
            terms,
            "ce",
            rows.beta,
            what=f"gain {regime_text(*HEADLINE)} − gain {regime_text(*other)}",
        )
        if item is not None:
            evidence.append(item)
    return decide(text, evidence)


CLAIMS = (claim_max_beats_cell_everywhere, claim_gain_largest_headline)
