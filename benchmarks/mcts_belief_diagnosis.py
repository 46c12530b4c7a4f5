"""Why ``mcts-belief`` (model §11) lands below greedy Mean: its root statistics, measured.

On tuning grids (base seed 1) under ``gaussian`` at (k, σ_noise) = (15, 5) this prints, per
altitude band, the median visits of the least-visited root action (of 700), the median gap
between the best and the second root Q (against the spread of one simulated return, the sd of
Ỹ at the landing cell), and the landed prior of ``mcts-belief``, greedy Mean and a hybrid that
flies Mean above z = 12 and ``mcts-belief`` below (positioning versus final selection).

    python benchmarks/mcts_belief_diagnosis.py --grids 40
"""

from __future__ import annotations

import argparse

import numpy as np

import touchdown as td
from touchdown.mcts.policies import MCTSPolicy
from touchdown.mcts.settings import MCTSSettings
from touchdown.paired import certainty_equivalent
from touchdown.planners import OneStepPlanner


class Hybrid:
    """Mean above ``switch``, ``mcts-belief`` at and below it."""

    def __init__(self, params: td.Params, terrain: td.Terrain, switch: int):
        self.mean = OneStepPlanner(params, "mean")
        self.search = MCTSPolicy("belief", params, terrain, MCTSSettings())
        self.switch = switch
        self.last_target = None

    def act(self, belief: td.Belief, cell: tuple[int, int], z: int) -> int:
        return (self.mean if z > self.switch else self.search).act(belief, cell, z)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    params = td.Params(k=15, sigma_noise=5, sensor="gaussian")
    bands = {"z >= 21": (21, 30), "12 <= z <= 20": (12, 20), "4 <= z <= 11": (4, 11)}
    least: dict[str, list[int]] = {b: [] for b in bands}
    gaps: dict[str, list[float]] = {b: [] for b in bands}
    landed: dict[str, list[float]] = {"mcts-belief": [], "mean": [], "hybrid (Mean above 12)": []}
    values: dict[str, list[float]] = {name: [] for name in landed}
    for g in range(args.grids):
        land = td.make_terrain(params, seed=args.seed, grid=g)
        policy = MCTSPolicy("belief", params, land, MCTSSettings())

        def observe(belief: td.Belief, cell: tuple[int, int], z: int, policy=policy) -> None:
            result = policy.search(belief, cell, z)
            q = np.sort(result.q)[::-1]
            for band, (lo, hi) in bands.items():
                if lo <= z <= hi:
                    least[band].append(int(result.visits.min()))
                    gaps[band].append(float(q[0] - q[1]))

        runs = {
            "mcts-belief": td.run_episode(
                MCTSPolicy("belief", params, land, MCTSSettings()), land, params, observe=observe
            ),
            "mean": td.run_episode("mean", land, params),
            "hybrid (Mean above 12)": td.run_episode(Hybrid(params, land, 12), land, params),
        }
        for name, record in runs.items():
            landed[name].append(float(land.prior[record.landing_cell]))
            values[name].append(record.landing_value)
    print(f"gaussian, (15, 5), seed {args.seed}, grids 0-{args.grids - 1}, 700 iterations, c = 3")
    print(f"{'altitudes':16s} {'least visits (median)':>22s} {'Q gap best-second (median)':>28s}")
    for band in bands:
        print(f"{band:16s} {np.median(least[band]):22.0f} {np.median(gaps[band]):28.3f}")
    print(f"one return's sd (sd of Y~ at a cell with sigma = 5): {params.sigma_noise:.2f}")
    print(f"{'policy':26s} {'landed prior':>13s} {'mean v':>8s} {'CE':>7s}")
    for name in landed:
        v = np.asarray(values[name])
        ce = float(certainty_equivalent(v, params.beta))
        print(f"{name:26s} {np.mean(landed[name]):13.2f} {v.mean():8.2f} {ce:7.2f}")


if __name__ == "__main__":
    main()
