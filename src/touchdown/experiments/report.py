"""``touchdown report OUT``: the products (a)–(f) of SPEC §8 from the stored rows only.

Nothing here runs an episode: every number comes from ``OUT/episodes/*.parquet``. Figures go
to ``OUT/figures`` (PNG and PDF), tables to ``OUT/tables`` (Markdown, CSV, LaTeX), and
``OUT/REPORT.md`` ties them together. A product whose rows are missing (e.g. no MCTS in a
heuristics-only run) is reported as missing, never invented.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from touchdown.errors import TouchdownError  # noqa: E402
from touchdown.experiments.runner import load_episodes  # noqa: E402
from touchdown.files import atomic_write  # noqa: E402
from touchdown.metrics import certainty_equivalent, p1  # noqa: E402
from touchdown.plots import is_reference, primary_figure  # noqa: E402
from touchdown.policies import PAPER_POLICIES, PolicySpec  # noqa: E402
from touchdown.sweep import summary_table  # noqa: E402

HEADLINE = (15.0, 5.0)
GAP_REGIMES = [(k, s) for k in (0.0, 4.0, 15.0) for s in (0.5, 2.0, 5.0)]
#: The paper's figure order: 8 heuristics, 5 MCTS, then the exact oracle.
PAPER_ORDER = PAPER_POLICIES
#: The mean-targeting baselines; every other heuristic of the paper is risk-averse.
MEAN_POLICIES = ("mean", "mean:explore")


@dataclass
class Report:
    """Accumulates Markdown sections and writes figures and tables under ``out``."""

    out: Path
    beta: float
    sections: list[str] = field(default_factory=list)

    def figure(self, fig: plt.Figure, name: str) -> str:
        """Save ``fig`` as PNG and PDF; return the Markdown image line."""
        (self.out / "figures").mkdir(parents=True, exist_ok=True)
        for ext in ("png", "pdf"):
            atomic_write(
                self.out / "figures" / f"{name}.{ext}",
                functools.partial(fig.savefig, dpi=130, format=ext),
            )
        plt.close(fig)
        return f"![{name}](figures/{name}.png)"

    def table(self, frame: pd.DataFrame, name: str, floatfmt: str = ".3f") -> str:
        """Save ``frame`` as Markdown, CSV and LaTeX; return the Markdown text."""
        tables = self.out / "tables"
        tables.mkdir(parents=True, exist_ok=True)
        markdown = frame.to_markdown(index=False, floatfmt=floatfmt)
        atomic_write(tables / f"{name}.md", lambda p: p.write_text(markdown + "\n"))
        atomic_write(tables / f"{name}.csv", lambda p: frame.to_csv(p, index=False))
        latex = frame.to_latex(index=False, float_format=lambda v: format(v, floatfmt))
        atomic_write(tables / f"{name}.tex", lambda p: p.write_text(latex))
        return markdown + f"\n\n(Also as [CSV](tables/{name}.csv) and [LaTeX](tables/{name}.tex).)"

    def add(self, text: str) -> None:
        """Append a Markdown block."""
        self.sections.append(text)


def _regime(frame: pd.DataFrame, k: float, sigma: float) -> pd.DataFrame:
    return frame[(frame["k"] == k) & (frame["sigma_noise"] == sigma)]


def _dedupe(frame: pd.DataFrame) -> pd.DataFrame:
    """One copy of each (seed, k, σ, grid, policy): the first study that ran it."""
    return frame.drop_duplicates(
        ["seed", "sensor", "k", "sigma_noise", "grid", "policy"], keep="first"
    )


def _ordered(table: pd.DataFrame) -> pd.DataFrame:
    """Rows in the paper's figure order; other one-step policies follow the eight heuristics,
    other MCTS policies the MCTS block.
    """
    rank = {key: float(n) for n, key in enumerate(PAPER_ORDER)}

    def position(policy: str) -> float:
        if policy in rank:
            return rank[policy]
        return 10.5 if policy.startswith("mcts") else 7.5

    order = table["policy"].map(position)
    return table.assign(_o=order).sort_values("_o", kind="stable").drop(columns="_o")


def _metrics(values: np.ndarray, beta: float) -> tuple[float, float, float]:
    return float(np.mean(values)), p1(values), float(certainty_equivalent(values, beta))


def _manifest(out: Path) -> dict[str, Any]:
    path = out / "experiment.json"
    if not path.is_file():
        raise TouchdownError(
            f"{out} has no experiment.json (not a folder written by touchdown run)"
        )
    return dict(json.loads(path.read_text()))


def headline_table(out: str | Path) -> pd.DataFrame | None:
    """The summary table of the headline regime (k = 15, σ_noise = 5), or None if absent."""
    rows = load_episodes(out)
    manifest = _manifest(Path(out))
    frame = _regime(_dedupe(rows[rows["role"] == "eval"]), *HEADLINE)
    if frame.empty:
        return None
    return _ordered(summary_table(frame, float(manifest["params"]["beta"])))


def write_report(out: str | Path) -> Path:
    """Write ``OUT/REPORT.md`` and its figures and tables; return the report's path."""
    out = Path(out)
    rows = load_episodes(out)
    manifest = _manifest(out)
    beta = float(manifest["params"]["beta"])
    report = Report(out, beta)
    evals = _dedupe(rows[rows["role"] == "eval"])
    tuning = rows[rows["role"] == "tuning"]
    report.add(
        f"# touchdown reproduction report: `{manifest['name']}`\n\n{manifest['description']}\n\n"
        f"Every number below is computed from the stored episode rows "
        f"({len(rows)} episodes in `episodes/`); β = {beta:g}. Regimes are (k, σ_noise). "
        "Intervals are 95 % percentile bootstraps (1000 resamples)."
    )
    headline = primary_product(report, evals)
    compute_product(report, evals)
    gap_product(report, evals)
    alpha_product(report, tuning)
    lambda_product(report, tuning)
    heatmap_product(report, evals)
    claims_product(report, evals, tuning, headline)
    path = out / "REPORT.md"
    text = "\n\n".join(report.sections) + "\n"
    atomic_write(path, lambda p: p.write_text(text))
    return path


def primary_product(report: Report, evals: pd.DataFrame) -> pd.DataFrame | None:
    """(a) Mean, P1, CE per policy at k = 15, σ_noise = 5."""
    frame = _regime(evals, *HEADLINE)
    if frame.empty:
        report.add("## (a) Primary results\n\nMissing: no evaluation rows at k = 15, σ_noise = 5.")
        return None
    grids = frame.groupby("policy")["grid"].nunique()
    table = _ordered(summary_table(frame, report.beta))
    fig_path = report.out / "figures"
    fig_path.mkdir(parents=True, exist_ok=True)
    title = (
        f"Landing value at k = 15, σ_noise = 5 over {int(grids.max())} grids "
        "(95 % bootstrap intervals)"
    )
    for ext in ("png", "pdf"):
        atomic_write(
            fig_path / f"primary.{ext}",
            functools.partial(primary_figure, table, title=title, fmt=ext),
        )
    shown = table[
        [
            "label",
            "policy",
            "n",
            "mean",
            "mean_lo",
            "mean_hi",
            "p1",
            "p1_lo",
            "p1_hi",
            "ce",
            "ce_lo",
            "ce_hi",
            "p5",
            "minimum",
            "std",
        ]
    ]
    report.add(
        "## (a) Primary results (k = 15, σ_noise = 5)\n\n![primary](figures/primary.png)\n\n"
        + report.table(shown, "primary")
    )
    return table


def compute_product(report: Report, evals: pd.DataFrame) -> None:
    """(b) Per-step decision time, from the rows of the headline regime."""
    frame = _regime(evals, *HEADLINE)
    if frame.empty:
        frame = evals
    table = _ordered(
        frame.groupby("policy", sort=False)
        .agg(
            label=("label", "first"),
            mean_ms=("step_ms_mean", "mean"),
            median_ms=("step_ms_median", "median"),
            episodes=("grid", "size"),
        )
        .reset_index()
    )
    report.add(
        "## (b) Compute time per decision\n\n"
        "Mean over all decisions (the mean of per-episode means: every episode has z0 "
        "decisions) and median of per-episode medians, in ms, measured inside the sweep "
        "(its worker processes share the machine). The single-threaded table of "
        "`benchmarks/step_time.py` and `benchmarks/mcts_time.py` is the clean measurement.\n\n"
        + report.table(
            table[["label", "policy", "mean_ms", "median_ms", "episodes"]],
            "compute_time",
            floatfmt=".4f",
        )
    )


def _per_policy(frame: pd.DataFrame, beta: float) -> dict[str, tuple[float, float, float]]:
    return {
        policy: _metrics(group["landing_value"].to_numpy(), beta)
        for policy, group in frame.groupby("policy", sort=False)
    }


def gap_rows(evals: pd.DataFrame, beta: float) -> pd.DataFrame:
    """(c) per regime: the best non-reference policy by CE and its gaps to the references."""
    out = []
    for k, sigma in GAP_REGIMES:
        frame = _regime(evals, k, sigma)
        if frame.empty:
            continue
        stats = _per_policy(frame, beta)
        candidates = {p: m for p, m in stats.items() if not is_reference(p)}
        if not candidates:
            continue
        best = max(candidates, key=lambda p: candidates[p][2])
        row: dict[str, object] = {
            "k": k,
            "sigma_noise": sigma,
            "best_by_CE": PolicySpec.parse(best).label,
        }
        for ref, name in (
            ("mcts-oracle", "Oracle"),
            ("mcts-blackbox", "Blackbox"),
            ("oracle-exact", "Exact"),
        ):
            for n, metric in enumerate(("mean", "P1", "CE")):
                value = stats[ref][n] - candidates[best][n] if ref in stats else math.nan
                row[f"{name} {metric}"] = value
        out.append(row)
    return pd.DataFrame(out)


def gap_product(report: Report, evals: pd.DataFrame) -> None:
    """(c) The gap table."""
    table = gap_rows(evals, report.beta)
    if table.empty:
        report.add("## (c) Gap to high-information references\n\nMissing: no gap-regime rows.")
        return
    report.add(
        "## (c) Gap to high-information references\n\n"
        "Per regime, the non-reference policy with the highest CE and (reference − best) for "
        "mean, P1 and CE; smaller is closer. `Exact` is `oracle-exact`, the true upper bound. "
        "NaN means that reference was not run in that regime.\n\n" + report.table(table, "gap")
    )


def alpha_table(tuning: pd.DataFrame, beta: float) -> pd.DataFrame:
    """The α sweep: mean, P1, CE per (k, mode, α) of the CVaR policies in tuning rows."""
    frame = tuning[
        tuning["policy"].str.startswith("cvar:") & ~tuning["policy"].str.contains("lambda")
    ]
    out = []
    for (k, sigma, policy), group in frame.groupby(["k", "sigma_noise", "policy"], sort=False):
        spec = PolicySpec.parse(policy)
        mean, tail, ce = _metrics(group["landing_value"].to_numpy(), beta)
        out.append(
            {
                "k": k,
                "sigma_noise": sigma,
                "mode": "exploratory" if spec.explore else "greedy",
                "alpha": spec.alpha,
                "mean": mean,
                "P1": tail,
                "CE": ce,
                "grids": len(group),
            }
        )
    table = pd.DataFrame(out)
    return table.sort_values(["k", "mode", "alpha"]).reset_index(drop=True) if out else table


def alpha_product(report: Report, tuning: pd.DataFrame) -> None:
    """(d) The CVaR α sweep at σ_noise = 5, k ∈ {7, 15}, greedy and exploratory."""
    table = alpha_table(tuning, report.beta)
    if table.empty:
        report.add("## (d) CVaR α sweep\n\nMissing: no α-sweep rows.")
        return
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    styles = {"greedy": "-", "exploratory": "--"}
    colours = {7.0: "tab:blue", 15.0: "tab:red"}
    for (k, mode), group in table.groupby(["k", "mode"]):
        for ax, metric in zip(axes, ("mean", "P1"), strict=True):
            ax.plot(
                group["alpha"],
                group[metric],
                styles[mode],
                marker="o",
                color=colours.get(k, "black"),
                label=f"k = {k:g}, {mode}",
            )
    axes[0].set_ylabel("mean landing value")
    axes[1].set_ylabel("1st percentile (P1)")
    axes[1].set_xlabel("CVaR level α (smaller is more conservative)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    grids = int(table["grids"].max())
    fig.suptitle(f"CVaR α sweep, σ_noise = 5, {grids} tuning grids (seed 1)")
    fig.tight_layout()
    image = report.figure(fig, "alpha_sweep")
    choice = []
    for (k, mode), group in table.groupby(["k", "mode"]):
        best_ce = group.loc[group["CE"].idxmax()]
        best_p1 = group.loc[group["P1"].idxmax()]
        choice.append(
            {
                "k": k,
                "mode": mode,
                "best α by CE": best_ce["alpha"],
                "CE": best_ce["CE"],
                "best α by P1": best_p1["alpha"],
                "P1": best_p1["P1"],
            }
        )
    report.add(
        "## (d) CVaR α sweep (tuning grids)\n\n"
        "The paper used α = 0.8 greedy and α = 0.25 exploratory; the evaluation studies run "
        "those, and also the α this sweep chooses where the experiment lists them (the "
        "`paper` preset adds greedy α = 0.25 and exploratory α = 0.4, the best CE at k = 15).\n\n"
        + image
        + "\n\n"
        + report.table(table, "alpha_sweep")
        + "\n\nBest α per regime and mode:\n\n"
        + report.table(pd.DataFrame(choice), "alpha_choice")
    )


def lambda_table(tuning: pd.DataFrame, beta: float) -> pd.DataFrame:
    """The λ_explore sweep: CE, P1 and mean per (policy, λ), averaged over regimes."""
    frame = tuning[tuning["policy"].str.contains("lambda-explore")]
    out = []
    for policy, group in frame.groupby("policy", sort=False):
        spec = PolicySpec.parse(policy)
        per_regime = [
            _metrics(g["landing_value"].to_numpy(), beta)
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


def lambda_product(report: Report, tuning: pd.DataFrame) -> None:
    """Tuning of λ_explore: the sweep and the choice (max CE averaged over policies)."""
    table = lambda_table(tuning, report.beta)
    if table.empty:
        report.add("## Tuning of λ_explore\n\nMissing: no λ-sweep rows.")
        return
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
    ax.set_title("λ_explore sweep on tuning grids (seed 1)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    image = report.figure(fig, "lambda_sweep")
    report.add(
        "## Tuning of λ_explore (tuning grids, seed 1)\n\n"
        f"Chosen λ_explore = **{chosen:g}**: the value with the highest CE averaged over the "
        "four exploratory policies and the tuning regimes.\n\n"
        + image
        + "\n\n"
        + report.table(table, "lambda_sweep", floatfmt=".4g")
        + "\n\nAveraged over policies:\n\n"
        + report.table(overall, "lambda_choice", floatfmt=".4g")
    )


def regime_grid(evals: pd.DataFrame, beta: float) -> pd.DataFrame:
    """Mean, P1, CE of every (k, σ_noise, policy) in the evaluation rows."""
    out = []
    for (k, sigma, policy), group in evals.groupby(["k", "sigma_noise", "policy"], sort=False):
        mean, tail, ce = _metrics(group["landing_value"].to_numpy(), beta)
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


def heatmap_product(report: Report, evals: pd.DataFrame) -> None:
    """(e) The whole k × σ_noise grid as heat maps."""
    grid = regime_grid(evals, report.beta)
    if grid.empty or grid["k"].nunique() < 2 or grid["sigma_noise"].nunique() < 2:
        report.add("## (e) Heat maps over k × σ_noise\n\nMissing: fewer than 2×2 regimes.")
        return
    ks = sorted(grid["k"].unique())
    sigmas = sorted(grid["sigma_noise"].unique())
    heuristics = [p for p in PAPER_ORDER[:8] if p in set(grid["policy"])]
    risk_averse = [p for p in heuristics if p not in MEAN_POLICIES]
    present = set(grid["policy"])
    if not risk_averse or "mean" not in present or "oracle-exact" not in present:
        report.add(
            "## (e) Heat maps over k × σ_noise\n\nMissing: needs `mean`, `oracle-exact` and at "
            "least one of the paper's risk-averse heuristics in every regime."
        )
        return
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


def _fmt(value: float) -> str:
    return (
        "n/a"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else (f"{value:.3f}")
    )


def tuned_greedy_cvar(tuning: pd.DataFrame, beta: float, present: set[str]) -> str:
    """Greedy CVaR at the α the tuning sweep chose for k = 15 (best CE), if it was evaluated;
    otherwise the paper's ``cvar:alpha=0.8``.
    """
    sweep = alpha_table(tuning, beta)
    if sweep.empty:
        return "cvar:alpha=0.8"
    greedy = sweep[(sweep["k"] == HEADLINE[0]) & (sweep["mode"] == "greedy")]
    if greedy.empty:
        return "cvar:alpha=0.8"
    key = PolicySpec("cvar", alpha=float(greedy.loc[greedy["CE"].idxmax(), "alpha"])).key
    return key if key in present else "cvar:alpha=0.8"


def claims_product(
    report: Report, evals: pd.DataFrame, tuning: pd.DataFrame, headline: pd.DataFrame | None
) -> None:
    """(f) Each claim of the paper, the numbers that test it here, and whether it holds."""
    claims: list[dict[str, str]] = []

    def claim(text: str, numbers: str, holds: bool | str | None) -> None:
        if isinstance(holds, str):
            verdict = holds
        else:
            verdict = (
                "not tested (rows missing)"
                if holds is None
                else ("holds" if holds else "does not hold")
            )
        claims.append({"claim": text, "numbers here": numbers, "verdict": verdict})

    stats = {} if headline is None else headline.set_index("policy").to_dict("index")

    def get(policy: str, metric: str) -> float:
        return float(stats[policy][metric]) if policy in stats else math.nan

    risk_expl = ["entropic-cell:explore", "entropic-max:explore", "cvar:explore:alpha=0.25"]
    tuned_cvar = tuned_greedy_cvar(tuning, report.beta, set(stats))
    needed = ["mean", *risk_expl, tuned_cvar]
    if all(p in stats for p in needed):
        beats = {
            p: (get(p, "p1") > get("mean", "p1"), get(p, "ce") > get("mean", "ce"))
            for p in [*risk_expl, tuned_cvar]
        }
        nums = (
            "; ".join(
                f"{PolicySpec.parse(p).label}: P1 {get(p, 'p1'):.2f}, CE {get(p, 'ce'):.2f}"
                for p in beats
            )
            + f"; Mean: P1 {get('mean', 'p1'):.2f}, CE {get('mean', 'ce'):.2f}"
        )
        claim(
            "At k=15, σ=5 every exploratory risk-averse policy and CVaR at its tuned α beat "
            "Mean on P1 and CE",
            nums,
            all(a and b for a, b in beats.values()),
        )
        heur = [p for p in PAPER_ORDER[:8] if p in stats]
        best_mean = max(heur, key=lambda p: get(p, "mean"))
        risk = [p for p in heur if p not in MEAN_POLICIES]
        claim(
            "Mean targeting fares well on the average landing value (within 0.25 of the best "
            "heuristic's mean)",
            f"Mean {get('mean', 'mean'):.3f}; best {PolicySpec.parse(best_mean).label} "
            f"{get(best_mean, 'mean'):.3f}",
            get(best_mean, "mean") - get("mean", "mean") <= 0.25,
        )
        claim(
            "…but is weaker in the lower tail: Mean has a lower P1 and CE than the best "
            "risk-averse heuristic",
            f"Mean P1 {get('mean', 'p1'):.2f}, CE {get('mean', 'ce'):.2f}; best P1 "
            f"{max(get(p, 'p1') for p in risk):.2f}, best CE "
            f"{max(get(p, 'ce') for p in risk):.2f}",
            get("mean", "p1") < max(get(p, "p1") for p in risk)
            and get("mean", "ce") < max(get(p, "ce") for p in risk),
        )
    else:
        claim("Risk-averse policies beat Mean on P1 and CE at k=15, σ=5", "", None)
    if "mean:explore" in stats and "mean" in stats:
        claim(
            "On the tail, exploration hinders mean targeting (Mean expl below Mean on P1 and CE)",
            f"Mean P1 {get('mean', 'p1'):.2f} CE {get('mean', 'ce'):.2f}; Mean expl P1 "
            f"{get('mean:explore', 'p1'):.2f} CE {get('mean:explore', 'ce'):.2f}",
            get("mean:explore", "p1") < get("mean", "p1")
            and get("mean:explore", "ce") < get("mean", "ce"),
        )
    if all(p in stats for p in ("entropic-max:explore", "cvar:explore:alpha=0.25")):
        heur = [p for p in PAPER_ORDER[:8] if p in stats]
        top2 = sorted(heur, key=lambda p: get(p, "ce"), reverse=True)[:2]
        claim(
            "The strongest non-MCTS strategies at k=15, σ=5 are Max σ expl and tuned CVaR expl",
            "top two by CE: "
            + ", ".join(f"{PolicySpec.parse(p).label} ({get(p, 'ce'):.2f})" for p in top2),
            set(top2) == {"entropic-max:explore", "cvar:explore:alpha=0.25"},
        )
    grid = regime_grid(evals, report.beta)
    if not grid.empty:
        pairs = []
        for _, g in grid.groupby(["k", "sigma_noise"]):
            m = g.set_index("policy")["CE"]
            for a, b in (
                ("entropic-max", "entropic-cell"),
                ("entropic-max:explore", "entropic-cell:explore"),
            ):
                if a in m and b in m:
                    pairs.append(m[a] > m[b])
        if all(
            p in stats
            for p in (
                "entropic-max",
                "entropic-cell",
                "entropic-max:explore",
                "entropic-cell:explore",
            )
        ):
            claim(
                "At k=15, σ=5 Max σ outperforms C-wise σ (CE, greedy and exploratory)",
                f"greedy {get('entropic-max', 'ce'):.2f} vs {get('entropic-cell', 'ce'):.2f}; "
                f"expl {get('entropic-max:explore', 'ce'):.2f} vs "
                f"{get('entropic-cell:explore', 'ce'):.2f}",
                get("entropic-max", "ce") > get("entropic-cell", "ce")
                and get("entropic-max:explore", "ce") > get("entropic-cell:explore", "ce"),
            )
        if pairs:
            claim(
                "Max σ consistently outperforms C-wise σ (CE, greedy and exploratory, every "
                "regime)",
                f"Max σ ahead in {sum(pairs)} of {len(pairs)} (regime, mode) pairs",
                all(pairs),
            )
        mean_ce = grid[grid["policy"] == "mean"].set_index(["k", "sigma_noise"])["CE"]
        risk = grid[grid["policy"].isin([p for p in PAPER_ORDER[:8] if p not in MEAN_POLICIES])]
        if not risk.empty and len(mean_ce) > 1:
            best = risk.groupby(["k", "sigma_noise"])["CE"].max()
            gain = (best - mean_ce).dropna()
            where = gain.idxmax()
            claim(
                "Risk-averse gains over Mean are largest when refinement is late and "
                "unresolved detail large (largest CE gain at k=15, σ=5)",
                f"largest CE gain {gain.max():.2f} at (k, σ) = ({where[0]:g}, {where[1]:g}); "
                f"at (15, 5): {gain.get(HEADLINE, math.nan):.2f}",
                tuple(where) == HEADLINE,
            )
    mcts_pairs = [
        ("mcts-mean", "mean:explore"),
        ("mcts-cvar:alpha=0.8", "cvar:explore:alpha=0.25"),
        ("mcts-entropic-max", "entropic-max:explore"),
    ]
    if all(a in stats and b in stats for a, b in mcts_pairs):
        outs = {a: get(a, "ce") > get(b, "ce") for a, b in mcts_pairs}
        claim(
            "Only MCTS CVaR beats its exploratory counterpart on CE (MCTS Mean and MCTS Max σ "
            "do not)",
            "; ".join(
                f"{PolicySpec.parse(a).label} CE {get(a, 'ce'):.2f} vs "
                f"{PolicySpec.parse(b).label} {get(b, 'ce'):.2f}"
                for a, b in mcts_pairs
            ),
            outs == {"mcts-mean": False, "mcts-cvar:alpha=0.8": True, "mcts-entropic-max": False},
        )
        heur_best = max((p for p in PAPER_ORDER[:8] if p in stats), key=lambda p: get(p, "ce"))
        mcts_best = max((a for a, _ in mcts_pairs), key=lambda p: get(p, "ce"))
        claim(
            "The closed-form heuristics perform comparably to or better than the lander-belief "
            "MCTS baselines (best heuristic CE ≥ best MCTS CE − 0.25)",
            f"best heuristic {PolicySpec.parse(heur_best).label} CE {get(heur_best, 'ce'):.2f}; "
            f"best MCTS {PolicySpec.parse(mcts_best).label} CE {get(mcts_best, 'ce'):.2f}",
            get(heur_best, "ce") >= get(mcts_best, "ce") - 0.25,
        )
        heur_ms = np.mean([get(p, "step_ms_mean") for p in PAPER_ORDER[:8] if p in stats])
        mcts_ms = np.mean([get(a, "step_ms_mean") for a, _ in mcts_pairs])
        claim(
            "The heuristics are orders of magnitude faster than MCTS (≥ 10× per decision)",
            f"heuristics {heur_ms:.4f} ms, MCTS {mcts_ms:.3f} ms per decision "
            f"(ratio {mcts_ms / heur_ms:.0f}×)",
            bool(mcts_ms / heur_ms >= 10),
        )
    gaps = gap_rows(evals, report.beta)
    if not gaps.empty and not gaps["Oracle P1"].isna().all():
        g = gaps.set_index(["k", "sigma_noise"])
        inc_k = all(
            g.loc[(0.0, s), "Oracle CE"] < g.loc[(15.0, s), "Oracle CE"]
            for s in (0.5, 2.0, 5.0)
            if (0.0, s) in g.index and (15.0, s) in g.index
        )
        inc_s = all(
            g.loc[(k, 0.5), "Oracle CE"] < g.loc[(k, 5.0), "Oracle CE"]
            for k in (0.0, 4.0, 15.0)
            if (k, 0.5) in g.index and (k, 5.0) in g.index
        )
        claim(
            "The gap to MCTS Oracle grows with k at fixed σ (CE, k = 0 → 15)",
            ", ".join(
                f"σ={s:g}: {_fmt(g['Oracle CE'].get((0.0, s)))} → "
                f"{_fmt(g['Oracle CE'].get((15.0, s)))}"
                for s in (0.5, 2.0, 5.0)
            ),
            inc_k,
        )
        claim(
            "The gap to MCTS Oracle grows with σ_noise at fixed k (CE, σ = 0.5 → 5)",
            ", ".join(
                f"k={k:g}: {_fmt(g['Oracle CE'].get((k, 0.5)))} → "
                f"{_fmt(g['Oracle CE'].get((k, 5.0)))}"
                for k in (0.0, 4.0, 15.0)
            ),
            inc_s,
        )
        worst = g["Oracle P1"].idxmax()
        claim(
            "The largest gap (P1, to MCTS Oracle) is at k=15, σ=5",
            f"largest P1 gap {g['Oracle P1'].max():.2f} at ({worst[0]:g}, {worst[1]:g})",
            tuple(worst) == HEADLINE,
        )
    sweep = alpha_table(tuning, report.beta)
    if not sweep.empty and sweep["k"].nunique() >= 2:
        best = sweep.loc[sweep.groupby(["k", "mode"])["P1"].idxmax()]
        by_mode = best.groupby("mode")["alpha"].nunique()
        claim(
            "The best tail-performing CVaR α is regime-dependent (differs between k=7 and k=15)",
            "; ".join(
                f"k={r.k:g} {r.mode}: α={r.alpha:g} (P1 {r.P1:.2f})" for r in best.itertuples()
            ),
            bool((by_mode > 1).any()),
        )
        k15 = sweep[sweep["k"] == 15.0].pivot(index="alpha", columns="mode", values="P1")
        if {"greedy", "exploratory"} <= set(k15.columns):
            diff = (k15["exploratory"] - k15["greedy"]).dropna()
            mid = diff[(diff.index > 0.1) & (diff.index < 0.9)]
            high = diff[diff.index >= 0.9]
            verdict: bool | str | None = None
            if len(high) and len(mid):
                if (mid > 0).all() and (high < 0).all():
                    verdict = True
                elif (mid > 0).any() and (high < 0).all():
                    improved = ", ".join(f"{a:g}" for a in mid.index[mid > 0])
                    verdict = f"partly holds (improves only at α = {improved})"
                else:
                    verdict = False
            claim(
                "At k=15 exploration improves P1 for intermediate α (0.1 < α < 0.9) but degrades "
                "it for very large α (≥ 0.9)",
                "expl − greedy P1: " + ", ".join(f"α={a:g}: {d:+.2f}" for a, d in diff.items()),
                verdict,
            )
    claim(
        "Entropic tail selection is less sensitive to its tuning parameter than CVaR",
        "β is fixed at 0.5 throughout (as in the paper); no β sweep was run",
        None,
    )
    report.add(
        "## (f) Claims of the paper, tested here\n\nDefaults are SPEC's; none was changed to "
        "make a claim hold.\n\n" + report.table(pd.DataFrame(claims), "claims")
    )
