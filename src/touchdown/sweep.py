"""The one sweep function: every policy on the same grids of one regime (SPEC §2, §8)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from touchdown.calibration import BANDS, CoverageTally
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
    "sensor",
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
    "terrain",
)


#: Calibration columns of a study that asks for them (SPEC §10, :mod:`touchdown.calibration`).
CALIBRATION_COLUMNS: tuple[str, ...] = tuple(
    f"cover_{kind}_{band}" for kind in ("n", "hit") for band in range(BANDS)
)


def episode_rows(
    params: Params,
    specs: Sequence[PolicySpec],
    seed: int,
    grids: Iterable[int],
    terrain: str = "smooth",
    terrain_options: Mapping[str, Any] | None = None,
    calibration: bool = False,
) -> list[dict[str, Any]]:
    """Run every policy on grids ``grids`` of base seed ``seed``: one row per episode.

    Grid g is drawn as SPEC §2 says, so it is the same for every policy, run, worker count
    and executor, and so is its observation noise (§10). ``oracle_value`` is the grid's
    ``oracle-exact`` value, for gaps. With ``calibration`` each row also carries the
    :class:`touchdown.calibration.CoverageTally` of its episode. ``terrain`` names the
    whole-terrain generator (``smooth`` is SPEC §2's default, drawn exactly as before); a
    generator whose terrains carry their own ``sigma_noise`` (``lunar``: the refinement's std)
    sets σ_noise per grid, and the row records the value used.
    """
    rows: list[dict[str, Any]] = []
    for grid in grids:
        if terrain == "smooth" and not terrain_options:
            land = make_terrain(params, seed, grid)
            run_params = params
        else:
            land = make_terrain(params, seed, grid, generator=terrain, **(terrain_options or {}))
            run_params = land.params_for(params)
        _, oracle_value = oracle_exact_target(land, run_params)
        for spec in specs:
            tally = CoverageTally(land, run_params) if calibration else None
            record = run_episode(spec, land, run_params, observe=tally)
            ms_mean, ms_median = step_ms(record)
            row = {
                "k": float(params.k),
                "sigma_noise": float(run_params.sigma_noise),
                "sensor": params.sensor,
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
                "terrain": terrain,
            }
            if tally is not None:
                row.update(tally.columns())
            rows.append(row)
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
