"""Sensor models of model §10: the designed update unchanged, the gaussian posterior exact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

import touchdown as td
from touchdown.calibration import CoverageTally, altitude_band
from touchdown.errors import TouchdownError
from touchdown.grid import footprint_mask
from touchdown.sensing import schedule
from touchdown.sensors import (
    SENSORS,
    measurement_variance,
    register_sensor,
    sensor_for,
    unregister_sensor,
)
from touchdown.terrain import Terrain


def spec_variance(z, sigma_noise, z_upd, k):
    """s(z)² of model §10, written from the text: 1/(π(z) − π(z+1)), inf where equal."""

    def pi(zz):
        w = schedule(zz, z_upd, k)
        return 1.0 / (sigma_noise**2 * (1.0 - w) ** 2)

    gained = pi(z) - pi(z + 1)
    return math.inf if gained <= 0 else 1.0 / gained


def test_registry_has_both_sensors_and_params_refuses_unknown():
    assert {"designed", "gaussian"} <= set(SENSORS)
    with pytest.raises(TouchdownError, match="unknown sensor 'sonar'"):
        td.Params(sensor="sonar")


@pytest.mark.parametrize("k", [0.0, 1.0, 4.0, 15.0])
def test_measurement_variance_matches_spec(k):
    p = td.Params(k=k, sigma_noise=3.0)
    var = measurement_variance(p)
    assert var[0] == 0.0
    for z in range(1, p.z0 + 1):
        expected = spec_variance(z, 3.0, p.z_upd, k)
        if math.isinf(expected):
            assert math.isinf(var[z]) and z >= p.z_upd
        else:
            assert var[z] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("k", [0.0, 2.0, 7.0, 15.0])
def test_cell_seen_at_every_altitude_has_sigma_new(k):
    """Looked at in every altitude from z_upd down to z, σ = σ_noise·(1 − w(z)) exactly."""
    p = td.Params(rows=9, cols=9, k=k, sigma_noise=5.0, sensor="gaussian")
    t = td.make_terrain(p, 2, 0)
    b = td.Belief.initial(t, p)
    sensor = sensor_for(p)
    for z in range(p.z0, 0, -1):
        sensor.sense(b, t, (4, 4), z)
        expected = p.sigma_noise * (1.0 - schedule(z, p.z_upd, k))
        assert b.sigma[4, 4] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_kalman_update_equals_conjugate_posterior():
    """After looks at z = 19..12 at one cell, μ and σ equal the closed-form normal posterior
    of the prior N(prior, σ0²) and the observations o_z = Y + s(z)·ε(z)."""
    p = td.Params(rows=5, cols=5, k=4.0, sigma_noise=2.0, sensor="gaussian")
    t = td.make_terrain(p, 5, 3)
    b = td.Belief.initial(t, p)
    sensor = sensor_for(p)
    cell = (2, 3)
    zs = range(19, 11, -1)
    for z in zs:
        sensor.sense(b, t, (2, 2), z)  # the footprint at these altitudes covers (2, 3)
    noise = t.observation_noise(p.z0)
    var = measurement_variance(p)
    y = t.truth[cell]
    precision = 1.0 / p.sigma_noise**2 + sum(1.0 / var[z] for z in zs)
    weighted = t.prior[cell] / p.sigma_noise**2 + sum(
        (y + math.sqrt(var[z]) * noise[z - 1][cell]) / var[z] for z in zs
    )
    assert b.sigma[cell] == pytest.approx(1.0 / math.sqrt(precision), rel=1e-10)
    assert b.mu[cell] == pytest.approx(weighted / precision, rel=1e-10, abs=1e-10)


def test_kalman_update_matches_monte_carlo_posterior():
    """Importance sampling: draws from the prior weighted by the likelihood of the
    observations give the posterior mean and std of one cell."""
    p = td.Params(rows=3, cols=3, k=2.0, sigma_noise=4.0, sensor="gaussian", z0=20)
    t = td.make_terrain(p, 11, 0)
    b = td.Belief.initial(t, p)
    sensor = sensor_for(p)
    zs = [15, 9, 4]
    for z in zs:
        sensor.sense(b, t, (1, 1), z)
    var = measurement_variance(p)
    noise = t.observation_noise(p.z0)
    y = t.truth[1, 1]
    obs = [y + math.sqrt(var[z]) * noise[z - 1][1, 1] for z in zs]
    rng = np.random.default_rng(0)
    draws = t.prior[1, 1] + p.sigma_noise * rng.standard_normal(400_000)
    logw = sum(-0.5 * (o - draws) ** 2 / var[z] for o, z in zip(obs, zs, strict=True))
    w = np.exp(logw - logw.max())
    w /= w.sum()
    mean = float(np.sum(w * draws))
    std = float(np.sqrt(np.sum(w * (draws - mean) ** 2)))
    assert mean == pytest.approx(b.mu[1, 1], abs=0.02 * p.sigma_noise)
    assert std == pytest.approx(b.sigma[1, 1], rel=0.02)


def test_gaussian_belief_is_calibrated():
    """Over many grids the z-scores (Y − μ)/σ of sensed cells have mean 0 and std 1, and
    the 90 % interval covers 0.90 within binomial error."""
    p = td.Params(rows=15, cols=15, sensor="gaussian", k=4.0)
    zs, covered, looked = [], 0, 0
    for g in range(40):
        t = td.make_terrain(p, 3, g)
        tally = CoverageTally(t, p)
        rec = td.run_episode("mean", t, p, observe=tally)
        covered += int(tally.covered.sum())
        looked += int(tally.looked.sum())
        b = td.Belief.initial(t, p)
        sensor = sensor_for(p)
        for step, cell in enumerate(rec.path[:-1]):
            sensor.sense(b, t, cell, p.z0 - step)
        partly = (b.sigma > 0) & (b.sigma < p.sigma_noise)
        zs.append(((t.truth - b.mu) / np.where(partly, b.sigma, 1.0))[partly])
    z = np.concatenate(zs)
    assert len(z) > 2000
    assert abs(z.mean()) < 4 / math.sqrt(len(z)) * 3
    assert z.std() == pytest.approx(1.0, abs=0.06)
    fraction = covered / looked
    tol = 4 * math.sqrt(0.9 * 0.1 / looked) * 3  # looks of one cell are correlated
    assert abs(fraction - 0.90) < tol


def test_designed_z_scores_are_the_scaled_refinement():
    """Under the designed update (Y − μ)/σ = Δ/σ_noise on every partly known cell: the proxy
    is marginally calibrated, but its z-score is a fixed function of the truth, so μ and σ
    reveal Y (the leak ``decode`` measures)."""
    p = td.Params(rows=15, cols=15, k=4.0)
    t = td.make_terrain(p, 3, 1)
    b = td.Belief.initial(t, p)
    for z in range(p.z0, 0, -1):
        sensor_for(p).sense(b, t, (7, 7 - z // 4), z)
    partly = (b.sigma > 0) & (b.sigma < p.sigma_noise)
    assert partly.sum() > 50
    np.testing.assert_allclose(
        ((t.truth - b.mu) / b.sigma)[partly], (t.refinement / p.sigma_noise)[partly], atol=1e-9
    )


def test_same_grid_two_policies_see_the_same_noise():
    """Where two policies look at the same cell from the same altitude, they read the same
    observation (the world's ε), so their beliefs agree there."""
    p = td.Params(rows=12, cols=12, sensor="gaussian", k=2.0)
    t = td.make_terrain(p, 4, 2)
    sensor = sensor_for(p)
    b1, b2 = td.Belief.initial(t, p), td.Belief.initial(t, p)
    sensor.sense(b1, t, (6, 6), 10)
    sensor.sense(b2, t, (6, 6), 10)
    np.testing.assert_array_equal(b1.mu, b2.mu)
    # a different policy's episode on the same grid draws the same ε array
    t_again = td.make_terrain(p, 4, 2)
    np.testing.assert_array_equal(t.observation_noise(30), t_again.observation_noise(30))
    seq = np.random.SeedSequence(4, spawn_key=(2, 1))
    np.testing.assert_array_equal(
        t.observation_noise(30), np.random.default_rng(seq).standard_normal((30, 12, 12))
    )
    # the terrain stream (spawn key (g,)) is unchanged by the noise
    np.testing.assert_array_equal(t.prior, td.make_terrain(td.Params(rows=12, cols=12), 4, 2).prior)


def test_predicted_sigma_of_each_sensor():
    p = td.Params(sensor="gaussian")
    s = sensor_for(p)
    sigma = np.array([5.0, 2.0, 0.0])
    var = measurement_variance(p)
    expected = np.array([1 / math.sqrt(1 / v**2 + 1 / var[10]) for v in sigma[:2]] + [0.0])
    np.testing.assert_allclose(s.predicted_sigma(sigma, 10), expected)
    np.testing.assert_array_equal(s.predicted_sigma(sigma, 25), sigma)
    np.testing.assert_array_equal(s.predicted_sigma(sigma, 0), 0.0)
    d = sensor_for(td.Params())
    np.testing.assert_array_equal(
        d.predicted_sigma(sigma, 10), np.minimum(sigma, 5.0 * (1 - schedule(10, 20, 15.0)))
    )


def test_looks_above_z_upd_change_nothing_under_gaussian():
    p = td.Params(sensor="gaussian")
    t = td.make_terrain(p, 0, 0)
    b = td.Belief.initial(t, p)
    for z in range(p.z0, p.z_upd - 1, -1):
        sensor_for(p).sense(b, t, (15, 15), z)
    np.testing.assert_array_equal(b.mu, t.prior)
    np.testing.assert_array_equal(b.sigma, p.sigma_noise)


def test_sigma_never_grows_and_only_footprint_changes():
    p = td.Params(rows=20, cols=20, sensor="gaussian", k=1.0)
    t = td.make_terrain(p, 9, 9)
    b = td.Belief.initial(t, p)
    for z in range(19, 0, -1):
        before = b.copy()
        sensor_for(p).sense(b, t, (10, 10 - z // 3), z)
        assert np.all(b.sigma <= before.sigma)
        outside = ~footprint_mask((10, 10 - z // 3), z, p.theta, t.shape)
        np.testing.assert_array_equal(b.mu[outside], before.mu[outside])


def test_altitude_bands():
    assert [altitude_band(z, 20) for z in (1, 5, 6, 10, 11, 15, 16, 19)] == [0, 0, 1, 1, 2, 2, 3, 3]


def register_blind(name: str) -> type:
    """Register, under ``name``, a sensor that senses nothing (σ stays as it is)."""

    @register_sensor(name)
    class Blind:
        def __init__(self, params):
            self.params = params

        def sense(self, belief, terrain, cell, z):
            return None

        def predicted_sigma(self, sigma, z):
            return sigma

    return Blind


def test_custom_sensor_is_one_class_and_one_entry():
    register_blind("blind-test")
    try:
        p = td.Params(rows=8, cols=8, sensor="blind-test")
        t = td.make_terrain(p, 0, 0)
        rec = td.run_episode("mean:explore", t, p)
        # a blind lander never learns: greedy on the prior, the same as the designed sensor
        # above z_upd, and its episode says which sensor it ran
        assert rec.sensor == "blind-test"
        assert rec.to_json()["noise_seed"] == [0, 0]
    finally:
        unregister_sensor("blind-test")


def test_terrain_seed_and_grid_round_trip_and_refusals(tmp_path):
    t = td.make_terrain(td.Params(rows=4, cols=5), 7, 3)
    assert (t.seed, t.grid) == (7, 3)
    path = tmp_path / "t.npz"
    td.save_terrain(t, path)
    back = td.load_terrain(path)
    assert (back.seed, back.grid) == (7, 3)
    np.testing.assert_array_equal(back.observation_noise(6), t.observation_noise(6))
    for bad in (np.array(-1), np.array(1.5), np.array([1, 2])):
        np.savez(tmp_path / "bad.npz", prior=t.prior, refinement=t.refinement, seed=bad)
        with pytest.raises(TouchdownError, match="'seed' must be one non-negative integer"):
            td.load_terrain(tmp_path / "bad.npz")
    with pytest.raises(TouchdownError, match="grid must be a non-negative integer"):
        Terrain(prior=t.prior, refinement=t.refinement, grid=-2)


def test_gaussian_z_scores_are_normal_on_one_band():
    """A KS test of the z-scores of the lowest band against N(0, 1)."""
    p = td.Params(rows=15, cols=15, sensor="gaussian", k=0.0)
    zs = []
    for g in range(30):
        t = td.make_terrain(p, 8, g)
        b = td.Belief.initial(t, p)
        for z in range(p.z0, 3, -1):
            sensor_for(p).sense(b, t, (7, 7), z)
        partly = (b.sigma > 0) & (b.sigma < p.sigma_noise)
        thinned = partly & (np.arange(15) % 3 == 0)  # every third column: fewer shared looks
        zs.append(((t.truth - b.mu) / np.where(partly, b.sigma, 1))[thinned])
    assert stats.kstest(np.concatenate(zs), "norm").pvalue > 1e-3
