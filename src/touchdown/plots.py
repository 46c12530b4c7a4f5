"""Figures drawn from summary tables (never from re-run episodes)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402

#: Policies that know more than the lander can (model §6): drawn apart as references.
REFERENCE_POLICIES = ("mcts-oracle", "mcts-blackbox", "oracle-exact")


def is_reference(policy: str) -> bool:
    """Whether a policy key names a high-information reference."""
    return policy.split(":")[0] in REFERENCE_POLICIES


def primary_figure(
    table: pd.DataFrame,
    path: str | Path,
    title: str,
    fmt: str | None = None,
    beta: float | None = None,
) -> None:
    """Mean, P1 and CE per policy with 95 % bootstrap intervals (model §8 product (a)).

    ``table`` is a :func:`touchdown.sweep.summary_table`. Written as PNG (and PDF when
    ``path`` ends in .pdf); ``beta``, the metric's β, goes in the CE panel's title.
    References are hatched grey, the lander's policies blue, MCTS policies orange.
    """
    metrics = [
        ("mean", "mean_lo", "mean_hi", "Mean landing value"),
        ("p1", "p1_lo", "p1_hi", "1st percentile (P1)"),
        ("ce", "ce_lo", "ce_hi", "Certainty equivalent (CE" + (f", β={beta:g})" if beta else ")")),
    ]
    labels = list(table["label"])
    y = np.arange(len(labels))[::-1]
    fig, axes = plt.subplots(1, 3, figsize=(14, 0.42 * len(labels) + 1.8), sharey=True)
    for ax, (col, lo, hi, name) in zip(axes, metrics, strict=True):
        values = table[col].to_numpy()
        lo_all = min(0.0, float(np.min(table[lo])))
        hi_all = float(np.max(table[hi]))
        # room for the labels on the right, and for a negative interval's cap on the left
        pad = 0.03 * (hi_all - lo_all) if lo_all < 0 else 0.0
        ax.set_xlim(lo_all - pad, hi_all + 0.15 * (hi_all - lo_all))
        err = np.vstack([values - table[lo].to_numpy(), table[hi].to_numpy() - values])
        for yi, policy, value, e_lo, e_hi in zip(
            y, table["policy"], values, err[0], err[1], strict=True
        ):
            ref = is_reference(policy)
            colour = "0.6" if ref else ("tab:orange" if policy.startswith("mcts") else "tab:blue")
            ax.barh(
                yi,
                value,
                color=colour,
                hatch="//" if ref else None,
                edgecolor="0.3",
                linewidth=0.5,
            )
            ax.errorbar(value, yi, xerr=[[e_lo], [e_hi]], color="black", capsize=3, lw=1)
            ax.text(
                max(value, 0.0) + e_hi + 0.01 * (hi_all - lo_all),
                yi,
                f"{value:.2f}",
                va="center",
                fontsize=8,
            )
        mean_rows = table.index[table["policy"] == "mean"]
        if len(mean_rows):
            ax.axvline(values[mean_rows[0]], color="tab:red", ls="--", lw=1, label="Mean (greedy)")
        ax.set_title(name)
        ax.set_xlabel("landing value (higher is better)")
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(y, labels)
    kinds = {
        "reference" if is_reference(p) else ("mcts" if p.startswith("mcts") else "heuristic")
        for p in table["policy"]
    }
    entries = [
        ("heuristic", plt.Rectangle((0, 0), 1, 1, color="tab:blue"), "closed-form heuristic"),
        ("mcts", plt.Rectangle((0, 0), 1, 1, color="tab:orange"), "MCTS (lander's belief)"),
        (
            "reference",
            plt.Rectangle((0, 0), 1, 1, facecolor="0.6", hatch="//", edgecolor="0.3"),
            "high-information reference",
        ),
    ]
    # a legend entry for each kind of policy the table holds (no MCTS entry without MCTS)
    shown: list[tuple[Artist, str]] = [(h, text) for kind, h, text in entries if kind in kinds]
    if (table["policy"] == "mean").any():
        shown.append((plt.Line2D([0], [0], color="tab:red", ls="--"), "Mean (greedy) baseline"))
    fig.legend(
        [h for h, _ in shown],
        [text for _, text in shown],
        loc="lower center",
        ncol=len(shown),
        frameon=False,
    )
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(Path(path), dpi=130, format=fmt)
    plt.close(fig)
