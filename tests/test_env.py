"""The Gymnasium environment touchdown/SiteSelection-v0 against the native runner."""

from __future__ import annotations

import pickle
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import touchdown
from touchdown import Params, PolicySpec, SiteSelectionEnv, build_policy, make_terrain
from touchdown.env import ENV_ID, PolicyAgent, belief_of
from touchdown.errors import TouchdownError
from touchdown.simulate import run_episode

SMALL = {"rows": 13, "cols": 11, "z0": 10, "z_upd": 8, "k": 4.0, "sigma_noise": 3.0}
PARAMS = Params(**SMALL)


def policy_specs() -> list[PolicySpec]:
    """Every one-step planner (each score, greedy and exploratory), oracle-exact and, when
    registered, every MCTS policy with few iterations."""
    specs = []
    for name in touchdown.SCORES:
        specs += [PolicySpec(name), PolicySpec(name, explore=True)]
    specs.append(PolicySpec("oracle-exact"))
    for name in touchdown.policy_names():
        if name.startswith("mcts-"):
            specs.append(PolicySpec(name, iterations=30))
    return specs


def run_in_env(env: gymnasium.Env, spec: PolicySpec, terrain: touchdown.Terrain, params: Params):
    agent = build_policy(spec, params, terrain)
    obs, _ = env.reset(options={"terrain": terrain})
    total, actions, done, info = 0.0, [], False, {}
    while not done:
        belief, cell, z = belief_of(obs)
        action = agent.act(belief, cell, z)
        actions.append(action)
        obs, reward, done, truncated, info = env.step(action)
        assert not truncated
        total += float(reward)
    return total, actions, info


def test_registered_on_import():
    assert ENV_ID in gymnasium.registry
    env = gymnasium.make("touchdown:touchdown/SiteSelection-v0", **SMALL)
    assert isinstance(env.unwrapped, SiteSelectionEnv)
    assert env.unwrapped.params == PARAMS
    assert env.action_space == gymnasium.spaces.Discrete(5)
    obs, _ = env.reset(seed=0)
    assert obs["mu"].shape == (13, 11) and obs["mu"].dtype == np.float64
    assert obs["altitude"] == 10
    assert tuple(obs["position"]) == PARAMS.start_cell


@pytest.mark.parametrize("spec", policy_specs(), ids=lambda s: s.key)
def test_env_matches_native_runner(spec):
    terrain = make_terrain(PARAMS, seed=7, grid=3)
    native = run_episode(spec, terrain, PARAMS)
    env = SiteSelectionEnv(**SMALL)
    total, actions, info = run_in_env(env, spec, terrain, PARAMS)
    assert tuple(actions) == native.actions
    assert tuple(info["landing_cell"]) == native.landing_cell
    assert info["landing_value"] == native.landing_value
    assert info["lateral_moves"] == native.lateral_moves
    assert total == pytest.approx(native.landing_value, abs=1e-9)
    assert env.unwrapped.path == list(native.path)


def test_observation_is_belief_after_sensing():
    """The belief each observation shows is the one run_episode's policy acts on."""
    terrain = make_terrain(PARAMS, seed=1)
    seen = []

    class Recorder:
        last_target = None

        def act(self, belief, cell, z):
            seen.append((belief.mu.copy(), belief.sigma.copy(), cell, z))
            return (z * 7 + cell[0]) % 5  # an arbitrary legal, deterministic action sequence

    native = run_episode(Recorder(), terrain, PARAMS)
    env = SiteSelectionEnv(**SMALL)
    obs, _ = env.reset(options={"terrain": terrain})
    for t, action in enumerate(native.actions):
        mu, sigma, cell, z = seen[t]
        np.testing.assert_array_equal(obs["mu"], mu)
        np.testing.assert_array_equal(obs["sigma"], sigma)
        assert tuple(obs["position"]) == cell and obs["altitude"] == z
        obs, reward, terminated, _, info = env.step(action)
        assert terminated == (t == PARAMS.z0 - 1)
        if not terminated:
            assert "landing_value" not in info and "landing_cell" not in info
    landed = native.landing_cell
    assert obs["sigma"][landed] == 0.0
    assert obs["mu"][landed] == terrain.truth[landed]
    assert obs["altitude"] == 0


def test_rewards_charge_saturated_moves():
    """Reward −c_move for each lateral action, saturated included; Y added at touchdown."""
    params = PARAMS.with_(start=(0, 0))
    env = SiteSelectionEnv(**{**SMALL, "start": (0, 0)})
    terrain = make_terrain(params, seed=2)
    obs, _ = env.reset(options={"terrain": terrain})
    rewards = []
    for _ in range(params.z0):
        obs, reward, terminated, _, info = env.step(0)  # "up" from row 0: always saturated
        rewards.append(reward)
    assert rewards[:-1] == [-params.c_move] * (params.z0 - 1)
    assert rewards[-1] == pytest.approx(terrain.truth[0, 0] - params.c_move)
    assert tuple(info["landing_cell"]) == (0, 0)
    assert info["lateral_moves"] == params.z0
    assert info["landing_value"] == pytest.approx(terrain.truth[0, 0] - params.c_move * params.z0)


def test_seed_maps_to_sweep_grids():
    """reset(seed=s) is grid 0 of base seed s; each unseeded reset takes the next grid."""
    env = SiteSelectionEnv(**SMALL)
    for g in range(3):
        env.reset(seed=5) if g == 0 else env.reset()
        expected = make_terrain(PARAMS, 5, g)
        assert env.unwrapped.grid == g
        np.testing.assert_array_equal(env.terrain.prior, expected.prior)
        np.testing.assert_array_equal(env.terrain.refinement, expected.refinement)
    env.reset(seed=5, options={"grid": 9})
    np.testing.assert_array_equal(env.terrain.prior, make_terrain(PARAMS, 5, 9).prior)


def _rollout(env: gymnasium.Env, seed: int, actions: list[int]):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, reward, terminated, _, info = env.step(a)
        out.append(obs)
        rewards.append(reward)
        if terminated:
            break
    return out, rewards, info


def test_same_seed_is_deterministic():
    rng = np.random.default_rng(0)
    actions = [int(a) for a in rng.integers(0, 5, size=PARAMS.z0)]
    first = _rollout(gymnasium.make(ENV_ID, **SMALL), 11, actions)
    second = _rollout(gymnasium.make(ENV_ID, **SMALL), 11, actions)
    assert gymnasium.utils.env_checker.data_equivalence(first, second)
    other = _rollout(gymnasium.make(ENV_ID, **SMALL), 12, actions)
    assert not np.array_equal(first[0][0]["mu"], other[0][0]["mu"])


def test_passes_check_env():
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", **{**SMALL, "z0": 4})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # Unbounded μ and σ are honest (Gaussian refinement); any other warning is a defect.
    others = [str(w.message) for w in caught if "infinity" not in str(w.message)]
    assert others == []


def test_pickles_mid_episode():
    env = SiteSelectionEnv(**SMALL)
    env.reset(seed=3)
    env.step(1)
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(3)
    b = clone.step(3)
    assert gymnasium.utils.env_checker.data_equivalence(a, b)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_env(mode):
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode, **{**SMALL, "z0": 3})
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs["mu"].shape == (2, 13, 11)
        np.testing.assert_array_equal(obs["altitude"], [3, 3])
        total = np.zeros(2)
        for _ in range(3):
            obs, reward, terminated, truncated, info = envs.step(np.array([3, 4]))
            total += reward
        assert terminated.all() and not truncated.any()
        np.testing.assert_allclose(total, info["landing_value"], atol=1e-9)
        for n, seed in enumerate([1, 2]):
            terrain = make_terrain(PARAMS.with_(z0=3), seed, 0)
            params = PARAMS.with_(z0=3)
            record = run_episode(_Fixed([3, 4][n]), terrain, params)
            assert info["landing_value"][n] == record.landing_value
    finally:
        envs.close()


class _Fixed:
    last_target = None

    def __init__(self, action: int):
        self.action = action

    def act(self, belief, cell, z):
        return self.action


def test_render_rgb_array():
    env = SiteSelectionEnv(render_mode="rgb_array", **{**SMALL, "z0": 2})
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    env.step(4)
    env.step(4)
    final = env.render()
    assert final.shape == frame.shape
    assert not np.array_equal(final, frame)  # the reveal draws the true map


def test_bad_use_is_refused():
    env = SiteSelectionEnv(**SMALL)
    with pytest.raises(TouchdownError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for action in (5, -1, 2.5, 2.0, "1", None, np.array([2])):
        with pytest.raises(TouchdownError, match="illegal action"):
            env.step(action)
    assert env.altitude == PARAMS.z0  # nothing was stepped
    wrong = make_terrain(Params(rows=5, cols=5), seed=0)
    with pytest.raises(TouchdownError, match="does not match"):
        env.reset(options={"terrain": wrong})
    with pytest.raises(TouchdownError, match="unknown reset option"):
        env.reset(options={"seed": 1})
    for _ in range(PARAMS.z0):
        env.step(4)
    with pytest.raises(TouchdownError, match="ended"):
        env.step(4)
    with pytest.raises(TouchdownError, match="bad environment parameter"):
        SiteSelectionEnv(altitude=3)
    for grid in (-1, 1.5, True, "2"):
        with pytest.raises(TouchdownError, match=r"options\['grid'\] must be an integer >= 0"):
            env.reset(seed=0, options={"grid": grid})
    with pytest.raises(TouchdownError, match="unknown prior generator 'ridges'"):
        SiteSelectionEnv(prior="ridges", **SMALL)  # refused when made, not at the first reset
    with pytest.raises(TouchdownError, match="unknown terrain generator 'moon'"):
        SiteSelectionEnv(generator="moon", **SMALL)
    with pytest.raises(TouchdownError, match="'decode' does not run under .* sensor 'gaussian'"):
        PolicyAgent("decode", SiteSelectionEnv(sensor="gaussian", **SMALL))
