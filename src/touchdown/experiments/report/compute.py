"""(b) Compute time per decision, beside the paper's own table (where the experiment is the
paper's setup), and the speed claim (model §8).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from touchdown.errors import TouchdownError
from touchdown.experiments.report import paper_tables
from touchdown.experiments.report.base import (
    HEADLINE,
    PAPER_HEURISTICS,
    Report,
    Rows,
    aligned,
    dedupe,
    label,
    ordered,
    regime,
    regime_text,
)
from touchdown.experiments.report.claims import (
    CLAIM_RESAMPLES,
    ClaimResult,
    Evidence,
    decide,
    not_tested,
)
from touchdown.experiments.report.header import is_paper_setup
from touchdown.experiments.report.primary import MCTS_PAIRS
from touchdown.paired import Contrast, bootstrap_metric, interval
from touchdown.results import load_results

#: "Orders of magnitude faster": at least this ratio of mean decision times.
SPEED_RATIO = 10.0


def timed_rows(rows: Rows, k: float, sigma: float) -> pd.DataFrame | None:
    """The evaluation rows of one regime whose decisions were timed one by one (a ``step_ms``
    list: episodes run through ``run_episode``, e.g. MCTS or a ``timed`` study), one per
    (world, policy), with ``timed_mean`` = the episode's mean ms per decision; None if the
    rows predate those lists.
    """
    needed = ["study", "role", "seed", "k", "sigma_noise", "sensor", "terrain", "grid"]
    if "step_ms" in rows.raw:  # rows made in memory with their lists
        frame = rows.raw
    else:
        try:
            frame = load_results(
                rows.out,
                decision_times=True,
                columns=[*needed, "policy", "policy_order", "step_ms"],
                regime=(k, sigma),
            )
        except TouchdownError:  # in-memory rows without lists, and no shards to read them
            return None
    if "step_ms" not in frame or frame.empty:
        return None
    frame = frame[(frame["sensor"] == rows.sensor) & (frame["terrain"] == rows.terrain)]
    # None (batched rows) or NaN (shards written before the lists) mean "not timed alone"
    frame = frame[frame["step_ms"].map(lambda v: hasattr(v, "__len__") and len(v) > 0)]
    frame = regime(dedupe(frame[frame["role"] == "eval"]), k, sigma)
    return frame.assign(timed_mean=[float(np.mean(v)) for v in frame["step_ms"]])


def decision_times(rows: Rows, k: float, sigma: float) -> dict[str, tuple[float, float]] | None:
    """(mean, median) over all decisions (not of per-episode medians) of each policy in one
    regime whose decisions were timed one by one; None if the rows predate those lists.
    """
    frame = timed_rows(rows, k, sigma)
    if frame is None:
        return None
    out = {}
    for policy, group in frame.groupby("policy", sort=False):
        ms = np.concatenate([np.asarray(v) for v in group["step_ms"]])
        out[str(policy)] = (float(ms.mean()), float(np.median(ms)))
    return out


def compute_table(rows: Rows) -> tuple[pd.DataFrame, tuple[float, float]]:
    """Per policy: mean ms per decision and a median, in the headline regime (or the first
    evaluation regime if it is absent). ``median of`` says what the median is taken over:
    every decision (episodes timed decision by decision), the batched engine's block time
    per decision (it does not time decisions one by one), or per-episode medians (rows
    written before per-decision times were stored).
    """
    frame = rows.regime(*HEADLINE)
    where = HEADLINE
    if frame.empty and not rows.evals.empty:
        where = (float(rows.evals["k"].iloc[0]), float(rows.evals["sigma_noise"].iloc[0]))
        frame = rows.regime(*where)
    table = ordered(
        frame.groupby("policy", sort=False)
        .agg(
            label=("label", "first"),
            mean_ms=("step_ms_mean", "mean"),
            median_ms=("step_ms_median", "median"),
            episodes=("grid", "size"),
        )
        .reset_index()
    )
    times = decision_times(rows, *where)
    if times is None:
        table["median of"] = "per-episode medians"
    else:
        timed = table["policy"].isin(list(times))
        for column, n in (("mean_ms", 0), ("median_ms", 1)):
            table[column] = [
                times[p][n] if p in times else m
                for p, m in zip(table["policy"], table[column], strict=True)
            ]
        table["median of"] = np.where(
            timed,
            "all decisions (timed one by one)",
            "batched block time per decision, looks included",
        )
    return table, where


def compute_product(report: Report, rows: Rows) -> list[ClaimResult]:
    """(b) Decision time per policy, and the paper's numbers beside them."""
    if rows.evals.empty:
        report.missing(
            "(b) Compute time per decision",
            f"no evaluation rows under the `{rows.sensor}` sensor on the `{rows.terrain}` terrain",
        )
        return []
    table, where = compute_table(rows)
    paper = paper_tables.compute_time().merge(table[["policy", "label", "mean_ms", "median_ms"]],
                                              on="policy", how="inner")  # fmt: skip
    paper = paper.assign(
        **{
            "mean ms − paper": paper["mean_ms"] - paper["paper mean ms"],
            "mean ratio (here / paper)": paper["mean_ms"] / paper["paper mean ms"],
            "median ms − paper": paper["median_ms"] - paper["paper median ms"],
            "median ratio (here / paper)": paper["median_ms"] / paper["paper median ms"],
        }
    )
    paper = paper[["label", "policy", "paper mean ms", "mean_ms", "mean ms − paper",
                   "mean ratio (here / paper)", "paper median ms", "median_ms",
                   "median ms − paper", "median ratio (here / paper)"]]  # fmt: skip
    text = (
        f"## (b) Compute time per decision {regime_text(*where)}\n\n"
        "Mean over all decisions and a median (the `median of` column says over what), in "
        "ms, measured inside the sweep (its worker processes share the machine). The "
        "single-threaded tables of `benchmarks/step_time.py` and `benchmarks/mcts_time.py` "
        "are the clean measurement.\n\n"
        + report.table(
            table[["label", "policy", "mean_ms", "median_ms", "median of", "episodes"]],
            "compute_time",
            floatfmt=".4f",
        )
    )
    if not paper.empty and is_paper_setup(rows.manifest):
        text += (
            "\n\nBeside the paper's Table `tab:compute_time` (its machine: single-threaded "
            "AMD Ryzen 9 9900X3D; a different implementation), with the difference:\n\n"
            + report.table(paper, "compute_time_vs_paper", floatfmt=".4g")
        )
    report.add(text)
    return []


def claim_heuristics_faster(rows: Rows) -> ClaimResult:
    """Mean decision time of the MCTS baselines ≥ 10× that of the paper's heuristics.

    The times are what the rows hold: each decision timed alone (model §7) by the sweep, in
    its worker processes, which share the machine with each other — not an idle
    single-threaded timing (``benchmarks/step_time.py`` and ``benchmarks/mcts_time.py`` give
    that). The claim's text says so, and names what makes the frozen-belief MCTS cheap: its
    rollouts are memoised per (cell, altitude) (:mod:`touchdown.mcts.memo`).
    """
    text = (
        "The heuristics are orders of magnitude faster than MCTS (mean decision time ratio "
        f"MCTS / heuristics ≥ {SPEED_RATIO:g}, {regime_text(*HEADLINE)}; each decision timed "
        "alone inside the sweep's worker processes, which share the machine, not an idle "
        "single-threaded timing; the frozen-belief MCTS memoises its greedy rollouts per "
        "(cell, altitude), so its 700 iterations cost a fraction of a millisecond)"
    )
    # decision times alone (model §7): only episodes timed decision by decision count, not
    # the batched engine's block time (which includes the looks)
    frame = timed_rows(rows, *HEADLINE)
    if frame is None:
        frame = pd.DataFrame(columns=["policy"])
    mcts = [a for a, _ in MCTS_PAIRS]
    heuristics = [p for p in PAPER_HEURISTICS if p in set(frame["policy"])]
    present = set(frame["policy"])
    absent = [p for p in mcts if p not in present]
    if absent or not heuristics:
        what = ", ".join(absent) if absent else "the paper's heuristics"
        return not_tested(text, f"no per-decision times of {what} at {regime_text(*HEADLINE)}")
    times = aligned(frame, [*heuristics, *mcts], column="timed_mean")
    if len(times) == 0:
        return not_tested(text, "no grid on which the heuristics and MCTS were both timed")
    point, boot = bootstrap_metric(times, "mean", rows.beta, CLAIM_RESAMPLES, rows.seed)
    h = len(heuristics)
    ratio = float(point[h:].mean() / point[:h].mean())
    sample = boot[:, h:].mean(axis=1) / boot[:, :h].mean(axis=1)
    lo, hi = interval(sample)
    evidence = Evidence(
        "MCTS / heuristics mean ms per decision",
        Contrast(len(times), ratio, lo, hi, sample),
        sign=1,
        threshold=SPEED_RATIO,
    )
    note = (
        f"heuristics {point[:h].mean():.4f} ms ({', '.join(label(p) for p in heuristics)}), "
        f"MCTS {point[h:].mean():.3f} ms (rollouts memoised per (cell, altitude))"
    )
    return decide(text, [evidence], note=note)


CLAIMS = (claim_heuristics_faster,)
