"""(j) Learned baselines (issue 22): a trained agent and a searched closed-form score against
the best paper heuristic and the best deployable planner.

Per (terrain, sensor, regime) of the evaluation rows that hold a ``learned`` or ``searched``
policy: each of them, the best paper heuristic *chosen on the tuning rows* (highest CE there,
as product (i) chooses it) and the best deployable planner of model §12 (chosen on the tuning
rows when they hold planners, else — said so in the text — on the evaluation rows): mean, P1,
CE, the per-decision time of the sweep's workers, and the cost of making the policy
(CPU-minutes and environment steps of training or of the CMA-ES search, read from the agent
or score file the policy names); then every learned row paired with the heuristic and the
planner on the grids all ran. The learning curves of every agent are one figure, from the
curve the agent file carries. Claims, one per learned policy and regime, use the paired rule
of product (f): "the searched score at least matches the best heuristic on CE" (issue 22's
goal; non-inferiority against the margin of model §8, as every "at least" claim) and "the
agent beats the best deployable planner on CE".
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

import touchdown.learn  # noqa: F401  (registers ``learned`` and ``searched``)
from touchdown.errors import TouchdownError
from touchdown.experiments.report.base import Report, Rows, aligned, label
from touchdown.experiments.report.claims import MARGIN, ClaimResult, decide, difference
from touchdown.experiments.report.deployable import (
    PLANNERS,
    _groups,
    _heading,
    _name,
    _same,
    best_heuristic,
)
from touchdown.paired import certainty_equivalent, paired_compare
from touchdown.policies import PolicySpec

#: The policies of issue 22, by name.
LEARNED = ("learned", "searched")


def cost_of(policy: str) -> dict[str, Any]:
    """CPU-minutes and environment steps it took to make ``policy`` (NaN for a policy that
    is not learned, or whose file cannot be read here).
    """
    spec = PolicySpec.parse(policy)
    none = {"cpu_minutes": np.nan, "env_steps": np.nan, "file": ""}
    if spec.name not in LEARNED:
        return none
    path = str(spec.option("path"))
    try:
        if spec.name == "learned":
            from touchdown.learn.training import read_meta

            state = read_meta(path)["state"]
            return {
                "cpu_minutes": state["cpu_seconds"] / 60,
                "env_steps": int(state["steps"]),
                "file": path,
            }
        from touchdown.learn.search import read_score

        raw = read_score(path)
        z0 = int(raw["params"]["z0"])
        return {
            "cpu_minutes": raw["cpu_seconds"] / 60,
            "env_steps": int(raw["episodes"]) * z0,
            "file": path,
        }
    except (TouchdownError, KeyError, TypeError):
        return none


def best_planner(evals: pd.DataFrame, tuning: pd.DataFrame, beta: float) -> tuple[str | None, str]:
    """(the deployable planner of highest CE, where it was chosen: ``tuning`` or ``eval``)."""
    for rows, where in ((tuning, "tuning"), (evals, "eval")):
        planners = rows[rows["policy"].map(_name).isin(PLANNERS)]
        if planners.empty:
            continue
        ces = {
            str(p): float(certainty_equivalent(g["landing_value"].to_numpy(), beta))
            for p, g in planners.groupby("policy", sort=False)
        }
        present = set(evals["policy"])
        ces = {p: v for p, v in ces.items() if p in present}
        if ces:
            return max(ces, key=lambda p: ces[p]), where
    return None, ""


def _summary(group: pd.DataFrame, policies: list[str], beta: float) -> pd.DataFrame:
    records = []
    for policy in policies:
        rows = group[group["policy"] == policy]
        v = rows["landing_value"].to_numpy()
        ms = rows["step_ms_mean"].to_numpy() if "step_ms_mean" in rows else np.array([np.nan])
        cost = cost_of(policy)
        records.append(
            {
                "label": label(policy),
                "policy": policy,
                "n": len(v),
                "mean": float(np.mean(v)),
                "p1": float(np.percentile(v, 1)),
                "ce": float(certainty_equivalent(v, beta)),
                "ms_per_decision": float(np.nanmean(ms)) if len(ms) else np.nan,
                "cpu_minutes": cost["cpu_minutes"],
                "env_steps": cost["env_steps"],
            }
        )
    frame = pd.DataFrame(records)
    frame["env_steps"] = frame["env_steps"].astype("Int64")  # a count, blank where hand-made
    return frame


def _paired(
    group: pd.DataFrame, policies: list[str], bases: list[str], beta: float
) -> pd.DataFrame:
    records = []
    for base in bases:
        for policy in policies:
            values = aligned(group, [policy, base])
            if policy == base or not len(values):
                continue
            c = paired_compare(values[:, 0], values[:, 1], beta)
            records.append({"label": label(policy), "against": label(base), **c.to_dict()})
    return pd.DataFrame(records)


def curves_figure(agents: list[str]) -> Any:
    """Learning curves of the agents (mean and CE of each rollout's landing values, smoothed
    over 20 rollouts) against environment steps; ``None`` when no agent file carries one.
    """
    import matplotlib.pyplot as plt

    from touchdown.learn.training import read_meta

    curves = {}
    for policy in agents:
        try:
            curve = pd.DataFrame(
                read_meta(str(PolicySpec.parse(policy).option("path")))["state"]["curve"]
            )
        except (TouchdownError, KeyError):
            continue
        if not curve.empty:
            curves[policy] = curve
    if not curves:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    for policy, curve in curves.items():
        for ax, metric in zip(axes, ("mean", "ce"), strict=True):
            smooth = curve[metric].rolling(20, min_periods=1).mean()
            ax.plot(curve["steps"], smooth, label=label(policy))
    for ax, name in zip(axes, ("mean landing value", "CE of landing values"), strict=True):
        ax.set_xlabel("environment steps")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Training episodes (stochastic policy, tuning grids), 20-rollout mean")
    fig.tight_layout()
    return fig


def _claims(
    group: pd.DataFrame,
    key: tuple[str, str, float, float | None],
    learned: list[str],
    heuristic: str | None,
    planner: str | None,
    beta: float,
    seed: int,
) -> list[ClaimResult]:
    out = []
    for policy in learned:
        name = PolicySpec.parse(policy).name
        if name == "searched" and heuristic is not None:
            claim = (
                f"[{_heading(key)}] {label(policy)} at least matches the best heuristic on CE "
                f"(non-inferiority: {label(policy)} − best > −{MARGIN:g})"
            )
            evidence = [
                difference(group, policy, heuristic, "ce", beta, 1, threshold=-MARGIN, seed=seed)
            ]
            out.append(decide(claim, evidence))
        if name == "learned" and planner is not None:
            claim = f"[{_heading(key)}] {label(policy)} beats the best deployable planner on CE"
            evidence = [difference(group, policy, planner, "ce", beta, 1, seed=seed)]
            out.append(decide(claim, evidence))
    return out


def learned_product(report: Report, rows: Rows) -> list[ClaimResult] | None:
    """(j): the tables, figure and claims of the module docstring; nothing without rows."""
    frame = rows.all
    evals = frame[frame["role"] == "eval"]
    if not evals["policy"].map(_name).isin(LEARNED).any():
        return None
    tuning = frame[frame["role"] == "tuning"]
    report.add(
        "## (j) Learned baselines (issue 22)\n\n"
        "A PPO agent trained through the Gymnasium environment on the tuning grids (base seed "
        "1) and a closed-form score whose weights CMA-ES searched on tuning grids, against the "
        "best paper heuristic (highest CE on the tuning rows) and the best deployable planner "
        "of model §12, paired on the evaluation grids. `cpu_minutes` and `env_steps` are what "
        "making the policy cost (training, or the search's episodes × z0); the others were "
        "made by hand. Decision times are per decision inside the sweep's workers."
    )
    claims: list[ClaimResult] = []
    agents: list[str] = []
    for key, group in _groups(evals):
        mine = [p for p in group["policy"].unique() if _name(str(p)) in LEARNED]
        if not mine:
            continue
        heuristic = best_heuristic(_same(tuning, key), rows.beta)
        planner, where = best_planner(group, _same(tuning, key), rows.beta)
        present = set(group["policy"])
        bases = [p for p in (heuristic, planner) if p is not None and p in present]
        order = [str(p) for p in mine] + bases
        text = f"### {_heading(key)}\n\n"
        text += (
            f"Best heuristic on the tuning grids: {label(heuristic)} (`{heuristic}`). "
            if heuristic is not None
            else "No tuning rows of the paper's heuristics here: no heuristic baseline. "
        )
        if planner is not None:
            text += f"Best deployable planner ({where} rows): {label(planner)} (`{planner}`)."
            if where == "eval":
                text += " It is chosen on the evaluation rows (no planner ran on tuning grids)."
        text += "\n\n"
        stem = "learned_" + "_".join(str(x).replace(".", "p") for x in key if x is not None)
        text += report.table(_summary(group, order, rows.beta), stem)
        paired = _paired(group, [str(p) for p in mine], bases, rows.beta)
        if not paired.empty:
            text += "\n\nPaired (row − against, difference with its 95 % interval):\n\n"
            text += report.table(paired, stem + "_paired")
        report.add(text)
        claims.extend(
            _claims(group, key, [str(p) for p in mine], heuristic, planner, rows.beta, rows.seed)
        )
        agents += [str(p) for p in mine if _name(str(p)) == "learned" and str(p) not in agents]
    fig = curves_figure(agents) if agents else None
    if fig is not None:
        report.add("Learning curves of the agents:\n\n" + report.figure(fig, "learned_curves"))
    return claims
