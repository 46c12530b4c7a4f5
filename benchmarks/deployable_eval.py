"""Deployable planners against the best heuristic, paired on the same grids (model §12).

Runs each policy on grids ``--first`` … ``--first + --grids − 1`` of base seed ``--seed``
(1 = the tuning grids, 0 = evaluation) in a regime, in worker processes, caches the landing
values per (policy, regime, seed, grid range) under ``--cache`` so a rerun only adds what is
missing, and prints the summary (mean, P1, CE, ms per decision) and the paired differences
against ``--baseline`` with 95 % paired-bootstrap intervals.

    python benchmarks/deployable_eval.py --seed 1 --grids 300 \
        --policies entropic-max:explore,lookahead,lookahead:depth=2:z-lookahead=2
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import touchdown as td
from touchdown.paired import certainty_equivalent, paired_compare


def _run(task: tuple[str, dict, int, int, str | None]) -> tuple[int, float, float, float]:
    spec, params_dict, seed, grid, generator = task
    params = td.Params(**params_dict)
    land = td.make_terrain(params, seed=seed, grid=grid, generator=generator)
    record = td.run_episode(spec, land, land.params_for(params))
    ms = np.asarray(record.step_seconds) * 1e3
    return grid, record.landing_value, float(ms.mean()), float(ms.max())


def values(
    spec: str,
    params: td.Params,
    seed: int,
    grids: range,
    cache: Path,
    workers: int,
    generator: str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Landing values and mean ms per decision of ``spec`` on ``grids`` (cached)."""
    key = json.dumps([spec, params.to_dict(), seed, generator], sort_keys=True, default=str)
    folder = cache / hashlib.sha256(key.encode()).hexdigest()[:16]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "key.json").write_text(key)
    store = folder / "rows.json"
    rows: dict[str, list[float]] = json.loads(store.read_text()) if store.exists() else {}
    todo = [g for g in grids if str(g) not in rows]
    if todo:
        tasks = [(spec, params.to_dict(), seed, g, generator) for g in todo]
        with ProcessPoolExecutor(workers) as pool:
            for done, (g, v, ms, top) in enumerate(pool.map(_run, tasks, chunksize=8)):
                rows[str(g)] = [v, ms, top]
                if done % 100 == 99:
                    store.write_text(json.dumps(rows))
        store.write_text(json.dumps(rows))
    out = np.array([rows[str(g)] for g in grids])
    return out[:, 0], out[:, 1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", required=True)
    ap.add_argument("--baseline", default="entropic-max:explore")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--grids", type=int, default=300)
    ap.add_argument("--k", type=float, default=15)
    ap.add_argument("--sigma-noise", type=float, default=5)
    ap.add_argument("--sensor", default="gaussian")
    ap.add_argument("--generator", default=None, help="a whole-terrain generator, e.g. lunar")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cache", type=Path, default=Path(".bench-cache/deployable"))
    args = ap.parse_args()
    params = td.Params(k=args.k, sigma_noise=args.sigma_noise, sensor=args.sensor)
    grids = range(args.first, args.first + args.grids)
    specs = [args.baseline] + [s for s in args.policies.split(",") if s and s != args.baseline]
    print(
        f"k = {args.k:g}, sigma_noise = {args.sigma_noise:g}, sensor {args.sensor}, "
        f"seed {args.seed}, grids {grids.start}-{grids.stop - 1}, "
        f"terrain {args.generator or 'default'}"
    )
    results = {}
    for spec in specs:
        t0 = time.perf_counter()
        results[spec] = values(
            spec, params, args.seed, grids, args.cache, args.workers, args.generator
        )
        print(f"  ran {spec} in {time.perf_counter() - t0:.0f} s", flush=True)
    beta = params.beta
    base = results[args.baseline][0]
    head = f"{'policy':44s} {'mean':>7s} {'P1':>7s} {'CE':>7s} {'ms':>7s}"
    head += f" {'dCE [95%]':>24s} {'dmean [95%]':>24s} {'dP1':>7s}"
    print(head)
    for spec, (v, ms) in results.items():
        line = (
            f"{spec:44s} {v.mean():7.2f} {np.percentile(v, 1):7.2f} "
            f"{float(certainty_equivalent(v, beta)):7.2f} {ms.mean():7.3f}"
        )
        if spec != args.baseline:
            c = paired_compare(v, base, beta)
            line += (
                f" {c.ce:+7.2f} [{c.ce_lo:+6.2f}, {c.ce_hi:+6.2f}]"
                f" {c.mean:+7.2f} [{c.mean_lo:+6.2f}, {c.mean_hi:+6.2f}] {c.p1:+7.2f}"
            )
        print(line)


if __name__ == "__main__":
    main()
