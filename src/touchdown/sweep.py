"""The one sweep function: every policy on the same grids of one regime (model §2, §8)."""

from __future__ import annotations

import dataclasses
import threading
from collections import OrderedDict
from collections.abc import Hashable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from touchdown.calibration import BANDS, CoverageTally
from touchdown.metrics import hazard_threshold, summarize
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.policies import PolicySpec
from touchdown.simulate import run_episode, step_ms
from touchdown.terrain import (
    GENERATOR_READS,
    Terrain,
    make_terrain,
    terrain_generators,
    terrain_label,
)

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
    "step_ms",
)


#: Columns of the rows of a DEM site's windows (:mod:`touchdown.dem.site`): the window's
#: first cell in the DEM's grid of cells and the episode's start cell within the window.
SITE_COLUMNS: tuple[str, ...] = ("window_i", "window_j", "start_i", "start_j")


#: Calibration columns of a study that asks for them (model §10, :mod:`touchdown.calibration`).
CALIBRATION_COLUMNS: tuple[str, ...] = tuple(
    f"cover_{kind}_{band}" for kind in ("n", "hit") for band in range(BANDS)
)


#: Whether :func:`episode_rows` runs the closed-form policies on the batched engine when not
#: told (``benchmarks/sweep_time.py`` turns it off to time the old runner).
BATCHED_BY_DEFAULT = True


def episode_rows(
    params: Params,
    specs: Sequence[PolicySpec],
    seed: int,
    grids: Iterable[int],
    calibration: bool = False,
    batched: bool | None = None,
    terrain: str = "smooth",
    terrain_options: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Run every policy on grids ``grids`` of base seed ``seed``: one row per episode.

    Grid g is drawn as model §2 says, so it is the same for every policy, run, worker count
    and executor, and so is its observation noise (§10). ``oracle_value`` is the grid's
    ``oracle-exact`` value, for gaps. Rows come grid by grid, policies in ``specs`` order.

    With ``batched`` (``None``: :data:`BATCHED_BY_DEFAULT`, true) every policy the
    compiled engine runs (:func:`touchdown.engine.batch_spec`: the built-in scores, greedy
    and exploratory, ``decode``, ``oracle-exact``) runs there on the whole block of grids,
    bit-identical to :func:`touchdown.simulate.run_episode` in landing cell, value and lateral
    moves; its ``step_ms_mean`` and ``step_ms_median`` are then both the block's kernel time per
    decision (looks included: the kernel does not time decisions one by one) and ``step_ms``
    is None. Every other policy (custom scores, MCTS) runs through ``run_episode``, and
    ``step_ms`` holds each of its decisions' times in ms. With ``calibration`` every row also
    carries the :class:`touchdown.calibration.CoverageTally` of its episode's looks (counted
    by the batched engine as ``run_episode(..., observe=tally)`` counts them).

    ``terrain`` names the whole-terrain generator (``smooth``, model §2's default, is drawn
    exactly as before); the rows' ``terrain`` is :func:`touchdown.terrain.terrain_label` of it
    and ``terrain_options``. A generator whose terrains carry their own ``sigma_noise``
    (``lunar``: the refinement's std) sets σ_noise per grid, so each such grid is its own
    block, with its own engine plan; the row records the σ_noise used.
    """
    grids = [int(g) for g in grids]
    batched = BATCHED_BY_DEFAULT if batched is None else batched
    rows_of: dict[tuple[int, int], dict[str, Any]] = {}
    if terrain != "smooth" or terrain_options:
        label = terrain_label(terrain, (terrain_options or {}).items())
        for n, grid in enumerate(grids):
            land = drawn_terrain(params, seed, grid, terrain, terrain_options or {})
            run_params = land.params_for(params)
            plans = _plans(specs, run_params, batched)
            _run_block(run_params, specs, plans, [grid], [land], n, calibration, rows_of, label)
            if land.window is not None:  # a window of a DEM site: which one, from where
                site = dict(zip(SITE_COLUMNS, (*land.window, *run_params.start_cell), strict=True))
                for s in range(len(specs)):
                    rows_of[(n, s)].update(site)
        return [rows_of[(g, s)] for g in range(len(grids)) for s in range(len(specs))]
    plans = _plans(specs, params, batched and bool(grids))
    chunk = _chunk_size(params)
    for lo in range(0, len(grids), chunk):
        block = grids[lo : lo + chunk]
        terrains = [make_terrain(params, seed, grid) for grid in block]
        _run_block(params, specs, plans, block, terrains, lo, calibration, rows_of, terrain)
    return [rows_of[(g, s)] for g in range(len(grids)) for s in range(len(specs))]


def terrain_rows(
    params: Params,
    specs: Sequence[PolicySpec],
    seed: int,
    grids: Iterable[int],
    terrains: Sequence[tuple[str, Mapping[str, Any]]] = (("smooth", {}),),
) -> list[dict[str, Any]]:
    """:func:`episode_rows` on each terrain of ``terrains`` in turn (a generator name and its
    options, :func:`touchdown.terrain.terrain_choices`): the same grid numbers on each; the
    rows' ``terrain`` column tells them apart.
    """
    grids = list(grids)
    rows: list[dict[str, Any]] = []
    for name, options in terrains:
        rows.extend(episode_rows(params, specs, seed, grids, terrain=name, terrain_options=options))
    return rows


class _KeptTerrains:
    """Terrains of the generators that declared the parameters they read, kept across the
    tasks a process runs, least recently used first out past ``limit`` bytes of maps.
    """

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.terrains: OrderedDict[Hashable, Terrain] = OrderedDict()
        self.nbytes = 0
        self._lock = threading.Lock()  # a Dask worker may run tasks in threads

    def get(self, key: Hashable) -> Terrain | None:
        with self._lock:
            land = self.terrains.get(key)
            if land is not None:
                self.terrains.move_to_end(key)
            return land

    def put(self, key: Hashable, land: Terrain) -> None:
        with self._lock:
            old = self.terrains.pop(key, None)
            if old is not None:
                self.nbytes -= _terrain_bytes(old)
            self.terrains[key] = land
            self.nbytes += _terrain_bytes(land)
            while len(self.terrains) > 1 and self.nbytes > self.limit:
                _, dropped = self.terrains.popitem(last=False)
                self.nbytes -= _terrain_bytes(dropped)


def _terrain_bytes(land: Terrain) -> int:
    layers = (land.prior, land.refinement, land.slope_deg, land.roughness_m)
    return sum(layer.nbytes for layer in layers if layer is not None)


#: The terrains :func:`drawn_terrain` keeps (256 MiB of maps; the DEM itself is not kept).
KEPT_TERRAINS = _KeptTerrains(256 * 2**20)


def drawn_terrain(
    params: Params, seed: int, grid: int, generator: str, options: Mapping[str, Any]
) -> Terrain:
    """Grid ``grid`` of base seed ``seed`` from ``generator``, drawn once per process for
    all the regimes that share what it reads.

    A lunar DEM costs about 80 ms and the physical studies draw each grid once per regime,
    sensor and study, so a generator registered with ``reads``
    (:func:`touchdown.terrain.register_generator`) has its terrains kept in
    :data:`KEPT_TERRAINS`, keyed by the generator, seed, grid, options and the parameters it
    reads. The kept copy drops the DEM itself (1.4 MB a grid; no episode reads it): in every
    map an episode reads it is :func:`touchdown.terrain.make_terrain`'s terrain. Other
    generators draw every time.
    """
    generators = terrain_generators()
    reads = GENERATOR_READS.get(generator) if generator in generators else None
    if reads is None:
        return make_terrain(params, seed, grid, generator=generator, **options)
    key = (
        generator,
        generators[generator],  # a name registered again draws anew
        seed,
        grid,
        tuple(getattr(params, name) for name in reads),
        tuple(sorted((name, repr(value)) for name, value in options.items())),
    )
    land = KEPT_TERRAINS.get(key)
    if land is None:
        drawn = make_terrain(params, seed, grid, generator=generator, **options)
        land = dataclasses.replace(drawn, dem=None, dem_pixel_m=None)
        KEPT_TERRAINS.put(key, land)
    # a copy: what a terrain caches as it is used (its observation noise, z0 maps) stays
    # with the copy, so a kept terrain never grows past what was counted
    return dataclasses.replace(land)


def _plans(specs: Sequence[PolicySpec], params: Params, batched: bool) -> list[Any]:
    """The engine plan of every spec the batched engine runs (``None`` for the others)."""
    if not batched:
        return [None] * len(specs)
    from touchdown.engine import batch_spec

    return [batch_spec(spec, params) for spec in specs]


def _run_block(
    params: Params,
    specs: Sequence[PolicySpec],
    plans: list[Any],
    block: list[int],
    terrains: list[Terrain],
    lo: int,
    calibration: bool,
    rows_of: dict[tuple[int, int], dict[str, Any]],
    terrain_name: str,
) -> None:
    """Run every spec on one block of grids (first index ``lo``) into ``rows_of``."""
    if any(plan is not None for plan in plans):
        from touchdown.engine import Block, oracle_values, run_batch

        stacked = Block.of(terrains)  # stacked once for every policy of the block
        oracle = [float(v) for v in oracle_values(stacked, params)]
    else:
        oracle = [oracle_exact_target(t, params)[1] for t in terrains]
    for s, spec in enumerate(specs):
        plan = plans[s]
        if plan is not None:
            result = run_batch(plan, stacked, calibration)
            ms = result.seconds * 1e3 / (len(block) * params.z0)
            for g, grid in enumerate(block):
                row = _row(
                    params, grid, spec, float(result.landing_value[g]), oracle[g],
                    int(result.lateral_moves[g]), int(result.landing_cell[g, 0]),
                    int(result.landing_cell[g, 1]), ms, ms, terrain_name,
                )  # fmt: skip
                if result.tally is not None:
                    row.update(zip(CALIBRATION_COLUMNS, map(int, result.tally[g]), strict=True))
                rows_of[(lo + g, s)] = row
            continue
        for g, (grid, land) in enumerate(zip(block, terrains, strict=True)):
            tally = CoverageTally(land, params) if calibration else None
            record = run_episode(spec, land, params, observe=tally)
            ms_mean, ms_median = step_ms(record)
            row = _row(
                params, grid, spec, record.landing_value, oracle[g], record.lateral_moves,
                record.landing_cell[0], record.landing_cell[1], ms_mean, ms_median,
                terrain_name,
            )  # fmt: skip
            # Every decision's time (ms), for medians over all decisions.
            row["step_ms"] = (np.asarray(record.step_seconds) * 1e3).astype(np.float32)
            if tally is not None:
                row.update(tally.columns())
            rows_of[(lo + g, s)] = row


def _chunk_size(params: Params) -> int:
    """Grids held in memory at once: about 4 million floats of terrain (and noise)."""
    per_grid = params.rows * params.cols * (3 + (params.z0 if params.sensor != "designed" else 0))
    return max(1, 4_000_000 // per_grid)


def _row(
    params: Params,
    grid: int,
    spec: PolicySpec,
    value: float,
    oracle: float,
    lateral: int,
    i: int,
    j: int,
    ms_mean: float,
    ms_median: float,
    terrain: str = "smooth",
) -> dict[str, Any]:
    """One row of :data:`EPISODE_COLUMNS`."""
    return {
        "k": float(params.k),
        "sigma_noise": float(params.sigma_noise),
        "sensor": params.sensor,
        "grid": int(grid),
        "policy": spec.key,
        "label": spec.label,
        "landing_value": value,
        "oracle_value": oracle,
        "lateral_moves": lateral,
        "landing_i": i,
        "landing_j": j,
        "step_ms_mean": ms_mean,
        "step_ms_median": ms_median,
        "terrain": terrain,
        "step_ms": None,
    }


def summary_table(
    episodes: pd.DataFrame,
    beta: float,
    by: Sequence[str] = ("policy",),
    tau: float | None = None,
    metrics: Sequence[str] | None = None,
) -> pd.DataFrame:
    """One row per group of ``by``: the §7 metrics of its landing values (every registered
    metric of :mod:`touchdown.metrics`, or ``metrics``), in first-seen order. The hazard
    threshold ``tau`` defaults to the rows' terrain's (:func:`~touchdown.metrics.hazard_threshold`).
    """
    out = []
    for keys, group in episodes.groupby(list(by), sort=False, dropna=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        row = dict(zip(by, keys, strict=True))
        if "label" in group:
            row["label"] = group["label"].iloc[0]
        if tau is None:
            terrains = group["terrain"].fillna("smooth") if "terrain" in group else ["smooth"]
            here = hazard_threshold(set(terrains))
        else:
            here = tau
        values = group["landing_value"].to_numpy()
        row.update(summarize(values, beta, tau=here, metrics=metrics).to_dict())
        row["step_ms_mean"] = float(np.mean(group["step_ms_mean"]))
        row["step_ms_median"] = float(np.median(group["step_ms_median"]))
        out.append(row)
    return pd.DataFrame(out)
