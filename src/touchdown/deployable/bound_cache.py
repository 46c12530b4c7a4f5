"""The bound's values of many worlds (model §12), computed in chunks on worker processes and
kept in a folder, so that a report computes each once and an interrupted one loses only the
chunk it was on.

A chunk is :data:`CHUNK` consecutive worlds of one base seed on the default terrain. Its file
is ``<folder>/<key>.npy``, the key a digest of the problem, the bound's settings, the worlds
and the source of the modules that compute it (so that an edited bound is never read from an
older file). Files are written whole (temporary name, then renamed).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from touchdown.deployable import bound, predictive
from touchdown.deployable.bound import bound_values
from touchdown.files import atomic_write
from touchdown.params import Params
from touchdown.terrain import make_terrain

#: Worlds per cached chunk.
CHUNK = 100


def _source_digest() -> str:
    digest = hashlib.sha256()
    for module in (bound, predictive):
        assert module.__file__ is not None
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def _chunk_values(
    params: dict[str, object], seed: int, grids: list[int], settings: dict[str, object]
) -> NDArray[np.float64]:
    """One chunk's values (run in a worker process)."""
    problem = Params.from_dict(params)
    lands = (make_terrain(problem, seed, g) for g in grids)
    return bound_values(lands, problem, **settings)  # type: ignore[arg-type]


def _npy(values: NDArray[np.float64]) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, values)
    return buffer.getvalue()


def cached_bound_values(
    folder: str | Path | None,
    params: Params,
    seed: int,
    grids: Sequence[int],
    keep: int | None = None,
    nodes: int = 10,
    multi_nodes: int = 3,
    objective: str = "entropic",
    workers: int | None = None,
) -> NDArray[np.float64]:
    """``bound_values`` of the default-terrain worlds (seed, g) for g in ``grids``, in that
    order; chunks already in ``folder`` are read, the others computed on ``workers``
    processes (all cores by default; one chunk runs in this process) and written there.
    ``folder=None`` keeps nothing.
    """
    settings: dict[str, object] = {
        "keep": keep, "nodes": nodes, "multi_nodes": multi_nodes, "objective": objective,
    }  # fmt: skip
    raw = {k: list(v) if isinstance(v, tuple) else v for k, v in params.to_dict().items()}
    source = _source_digest()
    chunks = [list(map(int, grids[i : i + CHUNK])) for i in range(0, len(grids), CHUNK)]
    paths: list[Path | None] = []
    for chunk in chunks:
        if folder is None:
            paths.append(None)
            continue
        key = json.dumps(
            {"params": raw, "settings": settings, "seed": seed, "grids": chunk, "src": source},
            sort_keys=True,
        )
        paths.append(Path(folder) / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.npy")
    values: list[NDArray[np.float64] | None] = [
        np.load(p) if p is not None and p.is_file() else None for p in paths
    ]
    todo = [i for i, v in enumerate(values) if v is None]

    def keep_chunk(i: int, result: NDArray[np.float64]) -> None:
        values[i] = result
        path = paths[i]
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(path, lambda tmp: tmp.write_bytes(_npy(result)))

    n_workers = min(workers or os.cpu_count() or 1, len(todo))
    if n_workers <= 1:
        for i in todo:
            keep_chunk(i, _chunk_values(raw, seed, chunks[i], settings))
    else:
        with ProcessPoolExecutor(max_workers=n_workers) as pool:
            futures = {i: pool.submit(_chunk_values, raw, seed, chunks[i], settings) for i in todo}
            for i, future in futures.items():
                keep_chunk(i, future.result())
    return np.concatenate([v for v in values if v is not None]) if values else np.empty(0)
