"""Every study and every regime an experiment ran: its summary table and figure (SPEC §8).

This product needs no paper policy or regime: a user's own experiment, in any regimes, with
any policies, sensors and terrains, gets one table (mean, P1, CE with 95 % bootstrap
intervals) and one figure per (study, sensor, terrain, regime), and with a baseline a paired
comparison of every policy against it on the same grids.
"""

from __future__ import annotations

import re

import pandas as pd

from touchdown.experiments.report.base import Report, Rows, ordered, regime, regimes
from touchdown.experiments.report.claims import ClaimResult
from touchdown.experiments.report.primary import COLUMNS, figure_results
from touchdown.paired import N_BOOT
from touchdown.results import paired
from touchdown.sweep import summary_table

_PAIRED_COLUMNS = [
    "label", "policy", "grids", "wins", "ties", "losses", "mean", "mean_lo", "mean_hi",
    "p1", "p1_lo", "p1_hi", "ce", "ce_lo", "ce_hi",
]  # fmt: skip


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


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
            for k, sigma in regimes(sub):
                here = regime(sub, k, sigma)
                name = _slug(f"study_{study}__{sensor}__{terrain}__k{k:g}__s{sigma:g}")
                table = ordered(summary_table(here, rows.beta))
                figure_results(report, table, name, here, (k, sigma))
                grids = int(here.groupby("policy")["grid"].nunique().max())
                block = (
                    f"#### k = {k:g}, σ_noise = {sigma:g}, sensor `{sensor}`, terrain "
                    f"`{terrain}`, {grids} grids\n\n![{name}](figures/{name}.png)\n\n"
                    + report.table(table[COLUMNS], name)
                )
                if baseline_key is not None and baseline_key in set(here["policy"]):
                    versus = paired(here, baseline_key, rows.beta, n_boot=n_boot)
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
    return paired(rows.all[rows.all["role"] == "eval"], baseline, rows.beta, n_boot=n_boot)
