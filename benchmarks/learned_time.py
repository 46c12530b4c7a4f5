"""Time per decision of a trained agent (``learned:path=FILE``, issue 22 goal: ≤ 1 ms), single
threaded, beside the greedy heuristic it is judged against: every decision of ``--grids``
episodes timed alone through the episode runner's policy interface. Run:
``.venv/bin/python benchmarks/learned_time.py AGENT.zip [--grids 50]`` (needs the [rl] extra).
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import touchdown as td  # noqa: E402
import touchdown.learn  # noqa: E402, F401  (registers learned)
from touchdown.learn.training import DEFAULT_PROBLEM  # noqa: E402


def decision_times(policy: str, params: td.Params, grids: int) -> np.ndarray:
    """Milliseconds of every decision of ``grids`` episodes (seed 0), each timed alone."""
    out = []
    for grid in range(grids):
        record = td.run_episode(policy, td.make_terrain(params, 0, grid), params)
        out.extend(record.step_seconds)
    return np.asarray(out) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("agent")
    parser.add_argument("--grids", type=int, default=50)
    args = parser.parse_args()
    params = td.Params(**DEFAULT_PROBLEM)
    print(f"{'policy':<40} {'decisions':>9} {'mean ms':>8} {'median':>8} {'p95':>8}")
    for policy in (f"learned:path={args.agent}", "entropic-cell", "entropic-max:explore"):
        decision_times(policy, params, 1)  # load and compile first
        started = time.perf_counter()
        ms = decision_times(policy, params, args.grids)
        print(
            f"{policy[:40]:<40} {ms.size:>9} {ms.mean():>8.3f} {np.median(ms):>8.3f} "
            f"{np.percentile(ms, 95):>8.3f}   ({time.perf_counter() - started:.1f} s)"
        )


if __name__ == "__main__":
    main()
