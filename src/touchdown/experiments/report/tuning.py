"""Tuning products on tuning grids: the λ_explore sweep and the entropic β sweep, with the
β-sensitivity claim (model §8; issue 9 item 6).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from touchdown.experiments.report.alpha import sweep_rows
from touchdown.experiments.report.base import (
    Report,
    Rows,
    aligned,
    metrics,
    regime,
    seeds_text,
    values_text,
)
from touchdown.experiments.report.claims import (
    CLAIM_RESAMPLES,
    ClaimResult,
    Evidence,
    decide,
    not_tested,
)
from touchdown.paired import Contrast, spread_difference
from touchdown.policies import PolicySpec

#: The entropic score families whose β the β sweep varies.
ENTROPIC = ("entropic-max", "entropic-cell")


def lambda_table(tuning: pd.DataFrame, beta: float) -> pd.DataFrame:
    """The λ_explore sweep: CE, P1 and mean per (policy, λ), averaged over regimes."""
    if tuning.empty:
        return pd.DataFrame()
    frame = tuning[tuning["policy"].str.contains("lambda-explore")]
    out = []
    for policy, group in frame.groupby("policy", sort=False):
        spec = PolicySpec.parse(policy)
        per_regime = [
            metrics(g["landing_value"].to_numpy(), beta)
            for _, g in group.groupby(["k", "sigma_noise"])
        ]
        base = spec.with_(lambda_explore=None)
        out.append(
            {
                "policy": base.label,
                "lambda_explore": spec.lambda_explore,
                "mean": float(np.mean([m[0] for m in per_regime])),
                "P1": float(np.mean([m[1] for m in per_regime])),
                "CE": float(np.mean([m[2] for m in per_regime])),
                "regimes": len(per_regime),
            }
        )
    return pd.DataFrame(out)


def lambda_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """Tuning of λ_explore: the sweep and the choice (max CE averaged over policies)."""
    table = lambda_table(rows.tuning, rows.beta)
    if table.empty:
        report.add("## Tuning of λ_explore\n\nMissing: no λ-sweep rows.")
        return []
    frame = rows.tuning[rows.tuning["policy"].str.contains("lambda-explore")]
    seeds = seeds_text(frame)
    overall = table.groupby("lambda_explore")[["mean", "P1", "CE"]].mean().reset_index()
    chosen = overall.loc[overall["CE"].idxmax(), "lambda_explore"]
    fig, ax = plt.subplots(figsize=(7, 4))
    for policy, group in table.groupby("policy", sort=False):
        x = group["lambda_explore"].replace(0.0, 3e-5)
        ax.semilogx(x, group["CE"], marker="o", label=policy)
    ax.axvline(
        chosen if chosen > 0 else 3e-5, color="black", ls=":", label=f"chosen λ = {chosen:g}"
    )
    ax.set_xlabel("λ_explore (λ = 0 drawn at 3e-5)")
    ax.set_ylabel("CE, averaged over tuning regimes")
    ax.set_title(f"λ_explore sweep on tuning grids ({seeds})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    image = report.figure(fig, "lambda_sweep")
    n_policies = table["policy"].nunique()
    report.add(
        f"## Tuning of λ_explore (tuning grids, {seeds})\n\n"
        f"Chosen λ_explore = **{chosen:g}**: the value with the highest CE averaged over the "
        f"{n_policies} exploratory policies and the {int(table['regimes'].max())} tuning "
        "regimes.\n\n"
        + image
        + "\n\n"
        + report.table(table, "lambda_sweep", floatfmt=".4g")
        + "\n\nAveraged over policies:\n\n"
        + report.table(overall, "lambda_choice", floatfmt=".4g")
    )
    return []


def _family(
    tuning: pd.DataFrame, name: str, parameter: str
) -> dict[tuple[float, float, bool], list[str]]:
    """(k, σ, explore) → the family's policy keys in parameter order."""
    frame = sweep_rows(tuning, name, parameter)
    out: dict[tuple[float, float, bool], list[str]] = {}
    for (k, sigma), group in frame.groupby(["k", "sigma_noise"]):
        specs = sorted(
            (PolicySpec.parse(p) for p in group["policy"].unique()),
            key=lambda s: float(getattr(s, parameter)),
        )
        for explore in (False, True):
            keys = [s.key for s in specs if s.explore == explore]
            if len(keys) >= 2:
                out[(float(k), float(sigma), explore)] = keys
    return out


def beta_table(tuning: pd.DataFrame, beta: float) -> pd.DataFrame:
    """The β sweep: mean, P1, CE per (k, σ, family, mode, β) of the entropic tuning rows."""
    out = []
    for name in ENTROPIC:
        frame = sweep_rows(tuning, name, "beta")
        for (k, sigma, policy), group in frame.groupby(["k", "sigma_noise", "policy"]):
            spec = PolicySpec.parse(policy)
            mean, tail, ce = metrics(group["landing_value"].to_numpy(), beta)
            out.append(
                {
                    "k": k,
                    "sigma_noise": sigma,
                    "score": name,
                    "mode": "exploratory" if spec.explore else "greedy",
                    "score β": spec.beta,
                    "mean": mean,
                    "P1": tail,
                    "CE": ce,
                    "grids": len(group),
                }
            )
    table = pd.DataFrame(out)
    if table.empty:
        return table
    return table.sort_values(["k", "score", "mode", "score β"]).reset_index(drop=True)


def spread_table(rows: Rows) -> pd.DataFrame:
    """Per (k, σ, mode, entropic family): the spread (max − min over its parameter) of CE and
    P1 of the entropic family over β and of CVaR over α, on the same tuning grids, and
    entropic − CVaR, each with a paired-bootstrap 95 % interval (computed once per rows).
    """
    if "beta_spread" not in rows.cache:
        rows.cache["beta_spread"] = _spread_table(rows)
    return rows.cache["beta_spread"]


def _spread_table(rows: Rows) -> pd.DataFrame:
    cvar = _family(rows.tuning, "cvar", "alpha")
    out: list[dict[str, object]] = []
    contrasts: dict[tuple[int, str], Contrast] = {}
    for name in ENTROPIC:
        for (k, sigma, explore), keys in _family(rows.tuning, name, "beta").items():
            if (k, sigma, explore) not in cvar:
                continue
            frame = regime(rows.tuning, k, sigma)
            both = aligned(frame, [*keys, *cvar[(k, sigma, explore)]])
            if len(both) == 0:
                continue
            row: dict[str, object] = {
                "k": k,
                "sigma_noise": sigma,
                "mode": "exploratory" if explore else "greedy",
                "score": name,
                "grids": len(both),
            }
            for metric, column in (("ce", "CE"), ("p1", "P1")):
                ent, cv, diff = spread_difference(
                    both[:, : len(keys)],
                    both[:, len(keys) :],
                    metric,
                    rows.beta,
                    CLAIM_RESAMPLES,
                    rows.seed,
                )
                for tag, c in (("β spread", ent), ("α spread", cv), ("β − α", diff)):
                    row[f"{column} {tag}"] = c.value
                    row[f"{column} {tag} lo"] = c.lo
                    row[f"{column} {tag} hi"] = c.hi
                contrasts[(len(out), column)] = diff
            out.append(row)
    table = pd.DataFrame(out)
    table.attrs["contrasts"] = contrasts  # (row, metric) → the β − α contrast, with its sample
    return table


def beta_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """The β sweep of the entropic scores beside CVaR's α sweep: figure and spread table."""
    table = beta_table(rows.tuning, rows.beta)
    if table.empty:
        report.add("## Entropic β sweep\n\nMissing: no β-sweep rows (entropic tuning rows).")
        return []
    frame = pd.concat([sweep_rows(rows.tuning, n, "beta") for n in ENTROPIC])
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    styles = {"greedy": "-", "exploratory": "--"}
    for (k, name, mode), group in table.groupby(["k", "score", "mode"]):
        for ax, metric in zip(axes, ("CE", "P1"), strict=True):
            ax.semilogx(
                group["score β"],
                group[metric],
                styles[mode],
                marker="o",
                label=f"{PolicySpec(name).label}, k = {k:g}, {mode}",
            )
    axes[0].set_ylabel("CE (metric β fixed)")
    axes[1].set_ylabel("1st percentile (P1)")
    axes[1].set_xlabel("β of the entropic score")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(
        f"Entropic β sweep, {values_text(table['sigma_noise'], 'σ_noise')}, "
        f"{int(table['grids'].max())} tuning grids ({seeds_text(frame)})"
    )
    fig.tight_layout()
    image = report.figure(fig, "beta_sweep")
    spreads = spread_table(rows)
    text = (
        "## Entropic β sweep (tuning grids)\n\n"
        f"The score's β varies; the metric's β stays {rows.beta:g}. "
        + image
        + "\n\n"
        + report.table(table, "beta_sweep")
    )
    if not spreads.empty:
        text += (
            "\n\nSpread (max − min over the parameter) of CE and P1: entropic over β, CVaR "
            "over α, on the same grids, with paired-bootstrap 95 % intervals:\n\n"
            + report.table(spreads, "beta_spread")
        )
    report.add(text)
    return []


def claim_entropic_less_sensitive(rows: Rows) -> ClaimResult:
    """The entropic scores' CE and P1 spread over β is smaller than CVaR's over α."""
    text = (
        "Entropic tail selection is less sensitive to its tuning parameter than CVaR "
        "(spread of CE and P1 over β below CVaR's over α)"
    )
    spreads = spread_table(rows)
    if spreads.empty:
        missing = []
        if beta_table(rows.tuning, rows.beta).empty:
            missing.append("no β-sweep rows")
        if not _family(rows.tuning, "cvar", "alpha"):
            missing.append("no α-sweep rows")
        return not_tested(
            text, "; ".join(missing) or "no β and α sweeps in the same regime and mode"
        )
    evidence = []
    contrasts = spreads.attrs["contrasts"]
    for n, row in enumerate(spreads.to_dict("records")):
        for metric in ("CE", "P1"):
            contrast = contrasts[(n, metric)]
            what = (
                f"k={row['k']:g} {PolicySpec(str(row['score'])).label} {row['mode']}: "
                f"{metric} spread β − α"
            )
            evidence.append(Evidence(what, contrast, sign=-1))
    return decide(text, evidence)


CLAIMS = (claim_entropic_less_sensitive,)
