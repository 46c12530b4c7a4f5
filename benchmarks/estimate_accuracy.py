"""How close ``touchdown run``'s time estimate comes to the real wall time.

For a few small experiments, prints the pilot-calibrated estimate
(:func:`touchdown.experiments.runner.estimate_seconds`), the previous estimator (one warm grid
per policy, total divided by the workers) for comparison, the pilot's own cost, and the
measured wall time of the run. Run: ``.venv/bin/python benchmarks/estimate_accuracy.py``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from touchdown.experiments.config import Experiment, load_experiment, parse_experiment
from touchdown.experiments.runner import (
    Task,
    estimate_seconds,
    plan_tasks,
    run_experiment,
    run_task,
)

MIXED = {
    "name": "mixed",
    "params": {"rows": 20, "cols": 20, "z0": 20, "z_upd": 14},
    "study": [
        {"name": "a", "grids": 60, "block": 20, "k": [4, 15], "sigma_noise": [5],
         "policies": ["heuristics", "oracle-exact"]},
        {"name": "b", "grids": 30, "block": 30, "regimes": [[4, 2], [15, 5]],
         "policies": ["mcts-mean:iterations=300", "mcts-blackbox:iterations=300"]},
    ],
}  # fmt: skip


def old_estimate(tasks: list[Task], workers: int) -> float:
    """The estimator before the pilot: one warm grid per policy, the sum over workers."""
    cost: dict[str, float] = {}
    total = 0.0
    for task in tasks:
        for spec in task.policies:
            if spec.key not in cost:
                probe = Task(task.study, task.role, task.params, task.seed, 0, 1, (spec,))
                run_task(probe)
                t0 = time.perf_counter()
                run_task(probe)
                cost[spec.key] = time.perf_counter() - t0
            total += cost[spec.key] * (task.last - task.first)
    return total / max(1, workers)


def measure(name: str, experiment: Experiment, executor: str, workers: int) -> None:
    tasks = plan_tasks(experiment)
    old = old_estimate(tasks, workers)
    t0 = time.perf_counter()
    new = estimate_seconds(tasks, workers)
    pilot = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        run_experiment(experiment, out, executor=executor, workers=workers, progress=False)
        actual = time.perf_counter() - t0
    episodes = sum(t.episodes for t in tasks)
    print(
        f"{name:<22} {executor:<10} {workers:>2} {len(tasks):>5} {episodes:>8} {actual:8.1f} "
        f"{new:8.1f} {new / actual:6.2f} {old:8.1f} {old / actual:6.2f} {pilot:6.1f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()}")
    print(
        f"{'experiment':<22} {'executor':<10} {'w':>2} {'tasks':>5} {'episodes':>8} "
        f"{'actual s':>8} {'pilot s':>8} {'ratio':>6} {'old s':>8} {'ratio':>6} {'cost':>6}"
    )
    quick = load_experiment("quick").with_grids(100)
    mixed = parse_experiment(MIXED, "mixed")
    for name, experiment in (("quick, 100 grids", quick), ("mixed (2 studies)", mixed)):
        measure(name, experiment, "serial", 1)
        measure(name, experiment, "processes", args.workers)
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
