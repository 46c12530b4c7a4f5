"""Sensor models (model §10) and the score registry at their edges: registering and
forgetting, refused altitudes, the footprint's corners, fresh arrays, and the measurement
variance's special cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

import touchdown as td
from test_scores import one
from test_sensors import register_blind, spec_variance
from touchdown.errors import TouchdownError
from touchdown.grid import footprint_mask
from touchdown.scores import SCORES, get_score
from touchdown.sensing import schedule
from touchdown.sensors import (
    SENSORS,
    measurement_variance,
    sensor_for,
    unregister_sensor,
)


def test_a_registered_score_is_looked_up_by_its_name():
    from touchdown.scores import register_score

    def halved(mu, sigma, reachable, *, beta, alpha):
        return 0.5 * mu

    try:
        assert register_score("halved-test")(halved) is halved
        assert get_score("halved-test") is halved
        assert one("halved-test", 4.0, 1.0) == 2.0
    finally:
        SCORES.pop("halved-test", None)
    with pytest.raises(ValueError, match=r"^unknown score 'halved-test' \(known: mean, "):
        get_score("halved-test")


def test_unregistered_sensor_is_gone_and_unknown_names_are_ignored():
    from touchdown.sensors import sensor_names

    assert sensor_names()[:2] == ["designed", "gaussian"]

    register_blind("gone-test")
    assert "gone-test" in sensor_names() and td.Params(sensor="gone-test").sensor == "gone-test"
    unregister_sensor("gone-test")
    assert "gone-test" not in SENSORS and "gone-test" not in sensor_names()
    with pytest.raises(TouchdownError, match="unknown sensor 'gone-test'"):
        td.Params(sensor="gone-test")
    unregister_sensor("gone-test")  # a second time, or a name never registered: no error
    assert {"designed", "gaussian"} <= set(sensor_names())


def test_gaussian_look_outside_the_altitudes_is_refused_in_words():
    p = td.Params(rows=8, cols=8, sensor="gaussian")
    t = td.make_terrain(p, 0, 0)
    b = td.Belief.initial(t, p)
    for z in (0, p.z0 + 1):
        with pytest.raises(
            ValueError, match=f"^a look is at an altitude 1 … z0 = {p.z0}, not {z}$"
        ):
            sensor_for(p).sense(b, t, (4, 4), z)


def test_gaussian_look_changes_sigma_on_the_footprint_only():
    """The footprint's bounding window holds corner cells outside the disk: they keep σ."""
    p = td.Params(rows=20, cols=20, sensor="gaussian", k=1.0)
    t = td.make_terrain(p, 9, 9)
    for z in (6, 12, 17):
        b = td.Belief.initial(t, p)
        sensor_for(p).sense(b, t, (10, 10), z)
        inside = footprint_mask((10, 10), z, p.theta, t.shape)
        outside = ~inside
        np.testing.assert_array_equal(b.sigma[outside], p.sigma_noise)
        assert np.all(b.sigma[inside] < p.sigma_noise)


def test_gaussian_predicted_sigma_is_a_new_double_array_of_the_input_shape():
    s = sensor_for(td.Params(sensor="gaussian"))
    sigma = np.array([[5.0, 2.0], [1.0, 0.5]])
    for z in (25, 0, 10):  # s = ∞, s = 0 and a finite s
        out = s.predicted_sigma(sigma, z)
        assert out.shape == sigma.shape and out.dtype == np.float64 and out is not sigma
        assert not np.shares_memory(out, sigma)
    np.testing.assert_array_equal(s.predicted_sigma(sigma, 25), sigma)
    for z in (25, 0):  # integer σ in, double σ out
        assert s.predicted_sigma(np.array([5, 2]), z).dtype == np.float64
    assert s.predicted_sigma(np.array([5.0, 2.0], dtype=np.float32), 25).dtype == np.float64


def test_measurement_variance_has_one_entry_per_altitude_and_its_edge_cases():
    for p in (td.Params(), td.Params(z0=10, z_upd=20), td.Params(sigma_noise=1.0, k=2.0)):
        var = measurement_variance(p)
        assert var.shape == (p.z0 + 1,) and var[0] == 0.0
        for z in range(1, p.z0 + 1):
            expected = spec_variance(z, p.sigma_noise, p.z_upd, p.k)
            if math.isinf(expected):
                assert math.isinf(var[z]), (p, z)
            else:
                assert var[z] == pytest.approx(expected, rel=1e-9), (p, z)
        assert np.isfinite(var[1 : min(p.z0, p.z_upd - 1) + 1]).all()
    # no noise: no look carries information, not even touchdown's
    assert np.isinf(measurement_variance(td.Params(sigma_noise=0.0))).all()
    # a schedule so sharp that w(z) rounds to 0 above touchdown: looks there say nothing
    sharp = measurement_variance(td.Params(k=1000.0))
    assert sharp[0] == 0.0 and np.isinf(sharp[1:]).all()


def test_designed_sensor_built_afresh_predicts_sigma_new_at_every_altitude():
    """σ_new(z) = σ_noise·(1 − w(z)) for z = 0 … z0 (built here, not from the cache)."""
    from touchdown.sensors import DesignedSensor

    p = td.Params(k=4.0, sigma_noise=3.0)
    sensor = DesignedSensor(p)
    want = np.array([3.0 * (1.0 - schedule(z, p.z_upd, 4.0)) for z in range(p.z0 + 1)])
    np.testing.assert_allclose(sensor.sigma_new, want, rtol=1e-12)
    sigma = np.full(3, 10.0)
    for z in (0, 5, p.z_upd, p.z0):
        np.testing.assert_allclose(sensor.predicted_sigma(sigma, z), want[z], rtol=1e-12)
