"""(e) Heat maps over k × σ_noise, and the claims that range over regimes (model §8)."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Patch, Rectangle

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
    piece_states,
)
from touchdown.experiments.report.picks import tuned_pick
from touchdown.metrics import METRICS, hazard_threshold
from touchdown.policies import PolicySpec


def regime_grid(evals: pd.DataFrame, beta: float) -> pd.DataFrame:
    """Mean, P1, CE and every other registered metric (hazard rate, …) of every
    (k, σ_noise, policy) in the evaluation rows.
    """
    out = []
    extra = [m for m in METRICS.values() if m.name not in ("mean", "p1", "ce")]
    for (k, sigma, policy), group in evals.groupby(["k", "sigma_noise", "policy"], sort=False):
        values = group["landing_value"].to_numpy()
        mean, tail, ce = metrics(values, beta)
        row = {
            "k": k,
            "sigma_noise": sigma,
            "policy": policy,
            "label": group["label"].iloc[0],
            "mean": mean,
            "P1": tail,
            "CE": ce,
        }
        tau = hazard_threshold(set(group["terrain"])) if "terrain" in group else 0.0
        for m in extra:
            row[m.label] = float(m(values, beta, tau))
        out.append(row)
    return pd.DataFrame(out)


def full_product(pairs: set[tuple[float, float]]) -> tuple[list[float], list[float]] | None:
    """(ks, σs) when ``pairs`` is every combination of its k and σ_noise values (at least
    2 × 2), else None: a heat map is drawn only over a full product.
    """
    ks = sorted({k for k, _ in pairs})
    sigmas = sorted({s for _, s in pairs})
    if len(ks) < 2 or len(sigmas) < 2 or len(pairs) != len(ks) * len(sigmas):
        return None
    return ks, sigmas


#: How a cell that did not run is drawn, and its legend entry.
NOT_RUN: dict[str, Any] = {"facecolor": "0.88", "hatch": "///", "edgecolor": "0.55"}


def draw_map(ax: plt.Axes, data: np.ndarray, cmap: str, vmin: float, vmax: float, fmt: str) -> Any:
    """One heat map panel: numbers in the cells that ran; cells that did not (NaN) hatched
    grey, never coloured as a value.
    """
    colours = plt.get_cmap(cmap).with_extremes(bad=(0.0, 0.0, 0.0, 0.0))
    image = ax.imshow(
        np.ma.masked_invalid(data), origin="lower", cmap=colours, vmin=vmin, vmax=vmax,
        aspect="auto",
    )  # fmt: skip
    for (r, c), value in np.ndenumerate(data):
        if np.isnan(value):
            ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1, 1, lw=0.0, **NOT_RUN))
            continue
        dark = cmap == "magma_r" and value > 0.6 * vmax
        ax.text(c, r, format(value, fmt), ha="center", va="center", fontsize=7,
                color="white" if dark else "black")  # fmt: skip
    return image


def _legend_not_run(fig: plt.Figure, any_missing: bool) -> None:
    if any_missing:
        fig.legend(
            [Patch(**NOT_RUN)], ["not run in this regime"], loc="lower right", frameon=False,
            fontsize=9,
        )  # fmt: skip


def heatmap_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """(e) The whole k × σ_noise grid as heat maps (drawn only over a full product of the
    regimes that ran; a policy's cell that did not run is hatched and named in the legend).
    """
    title = "(e) Heat maps over k × σ_noise"
    grid = regime_grid(rows.evals, rows.beta)
    if grid.empty:
        report.missing(title, "no evaluation rows")
        return []
    pairs = {(float(k), float(s)) for k, s in zip(grid["k"], grid["sigma_noise"], strict=True)}
    axes_of = full_product(pairs)
    if axes_of is None:
        why = (
            "only 1 regime ran (a heat map needs a full k × σ_noise product of at least 2 × 2)"
            if len(pairs) == 1
            else f"the {len(pairs)} regimes that ran are not a full k × σ_noise product of at "
            "least 2 × 2"
        )
        report.missing(title, why)
        return []
    ks, sigmas = axes_of
    present = set(grid["policy"])
    heuristics = [p for p in PAPER_HEURISTICS if p in present]
    risk_averse = [p for p in heuristics if p not in MEAN_POLICIES]
    if not risk_averse or "mean" not in present or "oracle-exact" not in present:
        report.missing(
            title, "needs `mean`, `oracle-exact` and one of the paper's risk-averse heuristics"
        )
        return []

    def pivot(policy: str, column: str) -> pd.DataFrame:
        sub = grid[grid["policy"] == policy]
        return sub.pivot(index="k", columns="sigma_noise", values=column).reindex(
            index=ks, columns=sigmas
        )

    exact = pivot("oracle-exact", "CE")
    gaps = {policy: exact - pivot(policy, "CE") for policy in heuristics}
    finite = [g.to_numpy() for g in gaps.values() if np.isfinite(g.to_numpy()).any()]
    vmax = max(float(np.nanmax(g)) for g in finite) if finite else 1.0
    ncols = min(4, len(heuristics))
    nrows = -(-len(heuristics) // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4 * ncols, 3.6 * nrows + 0.6), sharex=True, sharey=True,
        squeeze=False,
    )  # fmt: skip
    image = None
    missing_cells = False
    for ax, policy in zip(axes.flat, heuristics, strict=False):
        data = gaps[policy].to_numpy(dtype=float)
        missing_cells |= bool(np.isnan(data).any())
        image = draw_map(ax, data, "magma_r", 0.0, vmax, ".2f")
        ax.set_title(PolicySpec.parse(policy).label)
        ax.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
        ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
    for ax in axes.flat[len(heuristics) :]:
        ax.remove()
    for ax in axes[-1]:
        ax.set_xlabel("σ_noise")
    for ax in axes[:, 0]:
        ax.set_ylabel("k")
    if image is not None:
        fig.colorbar(image, ax=axes, label="CE gap to oracle-exact (lower is better)")
    _legend_not_run(fig, missing_cells)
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
    missing_cells = False
    for ax, metric in zip(axes, ("CE gain", "P1 gain", "mean gain"), strict=True):
        data = (
            gain.pivot(index="k", columns="sigma_noise", values=metric)
            .reindex(index=ks, columns=sigmas)
            .to_numpy(dtype=float)
        )
        missing_cells |= bool(np.isnan(data).any())
        lim = float(np.nanmax(np.abs(data))) if np.isfinite(data).any() else 1.0
        im = draw_map(ax, data, "RdBu", -(lim or 1.0), lim or 1.0, "+.2f")
        ax.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
        ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
        ax.set_xlabel("σ_noise")
        ax.set_ylabel("k")
        ax.set_title(f"{metric}: best risk-averse (by CE) − Mean")
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle("Where risk-averse scoring helps: blue = better than greedy Mean")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    _legend_not_run(fig, missing_cells)
    gain_image = report.figure(fig, "heatmap_gain")
    report.add(
        "## (e) Heat maps over k × σ_noise\n\n"
        + gain_image
        + "\n\n"
        + gap_image
        + "\n\n"
        + report.table(gain.dropna(subset=["CE gain"]), "regime_gain")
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
                evidence.append(difference(frame, a, b, "ce", rows.beta, what=what, seed=rows.seed))
    if len(evidence) < 2:
        return not_tested(text, "Max σ and C-wise σ together in fewer than two (regime, mode)")
    result = decide(text, evidence)
    states = piece_states(evidence)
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
    if rows.evals.empty:
        return not_tested(text, "no evaluation rows")
    risk = [p for p in PAPER_HEURISTICS if p not in MEAN_POLICIES]
    # the best risk-averse heuristic of each regime is picked on that regime's tuning grids
    # and tested on its evaluation grids (model §8)
    best: dict[tuple[float, float], str] = {}
    unpicked: list[str] = []
    for k, sigma in regimes(rows.evals):
        present = set(regime(rows.evals, k, sigma)["policy"])
        candidates = [p for p in risk if p in present]
        if "mean" not in present or not candidates:
            continue
        pick, _ = tuned_pick(rows, candidates, 2, (k, sigma))
        if pick:
            best[(k, sigma)] = pick
        else:
            unpicked.append(regime_text(k, sigma))
    if HEADLINE not in best or len(best) < 2:
        return not_tested(
            text,
            f"needs Mean and a risk-averse heuristic with tuning rows at "
            f"{regime_text(*HEADLINE)} and in another regime",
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
            seed=rows.seed,
        )
        if item is not None:
            evidence.append(item)
    note = "the best risk-averse heuristic of each regime picked by CE on its tuning grids"
    if unpicked:
        note += f"; left out, without tuning rows: {', '.join(unpicked)}"
    return decide(text, evidence, note=note)


CLAIMS = (claim_max_beats_cell_everywhere, claim_gain_largest_headline)
