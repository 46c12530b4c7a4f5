"""(d) The CVaR α sweep on tuning grids, greedy and exploratory, and its claims (model §8)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from touchdown.experiments.report.base import (
    HEADLINE,
    Report,
    Rows,
    label,
    metrics,
    seeds_text,
    values_text,
)
from touchdown.experiments.report.claims import (
    ClaimResult,
    decide,
    difference,
    not_tested,
)
from touchdown.policies import PolicySpec


def sweep_rows(tuning: pd.DataFrame, name: str, parameter: str) -> pd.DataFrame:
    """Tuning rows of one-step ``name`` policies that set ``parameter`` and nothing else
    tuned (no λ_explore, no other sweep's parameter).
    """
    if tuning.empty:
        return tuning
    specs = {p: PolicySpec.parse(p) for p in tuning["policy"].unique()}
    keep = {
        p
        for p, s in specs.items()
        if s.name == name
        and getattr(s, parameter) is not None
        and s.lambda_explore is None
        and all(getattr(s, other) is None for other in ("alpha", "beta") if other != parameter)
    }
    return tuning[tuning["policy"].isin(keep)]


def alpha_table(tuning: pd.DataFrame, beta: float) -> pd.DataFrame:
    """The α sweep: mean, P1, CE per (k, σ_noise, mode, α) of the CVaR tuning rows."""
    frame = sweep_rows(tuning, "cvar", "alpha")
    out = []
    for (k, sigma, policy), group in frame.groupby(["k", "sigma_noise", "policy"], sort=False):
        spec = PolicySpec.parse(policy)
        mean, tail, ce = metrics(group["landing_value"].to_numpy(), beta)
        out.append(
            {
                "k": k,
                "sigma_noise": sigma,
                "mode": "exploratory" if spec.explore else "greedy",
                "alpha": spec.alpha,
                "policy": policy,
                "mean": mean,
                "P1": tail,
                "CE": ce,
                "grids": len(group),
            }
        )
    table = pd.DataFrame(out)
    return table.sort_values(["k", "mode", "alpha"]).reset_index(drop=True) if out else table


def alpha_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """(d) The α sweep: figure, table, the best α per regime and mode, and what was evaluated."""
    table = alpha_table(rows.tuning, rows.beta)
    if table.empty:
        report.add("## (d) CVaR α sweep\n\nMissing: no α-sweep rows (CVaR tuning rows).")
        return []
    frame = sweep_rows(rows.tuning, "cvar", "alpha")
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    styles = {"greedy": "-", "exploratory": "--"}
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    ks = sorted(table["k"].unique())
    for (k, sigma, mode), group in table.groupby(["k", "sigma_noise", "mode"]):
        for ax, metric in zip(axes, ("mean", "P1"), strict=True):
            ax.plot(
                group["alpha"],
                group[metric],
                styles[mode],
                marker="o",
                color=colours[ks.index(k) % len(colours)],
                label=f"k = {k:g}, σ = {sigma:g}, {mode}",
            )
    axes[0].set_ylabel("mean landing value")
    axes[1].set_ylabel("1st percentile (P1)")
    axes[1].set_xlabel("CVaR level α (smaller is more conservative)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    grids = int(table["grids"].max())
    fig.suptitle(
        f"CVaR α sweep, {values_text(table['sigma_noise'], 'σ_noise')}, {grids} tuning grids "
        f"({seeds_text(frame)})"
    )
    fig.tight_layout()
    image = report.figure(fig, "alpha_sweep")
    choice = alpha_choice(table)
    evaluated = sorted(
        {p for p in rows.evals["policy"].unique() if PolicySpec.parse(p).name == "cvar"}
    )
    sentence = (
        "CVaR policies the evaluation studies ran: "
        + (", ".join(f"`{p}`" for p in evaluated) if evaluated else "none")
        + ". The sweep's best α by CE: "
        + "; ".join(
            f"k = {r['k']:g} {r['mode']}: α = {r['best α by CE']:g}"
            + (
                ""
                if PolicySpec(
                    "cvar", explore=r["mode"] == "exploratory", alpha=r["best α by CE"]
                ).key
                in evaluated
                else " (not evaluated)"
            )
            for r in choice.to_dict("records")
        )
        + "."
    )
    report.add(
        "## (d) CVaR α sweep (tuning grids)\n\n"
        + sentence
        + "\n\n"
        + image
        + "\n\n"
        + report.table(table.drop(columns=["policy"]), "alpha_sweep")
        + "\n\nBest α per regime and mode:\n\n"
        + report.table(choice, "alpha_choice")
    )
    return []


def alpha_choice(table: pd.DataFrame) -> pd.DataFrame:
    """Per (k, mode): the α with the best CE and the α with the best P1."""
    out = []
    for (k, mode), group in table.groupby(["k", "mode"]):
        best_ce = group.loc[group["CE"].idxmax()]
        best_p1 = group.loc[group["P1"].idxmax()]
        out.append(
            {
                "k": k,
                "mode": mode,
                "best α by CE": best_ce["alpha"],
                "CE": best_ce["CE"],
                "best α by P1": best_p1["alpha"],
                "P1": best_p1["P1"],
            }
        )
    return pd.DataFrame(out)


def claim_alpha_regime_dependent(rows: Rows) -> ClaimResult:
    """The best-P1 α differs between k = 7 and k = 15, in some mode.

    The picks are the best α by P1 on the tuning grids, per regime and mode; they are tested
    on the evaluation grids. In a mode where the two regimes pick different α, the evidence is
    that each regime's pick beats the other's there (P1), and the mode supports the claim only
    when both hold (all pieces within the mode); the claim holds when some mode does (any
    across modes). Where a mode picks the same α at both k, that mode cannot support the
    claim; its evidence is that this α does not beat its runner-up (sign −1) at each k, and
    it tells against the claim only where the common pick beats its runner-up in both
    regimes (both pieces fail).
    """
    text = (
        "The best tail-performing CVaR α is regime-dependent (differs between k=7 and k=15; "
        "α picked on the tuning grids, tested on the evaluation grids)"
    )
    table = alpha_table(rows.tuning, rows.beta)
    ks = (7.0, HEADLINE[0])
    if table.empty or not set(ks) <= set(table["k"]):
        return not_tested(text, "no α-sweep rows at both k = 7 and k = 15")
    plans: list[tuple[int, float, float, str, str, int]] = []  # group, k, σ, pick, rival, sign
    chosen = []
    against: list[int] = []  # the groups of modes that pick the same α at both k
    group = 0
    for mode in ("greedy", "exploratory"):
        sub = table[table["mode"] == mode]
        by_k = {k: sub[sub["k"] == k].sort_values("P1", ascending=False) for k in ks}
        if any(len(b) < 2 for b in by_k.values()):
            continue
        pick = {k: str(by_k[k]["policy"].iloc[0]) for k in ks}
        chosen.append(
            f"{mode}: k=7 α={PolicySpec.parse(pick[7.0]).alpha:g}, "
            f"k=15 α={PolicySpec.parse(pick[15.0]).alpha:g}"
        )
        for here, other in (ks, ks[::-1]):
            sigma = float(by_k[here]["sigma_noise"].iloc[0])
            if pick[here] != pick[other]:
                plans.append((group, here, sigma, pick[here], pick[other], 1))
            else:
                rival = str(by_k[here]["policy"].iloc[1])
                plans.append((group, here, sigma, pick[here], rival, -1))
        if pick[ks[0]] == pick[ks[1]]:
            against.append(group)
        group += 1
    if not plans:
        return not_tested(text, "no mode with two or more α at both k")
    absent = [
        f"{label(p)} at k = {k:g}"
        for _, k, sigma, a, b, _ in plans
        for p in (a, b)
        if p not in set(rows.regime(k, sigma)["policy"])
    ]
    if absent:
        return not_tested(
            text,
            "no evaluation rows of the tuning picks "
            + ", ".join(dict.fromkeys(absent))
            + f" ({'; '.join(chosen)})",
        )
    evidence = [
        difference(
            rows.regime(k, sigma),
            a,
            b,
            "p1",
            rows.beta,
            sign,
            f"k={k:g}: {label(a)} − {label(b)} P1",
            seed=rows.seed,
        )
        for _, k, sigma, a, b, sign in plans
    ]
    return decide(
        text,
        evidence,
        note="best α by P1 on the tuning grids, " + "; ".join(chosen),
        groups=[g for g, *_ in plans],
        against=against,
    )


def claim_exploration_and_alpha(rows: Rows) -> ClaimResult:
    """At k = 15 exploration raises P1 for 0.1 < α < 0.9 and lowers it for α ≥ 0.9."""
    text = (
        "At k=15 exploration improves P1 for intermediate α (0.1 < α < 0.9) but degrades it "
        "for very large α (≥ 0.9)"
    )
    table = alpha_table(rows.tuning, rows.beta)
    k15 = table[table["k"] == HEADLINE[0]] if not table.empty else table
    if k15.empty:
        return not_tested(text, "no α-sweep rows at k = 15")
    pivot = k15.pivot_table(index="alpha", columns="mode", values="policy", aggfunc="first")
    if not {"greedy", "exploratory"} <= set(pivot.columns):
        return not_tested(text, "the α sweep at k = 15 lacks greedy or exploratory rows")
    pivot = pivot.dropna()
    mid = [a for a in pivot.index if 0.1 < a < 0.9]
    high = [a for a in pivot.index if a >= 0.9]
    if not mid or not high:
        return not_tested(text, "the α sweep at k = 15 lacks α in (0.1, 0.9) or α ≥ 0.9")
    sigma = float(k15["sigma_noise"].iloc[0])
    frame = rows.regime(HEADLINE[0], sigma, True)
    evidence = [
        difference(
            frame,
            pivot.loc[a, "exploratory"],
            pivot.loc[a, "greedy"],
            "p1",
            rows.beta,
            sign=1 if a < 0.9 else -1,
            what=f"α={a:g} expl − greedy P1",
            seed=rows.seed,
        )
        for a in [*mid, *high]
    ]
    return decide(text, evidence)


CLAIMS = (claim_alpha_regime_dependent, claim_exploration_and_alpha)
