"""Per-decision time of the five UCT baselines (model §6, §7), JIT and CLI cold-start costs, and
a side-by-side with pomdp-py's POUCT on the same oracle problem.

Run: ``.venv/bin/python benchmarks/mcts_time.py [--episodes 20] [--pomdp-decisions 10]
[--variants blackbox]``.
Prints tables; asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from touchdown import Belief, Params, make_terrain, run_episode, save_terrain, sense
from touchdown.grid import ACTIONS, NONE, move, step_toward_table
from touchdown.mcts import MCTSPolicy, MCTSSettings

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("mean", "cvar", "entropic-max", "oracle", "blackbox", "belief")
TARGET_MS = {"blackbox": 6.0}


def decision_times(episodes: int, params: Params, variants: tuple[str, ...] = VARIANTS) -> None:
    # warm the compiled kernels (loaded from numba's cache) outside the timings
    warm = make_terrain(params, 999, 0)
    for v in variants:
        run_episode(f"mcts-{v}:iterations=5", warm, params)
    print(f"## Decision time at 700 iterations ({episodes} episodes x z0={params.z0} decisions,")
    print(f"## {params.rows}x{params.cols}, k={params.k:g}, sigma_noise={params.sigma_noise:g})")
    print(f"{'policy':<20}{'mean ms':>10}{'median ms':>11}{'p95 ms':>9}{'target':>9}  ok")
    for v in variants:
        ms: list[float] = []
        for g in range(episodes):
            terrain = make_terrain(params, 0, g)
            ms += [s * 1e3 for s in run_episode(f"mcts-{v}", terrain, params).step_seconds]
        arr = np.asarray(ms)
        target = TARGET_MS.get(v, 3.0)
        ok = "yes" if arr.mean() <= target else "NO"
        print(
            f"{'mcts-' + v:<20}{arr.mean():>10.3f}{np.median(arr):>11.3f}"
            f"{np.percentile(arr, 95):>9.3f}{target:>9.1f}  {ok}"
        )


_JIT_SNIPPET = """
import time
t0 = time.perf_counter()
from touchdown import Params, make_terrain, Belief
from touchdown.mcts import MCTSPolicy, MCTSSettings
t1 = time.perf_counter()
p = Params()
t = make_terrain(p, 0, 0)
b = Belief.initial(t, p)
out = []
for v in ("oracle", "blackbox"):
    s = time.perf_counter(); pol = MCTSPolicy(v, p, t, MCTSSettings(iterations=700))
    build = time.perf_counter() - s  # the compiled kernels are loaded (or compiled) here
    s = time.perf_counter(); pol.act(b, p.start_cell, p.z0); first = time.perf_counter() - s
    s = time.perf_counter(); pol.act(b, p.start_cell, p.z0); second = time.perf_counter() - s
    out.append(f"{v}:{build}:{first}:{second}")
print(f"import:{t1 - t0}", *out)
"""


def _fresh_python(cache_dir: str) -> dict[str, tuple[float, ...]]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run(
        [sys.executable, "-c", _JIT_SNIPPET], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    parsed: dict[str, tuple[float, ...]] = {}
    for item in out:
        name, *vals = item.split(":")
        parsed[name] = tuple(float(v) for v in vals)
    return parsed


def _cli_seconds(cache_dir: str, terrain_file: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    exe = str(Path(sys.executable).with_name("touchdown"))
    t0 = time.perf_counter()
    subprocess.run(
        [exe, "episode", "--terrain", terrain_file, "--policy", "mcts-oracle", "--json"],
        env=env,
        capture_output=True,
        check=True,
    )
    return time.perf_counter() - t0


def jit_and_cli() -> None:
    print(
        "\n## JIT compile or cache load (at policy construction, model §7: decision times "
        "exclude it) and CLI first-call latency"
    )
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "numba-cache")
        cold = _fresh_python(cache)  # empty cache: compiles and writes the cache
        warm = _fresh_python(cache)  # same cache: loads the compiled code
        print(f"{'':<34}{'cold cache s':>14}{'warm cache s':>14}")
        for v in ("oracle", "blackbox"):
            rows = (
                ("building mcts-", 0, ".3f"),
                ("first mcts-", 1, ".4f"),
                ("second mcts-", 2, ".4f"),
            )
            for what, n, fmt in rows:
                name = what + v + (" policy" if n == 0 else " decision")
                print(f"{name:<34}{cold[v][n]:>14{fmt}}{warm[v][n]:>14{fmt}}")
        terrain_file = os.path.join(tmp, "t.npz")
        save_terrain(make_terrain(Params(), 1, 0), terrain_file)
        cli_cache = os.path.join(tmp, "cli-cache")
        cli_cold = _cli_seconds(cli_cache, terrain_file)
        cli_warm = _cli_seconds(cli_cache, terrain_file)
        label = "touchdown episode --policy mcts-oracle"
        print(f"{label + ' (wall)':<34}{cli_cold:>14.3f}{cli_warm:>14.3f}")
        shutil.rmtree(cache, ignore_errors=True)


def pomdp_py_comparison(params: Params, decisions: int) -> None:
    print("\n## pomdp-py POUCT vs touchdown mcts-oracle, same oracle problem, 700 sims/decision")
    try:
        import pomdp_py  # type: ignore[import-not-found]
    except ImportError as exc:  # pragma: no cover - depends on the bench extra
        print(f"pomdp-py is not installed ({exc}); install the 'bench' extra")
        return
    terrain = make_terrain(params, 0, 0)
    truth = terrain.prior + terrain.refinement
    shape = params.shape
    c_move, lam = params.c_move, params.travel_weight

    class S(pomdp_py.State):
        def __init__(self, cell, z):
            self.cell, self.z = cell, z

        def __hash__(self):
            return hash((self.cell, self.z))

        def __eq__(self, other):
            return self.cell == other.cell and self.z == other.z

    class A(pomdp_py.Action):
        def __init__(self, index):
            self.index = index

        def __hash__(self):
            return self.index

        def __eq__(self, other):
            return self.index == other.index

    class Obs(pomdp_py.Observation):
        def __hash__(self):
            return 0

        def __eq__(self, other):
            return True

    actions = [A(a) for a in range(len(ACTIONS))]
    obs = Obs()

    class T(pomdp_py.TransitionModel):
        def sample(self, state, action):
            return S(move(state.cell, action.index, shape), state.z - 1)

    class Z(pomdp_py.ObservationModel):
        def sample(self, next_state, action):
            return obs

        def probability(self, observation, next_state, action):
            return 1.0

    class R(pomdp_py.RewardModel):
        def sample(self, state, action, next_state):
            r = -c_move if action.index != NONE else 0.0
            return r + (float(truth[next_state.cell]) if next_state.z == 0 else 0.0)

    dist_cache: dict[tuple[tuple[int, int], int], int] = {}

    class Greedy(pomdp_py.RolloutPolicy):
        """Greedy on Y (§5), the same rollout as mcts-oracle."""

        def rollout(self, state, history=None):
            if state.z <= 0:
                return actions[NONE]
            key = (state.cell, state.z)
            if key not in dist_cache:
                i = np.arange(shape[0])[:, None]
                j = np.arange(shape[1])[None, :]
                d = np.abs(i - state.cell[0]) + np.abs(j - state.cell[1])
                obj = np.where(d <= state.z, truth - lam * d, -np.inf)
                dist_cache[key] = int(np.argmax(obj))
            return actions[int(step_toward_table(state.cell, shape).flat[dist_cache[key]])]

        def get_all_actions(self, state=None, history=None):
            return actions

    ours_ms: list[float] = []
    theirs_ms: list[float] = []
    ours = MCTSPolicy("oracle", params, terrain, MCTSSettings(iterations=700))
    belief = Belief.initial(terrain, params)
    ours.act(belief, params.start_cell, params.z0)  # warm
    cell = params.start_cell
    agree = 0
    for z in range(params.z0, params.z0 - decisions, -1):
        sense(belief, terrain, cell, z, params)
        t0 = time.perf_counter()
        a_ours = ours.act(belief, cell, z)
        ours_ms.append((time.perf_counter() - t0) * 1e3)
        agent = pomdp_py.Agent(pomdp_py.Histogram({S(cell, z): 1.0}), Greedy(), T(), Z(), R())
        planner = pomdp_py.POUCT(
            max_depth=z,
            discount_factor=1.0,
            num_sims=700,
            exploration_const=3.0,
            rollout_policy=agent.policy_model,
            show_progress=False,
        )
        t0 = time.perf_counter()
        a_theirs = planner.plan(agent).index
        theirs_ms.append((time.perf_counter() - t0) * 1e3)
        agree += a_ours == a_theirs
        cell = move(cell, a_ours, shape)
    o, t = float(np.mean(ours_ms)), float(np.mean(theirs_ms))
    print(f"decisions timed: {decisions} (z = {params.z0} .. {params.z0 - decisions + 1})")
    print(f"{'planner':<28}{'mean ms':>10}{'median ms':>11}")
    print(f"{'touchdown mcts-oracle':<28}{o:>10.3f}{np.median(ours_ms):>11.3f}")
    print(f"{'pomdp-py POUCT':<28}{t:>10.3f}{np.median(theirs_ms):>11.3f}")
    print(f"speed-up (mean POUCT / mean ours): {t / o:.1f}x (target >= 20x)")
    print(f"same root action in {agree}/{decisions} decisions (POUCT breaks ties randomly)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--pomdp-decisions", type=int, default=10)
    parser.add_argument("--skip-cold", action="store_true", help="skip the JIT/CLI section")
    parser.add_argument(
        "--sensor",
        default="designed",
        help="sensor model of the episodes (designed, gaussian); the targets are for designed",
    )
    parser.add_argument(
        "--variants",
        default=",".join(VARIANTS),
        help="comma-separated MCTS variants to time (e.g. 'blackbox'); the JIT/CLI and "
        "pomdp-py sections run only with all six",
    )
    args = parser.parse_args()
    variants = tuple(v for v in args.variants.split(",") if v)
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown} (known: {', '.join(VARIANTS)})")
    params = Params(sensor=args.sensor)
    print(f"sensor: {params.sensor}")
    print(f"load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    decision_times(args.episodes, params, variants)
    if set(variants) != set(VARIANTS):
        return
    if not args.skip_cold:
        jit_and_cli()
    pomdp_py_comparison(params, args.pomdp_decisions)


if __name__ == "__main__":
    main()
