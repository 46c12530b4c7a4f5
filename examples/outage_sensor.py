"""A custom sensor model in one class (model §10): the gaussian sensor with per-cell outages.

Each look misses a footprint cell with probability ``OUTAGE`` (a dropped pixel, a shadow):
that cell keeps its belief. The outages are part of the world, drawn from the grid's own
stream, so every policy on a grid sees the same ones (common random numbers). Register the
class, name it in ``Params(sensor=...)``, and every planner, the runner and the experiment
engine use it; the exploratory gain reads its ``predicted_sigma``.

Run: python examples/outage_sensor.py
"""

import numpy as np

import touchdown
from touchdown.grid import footprint_window
from touchdown.sensors import GaussianSensor, register_sensor

OUTAGE = 0.3


@register_sensor("gaussian-outage")
class OutageSensor(GaussianSensor):
    """Gaussian looks (§10), each footprint cell lost with probability OUTAGE."""

    def sense(self, belief, terrain, cell, z):
        seed, grid = terrain.noise_seed
        seq = np.random.SeedSequence(seed, spawn_key=(grid, 2, z))  # the world's outages
        lost = np.random.default_rng(seq).random(terrain.shape) < OUTAGE
        kept = touchdown.Belief(belief.mu.copy(), belief.sigma.copy())
        super().sense(belief, terrain, cell, z)
        rows, cols, _ = footprint_window(cell, z, self.params.theta, terrain.shape)
        window = lost[rows, cols]
        belief.mu[rows, cols][window] = kept.mu[rows, cols][window]
        belief.sigma[rows, cols][window] = kept.sigma[rows, cols][window]

    def predicted_sigma(self, sigma, z):
        """Expected σ after a look: a look succeeds with probability 1 − OUTAGE."""
        return OUTAGE * sigma + (1 - OUTAGE) * super().predicted_sigma(sigma, z)


results = {}
for sensor in ("gaussian", "gaussian-outage"):
    params = touchdown.Params(rows=20, cols=20, sensor=sensor, k=4)
    values, known = [], []
    for grid in range(12):
        terrain = touchdown.make_terrain(params, seed=0, grid=grid)
        record = touchdown.run_episode("cvar:explore:alpha=0.25", terrain, params)
        values.append(record.landing_value)
        beliefs = touchdown.replay_beliefs(record, terrain, params)
        known.append(float(np.mean(beliefs[-2].sigma)))  # mean σ at the last decision
        assert record.sensor == sensor
    results[sensor] = (np.mean(values), np.mean(known))
    print(
        f"{sensor:<16} mean v {results[sensor][0]:7.3f}   mean σ at z = 1 {results[sensor][1]:.3f}"
    )

# outages leave more ambiguity behind
assert results["gaussian-outage"][1] > results["gaussian"][1]
