"""Episodes computed once per run: a task takes the rows of a policy another study of the same
experiment already ran on the same worlds (model §8).

Two studies often share episodes: ``sensing``'s designed-sensor heuristics are
``heuristics``' in the same regimes, ``references``' ``mcts-blackbox`` is the designed
``mcts-blackbox`` of ``sensing-search-wide``. An episode is a function of its policy, the
parameters (regime and sensor), the grid's seed and number, the terrain generator and its
options, so such rows are the same rows: :func:`plan_reuse` marks, for each policy of a task,
the earlier tasks that compute it on every grid of the task, and :func:`reused_rows` reads
them from those tasks' finished shards when the task runs. A source not yet finished (or not
readable, e.g. on a Dask worker without the output folder) means the task computes the
policy itself: the rows are the same either way, so reuse saves time and changes nothing.
Timed studies (every decision timed alone) neither lend nor borrow, and the calibration
tallies must be asked for by both tasks.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

if TYPE_CHECKING:
    from touchdown.experiments.runner import Task


def _world(task: Task, policy: str) -> Hashable:
    """What a policy's episodes on a task's grids depend on, besides the grid numbers."""
    return (
        policy, task.params, task.seed, task.calibration, task.terrain, repr(task.terrain_params)
    )  # fmt: skip


def _covering(spans: list[tuple[int, int, str]], first: int, last: int) -> tuple[str, ...]:
    """Shards of ``spans`` ((first, last, shard) in plan order) that together hold every grid
    of [first, last), or ``()`` if some grid is in none.
    """
    chosen: list[str] = []
    at = first
    while at < last:
        holder = next(((lo, hi, s) for lo, hi, s in spans if lo <= at < hi), None)
        if holder is None:
            return ()
        chosen.append(holder[2])
        at = holder[1]
    return tuple(chosen)


def plan_reuse(tasks: list[Task]) -> list[Task]:
    """``tasks`` with each one's :attr:`Task.reuse`: for every policy an earlier task computes
    on all of its grids, the policy's key and the shards that hold those rows.
    """
    computed: dict[Hashable, list[tuple[int, int, str]]] = {}
    planned = []
    for task in tasks:
        if task.timed:  # every decision timed alone: neither lends nor borrows
            planned.append(task)
            continue
        reuse = []
        for spec in task.policies:
            world = _world(task, spec.key)
            sources = _covering(computed.get(world, []), task.first, task.last)
            if sources:
                reuse.append((spec.key, sources))
            else:
                computed.setdefault(world, []).append((task.first, task.last, task.shard_name))
        planned.append(replace(task, reuse=tuple(reuse)) if reuse else task)
    return planned


def reused_rows(task: Task, episodes_dir: Path) -> dict[str, pd.DataFrame]:
    """The rows of each policy of ``task.reuse`` whose source shards are all finished and
    hold every grid of the task, read from ``episodes_dir``; key → rows (grid order).
    """
    shards: dict[str, pd.DataFrame | None] = {}
    found: dict[str, pd.DataFrame] = {}
    for key, sources in task.reuse:
        parts = []
        for name in sources:
            if name not in shards:
                path = episodes_dir / name
                try:
                    shards[name] = pd.read_parquet(path) if path.is_file() else None
                except OSError:
                    shards[name] = None
            stored = shards[name]
            if stored is None:
                break
            grid = stored["grid"]
            parts.append(
                stored[(stored["policy"] == key) & (grid >= task.first) & (grid < task.last)]
            )
        else:
            rows = pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0]
            rows = rows.drop_duplicates("grid")  # overlapping sources hold a grid twice
            if len(rows) == task.last - task.first:
                found[key] = rows.sort_values("grid", kind="stable")
    return found
