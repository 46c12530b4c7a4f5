"""Touchdown planners as Gymnasium agents, evaluated on the same grids as a random agent.

Each observation is the belief after sensing (model §3), so touchdown.env.PolicyAgent runs
any registered policy on it exactly as the native runner would. At touchdown the info says
how far the landing fell short of the perfect-information optimum (``regret``).

Run: python examples/gym_planner_agent.py
"""

import gymnasium
import numpy as np

import touchdown
from touchdown.env import PolicyAgent

SETTINGS = {"rows": 20, "cols": 20, "z0": 20, "z_upd": 14, "k": 4.0}
GRIDS = 8


def evaluate(policy_name):
    """Landing values of one policy on grids 0..GRIDS-1 of base seed 7, through the env."""
    env = gymnasium.make("touchdown/SiteSelection-v0", **SETTINGS)
    rng = np.random.default_rng(0)
    # One agent for every episode: it rebuilds its policy for each new terrain (oracle-exact
    # reads the terrain, the others only the belief).
    agent = None if policy_name == "random" else PolicyAgent(policy_name, env)
    values, regrets = [], []
    obs, _ = env.reset(seed=7)
    for _ in range(GRIDS):
        done = False
        while not done:
            action = int(rng.integers(5)) if agent is None else agent.act(obs)
            obs, reward, done, _, info = env.step(action)
        values.append(info["landing_value"])
        regrets.append(info["regret"])
        obs, _ = env.reset()
    env.close()
    assert min(regrets) >= -1e-12  # no policy beats the perfect-information optimum
    return values


print(f"{'policy':<24} {'mean v':>8} {'P1':>8} {'CE(0.5)':>8}")
results = {}
for name in ("random", "mean", "cvar:explore:alpha=0.25", "oracle-exact"):
    results[name] = evaluate(name)
    s = touchdown.summarize(results[name], beta=0.5, n_boot=200)
    print(f"{name:<24} {s.mean:8.3f} {s.p1:8.3f} {s.ce:8.3f}")

# The exact oracle is an upper bound on every policy, grid by grid (model §6).
for name, values in results.items():
    assert np.all(np.array(values) <= np.array(results["oracle-exact"]) + 1e-12), name
