"""Altitude-limited sensing and the belief update of model §3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from touchdown.grid import footprint_mask, footprint_radius
from touchdown.params import Params
from touchdown.sensing import Belief, schedule, sense, sigma_after, touchdown
from touchdown.terrain import make_terrain

KS = [0.0, 0.5, 1.0, 2.0, 4.0, 7.0, 15.0]


@pytest.mark.parametrize("k", KS)
@pytest.mark.parametrize("z_upd", [1, 5, 20])
def test_schedule_ends_and_monotone(k, z_upd):
    assert schedule(z_upd, z_upd, k) == pytest.approx(0.0, abs=1e-15)
    assert schedule(0, z_upd, k) == pytest.approx(1.0, abs=1e-15)
    for z in (z_upd + 1e-9, z_upd + 0.5, z_upd + 1, 10 * z_upd + 3):
        assert schedule(z, z_upd, k) == 0.0
    zs = np.linspace(0, z_upd + 3, 401)
    w = np.array([schedule(float(z), z_upd, k) for z in zs])
    assert np.all(np.diff(w) <= 1e-15)
    assert np.all((w >= 0) & (w <= 1))


@pytest.mark.parametrize("k", KS[1:])
def test_schedule_matches_spec_formula(k, brute):
    for z in range(0, 25):
        assert schedule(z, 20, k) == pytest.approx(brute.schedule(z, 20, k), abs=1e-15)


def test_schedule_is_exactly_linear_for_k_zero():
    z_upd = 20
    zs = np.arange(0, z_upd + 1)
    w = np.array([schedule(int(z), z_upd, 0.0) for z in zs])
    np.testing.assert_allclose(w, 1 - zs / z_upd, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.diff(w, 2), 0.0, atol=1e-14)


def test_sharper_schedule_releases_later():
    # Larger k withholds information longer: w is smaller at every altitude inside (0, z_upd).
    for z in range(1, 20):
        ws = [schedule(z, 20, k) for k in KS]
        assert all(a >= b for a, b in zip(ws, ws[1:], strict=False))


def test_footprint_radius():
    assert footprint_radius(12, math.pi / 8) == pytest.approx(12 * math.tan(math.pi / 8))
    assert footprint_radius(0, math.pi / 8) == 0.0


@pytest.mark.parametrize(
    ("cell", "z", "theta", "shape"),
    [
        ((5, 5), 20, math.pi / 8, (11, 11)),
        ((0, 0), 9, math.pi / 8, (7, 9)),
        ((3, 8), 3, math.atan(1.0), (6, 9)),  # r = 3·tan(π/4) is just below 3 in floats
        ((4, 4), 9, math.atan(1 / 3), (9, 9)),  # r = 3 exactly
        ((2, 1), 5, math.atan(1.0), (5, 4)),  # r just below 5: offset (3, 4) at distance 5
        ((2, 2), 1, 0.0, (5, 5)),  # θ = 0: only the cell itself
        ((1, 1), 0, math.pi / 8, (3, 3)),
        ((0, 3), 30, math.pi / 8, (4, 4)),  # footprint bigger than the grid
    ],
)
def test_footprint_against_brute_force(cell, z, theta, shape, brute):
    np.testing.assert_array_equal(
        footprint_mask(cell, z, theta, shape), brute.footprint(cell, z, theta, shape)
    )


def test_footprint_includes_boundary_with_tolerance():
    mask = footprint_mask((4, 4), 9, math.atan(1 / 3), (9, 9))
    assert mask[1, 4] and mask[7, 4] and mask[4, 1] and mask[4, 7]
    assert not mask[1, 3]  # distance √10 > 3
    # 5·tan(π/4) = 4.999999999999999; the 1e-9 tolerance keeps the ring at distance 5.
    assert 5 * math.tan(math.atan(1.0)) < 5
    mask = footprint_mask((2, 1), 5, math.atan(1.0), (6, 6))
    mask = footprint_mask((0, 0), 5, math.atan(1.0), (6, 6))
    assert mask[3, 4] and mask[4, 3] and mask[5, 0] and mask[0, 5]  # distance exactly 5
    assert not mask[4, 4]


def _terrain_and_params(seed=0, **kw):
    params = Params(rows=15, cols=17, z0=20, z_upd=12, k=4.0, theta=math.pi / 6, **kw)
    return make_terrain(params, seed), params


def test_initial_belief():
    terrain, params = _terrain_and_params()
    b = Belief.initial(terrain, params)
    np.testing.assert_array_equal(b.mu, terrain.prior)
    np.testing.assert_array_equal(b.sigma, np.full(terrain.shape, params.sigma_noise))


def test_sigma_never_grows_and_mu_follows_the_rule():
    terrain, params = _terrain_and_params(seed=3)
    b = Belief.initial(terrain, params)
    rng = np.random.default_rng(0)
    for _ in range(60):
        cell = (int(rng.integers(0, 15)), int(rng.integers(0, 17)))
        z = int(rng.integers(0, 16))  # altitudes in any order, some above z_upd
        before = b.copy()
        sense(b, terrain, cell, z, params)
        inside = footprint_mask(cell, z, params.theta, terrain.shape)
        w = schedule(z, params.z_upd, params.k)
        assert np.all(b.sigma <= before.sigma)
        np.testing.assert_array_equal(
            b.sigma[inside], np.minimum(before.sigma[inside], params.sigma_noise * (1 - w))
        )
        np.testing.assert_allclose(
            b.mu[inside], (terrain.prior + w * terrain.refinement)[inside], rtol=0, atol=1e-12
        )
        np.testing.assert_array_equal(b.mu[~inside], before.mu[~inside])
        np.testing.assert_array_equal(b.sigma[~inside], before.sigma[~inside])


def test_sensing_above_z_upd_changes_sigma_not():
    terrain, params = _terrain_and_params()
    b = Belief.initial(terrain, params)
    sense(b, terrain, (7, 8), params.z_upd + 1, params)
    np.testing.assert_array_equal(b.sigma, params.sigma_noise)
    np.testing.assert_array_equal(b.mu, terrain.prior)


def test_sensing_at_zero_reveals_the_cell():
    terrain, params = _terrain_and_params()
    b = Belief.initial(terrain, params)
    sense(b, terrain, (3, 4), 0, params)
    assert b.sigma[3, 4] == 0.0
    assert b.mu[3, 4] == pytest.approx(terrain.truth[3, 4])
    assert sigma_after(0, params) == 0.0
    assert sigma_after(params.z_upd, params) == pytest.approx(params.sigma_noise)


def test_touchdown_reveals_only_the_landed_cell():
    terrain, params = _terrain_and_params()
    b = Belief.initial(terrain, params)
    before = b.copy()
    touchdown(b, terrain, (5, 6))
    assert b.sigma[5, 6] == 0.0
    assert b.mu[5, 6] == terrain.truth[5, 6]
    other = np.ones(terrain.shape, bool)
    other[5, 6] = False
    np.testing.assert_array_equal(b.sigma[other], before.sigma[other])
    np.testing.assert_array_equal(b.mu[other], before.mu[other])


@pytest.mark.parametrize("k", [1e-17, 1e-12, 1e-8])
def test_schedule_tends_to_linear_as_k_tends_to_zero(k):
    for z in range(0, 21):
        assert schedule(z, 20, k) == pytest.approx(1 - z / 20, abs=1e-7)
