"""Per-decision compute time (the paper's compute-time table, model §7/§8 product (b)).

Runs each heuristic policy on the same ``--episodes`` default-parameter grids (seed 0) in this
single process, under each sensor model of ``--sensors`` (model §10), and prints the mean and
median wall time of a decision alone (sensing and motion excluded), in milliseconds, and the
ratio of each sensor's median to the first sensor's. Run:
``.venv/bin/python benchmarks/step_time.py``.
"""

from __future__ import annotations

import argparse
import os
import platform

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from touchdown import Params, PolicySpec, make_terrain, run_episode  # noqa: E402
from touchdown.policies import HEURISTIC_POLICIES  # noqa: E402


def measure(spec: PolicySpec, params: Params, episodes: int) -> np.ndarray:
    """All decision times (seconds) of ``episodes`` episodes, after one warm-up episode."""
    run_episode(spec, make_terrain(params, 0, episodes), params)  # warm caches and JIT
    times: list[float] = []
    for grid in range(episodes):
        record = run_episode(spec, make_terrain(params, 0, grid), params)
        times.extend(record.step_seconds)
    return np.asarray(times)


def cpu_name() -> str:
    """The processor's model name (Linux), else the platform's machine type."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def main() -> None:
    """Print the compute-time table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--policies", default=",".join(HEURISTIC_POLICIES))
    parser.add_argument("--sensors", default="designed,gaussian")
    args = parser.parse_args()
    sensors = args.sensors.split(",")
    print(f"# decision time, {args.episodes} episodes, default parameters, {cpu_name()}")
    print(f"# load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(
        f"| {'policy':<42} | {'sensor':<9} | {'mean (ms)':>9} | {'median (ms)':>11} | "
        f"{'p99 (ms)':>8} | {'median ratio':>12} |"
    )
    print(f"|{'-' * 44}|{'-' * 11}|{'-' * 11}|{'-' * 13}|{'-' * 10}|{'-' * 14}|")
    for text in args.policies.split(","):
        spec = PolicySpec.parse(text)
        first = None
        for sensor in sensors:
            ms = measure(spec, Params(sensor=sensor), args.episodes) * 1e3
            median = float(np.median(ms))
            first = median if first is None else first
            print(
                f"| {spec.label + ' (' + spec.key + ')':<42} | {sensor:<9} | {ms.mean():9.4f} | "
                f"{median:11.4f} | {np.percentile(ms, 99):8.4f} | {median / first:12.2f} |"
            )


if __name__ == "__main__":
    main()
