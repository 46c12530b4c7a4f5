"""Physical terrain speed: a default ``lunar`` terrain generated and assessed, and the hazard
assessment of a large DEM, single-threaded. Targets (issue 10): default lunar terrain
(30 x 30 cells, 600 x 600 px) <= 0.2 s; assessment of 4000 x 4000 px <= 5 s.
Run: ``.venv/bin/python benchmarks/dem_time.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from touchdown import Params, make_terrain  # noqa: E402
from touchdown.dem.hazard import assess  # noqa: E402
from touchdown.dem.lunar import LunarParams, lunar_dem  # noqa: E402
from touchdown.terrain import grid_rng  # noqa: E402


def timed(fn, repeats: int) -> np.ndarray:
    fn()  # warm-up
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return np.asarray(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--large", type=int, default=4000, help="side of the large DEM (px)")
    args = parser.parse_args()
    params = Params()
    lunar = LunarParams()
    grids = iter(range(10**6))
    rows = [
        ("lunar terrain, 600x600 px (generate + assess)", "0.2",
         timed(lambda: make_terrain(params, 0, next(grids), generator="lunar"), args.repeats)),
        ("  of which the DEM alone", "",
         timed(lambda: lunar_dem(grid_rng(0, next(grids)), params, lunar), args.repeats)),
    ]  # fmt: skip
    dem600 = lunar_dem(grid_rng(0, 0), params, lunar)
    rows.append(
        ("  of which one assessment of 600x600 px", "",
         timed(lambda: assess(dem600, 0.2, 4.0), args.repeats))
    )  # fmt: skip
    big = np.random.default_rng(0).normal(0, 0.3, (args.large, args.large))
    rows.append(
        (f"hazard assessment, {args.large}x{args.large} px", "5",
         timed(lambda: assess(big, 0.2, 4.0), max(1, args.repeats // 5)))
    )  # fmt: skip
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"load average: {open('/proc/loadavg').read().strip()}")
    print(f"| {'what':48} | target (s) | median (s) | min (s) | max (s) |")
    print(f"|{'-' * 50}|-----------:|-----------:|--------:|--------:|")
    for name, target, t in rows:
        print(
            f"| {name:48} | {target:>10} | {np.median(t):10.3f} | {t.min():7.3f} | {t.max():7.3f} |"
        )


if __name__ == "__main__":
    main()
