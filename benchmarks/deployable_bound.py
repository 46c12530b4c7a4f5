"""The deployable bound of model §12 against a heuristic and the oracle, with wall times.

At ``Params(sensor="gaussian", k=15, sigma_noise=5)``, seed 0, grids 0 … ``--grids`` − 1, it
prints the CE (β = 0.5) and the mean of: the bound at keep = 0 (the plain relaxation), keep = 2
(the default at θ = π/8) and keep = 3 (on the first ``--grids-keep3`` grids: its 5-cell look is
slow); ``oracle-exact``; ``entropic-max:explore``; the gap bound − heuristic with a paired
bootstrap 95 % interval over grids (:func:`touchdown.paired.paired_compare`); and the wall
time of each. The mean column of a bound is that of its ``objective="mean"`` run (a bound on
the mean landing value). Then the same without keep = 3 at the nine regimes k ∈ {0, 4, 15} ×
σ_noise ∈ {0.5, 2, 5} on ``--regime-grids`` grids each. Run (one core):
``taskset -c 0 .venv/bin/python benchmarks/deployable_bound.py``.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import touchdown as td  # noqa: E402
from touchdown.deployable.bound import bound_values  # noqa: E402
from touchdown.metrics import certainty_equivalent  # noqa: E402
from touchdown.paired import paired_compare  # noqa: E402

HEURISTIC = "entropic-max:explore"


def worlds(params: td.Params, n: int):  # type: ignore[no-untyped-def]
    """Grids 0 … n − 1 of seed 0, drawn one at a time (their noise arrays are not all held)."""
    return (td.make_terrain(params, seed=0, grid=g) for g in range(n))


def bound_columns(params: td.Params, n: int, keep: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The entropic and the mean bound's values on n grids, and their wall time (s)."""
    bound_values(worlds(params, 1), params, keep=keep)  # compile or load the kernels
    bound_values(worlds(params, 1), params, keep=keep, objective="mean")
    t0 = time.perf_counter()
    entropic = bound_values(worlds(params, n), params, keep=keep)
    mean = bound_values(worlds(params, n), params, keep=keep, objective="mean")
    return entropic, mean, time.perf_counter() - t0


def policy_columns(params: td.Params, n: int) -> tuple[dict[str, np.ndarray], float]:
    """Landing values of the heuristic and the oracle on n grids, and the wall time (s)."""
    t0 = time.perf_counter()
    rows = td.compare([HEURISTIC, "oracle-exact"], grids=n, params=params).rows
    seconds = time.perf_counter() - t0
    out = {}
    for name in (HEURISTIC, "oracle-exact"):
        mine = rows[rows["policy"] == name].sort_values("grid")
        out[name] = mine["landing_value"].to_numpy(dtype=np.float64)
    return out, seconds


def table(params: td.Params, n: int, keeps: dict[int, int]) -> None:
    """Print one regime's table; ``keeps`` maps each keep to its number of grids."""
    beta = params.beta
    landed, policy_seconds = policy_columns(params, n)
    heuristic = landed[HEURISTIC]
    head = f"{'':28} {'grids':>5} {'CE':>8} {'mean':>8}  {'CE gap to heuristic [95% CI]':>32}"
    head += f"  {'mean gap [95% CI]':>26} {'wall s':>8}"
    print(head)
    print("-" * len(head))
    columns: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for keep, m in keeps.items():
        entropic, mean, seconds = bound_columns(params, m, keep)
        columns[keep] = (entropic, mean)
        ce_gap = paired_compare(entropic, heuristic[:m], beta)
        mean_gap = paired_compare(mean, heuristic[:m], beta)
        label = f"bound keep={keep}" + (" (plain)" if keep == 0 else "")
        print(
            f"{label:28} {m:5d} {certainty_equivalent(entropic, beta):8.3f} {mean.mean():8.3f}"
            f"  {ce_gap.ce:+8.3f} [{ce_gap.ce_lo:+7.3f}, {ce_gap.ce_hi:+7.3f}]        "
            f"  {mean_gap.mean:+7.3f} [{mean_gap.mean_lo:+6.3f}, {mean_gap.mean_hi:+6.3f}]"
            f" {seconds:8.1f}"
        )
        if m < n:
            print(
                f"{'  heuristic on those grids':28} {m:5d}"
                f" {certainty_equivalent(heuristic[:m], beta):8.3f} {heuristic[:m].mean():8.3f}"
            )
            for other, (e_other, m_other) in columns.items():
                if other == keep:
                    continue
                ce_step = paired_compare(entropic, e_other[:m], beta)
                mean_step = paired_compare(mean, m_other[:m], beta)
                print(
                    f"{f'  keep={other} on those grids':28} {m:5d}"
                    f" {certainty_equivalent(e_other[:m], beta):8.3f} {m_other[:m].mean():8.3f}"
                    f"  {ce_step.ce:+8.3f} [{ce_step.ce_lo:+7.3f}, {ce_step.ce_hi:+7.3f}]"
                    f" (keep={keep} − keep={other})"
                    f"  {mean_step.mean:+7.3f} [{mean_step.mean_lo:+6.3f},"
                    f" {mean_step.mean_hi:+6.3f}]"
                )
    for name, values in landed.items():
        print(
            f"{name:28} {n:5d} {certainty_equivalent(values, beta):8.3f} {values.mean():8.3f}"
            f"  {'':32}  {'':26} {policy_seconds:8.1f}"
        )


def main() -> None:
    """Print the headline table and the nine regimes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, default=2000)
    parser.add_argument("--grids-keep3", type=int, default=200)
    parser.add_argument("--regime-grids", type=int, default=500)
    args = parser.parse_args()
    params = td.Params(sensor="gaussian", k=15, sigma_noise=5)
    print(f"# k=15, sigma_noise=5, gaussian sensor, seed 0, beta={params.beta}")
    keeps = {0: args.grids, 2: args.grids}
    if args.grids_keep3 > 0:
        keeps[3] = args.grids_keep3
    table(params, args.grids, keeps)
    for k in (0.0, 4.0, 15.0):
        for sigma in (0.5, 2.0, 5.0):
            print(f"\n# k={k:g}, sigma_noise={sigma:g}")
            regime = td.Params(sensor="gaussian", k=k, sigma_noise=sigma)
            table(regime, args.regime_grids, {0: args.regime_grids, 2: args.regime_grids})


if __name__ == "__main__":
    main()
