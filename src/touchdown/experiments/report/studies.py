"""Every study and every regime an experiment ran: its summary table and figure (model §8).

This product needs no paper policy or regime: a user's own experiment, in any regimes, with
any policies, sensors and terrains, gets one table (mean, P1, CE with 95 % bootstrap
intervals) and one figure per (study, sensor, terrain, regime), and with a baseline a paired
comparison of every policy against it on the same grids.
"""

from __future__ import annotations

import functools
import re

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from touchdown.experiments.report.base import Report, Rows, ordered, regime, regimes
from touchdown.experiments.report.claims import ClaimResult
from touchdown.experiments.report.primary import COLUMNS
from touchdown.files import atomic_write
from touchdown.paired import N_BOOT
from touchdown.results import paired_table
from touchdown.sweep import summary_table

_PAIRED_COLUMNS = [
    "label", "policy", "grids", "wins", "ties", "losses", "mean", "mean_lo", "mean_hi",
    "p1", "p1_lo", "p1_hi", "ce", "ce_lo", "ce_hi",
]  # fmt: skip


def study_figure(report: Report, table: pd.DataFrame, name: str, title: str) -> str:
    """A light figure of a summary table: mean, P1 and CE with their 95 % intervals per
    policy on one axis (PNG only: a large experiment has one per regime).
    """
    n = len(table)
    fig, ax = plt.subplots(figsize=(9, 0.32 * n + 1.4))
    y = np.arange(n)[::-1]
    for offset, (col, colour, name_) in zip(
        (0.22, 0.0, -0.22),
        (("mean", "tab:blue", "mean"), ("p1", "tab:red", "P1"), ("ce", "tab:green", "CE")),
        strict=True,
    ):
        values = table[col].to_numpy()
        err = np.vstack([values - table[f"{col}_lo"].to_numpy(), table[f"{col}_hi"] - values])
        ax.errorbar(values, y + offset, xerr=err, fmt="o", ms=3, color=colour, label=name_)
    ax.set_yticks(y, list(table["label"]))
    ax.set_xlabel("landing value (higher is better), 95 % bootstrap intervals")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(title, fontsize=9)
    fig.subplots_adjust(
        left=0.25, right=0.98, top=1 - 0.5 / (0.32 * n + 1.4), bottom=0.6 / (0.32 * n + 1.4)
    )
    path = report.out / "figures"
    path.mkdir(parents=True, exist_ok=True)
    atomic_write(path / f"{name}.png", functools.partial(fig.savefig, dpi=100, format="png"))
    plt.close(fig)
    return f"![{name}](figures/{name}.png)"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def _regimes(frame: pd.DataFrame, terrain: str) -> list[tuple[float, float | None, pd.DataFrame]]:
    """(k, σ_noise, rows) per regime; a physical terrain sets σ_noise per grid, so its regime
    is k alone (σ_noise None).
    """
    if terrain == "smooth":
        return [(k, sigma, regime(frame, k, sigma)) for k, sigma in regimes(frame)]
    return [(float(k), None, sub) for k, sub in frame.groupby("k", sort=True)]


def study_product(
    report: Report, rows: Rows, baseline: str | None = None, n_boot: int = N_BOOT
) -> list[ClaimResult]:
    """Per (study, sensor, terrain, regime): the summary table and figure; with ``baseline``,
    the paired comparison against it wherever it ran.
    """
    frame = rows.all
    parts = ["## Every study and regime\n\nEvery (study, sensor, terrain, regime) the "
             "experiment ran, from its own rows (evaluation rows are deduplicated: a grid and "
             "policy run by two studies is shown under the first)."]  # fmt: skip
    baseline_key = None
    if baseline is not None:
        from touchdown.policies import PolicySpec

        baseline_key = PolicySpec.parse(baseline).key
        parts.append(
            f"Paired comparisons against `{baseline_key}`: per-grid win/tie/loss and "
            "policy − baseline differences of mean, P1 and CE with paired-bootstrap 95 % "
            "intervals (grids resampled)."
        )
    for study, by_study in frame.groupby("study", sort=False):
        role = str(by_study["role"].iloc[0])
        parts.append(f"### Study `{study}` ({role})")
        for (sensor, terrain), sub in by_study.groupby(["sensor", "terrain"], sort=False):
            for k, sigma, here in _regimes(sub, terrain):
                noise = f"s{sigma:g}" if sigma is not None else terrain
                name = _slug(f"study_{study}__{sensor}__{terrain}__k{k:g}__{noise}")
                table = ordered(summary_table(here, rows.beta))
                grids = int(here.groupby("policy")["grid"].nunique().max())
                spread = (
                    f"σ_noise = {sigma:g}"
                    if sigma is not None
                    else "σ_noise per grid (the terrain's refinement std)"
                )
                where = (
                    f"k = {k:g}, {spread}, sensor `{sensor}`, terrain `{terrain}`, {grids} grids"
                )
                image = study_figure(report, table, name, f"{study}: {where}".replace("`", ""))
                block = f"#### {where}\n\n{image}\n\n" + report.table(table[COLUMNS], name)
                if baseline_key is not None and baseline_key in set(here["policy"]):
                    versus = paired_table(here, baseline_key, rows.beta, n_boot=n_boot)
                    if not versus.empty:
                        block += f"\n\nAgainst `{baseline_key}`:\n\n" + report.table(
                            versus[_PAIRED_COLUMNS], f"{name}__vs_baseline"
                        )
                elif baseline_key is not None:
                    block += f"\n\n`{baseline_key}` did not run here."
                parts.append(block)
    report.add("\n\n".join(parts))
    return []


def baseline_table(rows: Rows, baseline: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Every evaluation policy against ``baseline``, per (sensor, terrain, regime)."""
    return paired_table(rows.all[rows.all["role"] == "eval"], baseline, rows.beta, n_boot=n_boot)
