"""A random agent in the Gymnasium environment touchdown/SiteSelection-v0.

The return of an episode is its landing value v (model §1): −c_move per lateral action and
the true value of the landing cell at touchdown.

Run: python examples/gym_random_agent.py
"""

import gymnasium
import numpy as np

import touchdown  # noqa: F401  (importing touchdown registers the environment)

env = gymnasium.make("touchdown/SiteSelection-v0", rows=20, cols=20, z0=20, z_upd=14)
env.action_space.seed(0)  # the agent's own randomness, separate from the terrain's

returns = []
obs, info = env.reset(seed=42)  # grid 0 of base seed 42; each later reset() is the next grid
for _episode in range(20):
    total, done = 0.0, False
    while not done:
        obs, reward, done, truncated, info = env.step(env.action_space.sample())
        total += reward
    assert abs(total - info["landing_value"]) < 1e-9
    returns.append(total)
    obs, info = env.reset()
env.close()

print(
    f"random agent over {len(returns)} grids: mean v = {np.mean(returns):.3f}, "
    f"worst v = {np.min(returns):.3f}"
)
