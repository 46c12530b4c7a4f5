"""Wall time of the experiment engine on this machine (issue 9's speed goals).

1. ``heuristics``: the eight heuristic policies of the paper over all 30 regimes x 1000 grids
   (240 000 episodes), processes executor, all cores, on the batched engine (the default),
   and the same sweep through ``run_episode`` (the old runner) on ``--old-grids`` grids per
   regime, scaled to episodes/s, in the same run.
2. ``quick``: the ``quick`` preset (k = 15, sigma_noise = 5, 200 grids, 13 paper policies +
   oracle-exact, MCTS included), processes executor, all cores.

Run: ``.venv/bin/python benchmarks/sweep_time.py [--grids N] [--only heuristics|quick]``.
Each run goes into a fresh temporary folder; the table prints wall seconds and episodes/s
with the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from touchdown import sweep
from touchdown.experiments.config import Experiment, Study, load_experiment
from touchdown.experiments.runner import plan_tasks, run_experiment
from touchdown.policies import HEURISTIC_POLICIES, PolicySpec


def heuristics_experiment(grids: int) -> Experiment:
    """The 8 heuristics over every regime of model §8."""
    study = Study(
        name="heuristics",
        seed=0,
        grids=grids,
        k=(0.0, 1.0, 2.0, 4.0, 7.0, 15.0),
        sigma_noise=(0.5, 1.0, 2.0, 3.0, 5.0),
        policies=tuple(PolicySpec.parse(p) for p in HEURISTIC_POLICIES),
        block=min(500, grids),
    )
    return Experiment("heuristics", load_experiment("quick").params, (study,))


def timed(experiment: Experiment, workers: int, batched: bool = True) -> tuple[float, int]:
    """(wall seconds, episodes) of one run into a fresh folder (workers fork this process,
    so the engine choice reaches them).
    """
    episodes = sum(t.episodes for t in plan_tasks(experiment))
    sweep.BATCHED_BY_DEFAULT = batched
    try:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_experiment(experiment, out, executor="processes", workers=workers, progress=False)
            return time.perf_counter() - t0, episodes
    finally:
        sweep.BATCHED_BY_DEFAULT = True


def loadavg() -> str:
    """The 1-, 5- and 15-minute load averages."""
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def main() -> None:
    """Print the sweep-time table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, default=1000, help="grids per regime (heuristics)")
    parser.add_argument("--old-grids", type=int, default=20, help="grids per regime, old runner")
    parser.add_argument("--quick-grids", type=int, default=200)
    parser.add_argument("--only", choices=("heuristics", "quick"))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    rows = []
    before = loadavg()
    if args.only in (None, "heuristics"):
        rows.append(
            (
                "8 heuristics x 30, engine",
                *timed(heuristics_experiment(args.grids), args.workers),
            )
        )
        rows.append(
            (
                "8 heuristics x 30, old runner",
                *timed(heuristics_experiment(args.old_grids), args.workers, batched=False),
            )
        )
    if args.only in (None, "quick"):
        quick = load_experiment("quick").with_grids(args.quick_grids)
        rows.append(("quick preset (MCTS incl.)", *timed(quick, args.workers)))
    print(f"# processes executor, {args.workers} workers, load average {before} -> {loadavg()}")
    print(f"| {'run':<30} | {'episodes':>9} | {'wall (s)':>9} | {'episodes/s':>10} |")
    print(f"|{'-' * 32}|{'-' * 11}|{'-' * 11}|{'-' * 12}|")
    for name, seconds, episodes in rows:
        print(f"| {name:<30} | {episodes:9d} | {seconds:9.1f} | {episodes / seconds:10.0f} |")


if __name__ == "__main__":
    main()
