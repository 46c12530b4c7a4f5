"""A terrain from your own arrays: touchdown.Terrain(prior=..., refinement=...) (model §2).

Run: python examples/terrain_from_array.py
"""

import tempfile
from pathlib import Path

import numpy as np

import touchdown

rows, cols = 21, 21
i, j = np.mgrid[0:rows, 0:cols]
# A smooth plateau on the right (the prior) ...
prior = 8.0 * np.tanh((j - 10) / 3.0)
# ... hiding rocks at its edge, which the lander sees only from low altitude (the refinement).
refinement = np.zeros((rows, cols))
refinement[4:17, 15:] = -15.0

terrain = touchdown.Terrain(prior=prior, refinement=refinement, start=(10, 10))
params = terrain.params_for(touchdown.Params(z0=16, z_upd=12, k=2.0))
print(f"grid {terrain.shape}, start {params.start_cell}, best true value {terrain.truth.max():.2f}")

# The belief planners see the rocks only once low, too late here; the oracle walks around them.
for policy in ("mean", "entropic-max:explore", "oracle-exact"):
    record = touchdown.run_episode(policy, terrain, params)
    print(f"{policy:<22} landed at {record.landing_cell}, v = {record.landing_value:.3f}")

# The same terrain as a file (.npz) and in the Gymnasium environment.
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "plateau.npz"
    touchdown.save_terrain(terrain, path)
    loaded = touchdown.load_terrain(path)
    assert np.array_equal(loaded.truth, terrain.truth) and loaded.start == (10, 10)

env = touchdown.SiteSelectionEnv(rows=rows, cols=cols, z0=16, z_upd=12, k=2.0)
obs, _ = env.reset(options={"terrain": terrain})
assert tuple(obs["position"]) == (10, 10)  # the terrain's start applies
done = False
while not done:
    obs, reward, done, _, info = env.step(3)  # always "right"
print(f"always-right in the env: landed at {info['landing_cell']}, v = {info['landing_value']:.3f}")
