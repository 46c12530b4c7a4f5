"""Decision and episode times on large grids (issue 9's scale goals).

- 200 x 200, z0 = 100: the Mean decision (median, mean) and the MCTS decisions
  (``mcts-mean``, ``mcts-blackbox``: mean per decision) through ``run_episode``;
- 1000 x 1000, z0 = 300: the wall time of one episode of every heuristic policy through
  ``run_episode`` and on the batched engine, and the ``mcts-mean`` decision (mean).

Other parameters are the defaults of model §1-§5 (z_upd = 20, k = 15, sigma_noise = 5).
Decision times exclude kernel loading (reported by ``load_seconds``, done at policy
construction). Run: ``.venv/bin/python benchmarks/scale_time.py [--only 200|1000]``.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from touchdown import Params, PolicySpec, make_terrain, run_episode  # noqa: E402
from touchdown.engine import batch_spec, load_kernels, run_batch  # noqa: E402
from touchdown.policies import HEURISTIC_POLICIES  # noqa: E402


def loadavg() -> str:
    """The 1-, 5- and 15-minute load averages."""
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def decisions(policy: str, params: Params, grids: int) -> tuple[np.ndarray, float]:
    """All decision times (ms) of ``grids`` episodes, and the largest load time (s)."""
    ms: list[float] = []
    load = 0.0
    for grid in range(grids):
        record = run_episode(policy, make_terrain(params, 0, grid), params)
        ms.extend(s * 1e3 for s in record.step_seconds)
        load = max(load, record.load_seconds)
    return np.asarray(ms), load


def small(grids: int) -> None:
    """200 x 200, z0 = 100."""
    params = Params(rows=200, cols=200, z0=100)
    print(f"\n## 200 x 200, z0 = 100 (load average {loadavg()})")
    print("| policy | decisions | median (ms) | mean (ms) | load (s) |")
    print("|---|---|---|---|---|")
    for policy, n in (("mean", grids), ("mcts-mean", 1), ("mcts-blackbox", 1)):
        ms, load = decisions(policy, params, n)
        print(f"| {policy} | {ms.size} | {np.median(ms):.4f} | {ms.mean():.4f} | {load:.2f} |")


def large() -> None:
    """1000 x 1000, z0 = 300."""
    params = Params(rows=1000, cols=1000, z0=300)
    terrain = make_terrain(params, 0, 0)
    load_kernels()
    print(f"\n## 1000 x 1000, z0 = 300, one grid (load average {loadavg()})")
    print("| policy | run_episode (s) | engine (s) | decision median (ms) | mean (ms) |")
    print("|---|---|---|---|---|")
    for text in (*HEURISTIC_POLICIES, "oracle-exact", "decode"):
        spec = PolicySpec.parse(text)
        t0 = time.perf_counter()
        record = run_episode(spec, terrain, params)
        wall = time.perf_counter() - t0
        plan = batch_spec(spec, params)
        assert plan is not None
        result = run_batch(plan, [terrain])
        assert result.landing_value[0] == record.landing_value
        ms = np.asarray(record.step_seconds) * 1e3
        print(
            f"| {text} | {wall:.3f} | {result.seconds:.3f} | {np.median(ms):.4f} | "
            f"{ms.mean():.4f} |"
        )
    ms, load = decisions("mcts-mean", params, 1)
    print(f"| mcts-mean | - | - | {np.median(ms):.4f} | {ms.mean():.4f} |")


def main() -> None:
    """Print the scale tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("200", "1000"))
    parser.add_argument("--grids", type=int, default=5, help="Mean episodes at 200 x 200")
    args = parser.parse_args()
    if args.only in (None, "200"):
        small(args.grids)
    if args.only in (None, "1000"):
        large()


if __name__ == "__main__":
    main()
