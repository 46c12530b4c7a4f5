"""The one sweep function: every policy on the same grids of one regime (SPEC §2, §8)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from touchdown.metrics import summarize
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.policies import PolicySpec
from touchdown.simulate import run_episode, step_ms
from touchdown.terrain import make_terrain

#: Columns of the per-episode table, in order.
EPISODE_COLUMNS: tuple[str, ...] = (
    "k",
    "sigma_noise",
    "grid",
    "policy",
    "label",
    "landing_value",
    "oracle_value",
    "lateral_moves",
    "landing_i",
    "landing_j",
    "step_ms_mean",
    "step_ms_median",
    "step_ms",
)


def episode_rows(
    params: Params, specs: Sequence[PolicySpec], seed: int, grids: Iterable[int]
) -> list[dict[str, Any]]:
    """Run every policy on grids ``grids`` of base seed ``seed``: one row per episode.

    Grid g is drawn as SPEC §2 says, so it is the same for every policy, run, worker count
    and executor. ``oracle_value`` is the grid's ``oracle-exact`` value, for gaps.
    """
    rows: list[dict[str, Any]] = []
    for grid in grids:
        terrain = make_terrain(params, seed, grid)
        _, oracle_value = oracle_exact_target(terrain, params)
        for spec in specs:
            record = run_episode(spec, terrain, params)
            ms_mean, ms_median = step_ms(record)
            rows.append(
                {
                    "k": float(params.k),
                    "sigma_noise": float(params.sigma_noise),
                    "grid": int(grid),
                    "policy": spec.key,
                    "label": spec.label,
                    "landing_value": record.landing_value,
                    "oracle_value": oracle_value,
                    "lateral_moves": record.lateral_moves,
                    "landing_i": record.landing_cell[0],
                    "landing_j": record.landing_cell[1],
                    "step_ms_mean": ms_mean,
                    "step_ms_median": ms_median,
                    # Every decision's time (ms), for medians over all decisions.
                    "step_ms": (np.asarray(record.step_seconds) * 1e3).astype(np.float32),
                }
            )
    return rows


def summary_table(
    episodes: pd.DataFrame, beta: float, by: Sequence[str] = ("policy",)
) -> pd.DataFrame:
    """One row per group of ``by``: the §7 metrics of its landing values, in first-seen order."""
    out = []
    for keys, group in episodes.groupby(list(by), sort=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        row = dict(zip(by, keys, strict=True))
        if "label" in group:
            row["label"] = group["label"].iloc[0]
        row.update(summarize(group["landing_value"].to_numpy(), beta).to_dict())
        row["step_ms_mean"] = float(np.mean(group["step_ms_mean"]))
        row["step_ms_median"] = float(np.median(group["step_ms_median"]))
        out.append(row)
    return pd.DataFrame(out)
