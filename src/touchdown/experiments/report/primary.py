"""(a) Primary results: mean, P1, CE per policy in the headline regime, and its claims
(model §8).
"""

from __future__ import annotations

import functools

import pandas as pd

from touchdown.experiments.report.alpha import alpha_table
from touchdown.experiments.report.base import (
    HEADLINE,
    MEAN_POLICIES,
    PAPER_HEURISTICS,
    Report,
    Rows,
    is_heuristic,
    ordered,
    regime_text,
)
from touchdown.experiments.report.claims import (
    MARGIN,
    ClaimResult,
    Evidence,
    coincidence_note,
    coinciding,
    decide,
    difference,
    missing_policies,
    not_tested,
)
from touchdown.experiments.report.picks import tuned_pick
from touchdown.files import atomic_write
from touchdown.metrics import summary_columns
from touchdown.plots import primary_figure
from touchdown.policies import PolicySpec
from touchdown.sweep import summary_table

#: The columns of the primary table.
COLUMNS = [
    "label", "policy", "n", "mean", "mean_lo", "mean_hi", "p1", "p1_lo", "p1_hi",
    "ce", "ce_lo", "ce_hi", "p5", "minimum", "std",
]  # fmt: skip
WHERE = f"at {regime_text(*HEADLINE)}"
#: The paper's exploratory risk-averse heuristics.
RISK_EXPLORATORY = ("entropic-cell:explore", "entropic-max:explore", "cvar:explore:alpha=0.25")
#: MCTS variant → the exploratory heuristic on the same score (the paper's pairing).
MCTS_PAIRS = (
    ("mcts-mean", "mean:explore"),
    ("mcts-cvar:alpha=0.8", "cvar:explore:alpha=0.25"),
    ("mcts-entropic-max", "entropic-max:explore"),
)


def primary_table(rows: Rows) -> pd.DataFrame | None:
    """The summary table of the headline regime in the paper's order, or None if absent."""
    frame = rows.regime(*HEADLINE)
    if frame.empty:
        return None
    return ordered(summary_table(frame, rows.beta))


def primary_product(
    report: Report, rows: Rows, name: str = "primary", level: str = "## (a) "
) -> list[ClaimResult]:
    """(a) Mean, P1, CE per policy at (k, σ) = (15, 5), table and figure; ``level`` starts
    its heading (another product showing it as a subsection passes e.g. ``"### "``).
    """
    table = primary_table(rows)
    heading = f"{level}Primary results {regime_text(*HEADLINE)}, sensor `{rows.sensor}`"
    if table is None:
        report.add(f"{heading}\n\nMissing: no evaluation rows {WHERE}.")
        return []
    figure_results(report, table, name, rows.regime(*HEADLINE), HEADLINE, rows.beta)
    report.add(
        f"{heading}\n\n![{name}](figures/{name}.png)\n\n"
        + report.table(table[[*COLUMNS[:3], *summary_columns(table.columns)]], name)
    )
    return []


def figure_results(
    report: Report,
    table: pd.DataFrame,
    name: str,
    frame: pd.DataFrame,
    where: tuple[float, float],
    beta: float,
) -> None:
    """The primary figure of a summary table, titled from its rows."""
    path = report.out / "figures"
    path.mkdir(parents=True, exist_ok=True)
    grids = int(frame.groupby("policy")["grid"].nunique().max())
    sensors = ", ".join(dict.fromkeys(frame["sensor"])) if "sensor" in frame else ""
    title = (
        f"Landing value at k = {where[0]:g}, σ_noise = {where[1]:g} over {grids} grids"
        f"{' (' + sensors + ' sensor)' if sensors else ''} (95 % bootstrap intervals)"
    )
    for ext in ("png", "pdf"):
        atomic_write(
            path / f"{name}.{ext}",
            functools.partial(
                primary_figure, table.reset_index(drop=True), title=title, fmt=ext, beta=beta
            ),
        )


def tuned_greedy_cvar(rows: Rows, present: set[str]) -> str:
    """Greedy CVaR at the α the tuning sweep chose for k = 15 (best CE on the tuning grids),
    if it was evaluated; otherwise the paper's ``cvar:alpha=0.8``.
    """
    sweep = alpha_table(rows.tuning, rows.beta)
    if sweep.empty:
        return "cvar:alpha=0.8"
    greedy = sweep[(sweep["k"] == HEADLINE[0]) & (sweep["mode"] == "greedy")]
    if greedy.empty:
        return "cvar:alpha=0.8"
    key = PolicySpec("cvar", alpha=float(greedy.loc[greedy["CE"].idxmax(), "alpha"])).key
    return key if key in present else "cvar:alpha=0.8"


def claim_risk_averse_beat_mean(rows: Rows) -> ClaimResult:
    """Every exploratory risk-averse policy and CVaR at its tuned α beat Mean (P1 and CE);
    policies that coincide on the evaluation grids are named and counted once.
    """
    text = (
        f"{WHERE.capitalize()} every exploratory risk-averse policy and CVaR at its tuned α "
        "beat Mean on P1 and CE"
    )
    frame = rows.regime(*HEADLINE)
    present = set(frame["policy"]) if not frame.empty else set()
    policies = [*RISK_EXPLORATORY, tuned_greedy_cvar(rows, present)]
    missing = missing_policies(frame, ["mean", *policies], WHERE)
    if missing:
        return not_tested(text, missing)
    groups = coinciding(frame, policies)
    evidence = [
        difference(frame, g[0], "mean", m, rows.beta, seed=rows.seed)
        for g in groups
        for m in ("p1", "ce")
    ]
    return decide(text, evidence, note=coincidence_note(frame, groups))


def _risk_averse(present: set[str]) -> list[str]:
    return [p for p in PAPER_HEURISTICS if p in present and p not in MEAN_POLICIES]


def _best_risk_averse(rows: Rows, stat: int) -> tuple[pd.DataFrame, str, str]:
    """(headline evaluation rows, the risk-averse heuristic picked on the tuning grids by
    summary ``stat`` (0 mean, 1 P1, 2 CE), its note); the pick is "" and the note says what is
    missing when something is.
    """
    frame = rows.regime(*HEADLINE)
    missing = missing_policies(frame, ["mean"], WHERE)
    risk = _risk_averse(set(frame["policy"])) if not frame.empty else []
    if missing or not risk:
        return frame, "", missing or f"no risk-averse heuristic of the paper {WHERE}"
    best, note = tuned_pick(rows, risk, stat)
    return frame, best, note


def claim_mean_fares_well_on_average(rows: Rows) -> ClaimResult:
    """Mean's average landing value is at least (non-inferiority, margin MARGIN) the best
    risk-averse heuristic's, the best picked on the tuning grids.
    """
    text = (
        f"Mean targeting fares well on the average {WHERE}: its mean is at least the best "
        f"risk-averse heuristic's mean (non-inferiority: Mean − best > −{MARGIN:g})"
    )
    frame, best, note = _best_risk_averse(rows, 0)
    if not best:
        return not_tested(text, note)
    evidence = [
        difference(frame, "mean", best, "mean", rows.beta, threshold=-MARGIN, seed=rows.seed)
    ]
    return decide(text, evidence, note=f"best risk-averse {note}")


def claim_mean_weaker_in_tail(rows: Rows) -> ClaimResult:
    """The best risk-averse heuristic (by CE, picked on the tuning grids) beats Mean on P1
    and CE.
    """
    text = (
        "…but is weaker in the lower tail: Mean has a lower P1 and CE than the best "
        f"risk-averse heuristic {WHERE}"
    )
    frame, best, note = _best_risk_averse(rows, 2)
    if not best:
        return not_tested(text, note)
    evidence = [difference(frame, best, "mean", m, rows.beta, seed=rows.seed) for m in ("p1", "ce")]
    return decide(text, evidence, note=f"best risk-averse {note}")


def claim_exploration_hinders_mean(rows: Rows) -> ClaimResult:
    """Mean expl is below Mean on P1 and CE."""
    text = (
        "On the tail, exploration hinders mean targeting (Mean expl below Mean on P1 and CE, "
        f"{WHERE})"
    )
    frame = rows.regime(*HEADLINE)
    missing = missing_policies(frame, ["mean", "mean:explore"], WHERE)
    if missing:
        return not_tested(text, missing)
    return decide(
        text,
        [
            difference(frame, "mean", "mean:explore", m, rows.beta, seed=rows.seed)
            for m in ("p1", "ce")
        ],
    )


def claim_strongest_heuristics(rows: Rows) -> ClaimResult:
    """Max σ expl and CVaR 0.25 expl each beat every other heuristic of the paper on CE;
    policies that coincide are named and counted once.
    """
    top = ("entropic-max:explore", "cvar:explore:alpha=0.25")
    text = f"The strongest non-MCTS strategies {WHERE} are Max σ expl and tuned CVaR expl (CE)"
    frame = rows.regime(*HEADLINE)
    missing = missing_policies(frame, top, WHERE)
    others = [p for p in PAPER_HEURISTICS if p not in top and p in set(frame["policy"])]
    if missing or not others:
        return not_tested(text, missing or f"no other heuristic of the paper {WHERE}")
    groups = coinciding(frame, [*top, *others])
    # the strongest: the groups holding a top policy; everything else is an "other"
    strong = [g for g in groups if g[0] in top]
    rest = [g for g in groups if g[0] not in top]
    if not rest:
        return not_tested(text, f"every other heuristic coincides with the strongest {WHERE}")
    evidence = [
        difference(frame, a[0], b[0], "ce", rows.beta, seed=rows.seed) for a in strong for b in rest
    ]
    return decide(text, evidence, note=coincidence_note(frame, groups))


def claim_max_beats_cell_headline(rows: Rows) -> ClaimResult:
    """Max σ beats C-wise σ on CE, greedy and exploratory, in the headline regime."""
    text = f"{WHERE.capitalize()} Max σ outperforms C-wise σ (CE, greedy and exploratory)"
    frame = rows.regime(*HEADLINE)
    pairs = (("entropic-max", "entropic-cell"), ("entropic-max:explore", "entropic-cell:explore"))
    missing = missing_policies(frame, [p for pair in pairs for p in pair], WHERE)
    if missing:
        return not_tested(text, missing)
    return decide(
        text, [difference(frame, a, b, "ce", rows.beta, seed=rows.seed) for a, b in pairs]
    )


def claim_only_mcts_cvar(rows: Rows) -> ClaimResult:
    """Only MCTS CVaR beats its exploratory counterpart on CE."""
    text = (
        "Only MCTS CVaR beats its exploratory counterpart on CE (MCTS Mean and MCTS Max σ do "
        f"not), {WHERE}"
    )
    frame = rows.regime(*HEADLINE)
    missing = missing_policies(frame, [p for pair in MCTS_PAIRS for p in pair], WHERE)
    if missing:
        return not_tested(text, missing)
    evidence = [
        difference(
            frame,
            a,
            b,
            "ce",
            rows.beta,
            sign=1 if a.startswith("mcts-cvar") else -1,
            seed=rows.seed,
        )
        for a, b in MCTS_PAIRS
    ]
    return decide(text, evidence)


def claim_heuristics_match_mcts(rows: Rows) -> ClaimResult:
    """The best closed-form heuristic (by CE, picked on the tuning grids) does at least as well
    (non-inferiority, margin MARGIN) as every lander-belief MCTS baseline on CE — hence as the
    best of them, with no pick among the MCTS on the grids they are tested on.
    """
    text = (
        "The closed-form heuristics perform comparably to or better than the lander-belief "
        f"MCTS baselines (best heuristic CE − MCTS CE > −{MARGIN:g} for every MCTS baseline, "
        f"{WHERE})"
    )
    frame = rows.regime(*HEADLINE)
    mcts = [a for a, _ in MCTS_PAIRS]
    missing = missing_policies(frame, mcts, WHERE)
    heuristics = (
        sorted(p for p in set(frame["policy"]) if is_heuristic(p)) if not frame.empty else []
    )
    if missing or not heuristics:
        return not_tested(text, missing or f"no closed-form heuristic {WHERE}")
    best, note = tuned_pick(rows, heuristics, 2)
    if not best:
        return not_tested(text, note)
    evidence: list[Evidence] = [
        difference(frame, best, m, "ce", rows.beta, threshold=-MARGIN, seed=rows.seed) for m in mcts
    ]
    return decide(text, evidence, note=f"best heuristic {note}")


CLAIMS = (
    claim_risk_averse_beat_mean,
    claim_mean_fares_well_on_average,
    claim_mean_weaker_in_tail,
    claim_exploration_hinders_mean,
    claim_strongest_heuristics,
    claim_max_beats_cell_headline,
    claim_only_mcts_cvar,
    claim_heuristics_match_mcts,
)
