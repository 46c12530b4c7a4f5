"""What Gymnasium users expect of touchdown/SiteSelection-v0 (issue 11): registration
without importing touchdown, evaluation infos, numeric vector infos, spawned vector seeds, the
policy agent, the flat observation and the fast renderer."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import gymnasium
import numpy as np
import pytest

from touchdown import Params, TouchdownError, make_terrain, run_episode
from touchdown.env import ENV_ID, FlatObservation, PolicyAgent, SiteSelectionEnv
from touchdown.planners import oracle_exact_target
from touchdown.vector_env import spawn_seeds

SMALL = {"rows": 13, "cols": 11, "z0": 10, "z_upd": 8, "k": 4.0, "sigma_noise": 3.0}
PARAMS = Params(**SMALL)


def _fresh(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_make_in_a_fresh_interpreter_without_importing_touchdown():
    """Gymnasium >= 1.0 dropped plugin loading: the module-prefixed id imports and registers;
    with Gymnasium < 1.0 the entry point makes the plain id work on `import gymnasium`."""
    done = _fresh(
        "import sys, gymnasium\n"
        "plain_ok = gymnasium.__version__.startswith('0.')\n"
        "before = 'touchdown' in sys.modules\n"
        "if plain_ok:\n"
        "    env = gymnasium.make('touchdown/SiteSelection-v0', rows=9, cols=9, z0=4)\n"
        "else:\n"
        "    assert not before\n"
        "    env = gymnasium.make('touchdown.env:touchdown/SiteSelection-v0', rows=9, cols=9,"
        " z0=4)\n"
        "obs, info = env.reset(seed=0)\n"
        "print(type(env.unwrapped).__name__, obs['mu'].shape, info['grid'])\n"
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["SiteSelectionEnv", "(9,", "9)", "0"]


def test_entry_point_registers_like_gymnasium_0_29_loads_it():
    """The installed metadata declares the plugin; loading it the way Gymnasium 0.26-0.29's
    `load_plugin_envs` does (under the namespace of its name) registers the plain id, in a
    fresh interpreter where touchdown was not imported; a second call changes nothing."""
    (plugin,) = [
        ep for ep in metadata.entry_points(group="gymnasium.envs") if ep.name == "touchdown"
    ]
    assert plugin.value == "touchdown.registration:register_env"
    done = _fresh(
        "import gymnasium\n"
        "from importlib import metadata\n"
        "from gymnasium.envs.registration import namespace, registry\n"
        "assert 'touchdown/SiteSelection-v0' not in registry\n"
        "(ep,) = [e for e in metadata.entry_points(group='gymnasium.envs')"
        " if e.name == 'touchdown']\n"
        "with namespace(ep.name):\n"
        "    ep.load()()\n"
        "spec = registry['touchdown/SiteSelection-v0']\n"
        "import touchdown\n"  # the import-time registration must not re-register
        "assert registry['touchdown/SiteSelection-v0'] is spec\n"
        "env = gymnasium.make('touchdown/SiteSelection-v0', rows=9, cols=9, z0=4)\n"
        "print(type(env.unwrapped).__name__)\n"
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "SiteSelectionEnv"
    assert "Overriding" not in done.stderr


@pytest.mark.parametrize("policy", ["mean", "cvar:explore:alpha=0.25", "oracle-exact"])
def test_info_at_touchdown_carries_oracle_and_regret(policy):
    env = gymnasium.make(ENV_ID, **SMALL)
    agent = PolicyAgent(policy, env)
    obs, info = env.reset(seed=4)
    assert (info["seed"], info["grid"], info["sensor"]) == (4, 0, "designed")
    total, done = 0.0, False
    while not done:
        obs, reward, done, _, info = env.step(agent.act(obs))
        total += float(reward)
    terrain = make_terrain(PARAMS, 4, 0)
    assert info["oracle_value"] == oracle_exact_target(terrain, PARAMS)[1]
    assert info["regret"] == pytest.approx(info["oracle_value"] - total, abs=1e-12)
    assert info["regret"] >= -1e-12
    if policy == "oracle-exact":
        assert info["regret"] == pytest.approx(0.0, abs=1e-12)
    assert (info["seed"], info["grid"], info["sensor"]) == (4, 0, "designed")
    assert info["landing_cell"].dtype == np.int64 and info["landing_cell"].shape == (2,)


def test_policy_agent_acts_like_the_native_runner_over_several_episodes():
    env = gymnasium.make(ENV_ID, **SMALL)
    agent = PolicyAgent("entropic-max:explore", env)
    obs, _ = env.reset(seed=9)
    for grid in range(3):
        actions, done = [], False
        while not done:
            action = agent.act(obs)
            actions.append(action)
            obs, _, done, _, info = env.step(action)
        native = run_episode("entropic-max:explore", make_terrain(PARAMS, 9, grid), PARAMS)
        assert tuple(actions) == native.actions
        assert info["landing_value"] == native.landing_value
        obs, _ = env.reset()


def test_vector_infos_are_numeric_arrays():
    envs = gymnasium.make_vec(ENV_ID, num_envs=3, **{**SMALL, "z0": 3})
    try:
        envs.reset(seed=1)
        for _ in range(3):
            _, _, terminated, _, info = envs.step(np.array([0, 3, 4]))
        assert terminated.all()
        for key, value in info.items():
            if key.startswith("_") or key == "sensor":
                continue
            assert isinstance(value, np.ndarray) and value.dtype != object, key
        assert info["landing_cell"].shape == (3, 2) and info["landing_cell"].dtype == np.int64
        np.testing.assert_allclose(info["regret"], info["oracle_value"] - info["landing_value"])
        assert list(info["sensor"]) == ["designed"] * 3
    finally:
        envs.close()


def test_vector_step_refuses_a_wrong_number_of_actions():
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, **SMALL)
    try:
        envs.reset(seed=1)
        for actions in (np.array([0]), np.array([0, 1, 2]), np.array([[0, 1]])):
            with pytest.raises(TouchdownError, match="one action per environment: 2 actions"):
                envs.step(actions)
        assert envs.envs[0].unwrapped.altitude == PARAMS.z0  # nothing was stepped
    finally:
        envs.close()


def test_make_vec_seeds_are_spawned_streams():
    envs = gymnasium.make_vec(ENV_ID, num_envs=3, **SMALL)
    assert type(envs).__name__ == "SiteSelectionVectorEnv"
    try:
        _, info = envs.reset(seed=123)
        seeds = [int(s) for s in info["seed"]]
        assert seeds == spawn_seeds(123, 3)
        assert len(set(seeds)) == 3 and not set(seeds) & {123, 124, 125}
        # sub-environment i lands on grid 0 of its own seed: distinct terrains
        priors = [env.unwrapped.terrain.prior for env in envs.envs]
        for i, seed in enumerate(seeds):
            np.testing.assert_array_equal(priors[i], make_terrain(PARAMS, seed, 0).prior)
        assert not np.array_equal(priors[0], priors[1]) and not np.array_equal(priors[1], priors[2])
        # no shared stream: the neighbouring seed's first environment is not our second one
        _, other = envs.reset(seed=124)
        assert not set(int(s) for s in other["seed"]) & set(seeds)
        # a list of seeds is used as given
        _, given = envs.reset(seed=[5, 6, 7])
        assert list(given["seed"]) == [5, 6, 7]
    finally:
        envs.close()


def test_spawn_seeds_is_deterministic_and_prefix_stable():
    assert spawn_seeds(7, 4) == spawn_seeds(7, 4)
    assert spawn_seeds(7, 4)[:2] == spawn_seeds(7, 2)
    assert all(0 <= s < 2**63 for s in spawn_seeds(7, 4))


def test_flat_observation_wrapper():
    env = FlatObservation(gymnasium.make(ENV_ID, **SMALL))
    obs, _ = env.reset(seed=2)
    n = 13 * 11
    assert obs.shape == (2 * n + 3,) and obs.dtype == np.float64
    assert env.observation_space.contains(obs)
    raw = env.unwrapped
    np.testing.assert_array_equal(obs[:n], raw.belief.mu.ravel())
    np.testing.assert_array_equal(obs[n : 2 * n], raw.belief.sigma.ravel())
    assert tuple(obs[-3:]) == (*PARAMS.start_cell, PARAMS.z0)
    obs, *_ = env.step(1)
    assert obs[-1] == PARAMS.z0 - 1


def test_flat_observation_is_recreated_from_its_spec():
    # gymnasium.make(env.spec) re-creates a wrapped env from its wrappers' recorded arguments
    wrapped = FlatObservation(gymnasium.make(ENV_ID, **SMALL))
    again = gymnasium.make(wrapped.spec)
    try:
        assert isinstance(again, FlatObservation)
        first, _ = wrapped.reset(seed=4)
        second, _ = again.reset(seed=4)
        np.testing.assert_array_equal(first, second)
    finally:
        again.close()


def test_gaussian_sensor_observation_is_the_posterior():
    """With sensor="gaussian" every observation is the Kalman posterior the native runner's
    policy acts on (model §10)."""
    params = PARAMS.with_(sensor="gaussian")
    terrain = make_terrain(params, seed=1, grid=2)
    seen = []

    class Recorder:
        last_target = None

        def act(self, belief, cell, z):
            seen.append((belief.mu.copy(), belief.sigma.copy()))
            return (z * 3 + cell[1]) % 5

    native = run_episode(Recorder(), terrain, params)
    env = SiteSelectionEnv(**SMALL, sensor="gaussian")
    obs, info = env.reset(seed=1, options={"grid": 2})
    assert info["sensor"] == "gaussian"
    for t, action in enumerate(native.actions):
        np.testing.assert_array_equal(obs["mu"], seen[t][0])
        np.testing.assert_array_equal(obs["sigma"], seen[t][1])
        obs, _, _, _, info = env.step(action)
    assert info["landing_value"] == native.landing_value
    assert native.sensor == "gaussian"


def test_render_hides_the_truth_until_touchdown():
    """(Speed is measured by benchmarks/render_time.py, not asserted here.)"""
    env = SiteSelectionEnv(render_mode="rgb_array", **SMALL)
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(PARAMS.z0):
        env.step(3)
        frames.append(env.render())
    assert len({f.shape for f in frames}) == 1 and frames[0].dtype == np.uint8
    third = frames[0].shape[1] // 3
    hidden, revealed = frames[-2][30:, 2 * third + 10 :], frames[-1][30:, 2 * third + 10 :]
    assert len(np.unique(hidden.reshape(-1, 3), axis=0)) == 1  # the true map is hidden ...
    assert len(np.unique(revealed.reshape(-1, 3), axis=0)) > 10  # ... until touchdown
