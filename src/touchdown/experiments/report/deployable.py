"""(i) Deployable planners (model §12): what a lander that cannot read the truth can reach.

Per (terrain, sensor, regime) of the evaluation rows that hold a deployable planner
(``anticipate``, ``lookahead``, ``pomcpow``, ``mcts-belief``): every policy's mean, P1, CE
and decision time; the best paper heuristic *chosen on the tuning rows* of the same terrain,
sensor and regime (highest CE there), never on the evaluation grids; every planner's paired
difference with it (paired bootstrap over grids); and, under ``gaussian``, the
information-relaxation bound of :mod:`touchdown.deployable.bound` computed on the same worlds
(regenerated from their seed and grid — no episode is run), with the share of the gap
between the best heuristic and the bound that each planner closes. The claims "planner X
beats the best heuristic on CE" are decided with the paired rule of product (f), one claim per
planner (no claim rests on the best of several intervals).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.experiments.report.base import Report, Rows, aligned, is_heuristic, label
from touchdown.experiments.report.claims import (
    ClaimResult,
    as_evaluated,
    decide,
    difference,
    not_tested,
)
from touchdown.paired import certainty_equivalent, paired_compare
from touchdown.params import Params
from touchdown.policies import PolicySpec

#: The deployable planners of model §11 and §12, by policy name.
PLANNERS = ("anticipate", "lookahead", "pomcpow", "mcts-belief")
#: References that read the truth (shown, never chosen as a baseline).
REFERENCES = ("mcts-blackbox", "oracle-exact")
#: Regimes are (terrain, sensor, k, σ_noise); a physical terrain sets σ_noise per grid.
_KEYS = ["terrain", "sensor", "k", "sigma_noise"]


def _name(policy: str) -> str:
    return policy if is_bound(policy) else PolicySpec.parse(policy).name


def is_bound(policy: object) -> bool:
    """Whether a policy column holds a bound's values (:data:`BOUNDS`), not a policy's."""
    return policy in BOUNDS


def _groups(frame: pd.DataFrame) -> Iterator[tuple[tuple[str, str, float, float | None], Any]]:
    """(terrain, sensor, k, σ_noise or None on a physical terrain) and its rows."""
    smooth = frame["terrain"] == "smooth"
    for key, group in frame[smooth].groupby(_KEYS, sort=True):
        yield (str(key[0]), str(key[1]), float(key[2]), float(key[3])), group
    for key, group in frame[~smooth].groupby(_KEYS[:3], sort=True):
        yield (str(key[0]), str(key[1]), float(key[2]), None), group


def _same(frame: pd.DataFrame, key: tuple[str, str, float, float | None]) -> pd.DataFrame:
    terrain, sensor, k, sigma = key
    sub = frame[(frame["terrain"] == terrain) & (frame["sensor"] == sensor) & (frame["k"] == k)]
    return sub if sigma is None else sub[sub["sigma_noise"] == sigma]


def _tuning_of(
    tuning: pd.DataFrame,
    key: tuple[str, str, float, float | None],
    group: pd.DataFrame,
    params: Params,
) -> pd.DataFrame:
    """The tuning rows of ``key``'s regime of the policies ``group`` evaluated, each under its
    evaluated key (a tuning sweep's ``entropic-max:beta=0.5`` is ``entropic-max``), so the
    baseline picked there is one the evaluation grids ran.
    """
    return as_evaluated(_same(tuning, key), [str(p) for p in group["policy"].unique()], params)


def best_heuristic(tuning: pd.DataFrame, beta: float) -> str | None:
    """The heuristic of highest CE on the tuning rows (first in row order on a tie)."""
    best, best_ce = None, -np.inf
    for policy, group in tuning.groupby("policy", sort=False):
        if not is_heuristic(str(policy)):  # never a planner (§12) nor an MCTS
            continue
        ce = float(certainty_equivalent(group["landing_value"].to_numpy(), beta))
        if ce > best_ce:
            best, best_ce = str(policy), ce
    return best


def bound_column(
    group: pd.DataFrame,
    key: tuple[str, str, float, float | None],
    params: Params,
    keep: int | None = None,
    cache: Path | None = None,
) -> pd.DataFrame:
    """The bound's value per world of ``group`` (policy column :data:`BOUND`, or
    :data:`BOUND3` for ``keep=3``); default-terrain values are cached in ``cache``
    (:mod:`touchdown.deployable.bound_cache`).
    """
    from touchdown.deployable.bound import bound_values
    from touchdown.deployable.bound_cache import cached_bound_values
    from touchdown.terrain import make_terrain, parse_terrain_label

    terrain, sensor, k, sigma = key
    worlds = group[["seed", "grid", "sigma_noise"]].drop_duplicates().sort_values(["seed", "grid"])
    generator, options = parse_terrain_label(terrain)
    regime = params.with_(sensor=sensor, k=k)
    if sigma is not None:
        regime = regime.with_(sigma_noise=sigma)
    if generator == "smooth" and not options and sigma is not None:
        parts = [
            cached_bound_values(cache, regime, int(seed), sub["grid"].astype(int).tolist(), keep)
            for seed, sub in worlds.groupby("seed", sort=True)
        ]
        values = np.concatenate(parts)
    else:
        lands = [
            make_terrain(regime, int(seed), int(grid), generator=generator, **options)
            for seed, grid in worlds[["seed", "grid"]].itertuples(index=False)
        ]
        values = np.concatenate([bound_values([land], land.params_for(regime)) for land in lands])
    name = BOUND3 if keep == 3 else BOUND
    return worlds.assign(policy=name, landing_value=values, terrain=terrain, sensor=sensor, k=k)


#: The policy column of the bound's rows (not a policy: a value per world, model §12), at the
#: default kept altitudes (L = 2 at θ = π/8) ...
BOUND = "deployable-bound"
#: ... and keeping the 5-cell look at z = 3 too (tighter, about 1 CPU-second a grid: computed
#: at the headline regime only, :data:`BOUND3_REGIME`).
BOUND3 = "deployable-bound:keep=3"
BOUNDS = (BOUND, BOUND3)
#: Where the L = 3 bound is computed (k, σ_noise): the headline regime of issue 18.
BOUND3_REGIME = (15.0, 5.0)
_BOUND_LABELS = {BOUND: "Deployable bound (L = 2)", BOUND3: "Deployable bound (L = 3)"}


def _label(policy: object) -> str:
    return _BOUND_LABELS.get(str(policy)) or label(str(policy))


def _summary(group: pd.DataFrame, beta: float) -> pd.DataFrame:
    records = []
    for policy, rows in group.groupby("policy", sort=False):
        v = rows["landing_value"].to_numpy()
        ms = rows["step_ms_mean"].to_numpy() if "step_ms_mean" in rows else np.array([np.nan])
        records.append(
            {
                "label": _label(policy),
                "policy": policy,
                "n": len(v),
                # the bound bounds the CE (or, under objective=mean, the mean) only
                "mean": float(np.mean(v)) if not is_bound(policy) else np.nan,
                "p1": float(np.percentile(v, 1)) if not is_bound(policy) else np.nan,
                "ce": float(certainty_equivalent(v, beta)),
                "ms_per_decision": float(np.nanmean(ms)) if not is_bound(policy) else np.nan,
            }
        )
    return pd.DataFrame(records).sort_values("ce", ascending=False, kind="stable")


def _paired(group: pd.DataFrame, base: str, beta: float, gap: float | None) -> pd.DataFrame:
    records = []
    for policy in group["policy"].unique():
        if policy == base:
            continue
        values = aligned(group, [policy, base])
        if not len(values):
            continue
        c = paired_compare(values[:, 0], values[:, 1], beta)
        record = {
            "label": _label(policy),
            "n": c.n,
            "wins": c.wins,
            "ties": c.ties,
            "losses": c.losses,
            "ce": c.ce,
            "ce_lo": c.ce_lo,
            "ce_hi": c.ce_hi,
            "mean": c.mean,
            "mean_lo": c.mean_lo,
            "mean_hi": c.mean_hi,
            "p1": c.p1,
            "p1_lo": c.p1_lo,
            "p1_hi": c.p1_hi,
        }
        if is_bound(policy):  # a bound on the CE only: its mean and P1 bound nothing
            for name in ("mean", "mean_lo", "mean_hi", "p1", "p1_lo", "p1_hi"):
                record[name] = np.nan
            for name in ("wins", "ties", "losses"):
                record[name] = None
        if gap is not None and gap > 0 and _name(str(policy)) in PLANNERS:
            record["gap_closed"] = c.ce / gap
        records.append(record)
    frame = pd.DataFrame(records)
    for name in ("wins", "ties", "losses"):
        if name in frame:
            frame[name] = frame[name].astype("Int64")  # counts, blank for the bound
    return frame


def _heading(key: tuple[str, str, float, float | None]) -> str:
    terrain, sensor, k, sigma = key
    regime = f"k = {k:g}, σ_noise = {sigma:g}" if sigma is not None else f"k = {k:g}"
    return f"{terrain}, sensor `{sensor}`, {regime}"


def deployable_product(report: Report, rows: Rows) -> list[ClaimResult] | None:
    """(i): the tables and the claims of the module docstring; nothing without planners."""
    frame = rows.all
    evals = frame[frame["role"] == "eval"]
    planners = evals[evals["policy"].map(_name).isin(PLANNERS)]
    if planners.empty:
        return None
    params = rows.params
    tuning = frame[frame["role"] == "tuning"]
    report.add(
        "## (i) Deployable planners (model §12)\n\n"
        "Policies that read only the belief, their cell and altitude (never Y), against the "
        "best paper heuristic of the regime — the heuristic of highest CE on the tuning grids "
        "(their own base seed), paired on the evaluation grids. Under `gaussian` on the "
        "default terrain (Y ~ N(prior, σ_noise²) per cell, the model the bound is derived in) "
        "the bound of model §12 (information relaxation keeping the looks at z ≤ L: L = 2, the "
        "single-cell looks, everywhere; L = 3, the 5-cell look at z = 3 too, tighter and "
        "about 1 CPU-second a grid, at k = 15, σ_noise = 5) is computed on the same worlds "
        "(cached in OUT/cache/bound): each bounds the expected CE of every deployable policy, "
        "so a planner's sample CE can exceed it only by sampling noise (the paired interval "
        "of bound − planner is the figure to cite); on a DEM it is not computed. "
        "`gap_closed` is a planner's CE gain over the heuristic as a share of the tightest "
        "bound's. The "
        "bound bounds the CE only (it maximises the entropic utility), so it has no mean or "
        "P1. "
        "Decision times are per decision, measured inside the sweep's worker processes. "
        "`mcts-belief` is model §11's search, kept as specified; why it lands below the "
        "greedy heuristics (root visits locked onto early luck, open-loop tree, risk-neutral "
        "return) is measured in docs/model.md §11."
    )
    claims: list[ClaimResult] = []
    for key, group in _groups(evals):
        if not group["policy"].map(_name).isin(PLANNERS).any():
            continue
        base = best_heuristic(_tuning_of(tuning, key, group, params), rows.beta)
        gap = None
        if key[1] == "gaussian" and key[0] == "smooth":
            # the bound's derivation needs Y ~ N(prior, σ_noise²) per cell, §2's default
            # terrain; a DEM's refinement is neither Gaussian nor independent (model §12)
            cache = report.out / "cache" / "bound"
            bounds = [bound_column(group, key, params, cache=cache)]
            if (key[2], key[3]) == BOUND3_REGIME:
                bounds.append(bound_column(group, key, params, keep=3, cache=cache))
            group = pd.concat([group, *bounds], ignore_index=True)
        title = _heading(key)
        summary = _summary(group, rows.beta)
        text = f"### {title}\n\n"
        if base is None:
            text += "No tuning rows of the paper's heuristics here: no baseline is chosen.\n\n"
        else:
            text += f"Best heuristic on the tuning grids: {label(base)} (`{base}`).\n\n"
        stem = "deployable_" + "_".join(
            str(x).replace(".", "p") for x in key if x is not None
        ).replace("(", "").replace(")", "").replace("=", "").replace(", ", "_")
        text += report.table(summary, stem)
        if base is not None:
            tables = report.out / "tables"
            tables.mkdir(parents=True, exist_ok=True)
            pd.DataFrame({"policy": [base]}).to_csv(tables / f"{stem}_base.csv", index=False)
            present = [b for b in (BOUND3, BOUND) if b in set(group["policy"])]
            if present:  # the tightest bound, paired on the worlds both hold
                both = aligned(group, [present[0], base])
                gap = paired_compare(both[:, 0], both[:, 1], rows.beta).ce
            paired = _paired(group, base, rows.beta, gap)
            if not paired.empty:
                text += f"\n\nPaired against {label(base)} (difference, 95 % interval):\n\n"
                text += report.table(paired, stem + "_paired")
            claims.extend(_claims(group, key, base, rows.beta, rows.seed))
        report.add(text)
    return claims


def deployable_claims(rows: Rows) -> list[ClaimResult]:
    """The claims of (i) alone (no tables, no bound): one per planner and regime, against the
    best heuristic of the tuning rows — what :func:`deployable_product` decides.
    """
    evals = rows.all[rows.all["role"] == "eval"]
    tuning = rows.all[rows.all["role"] == "tuning"]
    params = rows.params
    claims: list[ClaimResult] = []
    for key, group in _groups(evals):
        if not any(_name(str(p)) in PLANNERS for p in group["policy"].unique()):
            continue
        base = best_heuristic(_tuning_of(tuning, key, group, params), rows.beta)
        if base is not None:
            claims.extend(_claims(group, key, base, rows.beta, rows.seed))
    return claims


def _claims(
    group: pd.DataFrame,
    key: tuple[str, str, float, float | None],
    base: str,
    beta: float,
    seed: int = 0,
) -> list[ClaimResult]:
    """One claim per planner (so no claim rests on the best of several intervals)."""
    out = []
    for policy in group["policy"].unique():
        if _name(str(policy)) not in PLANNERS:
            continue
        claim = f"[{_heading(key)}] {label(str(policy))} beats the best heuristic on CE"
        evidence = [difference(group, str(policy), base, "ce", beta, 1, seed=seed)]
        out.append(decide(claim, evidence))
    return out or [not_tested(f"[{_heading(key)}] a planner beats the best heuristic", "none")]
