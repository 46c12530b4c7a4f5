"""A custom terrain generator (model §2): one function registered by name.

Run: python examples/custom_terrain.py
"""

import numpy as np

import touchdown
from touchdown.terrain import register_prior


@register_prior("ridges")
def ridges(rng, params):
    """Parallel ridges at a random angle, rescaled to [prior_min, prior_max]."""
    i, j = np.mgrid[0 : params.rows, 0 : params.cols]
    angle = rng.uniform(0, np.pi)
    wave = np.sin((i * np.cos(angle) + j * np.sin(angle)) * 2 * np.pi / 8.0)
    unit = (wave - wave.min()) / (np.ptp(wave) or 1.0)
    return params.prior_min + unit * (params.prior_max - params.prior_min)


params = touchdown.Params(rows=24, cols=24, z0=20, z_upd=15)
# Grid g of seed s draws from the stream of model §2: prior first (ours), then the refinement.
terrain = touchdown.make_terrain(params, seed=1, grid=0, prior="ridges")
again = touchdown.make_terrain(params, seed=1, grid=0, prior="ridges")
assert np.array_equal(terrain.prior, again.prior)  # common random numbers: same grid each time
assert terrain.prior.min() == params.prior_min

for policy in ("mean", "entropic-max:explore", "oracle-exact"):
    record = touchdown.run_episode(policy, terrain, params)
    print(f"{policy:<22} landed at {record.landing_cell}, v = {record.landing_value:.3f}")
# The generator is also available to the environment: gymnasium.make(..., prior="ridges").
