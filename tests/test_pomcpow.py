"""pomcpow (model §12): the compiled search equals its plain twin, reads no truth, is
deterministic per seed, and finds the known answer of a one-decision problem."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import touchdown as td
from touchdown.deployable.pomcpow import POMCPOWPolicy, build_pomcpow
from touchdown.deployable.pomcpow_reference import reference_search
from touchdown.deployable.settings import POMCPOWSettings
from touchdown.errors import TouchdownError
from touchdown.grid import NONE, move
from touchdown.sensors import sensor_for


def sensed_belief(terrain, params, cell, down_to):
    """The belief of a lander that held ``cell`` from z0 down to ``down_to``."""
    b = td.Belief.initial(terrain, params)
    for z in range(params.z0, down_to - 1, -1):
        sensor_for(params).sense(b, terrain, cell, z)
    return b


def small(sensor, theta=0.5, **changes):
    return td.Params(
        rows=7, cols=6, z0=8, z_upd=6, k=4, sigma_noise=3, sensor=sensor, theta=theta, **changes
    )


CASES = [
    (sensor, objective, theta, k_obs, alpha_obs)
    for sensor in ("designed", "gaussian")
    for objective in ("entropic", "mean")
    for theta, k_obs, alpha_obs in ((0.5, 2.0, 0.25), (1.2, 1.0, 0.5), (0.39, 3.0, 0.1))
]


@pytest.mark.parametrize(("sensor", "objective", "theta", "k_obs", "alpha_obs"), CASES)
def test_compiled_equals_reference(sensor, objective, theta, k_obs, alpha_obs):
    """Same actions, visits and root values to 1e-9, from the middle, corners and edges, with
    a cone wider than the reachable set (θ = 1.2) and a narrow one."""
    p = small(sensor, theta)
    t = td.make_terrain(p, 3, 1)
    s = POMCPOWSettings(
        iterations=120, objective=objective, k_obs=k_obs, alpha_obs=alpha_obs, seed=4
    )
    policy = POMCPOWPolicy(p, s)
    for cell, z in (((3, 3), 5), ((0, 5), 3), ((6, 0), 7), ((2, 2), 1), ((3, 2), 8)):
        b = sensed_belief(t, p, cell, z)
        result = policy.search(b, cell, z)
        action, value, q, visits = reference_search(b, cell, z, p, s, result.key)
        assert result.action == action
        assert list(result.visits) == visits
        np.testing.assert_allclose(result.value, value, atol=1e-9, rtol=0)
        np.testing.assert_allclose(result.q, q, rtol=1e-9, atol=1e-12)


def test_observation_children_are_widened():
    """An informative look branches: below the root's action nodes the visits split over
    more outcomes than one, so the root values depend on k_obs."""
    p = small("gaussian")
    t = td.make_terrain(p, 3, 2)
    b = sensed_belief(t, p, (3, 3), 5)
    values = [
        POMCPOWPolicy(p, POMCPOWSettings(iterations=200, k_obs=k)).search(b, (3, 3), 5, 7).value
        for k in (0.5, 4.0)
    ]
    assert not np.allclose(values[0], values[1])


def test_deterministic_per_seed_and_seeds_differ():
    p = small("gaussian")
    t = td.make_terrain(p, 5, 0)
    runs = [td.run_episode(f"pomcpow:iterations=80:policy-seed={s}", t, p) for s in (1, 1, 2)]
    assert runs[0].actions == runs[1].actions
    assert runs[0].landing_value == runs[1].landing_value
    b = sensed_belief(t, p, (3, 3), 5)
    results = [
        POMCPOWPolicy(p, POMCPOWSettings(iterations=80, seed=s)).search(b, (3, 3), 5)
        for s in (1, 2)
    ]
    assert results[0].key != results[1].key
    assert not np.array_equal(results[0].value, results[1].value)


@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_never_reads_the_truth(sensor):
    """Built on a terrain whose refinement (so Y) is changed, given the same belief, it acts
    and values the same."""
    p = small(sensor)
    t = td.make_terrain(p, 3, 1)
    other = dataclasses.replace(t, refinement=-3.0 * t.refinement + 1.0)
    spec = td.PolicySpec.parse("pomcpow:iterations=60:policy-seed=3")
    a, b = build_pomcpow(spec, p, t), build_pomcpow(spec, p, other)
    for cell, z in (((3, 3), 6), ((1, 4), 4), ((5, 1), 2)):
        belief = sensed_belief(t, p, cell, z)
        assert a.act(belief, cell, z) == b.act(belief, cell, z)
        np.testing.assert_array_equal(a.last_result.value, b.last_result.value)
        assert a.last_target is None


@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_episodes_take_legal_actions(sensor):
    p = small(sensor)
    for grid in range(3):
        t = td.make_terrain(p, 8, grid)
        r = td.run_episode("pomcpow:iterations=40", t, p)
        assert len(r.actions) == p.z0
        assert all(a in range(5) for a in r.actions)
        assert r.landing_value <= td.run_episode("oracle-exact", t, p).landing_value + 1e-12


def test_refused_in_one_line_under_a_sensor_without_predictive_law(lawless_sensor):
    p = td.Params(rows=5, cols=5, z0=4, z_upd=3, sensor=lawless_sensor)
    with pytest.raises(TouchdownError, match="predictive law") as caught:
        POMCPOWPolicy(p)
    assert "\n" not in str(caught.value)
    with pytest.raises(TouchdownError):
        td.build_policy("pomcpow", p, td.make_terrain(p, seed=0, grid=0))


def one_decision():
    """z0 = 1 on a 3 × 3 grid from the centre: the neighbours' beliefs are set by hand.

    up (0, 1): μ 3, σ 2 (CE 2);  down (2, 1): μ 2.5, σ 0 (CE 2.5);  left (1, 0): μ 5, σ 3
    (CE 2.75);  right (1, 2): μ 1, σ 0;  centre (none): μ 2.7, σ 0.5 (CE 2.6375).
    """
    p = td.Params(rows=3, cols=3, z0=1, z_upd=1, sensor="gaussian", c_move=0.2)
    mu = np.zeros((3, 3))
    sigma = np.zeros((3, 3))
    for (i, j), m, s in (((0, 1), 3, 2), ((2, 1), 2.5, 0), ((1, 0), 5, 3), ((1, 2), 1, 0)):
        mu[i, j], sigma[i, j] = m, s
    mu[1, 1], sigma[1, 1] = 2.7, 0.5
    return p, td.Belief(mu=mu, sigma=sigma)


@pytest.mark.parametrize("objective", ["entropic", "mean"])
def test_one_decision_picks_the_best_certainty_equivalent_or_mean(objective):
    """Landing values: CE μ − βσ²/2 (entropic) or μ (mean), minus c_move for a move."""
    p, belief = one_decision()
    policy = POMCPOWPolicy(p, POMCPOWSettings(iterations=50, objective=objective))
    action = policy.act(belief, (1, 1), 1)
    landed = [move((1, 1), a, (3, 3)) for a in range(5)]
    ce = [belief.mu[c] - (0.5 * p.beta * belief.sigma[c] ** 2 if objective == "entropic" else 0)
          for c in landed]  # fmt: skip
    expected = [v - (0 if a == NONE else p.c_move) for a, v in enumerate(ce)]
    assert action == int(np.argmax(expected))
    assert action == (NONE if objective == "entropic" else 2)
    np.testing.assert_allclose(policy.last_result.value, expected, atol=1e-9)


def test_ties_go_to_none_then_action_order():
    p = td.Params(rows=3, cols=3, z0=1, z_upd=1, sensor="gaussian", c_move=0.0)
    flat = td.Belief(mu=np.ones((3, 3)), sigma=np.zeros((3, 3)))
    assert POMCPOWPolicy(p, POMCPOWSettings(iterations=20)).act(flat, (1, 1), 1) == NONE
    mu = np.ones((3, 3))
    mu[1, 1] = 0.0
    tied = td.Belief(mu=mu, sigma=np.zeros((3, 3)))
    assert POMCPOWPolicy(p, POMCPOWSettings(iterations=20)).act(tied, (1, 1), 1) == 0
