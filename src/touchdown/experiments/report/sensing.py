"""(g) Sensing: the results under the ``gaussian`` sensor beside the ``designed`` one, the
leak of the designed update, the calibration of both beliefs, and every claim re-tested
under ``gaussian`` (model §3, §8, §10, §11; issue 8).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from touchdown.calibration import BANDS
from touchdown.experiments.report.base import (
    CLAIM_BOOT,
    Report,
    Rows,
    is_heuristic,
    label,
    per_policy,
    regime,
    regimes,
)
from touchdown.experiments.report.claims import Claim, ClaimResult, difference, evaluate
from touchdown.experiments.report.primary import primary_product
from touchdown.plots import is_reference

GAUSSIAN = "gaussian"
DESIGNED = "designed"
#: The references of the sensing gap table, with their column names.
SENSING_REFERENCES = (
    ("mcts-belief", "MCTS belief"),
    ("mcts-blackbox", "Blackbox"),
    ("oracle-exact", "Exact"),
)
#: The central 90 % interval the calibration counts.
NOMINAL = 0.90


def best_heuristic(frame: pd.DataFrame, beta: float) -> str | None:
    """The closed-form heuristic with the highest CE in ``frame``."""
    stats = per_policy(frame, beta)
    candidates = {p: m for p, m in stats.items() if is_heuristic(p)}
    return max(candidates, key=lambda p: candidates[p][2]) if candidates else None


def named(stats: Mapping[str, object], name: str) -> str | None:
    """The policy key in ``stats`` of the policy ``name`` (its exact key first, else the
    first key with that name and settings, e.g. ``mcts-belief:iterations=200``).
    """
    if name in stats:
        return name
    keys = sorted(p for p in stats if p.split(":")[0] == name)
    return keys[0] if keys else None


def sensing_gap_table(rows: Rows) -> pd.DataFrame:
    """Per sensor and regime with a reference: the best heuristic by CE and each reference's
    gap (reference − best) in P1 and CE.
    """
    out = []
    refs = {r for r, _ in SENSING_REFERENCES}
    evals = rows.all[(rows.all["role"] == "eval") & (rows.all["terrain"] == rows.terrain)]
    for sensor, by_sensor in evals.groupby("sensor", sort=False):
        with_refs = by_sensor[by_sensor["policy"].map(lambda p: p.split(":")[0] in refs)]
        for k, sigma in regimes(with_refs) if not with_refs.empty else []:
            frame = regime(by_sensor, k, sigma)
            best = best_heuristic(frame, rows.beta)
            if best is None:
                continue
            stats = per_policy(frame, rows.beta)
            row: dict[str, object] = {
                "sensor": sensor,
                "k": k,
                "sigma_noise": sigma,
                "best heuristic": label(best),
                "best CE": stats[best][2],
            }
            for ref, name in SENSING_REFERENCES:
                key = named(stats, ref)
                for n, metric in ((1, "P1"), (2, "CE")):
                    row[f"{name} {metric}"] = (
                        stats[key][n] - stats[best][n] if key is not None else np.nan
                    )
            out.append(row)
    return pd.DataFrame(out)


def leak_table(rows: Rows) -> pd.DataFrame:
    """Designed sensor: ``decode`` vs the best heuristic vs ``mcts-blackbox`` per regime where
    ``decode`` ran, with the paired CE and P1 difference decode − best heuristic.
    """
    designed = rows.for_sensor(DESIGNED).evals
    out = []
    decode = designed[designed["policy"] == "decode"] if not designed.empty else designed
    for k, sigma in regimes(decode) if not decode.empty else []:
        frame = regime(designed, k, sigma)
        best = best_heuristic(frame, rows.beta)
        if best is None:
            continue
        stats = per_policy(frame, rows.beta)
        row: dict[str, object] = {"k": k, "sigma_noise": sigma, "best heuristic": label(best)}
        blackbox = named(stats, "mcts-blackbox")
        for policy, name in (("decode", "decode"), (best, "best"), (blackbox, "Blackbox")):
            for n, metric in enumerate(("mean", "P1", "CE")):
                row[f"{name} {metric}"] = stats[policy][n] if policy in stats else np.nan
        for metric in ("p1", "ce"):
            e = difference(frame, "decode", best, metric, rows.beta, seed=rows.seed)
            tag = "P1" if metric == "p1" else "CE"
            row[f"decode − best {tag}"] = e.contrast.value
            row[f"decode − best {tag} lo"] = e.contrast.lo
            row[f"decode − best {tag} hi"] = e.contrast.hi
        out.append(row)
    return pd.DataFrame(out)


def calibration_table(rows: Rows, seed: int = 0) -> pd.DataFrame:
    """Per sensor and altitude band: the fraction of sensed cells whose Y lies in the belief's
    central 90 % interval (model §10), over the episodes of policies that steer by their
    belief, with a 95 % bootstrap interval over grids.
    """
    names = [f"cover_n_{b}" for b in range(BANDS)] + [f"cover_hit_{b}" for b in range(BANDS)]
    if any(n not in rows.raw for n in names):
        return pd.DataFrame()
    frame = rows.raw.dropna(subset=names)
    frame = frame[(frame["terrain"] == rows.terrain) & (frame["role"] == "eval")]
    # only landers that steer by their belief: a reference that reads the truth (oracle-exact,
    # mcts-oracle, mcts-blackbox) looks where Y is extreme, and there no belief is calibrated
    frame = frame[~frame["policy"].map(is_reference)]
    # a grid's terrain and noise come from its (seed, grid) streams in every regime and for
    # every policy (common random numbers), so its tallies are correlated: resample grids
    world = [c for c in ("seed", "grid") if c in frame]
    out = []
    rng = np.random.default_rng(seed)
    for sensor, by_sensor in frame.groupby("sensor", sort=False):
        group = by_sensor.groupby(world, sort=False)[names].sum()
        for b in range(BANDS):
            n = group[f"cover_n_{b}"].to_numpy(dtype=np.float64)
            hit = group[f"cover_hit_{b}"].to_numpy(dtype=np.float64)
            if n.sum() == 0:
                continue
            idx = rng.integers(0, len(n), size=(CLAIM_BOOT, len(n)))
            boot = hit[idx].sum(axis=1) / np.maximum(n[idx].sum(axis=1), 1.0)
            lo, hi = np.percentile(boot, [2.5, 97.5])
            out.append(
                {
                    "sensor": sensor,
                    "altitude band": b,
                    "pairs": int(n.sum()),
                    "coverage": float(hit.sum() / n.sum()),
                    "coverage lo": float(lo),
                    "coverage hi": float(hi),
                    f"{NOMINAL:g} inside interval": bool(lo <= NOMINAL <= hi),
                }
            )
    return pd.DataFrame(out)


#: The verdicts that decide a claim; "changes" compares only these.
DECIDED = ("holds", "does not hold")


def changes(designed: str, gaussian: str) -> str:
    """``yes``/``no`` where both verdicts are decided (holds or does not hold), else ``n/a``
    (a claim not tested or not resolved on one side cannot be said to change).
    """
    if designed not in DECIDED or gaussian not in DECIDED:
        return "n/a"
    return "yes" if designed != gaussian else "no"


def sensing_product(
    report: Report, rows: Rows, claims: Sequence[Claim], designed: Sequence[ClaimResult]
) -> list[ClaimResult]:
    """(g) Everything under both sensors; ``designed`` are the claims' verdicts of (f)."""
    heading = "## (g) Sensing: the designed update and the gaussian sensor"
    if GAUSSIAN not in rows.sensors:
        report.add(f"{heading}\n\nMissing: no rows under the `{GAUSSIAN}` sensor.")
        return []
    report.add(heading)
    gaussian = rows.for_sensor(GAUSSIAN)
    primary_product(report, gaussian, name="primary_gaussian", level="### (g) ")
    parts = []
    gap = sensing_gap_table(rows)
    if gap.empty:
        parts.append("Gap table: missing (no regime with a sensing reference).")
    else:
        parts.append(
            "Gap of the best heuristic (by CE) to `mcts-belief`, `mcts-blackbox` and "
            "`oracle-exact` (reference − best), under each sensor:\n\n"
            + report.table(gap, "sensing_gap")
        )
    leak = leak_table(rows)
    if leak.empty:
        parts.append("Leak: missing (no `decode` rows under the designed sensor).")
    else:
        parts.append(
            "The leak of the designed update: `decode` (schedule inversion, model §11) against "
            "the best heuristic and `mcts-blackbox`; decode − best with paired 95 % "
            "intervals:\n\n" + report.table(leak, "sensing_leak")
        )
    calibration = calibration_table(rows)
    if calibration.empty:
        parts.append("Calibration: missing (no rows with calibration columns).")
    else:
        parts.append(
            f"Calibration: fraction of sensed cells whose Y lies in the belief's central "
            f"{NOMINAL:.0%} interval, per altitude band (95 % bootstrap intervals over "
            "grids):\n\n" + report.table(calibration, "sensing_calibration")
        )
    retested = evaluate(claims, gaussian)
    table = pd.DataFrame(
        [
            {
                "claim": d.claim,
                f"verdict ({DESIGNED})": d.verdict,
                f"verdict ({GAUSSIAN})": g.verdict,
                "changes": changes(d.verdict, g.verdict),
                f"numbers ({GAUSSIAN})": g.numbers,
            }
            for d, g in zip(designed, retested, strict=True)
        ]
    )
    if table.empty:  # no claim of (f) was tested: nothing to re-test
        report.add("\n\n".join(parts))
        return []
    parts.append(
        f"Every claim of (f) re-tested under `{GAUSSIAN}` (`changes` compares two decided "
        "verdicts, holds or does not hold; `n/a` where either side is not tested or not "
        "resolved):\n\n" + report.table(table, "claims_gaussian")
    )
    report.add("\n\n".join(parts))
    return []
