"""The results API: episode rows as a DataFrame, summaries and paired comparisons (model §7, §8).

``load_results(OUT)`` reads the rows an experiment stored under ``OUT/episodes``; ``compare``
runs an in-memory study; ``summarize`` turns rows into the §7 table; ``paired_table`` compares
every policy with a named baseline on the same grids. Nothing here re-runs a stored episode.

Episode rows — one row per (study, regime, grid, policy); every column of a run:

==================  =======  ==================================================================
column              unit     meaning
==================  =======  ==================================================================
``study``           —        study name of the experiment file (``compare``: ``"compare"``)
``role``            —        ``eval`` (reported) or ``tuning`` (chooses α, λ_explore, β)
``seed``            —        base seed S of the grids (model §2)
``k``               —        schedule sharpness k of the regime (model §3)
``sigma_noise``     value    σ_noise of the regime: scale of the refinement Δ (model §2)
``sensor``          —        sensor model (model §3, §10): ``designed`` or ``gaussian``
``terrain``         —        ``smooth`` (model §2) or a DEM generator, with a study's
                             ``terrain_params`` when given: ``lunar(rock_abundance=0.05)``
``grid``            —        grid number g within the seed (model §2); same grid for every policy
``policy``          —        canonical policy spec, e.g. ``cvar:explore:alpha=0.25`` (model §9)
``label``           —        short name in the paper's words, e.g. ``CVaR 0.25 expl``
``landing_value``   value    v = Y(landing cell) − c_move × lateral moves (model §1, §7)
``oracle_value``    value    the grid's ``oracle-exact`` landing value (upper bound, model §6)
``lateral_moves``   moves    non-``none`` actions taken over the episode (model §1)
``landing_i``       cell     row of the landing cell
``landing_j``       cell     column of the landing cell
``step_ms_mean``    ms       mean wall time of the episode's decisions
``step_ms_median``  ms       median wall time of the episode's decisions
``step_ms``         ms       every decision's wall time (list of z0 floats; only with
                             ``decision_times=True``)
``policy_order``    —        position of the policy in its study's list (for ordering)
``cover_n_b``       pairs    calibration studies only: (look, cell) pairs sensed at altitude
                             band b = 0 … 3 with 0 < σ < σ_noise (model §10)
``cover_hit_b``     pairs    of those, how many have |Y − μ| ≤ 1.6448536·σ (central 90 %)
``window_i``        cell     studies of one DEM (terrain ``dem``) only: the row of the window's
``window_j``                 first cell, and its column, in the DEM's grid of cells
``start_i``         cell     the same studies: the episode's start cell within the window
``start_j``
==================  =======  ==================================================================

Rows written before a column existed get its default: ``sensor = "designed"``,
``terrain = "smooth"``. "value" is the unit of the landing value Y (model §2).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, overload

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from touchdown.errors import TouchdownError
from touchdown.metrics import (
    HAZARD_TAU_SMOOTH,
    METRICS,
    Summary,
    chosen_metrics,
    hazard_threshold,
    paired_difference,
    summary_columns,
)
from touchdown.metrics import summarize as summarize_values
from touchdown.paired import N_BOOT, TIE_TOLERANCE
from touchdown.params import Params
from touchdown.policies import PolicySpec, distinct_policies
from touchdown.sweep import summary_table, terrain_rows
from touchdown.terrain import terrain_choices

#: Columns a row gets when the code that wrote it predates them, with their value.
DEFAULTS = {"sensor": "designed", "terrain": "smooth"}
#: The columns that name one episode's world: the same values mean the same grid and noise.
WORLD = ("seed", "k", "sigma_noise", "sensor", "terrain", "grid")
#: The columns a default summary groups by when the rows hold more than one value: the role
#: (tuning grids apart from evaluation grids) and the regime.
REGIME = ("role", "sensor", "terrain", "k", "sigma_noise")
#: The per-decision list column, left out unless asked for (it is most of a row's bytes).
DECISION_TIMES = "step_ms"


def with_defaults(rows: pd.DataFrame) -> pd.DataFrame:
    """``rows`` with every :data:`DEFAULTS` column present and filled: shards written before
    a column existed lack it, and concatenated with newer shards they hold NaN there.
    """
    filled = {
        c: (rows[c].fillna(v) if c in rows else v)
        for c, v in DEFAULTS.items()
        if c not in rows or rows[c].isna().any()
    }
    return rows.assign(**filled) if filled else rows


def load_results(
    out: str | Path,
    decision_times: bool = False,
    columns: Sequence[str] | None = None,
    regime: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """Every episode row stored under ``OUT/episodes`` (the columns of this module's table).

    Args:
        out: An experiment's output folder (``touchdown run ... --out OUT``).
        decision_times: Also read the ``step_ms`` list column (every decision's time).
        columns: Read only these columns (those a shard lacks are left out or defaulted).
        regime: Read only the rows of this (k, σ_noise).

    Raises:
        TouchdownError: ``OUT`` holds no shards, or a shard cannot be read.

    """
    import pyarrow.parquet as pq

    episodes_dir = Path(out) / "episodes"
    shards = sorted(episodes_dir.glob("*.parquet")) if episodes_dir.is_dir() else []
    if not shards:
        raise TouchdownError(f"{out} holds no episode shards (run an experiment into it first)")
    frames = []
    for shard in shards:
        try:
            names = pq.read_schema(shard).names
            wanted = [
                c
                for c in names
                if (decision_times or c != DECISION_TIMES) and (columns is None or c in columns)
            ]
            filters = None
            if regime is not None:
                filters = [("k", "==", float(regime[0])), ("sigma_noise", "==", float(regime[1]))]
            frames.append(pq.read_table(shard, columns=wanted, filters=filters).to_pandas())
        except Exception as exc:  # pyarrow raises several types for a damaged file
            raise TouchdownError(f"cannot read shard {shard} ({exc})") from None
    frame = _labelled(with_defaults(pd.concat(frames, ignore_index=True)), Path(out))
    order = [c for c in ("study", "k", "sigma_noise", "grid", "policy_order") if c in frame]
    return frame.sort_values(order, kind="stable").reset_index(drop=True)


def _labelled(frame: pd.DataFrame, out: Path) -> pd.DataFrame:
    """``frame`` with the ``terrain`` of each study whose manifest entry has
    ``terrain_params`` as its :func:`~touchdown.terrain.terrain_label` (shards written before
    rows carried the parameters say the bare generator name).
    """
    from touchdown.terrain import terrain_label

    path = out / "experiment.json"
    if "study" not in frame or "terrain" not in frame or not path.is_file():
        return frame
    for study in json.loads(path.read_text()).get("studies", []):
        options = study.get("terrain_params") or {}
        if options:
            mine = frame["study"] == study["name"]
            frame.loc[mine, "terrain"] = terrain_label(study["terrain"], options.items())
    return frame


@overload
def summarize(
    rows: pd.DataFrame,
    beta: float = ...,
    by: Sequence[str] | None = ...,
    n_boot: int = ...,
    seed: int = ...,
    metrics: Sequence[str] | None = ...,
    tau: float | None = ...,
) -> pd.DataFrame: ...


@overload
def summarize(  # type: ignore[overload-cannot-match]
    rows: ArrayLike,
    beta: float = ...,
    by: Sequence[str] | None = ...,
    n_boot: int = ...,
    seed: int = ...,
    metrics: Sequence[str] | None = ...,
    tau: float | None = ...,
) -> Summary: ...


def summarize(
    rows: pd.DataFrame | ArrayLike,
    beta: float = 0.5,
    by: Sequence[str] | None = None,
    n_boot: int = 1000,
    seed: int = 0,
    metrics: Sequence[str] | None = None,
    tau: float | None = None,
) -> pd.DataFrame | Summary:
    """The §7 table of episode ``rows``: per group of ``by``, n, every registered metric of
    :mod:`touchdown.metrics` (mean, P1, CE, hazard rate, and any of yours) with its 95 %
    bootstrap interval, P5, minimum, std and decision time, in first-seen order.

    ``metrics`` names the metrics to show (every registered one if None); ``tau`` is the
    hazard threshold of ``hazard-rate`` (default: the rows' terrain's, 0 on the default
    terrain and −10 on a DEM terrain, :func:`touchdown.metrics.hazard_threshold`).

    Each group counts an episode once: rows of one policy on one world (:data:`WORLD`) that
    several studies hold (a study that reuses another's episodes, the calibration copy of a
    study's grids) are one episode, unless ``by`` tells the studies apart. Without ``by``,
    the groups are the policies within each column of :data:`REGIME` (role and regime) that
    takes more than one value in ``rows``, so regimes, sensors and tuning grids are never
    pooled unasked. On physical terrains σ_noise is each grid's own, not a regime
    (:func:`physical_regimes`).

    Given an array of landing values instead of rows, the :class:`~touchdown.Summary` of
    those values (:func:`touchdown.metrics.summarize`).
    """
    _check_metrics(metrics)
    if not isinstance(rows, pd.DataFrame):
        return summarize_values(
            rows, beta, n_boot=n_boot, seed=seed, tau=HAZARD_TAU_SMOOTH if tau is None else tau,
            metrics=metrics,
        )  # fmt: skip
    if rows.empty:
        raise TouchdownError("no rows to summarize")
    rows = with_defaults(rows)
    if by is None or "sigma_noise" in by:
        rows = physical_regimes(rows)
    if by is None:
        by = [c for c in REGIME if c in rows and rows[c].nunique(dropna=False) > 1]
        by.append("policy")
    missing = [c for c in (*by, "landing_value") if c not in rows]
    if missing:
        raise TouchdownError(f"rows lack column {missing[0]!r}")
    rows = once_per_world(rows, by)
    try:
        if (n_boot, seed) == (1000, 0):
            return summary_table(rows, beta, by=by, tau=tau, metrics=metrics)
        out = []
        for keys, group in rows.groupby(list(by), sort=False, dropna=False):
            keys = keys if isinstance(keys, tuple) else (keys,)
            row: dict[str, object] = dict(zip(by, keys, strict=True))
            if "label" in group:
                row["label"] = group["label"].iloc[0]
            values = group["landing_value"].to_numpy()
            here = _tau(group) if tau is None else tau
            row.update(
                summarize_values(
                    values, beta, n_boot=n_boot, seed=seed, tau=here, metrics=metrics
                ).to_dict()
            )
            out.append(row)
    except ValueError as exc:  # terrains of two hazard thresholds pooled in one group
        raise TouchdownError(str(exc)) from None
    return pd.DataFrame(out)


def _check_metrics(metrics: Sequence[str] | None) -> None:
    """Refuse an unknown metric name in one line, with the known ones."""
    if metrics is None:
        return
    try:
        chosen_metrics(metrics)
    except ValueError as exc:
        raise TouchdownError(str(exc)) from None


def _tau(rows: pd.DataFrame) -> float:
    """The hazard threshold of ``rows``' terrain (:func:`touchdown.metrics.hazard_threshold`)."""
    if "terrain" not in rows:
        return HAZARD_TAU_SMOOTH
    return hazard_threshold(set(rows["terrain"].fillna("smooth")))


def physical_regimes(rows: pd.DataFrame) -> pd.DataFrame:
    """``rows`` with ``sigma_noise`` left empty (NaN) on physical terrains: a DEM terrain sets
    σ_noise per grid from its refinement, so there its regime is k alone.
    """
    if "sigma_noise" not in rows or "terrain" not in rows:
        return rows
    smooth = rows["terrain"].fillna("smooth") == "smooth"
    if smooth.all():
        return rows
    return rows.assign(sigma_noise=rows["sigma_noise"].where(smooth))


def once_per_world(rows: pd.DataFrame, by: Sequence[str] = ()) -> pd.DataFrame:
    """``rows`` with one row per (``by`` group, world, policy): the first stored.

    Rows of one policy on one world are copies of one episode (studies of one run that share
    it). Two that landed differently come from runs under parameters the rows do not record
    (θ, c_move, …): they are refused, not merged. Rows without the world columns
    (:data:`WORLD`) are returned as they are.

    Raises:
        TouchdownError: Two rows of one (group, world, policy) differ in landing value.

    """
    world = [c for c in WORLD if c in rows]
    if "grid" not in world or "policy" not in rows:
        return rows
    keys = list(dict.fromkeys([*by, *world, "policy"]))
    if "landing_value" not in rows:  # e.g. rows read for their decision times alone
        return rows.drop_duplicates(keys, keep="first")
    episodes = rows.drop_duplicates([*keys, "landing_value"], keep="first")
    once = episodes.drop_duplicates(keys, keep="first")
    if len(once) < len(episodes):
        clash = episodes[episodes.duplicated(keys, keep=False)].iloc[0]
        raise TouchdownError(
            f"the rows hold two different episodes of policy {clash['policy']!r} on grid "
            f"{clash['grid']} of one world ({', '.join(f'{c} {clash[c]}' for c in world)}): "
            "they come from runs under other parameters; tell them apart with by=[...] "
            "(e.g. 'study') or keep one run's rows"
        )
    return once


def paired_table(
    rows: pd.DataFrame,
    baseline: str,
    beta: float = 0.5,
    by: Sequence[str] = ("k", "sigma_noise", "sensor", "terrain"),
    n_boot: int = N_BOOT,
    seed: int = 0,
    metrics: Sequence[str] | None = None,
    tau: float | None = None,
) -> pd.DataFrame:
    """Every policy against ``baseline`` on the grids both ran (same world, §2 and §10).

    One row per (group of ``by``, policy ≠ baseline): grids compared, win/tie/loss counts
    (policy higher / equal / lower than the baseline on a grid) and the differences
    policy − baseline of every registered metric (mean, P1, CE at the metric's ``beta``,
    hazard rate at ``tau``, and any of yours; or those ``metrics`` names) with
    paired-bootstrap 95 % intervals that resample grids. A lower hazard rate is better: its
    difference is negative where the policy lands on hazards less often.

    Raises:
        TouchdownError: ``baseline`` is not among the rows' policies.

    """
    _check_metrics(metrics)
    rows = with_defaults(rows)
    key = _policy_key(baseline, set(rows["policy"]))
    world = [c for c in WORLD if c in rows]
    group_cols = [c for c in by if c in rows]
    out = []
    if "sigma_noise" in group_cols and "terrain" in rows:
        # a physical terrain sets σ_noise per grid: its regime is k alone (σ_noise shown NaN)
        rows = physical_regimes(rows)
        world = [c for c in world if c != "sigma_noise"]
    groups = rows.groupby(group_cols, sort=False, dropna=False) if group_cols else [((), rows)]
    for keys, group in groups:
        keys = keys if isinstance(keys, tuple) else (keys,)
        base = group[group["policy"] == key].drop_duplicates(world)
        if base.empty:
            continue
        try:
            here = _tau(group) if tau is None else tau
        except ValueError as exc:
            raise TouchdownError(str(exc)) from None
        for policy, other in group[group["policy"] != key].groupby("policy", sort=False):
            merged = base.merge(other.drop_duplicates(world), on=world, suffixes=("_b", ""))
            if merged.empty:
                continue
            a = merged["landing_value"].to_numpy(dtype=np.float64)
            b = merged["landing_value_b"].to_numpy(dtype=np.float64)
            diff = a - b
            ties = np.abs(diff) <= TIE_TOLERANCE
            row: dict[str, object] = dict(zip(group_cols, keys, strict=True))
            row.update(
                {
                    "policy": policy,
                    "label": other["label"].iloc[0],
                    "baseline": key,
                    "grids": len(merged),
                    "wins": int(np.sum((diff > 0) & ~ties)),
                    "ties": int(np.sum(ties)),
                    "losses": int(np.sum((diff < 0) & ~ties)),
                    **paired_difference(a, b, beta, here, n_boot, seed, metrics),
                }
            )
            out.append(row)
    return pd.DataFrame(out)


def paired_columns(table: pd.DataFrame) -> list[str]:
    """The columns of a :func:`paired_table` a report shows: who, grids, win/tie/loss and
    every metric's difference with its interval (registry order).
    """
    lead = ["label", "policy", "grids", "wins", "ties", "losses"]
    return [c for c in lead if c in table] + summary_columns(
        [c for c in table.columns if c not in ("p5", "minimum", "std")]
    )


def _policy_key(name: str, present: set[str]) -> str:
    """The canonical key of a policy named in any spelling ``PolicySpec.parse`` reads."""
    key = PolicySpec.parse(name).key
    if key not in present:
        raise TouchdownError(
            f"baseline {name!r} is not among the policies ({', '.join(sorted(present))})"
        )
    return key


@dataclass(frozen=True)
class Comparison:
    """An in-memory study: its rows, the §7 table and (with a baseline) paired differences."""

    rows: pd.DataFrame
    summary: pd.DataFrame
    paired: pd.DataFrame | None


def compare(
    policies: Iterable[str | PolicySpec],
    grids: int | Iterable[int] = 200,
    params: Params | None = None,
    seed: int = 0,
    baseline: str | None = None,
    n_boot: int = N_BOOT,
    terrain: str | Iterable[str | tuple[str, Mapping[str, Any]]] | None = None,
    terrain_params: Mapping[str, Any] | None = None,
    dem: str | Path | None = None,
) -> Comparison:
    """Run ``policies`` on the same grids of one regime, in memory (model §2, §8).

    Args:
        policies: Policy specs (text or :class:`~touchdown.PolicySpec`).
        grids: How many grids (0 … N − 1), or which grid numbers.
        params: The problem (regime, sensor, …); the model defaults if omitted.
        seed: Base seed of the grids.
        baseline: A policy to compare every other one with, paired on grids.
        n_boot: Bootstrap resamples of the paired intervals.
        terrain: A whole-terrain generator (``smooth``, the default; ``lunar``; ``dem``) or
            a list of them (names, or (name, options) pairs): every policy runs on the same
            grid numbers of each, told apart by the ``terrain`` column.
        terrain_params: The options of the one generator besides ``smooth``, e.g.
            ``{"rock_abundance": 0.05}`` for ``lunar`` or ``{"starts": "random"}`` for a DEM.
        dem: A GeoTIFF DEM: the ``dem`` site of that file (:mod:`touchdown.dem.site`): grid g
            is one of its windows of ``params.rows × params.cols`` cells, from one of its
            start cells, under grid g's observation noise; the rows say which window
            (``window_i``, ``window_j``) and start (``start_i``, ``start_j``).

    """
    params = params or Params()
    terrains = terrain_choices(terrain, terrain_params, dem, params)
    specs = [p if isinstance(p, PolicySpec) else PolicySpec.parse(p) for p in policies]
    if not specs:
        raise TouchdownError("no policies given")
    distinct_policies(specs, params)
    grid_ids = range(grids) if isinstance(grids, int) else list(grids)
    if not len(grid_ids):
        raise TouchdownError("no grids given")
    if len(set(grid_ids)) != len(grid_ids):
        raise TouchdownError("a grid is listed twice")
    frame = pd.DataFrame(terrain_rows(params, specs, seed, grid_ids, terrains))
    frame.insert(0, "study", "compare")
    frame.insert(1, "role", "eval")
    frame.insert(2, "seed", seed)
    frame["policy_order"] = frame["policy"].map({s.key: n for n, s in enumerate(specs)})
    frame = with_defaults(frame)
    sensor = params.to_dict().get("sensor")
    if sensor is not None:
        frame["sensor"] = sensor
    table = summarize(frame, params.beta)
    comparison = None
    if baseline is not None:
        comparison = paired_table(frame, baseline, params.beta, n_boot=n_boot)
    return Comparison(frame, table, comparison)


def format_paired(table: pd.DataFrame) -> str:
    """A plain-text table of :func:`paired_table`: win/tie/loss and the difference of every
    metric it holds with its interval, led by the regime columns that take more than one
    value in ``table``.
    """
    regime = [c for c in REGIME if c in table and table[c].nunique(dropna=False) > 1]
    widths = {c: max(len(c), *(len(_text(v)) for v in table[c])) for c in regime}
    lead = "".join(f"{c:<{widths[c]}} " for c in regime)
    shown = [m for m in METRICS.values() if m.column in table]
    head = f"{lead}{'policy':<22} {'W/T/L':>14} " + " ".join(
        f"{'Δ' + m.label + ' [95% CI]':>24}" for m in shown
    )
    lines = [head, "-" * len(head)]
    for row in table.to_dict("records"):
        wtl = f"{row['wins']}/{row['ties']}/{row['losses']}"
        cells = [
            f"{row[m.column]:+7.3f} [{row[m.column + '_lo']:+6.2f},{row[m.column + '_hi']:+6.2f}]"
            for m in shown
        ]
        lead = "".join(f"{_text(row[c]):<{widths[c]}} " for c in regime)
        lines.append(f"{lead}{row['label']:<22} {wtl:>14} " + " ".join(f"{c:>24}" for c in cells))
    return "\n".join(lines)


def _text(value: object) -> str:
    """A regime value as a table shows it: ``2`` for 2.0, ``0.5``, ``gaussian``, ``-`` for
    none (σ_noise on a physical terrain, set per grid).
    """
    if isinstance(value, float):
        return "-" if value != value else f"{value:g}"
    return str(value)


def decision_times(rows: pd.DataFrame) -> np.ndarray:
    """Every decision time (ms) of ``rows`` loaded with ``decision_times=True``."""
    if DECISION_TIMES not in rows or rows.empty:
        return np.empty(0)
    return np.concatenate([np.asarray(v, dtype=np.float64) for v in rows[DECISION_TIMES]])
