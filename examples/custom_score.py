"""A custom cell score in a few lines (model §4): register it, then use it as a policy name.

Run: python examples/custom_score.py
"""

import numpy as np

import touchdown
from touchdown.scores import register_score


@register_score("mean-minus-sigma")
def mean_minus_sigma(mu, sigma, reachable, *, beta, alpha):
    """A one-sigma lower bound: μ − σ (vectorised over the whole grid)."""
    return mu - sigma


params = touchdown.Params(rows=20, cols=20, z0=20, z_upd=14)
assert "mean-minus-sigma" in touchdown.policy_names()  # every registered score is a planner

values = {"mean": [], "mean-minus-sigma": [], "mean-minus-sigma:explore": []}
for grid in range(10):
    terrain = touchdown.make_terrain(params, seed=0, grid=grid)  # the same grids for each policy
    for policy in values:
        values[policy].append(touchdown.run_episode(policy, terrain, params).landing_value)

print(f"{'policy':<26} {'mean v':>8} {'CE(0.5)':>8}")
for policy, v in values.items():
    ce = touchdown.certainty_equivalent(v, beta=0.5)
    print(f"{policy:<26} {np.mean(v):8.3f} {ce:8.3f}")
    assert np.all(np.isfinite(v))
