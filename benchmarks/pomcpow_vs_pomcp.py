"""pomcpow (model §12) side by side with pomdp-py's POMCP on the same belief problem.

The problem: a 9 × 9 grid, z0 = 9, z_upd = 8, the ``gaussian`` sensor with k = 15 and
σ_noise = 5, β = 0.5. Both planners read only the lander's belief (μ, σ), its cell and
altitude, and the sensor's predictive law; the true world only makes the episode's looks
(:func:`touchdown.run_episode`).

POMCP is written for pomdp-py as that library asks: a state is (cell, altitude, lateral
actions so far, world), where a world Ỹ is one of the decision's particles, drawn from the
belief N(μ, σ²); the transition moves and lowers the altitude (z = 0 is absorbing); the
observation of a look at (cell, z) is o(c) = Ỹ(c) + s(z)·ε over the footprint (one constant
observation where a look carries nothing, z ≥ z_upd, and at touchdown); the reward is paid at
touchdown and is the entropic utility of the landing value, −e^(−β(Ỹ(landing) − c_move·lateral
− ref)), so that POMCP maximises the same objective as pomcpow (ref = the best reachable CE of
the root belief, for scale); the rollout policy steps toward the greedy target of §5 on the
root belief's CE score. A fresh tree and a fresh particle set are built for every decision.

It prints (1) the time per decision of both at equal iterations and their ratio, and (2) CE
and mean of the landing value over the episodes at equal CPU time per decision (pomcpow's
iterations fitted so that its mean decision time matches POMCP's). Run it pinned to one core:

    taskset -c 1 .venv/bin/python benchmarks/pomcpow_vs_pomcp.py [--episodes 100]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import numpy as np

import touchdown as td
from touchdown.deployable.pomcpow import POMCPOWPolicy
from touchdown.deployable.settings import POMCPOWSettings
from touchdown.grid import footprint_window, move
from touchdown.sensors import measurement_variance

try:
    import pomdp_py
except ImportError as exc:  # pragma: no cover - the bench extra
    raise SystemExit("this benchmark needs pomdp-py: pip install -e '.[bench]'") from exc

PARAMS = td.Params(rows=9, cols=9, z0=9, z_upd=8, sensor="gaussian", k=15, sigma_noise=5)
#: Terrain seed of the benchmark's grids (not the tuning seed 1, not the evaluation seed 0).
SEED = 3


@dataclass(frozen=True, eq=True)
class LanderState(pomdp_py.State):
    """(cell, altitude, lateral actions so far, index of the world particle)."""

    cell: tuple[int, int]
    z: int
    lateral: int
    world: int


@dataclass(frozen=True, eq=True)
class LanderAction(pomdp_py.Action):
    """One of the five actions of §1 (0 up, 1 down, 2 left, 3 right, 4 none)."""

    index: int


@dataclass(frozen=True, eq=True)
class LookObservation(pomdp_py.Observation):
    """The look's outcomes over the footprint (empty where a look carries nothing)."""

    values: tuple[float, ...]


ACTIONS = [LanderAction(a) for a in range(5)]
NOTHING = LookObservation(())


class Worlds:
    """The decision's particles: worlds Ỹ drawn from the belief, ``[n, rows, cols]``."""

    def __init__(self, belief: td.Belief, n: int, rng: np.random.Generator):
        self.y = belief.mu + belief.sigma * rng.standard_normal((n, *belief.mu.shape))


class Transition(pomdp_py.TransitionModel):
    def __init__(self, params: td.Params):
        self.shape = params.shape

    def sample(self, state, action):
        if state.z == 0:
            return state
        lateral = state.lateral + (action.index != 4)
        return LanderState(move(state.cell, action.index, self.shape), state.z - 1, lateral,
                           state.world)  # fmt: skip


class Observation(pomdp_py.ObservationModel):
    def __init__(self, params: td.Params, worlds: Worlds, rng: np.random.Generator):
        self.params = params
        self.worlds = worlds
        self.scale = np.sqrt(measurement_variance(params))
        self.rng = rng

    def sample(self, next_state, action):
        z = next_state.z
        if z == 0 or not np.isfinite(self.scale[z]):
            return NOTHING
        p = self.params
        rs, cs, mask = footprint_window(next_state.cell, z, p.theta, p.shape)
        y = self.worlds.y[next_state.world][rs, cs][mask]
        o = y + self.scale[z] * self.rng.standard_normal(y.shape)
        return LookObservation(tuple(np.round(o, 6).tolist()))


class Reward(pomdp_py.RewardModel):
    def __init__(self, params: td.Params, worlds: Worlds, ref: float):
        self.params = params
        self.worlds = worlds
        self.ref = ref

    def sample(self, state, action, next_state):
        if state.z == 0 or next_state.z != 0:
            return 0.0
        i, j = next_state.cell
        v = self.worlds.y[next_state.world][i, j] - self.params.c_move * next_state.lateral
        return -math.exp(-self.params.beta * (v - self.ref))


class GreedyRollout(pomdp_py.RolloutPolicy):
    """Steps toward §5's greedy target on the root belief's CE score (memoised per state)."""

    def __init__(self, params: td.Params, ce: np.ndarray):
        self.params = params
        self.ce = ce
        self.memo: dict[tuple[tuple[int, int], int], LanderAction] = {}
        ii, jj = np.indices(params.shape)
        self.ii, self.jj = ii, jj

    def get_all_actions(self, state=None, history=None):
        return ACTIONS

    def rollout(self, state, history=None):
        key = (state.cell, state.z)
        if key not in self.memo:
            i, j = state.cell
            d = np.abs(self.ii - i) + np.abs(self.jj - j)
            obj = np.where(d <= max(state.z, 0), self.ce - self.params.c_move * d, -np.inf)
            ti, tj = divmod(int(np.argmax(obj)), self.params.cols)
            di, dj = ti - i, tj - j
            if di == 0 and dj == 0:
                a = 4
            elif abs(di) >= abs(dj):
                a = 0 if di < 0 else 1
            else:
                a = 2 if dj < 0 else 3
            self.memo[key] = ACTIONS[a]
        return self.memo[key]


class POMCPPolicy:
    """pomdp-py's POMCP as a touchdown policy: a fresh tree and particle set per decision."""

    def __init__(self, params: td.Params, num_sims: int = -1, planning_time: float = -1.0,
                 particles: int = 1000, exploration: float = 1.0, seed: int = 0):  # fmt: skip
        self.params = params
        self.num_sims = num_sims
        self.planning_time = planning_time
        self.particles = particles
        self.exploration = exploration
        self.rng = np.random.default_rng(seed)
        self.last_target = None

    def act(self, belief: td.Belief, cell: tuple[int, int], z: int) -> int:
        p = self.params
        worlds = Worlds(belief, self.particles, self.rng)
        ce = belief.mu - 0.5 * p.beta * belief.sigma**2
        ii, jj = np.indices(p.shape)
        reach = np.abs(ii - cell[0]) + np.abs(jj - cell[1]) <= z
        ref = float(ce[reach].max())
        init = pomdp_py.Particles([LanderState(cell, z, 0, w) for w in range(self.particles)])
        rollout = GreedyRollout(p, ce)
        agent = pomdp_py.Agent(
            init, rollout, Transition(p), Observation(p, worlds, self.rng), Reward(p, worlds, ref)
        )
        # rewards are utilities of order e^(β·σ)·1: scale the constant as pomcpow's
        sigma_bar = float(np.sqrt(np.mean(belief.sigma[reach] ** 2)))
        planner = pomdp_py.POMCP(
            max_depth=z + 1,
            discount_factor=1.0,
            num_sims=self.num_sims,
            planning_time=self.planning_time,
            exploration_const=self.exploration * p.beta * max(sigma_bar, 1e-3),
            rollout_policy=rollout,
            show_progress=False,
        )
        return planner.plan(agent).index


def ce_of(values: np.ndarray, beta: float) -> float:
    return float(-np.log(np.mean(np.exp(-beta * values))) / beta)


class CPUTimed:
    """A policy wrapper that records the CPU time of each decision of its thread: on a
    shared machine wall time also counts the time the process waited for the core.
    """

    def __init__(self, policy):
        self.policy = policy
        self.seconds: list[float] = []
        self.last_target = None

    def act(self, belief: td.Belief, cell: tuple[int, int], z: int) -> int:
        t0 = time.thread_time()
        action = self.policy.act(belief, cell, z)
        self.seconds.append(time.thread_time() - t0)
        return action


def run(policy_factory, grids: list[int]) -> tuple[np.ndarray, float]:
    """(landing values, mean CPU seconds per decision) of a fresh policy per grid."""
    values = []
    seconds: list[float] = []
    for g in grids:
        terrain = td.make_terrain(PARAMS, seed=SEED, grid=g)
        policy = policy_factory(g)
        if isinstance(policy, str):
            policy = td.build_policy(policy, PARAMS, terrain)
        timed = CPUTimed(policy)
        values.append(td.run_episode(timed, terrain, PARAMS).landing_value)
        seconds.extend(timed.seconds)
    return np.array(values), float(np.mean(seconds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--timing-episodes", type=int, default=5)
    args = parser.parse_args()
    p = PARAMS
    n_it = args.iterations

    def pomcpow(iterations: int):
        return lambda g: POMCPOWPolicy(p, POMCPOWSettings(iterations=iterations, seed=g))

    def pomcp(**kw):
        return lambda g: POMCPPolicy(p, seed=g, **kw)

    timing = list(range(args.timing_episodes))
    pomcpow(n_it)(0)  # load the compiled search
    _, t_ow = run(pomcpow(n_it), timing)
    _, t_cp = run(pomcp(num_sims=n_it), timing)
    print(f"problem: {p.rows}x{p.cols}, z0={p.z0}, z_upd={p.z_upd}, {p.sensor}, k={p.k:g}, "
          f"sigma_noise={p.sigma_noise:g}, beta={p.beta:g}")  # fmt: skip
    print(f"\n(1) equal iterations ({n_it} per decision, {len(timing)} episodes)")
    print(f"{'planner':<22}{'CPU ms / decision':>19}")
    print(f"{'pomcpow (numba)':<22}{t_ow * 1e3:>19.3f}")
    print(f"{'POMCP (pomdp-py)':<22}{t_cp * 1e3:>19.3f}")
    print(f"speed ratio POMCP / pomcpow: {t_cp / t_ow:.0f}x")

    # equal CPU time: POMCP at n_it simulations; pomcpow's iterations fitted to its time on
    # the timing episodes (a cost per iteration that grows with the tree: refitted 4 times)
    scaled = n_it
    t_fit = t_ow
    for _ in range(4):
        scaled = max(n_it, int(scaled * t_cp / t_fit))
        _, t_fit = run(pomcpow(scaled), timing)
    grids = list(range(100, 100 + args.episodes))
    v_cp, t_cp = run(pomcp(num_sims=n_it), grids)
    v_ow, t_ow2 = run(pomcpow(scaled), grids)
    v_ex, t_ex = run(lambda g: "entropic-max:explore", grids)
    v_or, _ = run(lambda g: "oracle-exact", grids)
    print(f"\n(2) equal CPU time per decision ({len(grids)} episodes, terrain seed {SEED})")
    print(f"{'planner':<34}{'iterations':>11}{'CPU ms / decision':>19}{'CE':>9}{'mean':>9}")
    rows = [
        ("POMCP (pomdp-py)", n_it, t_cp, v_cp),
        ("pomcpow (numba)", scaled, t_ow2, v_ow),
        ("entropic-max:explore (reference)", 0, t_ex, v_ex),
    ]
    for name, it, t, v in rows:
        print(f"{name:<34}{it:>11}{t * 1e3:>19.3f}{ce_of(v, p.beta):>9.3f}{v.mean():>9.3f}")
    print(f"{'oracle-exact (bound)':<34}{'':>11}{'':>19}{ce_of(v_or, p.beta):>9.3f}"
          f"{v_or.mean():>9.3f}")  # fmt: skip
    diff = v_ow - v_cp
    se = diff.std(ddof=1) / math.sqrt(len(diff))
    print(f"paired mean difference pomcpow − POMCP: {diff.mean():+.3f} ± {se:.3f} (1 s.e.)")


if __name__ == "__main__":
    main()
