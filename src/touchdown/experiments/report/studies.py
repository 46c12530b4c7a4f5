"""Every study and every regime an experiment ran: its summary table and figure, and its
paired table and figure against the study's baseline (model §8).

This product needs no paper policy or regime: a user's own experiment, in any regimes, with
any policies, sensors and terrains, gets per (study, sensor, terrain, regime) one summary
table (every registered metric of :mod:`touchdown.metrics` with its 95 % bootstrap interval)
and figure, and one paired comparison of every policy against the study's baseline on the
same grids (win/tie/loss and the difference of every metric with its paired-bootstrap
interval), as a table and a figure. The baseline is ``report --baseline`` where it ran, else
the study's ``baseline`` key, else ``mean`` if the study ran it, else its first policy.
"""

from __future__ import annotations

import functools
import re
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from touchdown.experiments.report.base import Report, Rows, ordered, regime, regimes
from touchdown.experiments.report.claims import ClaimResult
from touchdown.files import atomic_write
from touchdown.metrics import METRICS, summary_columns
from touchdown.paired import N_BOOT
from touchdown.policies import PolicySpec
from touchdown.results import paired_columns, paired_table
from touchdown.sweep import summary_table

#: Colours of the metrics in a figure, by registry order.
_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _save_png(report: Report, fig: plt.Figure, name: str) -> str:
    path = report.out / "figures"
    path.mkdir(parents=True, exist_ok=True)
    atomic_write(path / f"{name}.png", functools.partial(fig.savefig, dpi=100, format="png"))
    plt.close(fig)
    return f"![{name}](figures/{name}.png)"


def _value_metrics(table: pd.DataFrame) -> tuple[list[Any], list[Any]]:
    """The registered metrics in ``table``: those on the landing value's scale, and the
    probabilities (hazard rate), which get a panel of their own.
    """
    shown = [m for m in METRICS.values() if f"{m.column}_lo" in table]
    values = [m for m in shown if m.higher_is_better]
    return values, [m for m in shown if not m.higher_is_better]


def study_figure(report: Report, table: pd.DataFrame, name: str, title: str) -> str:
    """A light figure of a summary table: every metric with its 95 % interval per policy —
    the landing-value metrics on one axis, the hazard rate (and any lower-is-better metric)
    on a second (PNG only: a large experiment has one per regime).
    """
    n = len(table)
    values, rates = _value_metrics(table)
    height = 0.32 * n + 1.4
    fig, axes = plt.subplots(
        1, 1 + bool(rates), figsize=(9 + 3.5 * bool(rates), height), squeeze=False,
        sharey=True, gridspec_kw={"width_ratios": [3, 1] if rates else [1]},
    )  # fmt: skip
    y = np.arange(n)[::-1]
    for ax, group in zip(axes[0], (values, rates), strict=False):
        offsets = np.linspace(0.22, -0.22, len(group)) if len(group) > 1 else [0.0]
        for offset, m in zip(offsets, group, strict=True):
            colour = _COLOURS[list(METRICS).index(m.name) % len(_COLOURS)]
            v = table[m.column].to_numpy(dtype=float)
            err = np.vstack(
                [v - table[f"{m.column}_lo"].to_numpy(), table[f"{m.column}_hi"].to_numpy() - v]
            )
            ax.errorbar(v, y + offset, xerr=err, fmt="o", ms=3, color=colour, label=m.label,
                        capsize=2)  # fmt: skip
        ax.grid(axis="x", alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    axes[0, 0].set_yticks(y, list(table["label"]))
    axes[0, 0].set_xlabel("landing value (higher is better), 95 % bootstrap intervals")
    if rates:
        top = max(float(table[f"{m.column}_hi"].max()) for m in rates)
        axes[0, 1].set_xlim(-0.02, max(0.1, min(1.0, top) * 1.1))  # a probability's scale
        axes[0, 1].set_xlabel("probability (lower is better)")
    fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.2, right=0.98, top=1 - 0.5 / height, bottom=0.6 / height,
                        wspace=0.05)  # fmt: skip
    return _save_png(report, fig, name)


def paired_figure(report: Report, versus: pd.DataFrame, name: str, title: str) -> str:
    """Policy − baseline of every metric with its paired-bootstrap 95 % interval, one panel
    per metric, a line at 0 (PNG).
    """
    shown = [m for m in METRICS.values() if f"{m.column}_lo" in versus]
    n = len(versus)
    height = 0.32 * n + 1.6
    fig, axes = plt.subplots(1, len(shown), figsize=(3.4 * len(shown) + 2, height),
                             sharey=True, squeeze=False)  # fmt: skip
    y = np.arange(n)[::-1]
    for ax, m in zip(axes[0], shown, strict=True):
        v = versus[m.column].to_numpy(dtype=float)
        err = np.vstack(
            [v - versus[f"{m.column}_lo"].to_numpy(), versus[f"{m.column}_hi"].to_numpy() - v]
        )
        colour = _COLOURS[list(METRICS).index(m.name) % len(_COLOURS)]
        ax.errorbar(v, y, xerr=err, fmt="o", ms=4, color=colour, capsize=3)
        ax.axvline(0.0, color="0.3", lw=0.8)
        better = "higher" if m.higher_is_better else "lower"
        ax.set_title(f"Δ{m.label} ({better} is better)", fontsize=9)
        ax.grid(axis="x", alpha=0.3)
    axes[0, 0].set_yticks(y, list(versus["label"]))
    fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.2, right=0.98, top=1 - 0.55 / height, bottom=0.35 / height,
                        wspace=0.08)  # fmt: skip
    return _save_png(report, fig, name)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def _regimes(frame: pd.DataFrame, terrain: str) -> list[tuple[float, float | None, pd.DataFrame]]:
    """(k, σ_noise, rows) per regime; a physical terrain sets σ_noise per grid, so its regime
    is k alone (σ_noise None).
    """
    if terrain == "smooth":
        return [(k, sigma, regime(frame, k, sigma)) for k, sigma in regimes(frame)]
    return [(float(k), None, sub) for k, sub in frame.groupby("k", sort=True)]


def study_baseline(
    study: str, frame: pd.DataFrame, manifest: dict[str, Any], asked: str | None
) -> str:
    """The baseline of a study's paired tables (module docstring)."""
    present = list(
        frame.sort_values("policy_order", kind="stable")["policy"].drop_duplicates()
        if "policy_order" in frame
        else frame["policy"].drop_duplicates()
    )
    if asked is not None and asked in present:
        return asked
    for entry in manifest.get("studies", []):
        if entry.get("name") == study and entry.get("baseline") in present:
            return str(entry["baseline"])
    return "mean" if "mean" in present else str(present[0])


def _table_columns(table: pd.DataFrame) -> list[str]:
    return [c for c in ("label", "policy", "n") if c in table] + summary_columns(table.columns)


def study_product(
    report: Report, rows: Rows, baseline: str | None = None, n_boot: int = N_BOOT
) -> list[ClaimResult]:
    """Per (study, sensor, terrain, regime): the summary table and figure, and the paired
    table and figure against the study's baseline (module docstring).
    """
    frame = rows.all
    parts = ["## Every study and regime\n\nEvery (study, sensor, terrain, regime) the "
             "experiment ran, from its own rows (evaluation rows are deduplicated: a grid and "
             "policy run by two studies is shown under the first). Against the baseline: "
             "per-grid win/tie/loss and policy − baseline differences of every metric with "
             "paired-bootstrap 95 % intervals (grids resampled); a lower hazard rate is "
             "better."]  # fmt: skip
    asked = PolicySpec.parse(baseline).key if baseline is not None else None
    for study, by_study in frame.groupby("study", sort=False):
        role = str(by_study["role"].iloc[0])
        base = study_baseline(str(study), by_study, rows.manifest, asked)
        parts.append(f"### Study `{study}` ({role}), baseline {PolicySpec.parse(base).label}")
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
                caption = f"{study}: {where}".replace("`", "")
                image = study_figure(report, table, name, caption)
                block = f"#### {where}\n\n{image}\n\n" + report.table(
                    table[_table_columns(table)], name
                )
                if base in set(here["policy"]) and here["policy"].nunique() > 1:
                    versus = ordered(paired_table(here, base, rows.beta, n_boot=n_boot))
                    if not versus.empty:
                        label = PolicySpec.parse(base).label
                        figure = paired_figure(
                            report, versus, f"{name}__vs_baseline",
                            f"{caption}: policy − {label}, paired 95 % intervals",
                        )  # fmt: skip
                        block += (
                            f"\n\nAgainst {label} (`{base}`), paired on the same grids:\n\n"
                            f"{figure}\n\n"
                            + report.table(versus[paired_columns(versus)], f"{name}__vs_baseline")
                        )
                parts.append(block)
    report.add("\n\n".join(parts))
    return []


def baseline_table(rows: Rows, baseline: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Every evaluation policy against ``baseline``, per (sensor, terrain, regime)."""
    return paired_table(rows.all[rows.all["role"] == "eval"], baseline, rows.beta, n_boot=n_boot)
