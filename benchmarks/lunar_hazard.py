"""Hazard fractions of the ``lunar`` generator before and after issue 19's physics.

"Before" is the generator as committed at ``d6df6a2`` (every crater fresh with d/D = 0.2,
centres inside the DEM only, Golombek–Rapp rocks): its modules are read from git with
``git show`` into a temporary package and run on the same grid streams. "After" is the
working tree. Both DEMs are assessed by the current :func:`touchdown.dem.hazard.assess` and
valued by the default ``linear`` mapping.

Per generator, over ``--grids`` default grids (30 × 30 cells of 4 m) of seed ``--seed``:
the fraction of cells with slope > 10°, with roughness > 0.3 m and with Y = −10, and the
edge/centre ratio: that fraction on the outer ring of cells over the fraction on the rest;
then the populations: mean crater d/D, the degradation classes and the density of 1–2 m
boulders (the old model's from its Golombek–Rapp table, the new one's counted on draws).
Run: ``taskset -c 1 nice .venv/bin/python benchmarks/lunar_hazard.py [--grids 120]``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from touchdown import Params  # noqa: E402
from touchdown.dem.hazard import assess  # noqa: E402
from touchdown.dem.lunar import LunarParams, lunar_craters, lunar_dem, lunar_rocks  # noqa: E402
from touchdown.dem.value import landing_value  # noqa: E402
from touchdown.terrain import grid_rng  # noqa: E402

BEFORE = "d6df6a2"
ROOT = Path(__file__).resolve().parents[1]
_MODULES = ("surface", "craters", "rocks", "stamp", "lunar")


def before_generator(tmp: Path):
    """``lunar_dem`` and ``LunarParams`` of commit BEFORE, as a private package in ``tmp``."""
    package = tmp / "_lunar_before"
    package.mkdir()
    (package / "__init__.py").write_text("")
    names = "|".join(_MODULES)
    for name in _MODULES:
        source = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{BEFORE}:src/touchdown/dem/{name}.py"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        source = re.sub(rf"touchdown\.dem\.({names})\b", r"_lunar_before.\1", source)
        # The old module registers itself as "lunar"; the current registry must keep its own.
        source = source.replace(
            "from touchdown.terrain import Terrain, register_generator",
            "from touchdown.terrain import Terrain\n"
            "def register_generator(*_a, **_k):\n    return lambda fn: fn\n",
        )
        (package / f"{name}.py").write_text(source)
    sys.path.insert(0, str(tmp))
    module = importlib.import_module("_lunar_before.lunar")
    rocks = importlib.import_module("_lunar_before.rocks")
    return module.lunar_dem, module.LunarParams, rocks


def measure(make_dem, lunar, params: Params, seed: int, grids: int) -> dict[str, float]:
    """Hazard fractions (whole grid, edge ring, interior) over ``grids`` grids."""
    counts = {key: np.zeros(3) for key in ("slope > 10°", "roughness > 0.3 m", "Y = −10", "cells")}
    seconds = []
    for g in range(grids):
        start = time.perf_counter()
        dem = make_dem(grid_rng(seed, g), params, lunar)
        seconds.append(time.perf_counter() - start)
        hazard = assess(dem, lunar.pixel_m, lunar.cell_m, lunar.pad_m)
        y = landing_value(hazard.slope_deg, hazard.roughness_m)
        edge = np.ones(y.shape, dtype=bool)
        edge[1:-1, 1:-1] = False
        masks = {
            "slope > 10°": hazard.slope_deg > 10.0,
            "roughness > 0.3 m": hazard.roughness_m > 0.3,
            "Y = −10": y <= -10.0,
            "cells": np.ones(y.shape, dtype=bool),
        }
        for key, mask in masks.items():
            counts[key] += [mask.sum(), mask[edge].sum(), mask[~edge].sum()]
    cells = counts.pop("cells")
    out: dict[str, float] = {}
    for key, c in counts.items():
        whole, ring, inner = c / cells
        out[key] = whole
        out[f"{key} edge/centre"] = ring / inner if inner > 0 else float("nan")
    out["DEM time per grid (s, median)"] = float(np.median(seconds))
    return out


def populations(seed: int, grids: int) -> dict[str, float]:
    """The new crater and rock populations of the same grids: states, d/D, boulder density."""
    lunar = LunarParams()
    side = (Params().rows * lunar.cell_m, Params().cols * lunar.cell_m)
    classes, ratios, boulders = [], [], 0
    for g in range(grids):
        rng = np.random.default_rng(seed * 1_000_003 + g)
        craters = lunar_craters(rng, side, lunar)
        classes.append(craters.degradation_class)
        ratios.append(craters.depth_ratio)
        rocks = lunar_rocks(rng, side, lunar)
        inside = ((rocks.centres >= 0) & (rocks.centres < np.array(side))).all(axis=1)
        boulders += int(np.sum(rocks.diameters[inside] >= 1.0))
    c, r = np.concatenate(classes), np.concatenate(ratios)
    return {
        "crater d/D, mean": float(r.mean()),
        "craters fresh (depth >= 0.8 of fresh)": float(np.mean(c == 0)),
        "craters degraded (0.4-0.8)": float(np.mean(c == 1)),
        "craters heavily degraded (< 0.4)": float(np.mean(c == 2)),
        "rocks 1-2 m per m^2 (drawn)": boulders / (grids * side[0] * side[1]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--grids", type=int, default=120)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    params = Params()
    with tempfile.TemporaryDirectory() as tmp:
        old_dem, old_params, old_rocks = before_generator(Path(tmp))
        before = measure(old_dem, old_params(), params, args.seed, args.grids)
        # Every old crater is fresh at d/D = 0.2; the old rocks are Golombek–Rapp's (k = 0.03).
        _, cumulative = old_rocks.rock_cumulative_table(0.03, 1.0, 2.0)
        before.update(
            {
                "crater d/D, mean": 0.2,
                "craters fresh (depth >= 0.8 of fresh)": 1.0,
                "craters degraded (0.4-0.8)": 0.0,
                "craters heavily degraded (< 0.4)": 0.0,
                "rocks 1-2 m per m^2 (drawn)": float(cumulative[-1]),
            }
        )
    after = measure(lunar_dem, LunarParams(), params, args.seed, args.grids)
    after.update(populations(args.seed, args.grids))
    print(
        f"lunar generator, {args.grids} grids of seed {args.seed}, "
        f"{params.rows} x {params.cols} cells of {LunarParams().cell_m:g} m; "
        f"before = git {BEFORE}, after = working tree\n"
    )
    print(f"| {'measure':<38} | {'before':>8} | {'after':>8} |")
    print(f"|{'-' * 40}|{'-' * 9}:|{'-' * 9}:|")
    for key in before:
        fmt = "{:8.2%}"
        if "edge" in key or "time" in key or "d/D" in key:
            fmt = "{:8.3f}"
        elif "per m^2" in key:
            fmt = "{:8.1e}"
        print(f"| {key:<38} | {fmt.format(before[key])} | {fmt.format(after[key])} |")


if __name__ == "__main__":
    main()
