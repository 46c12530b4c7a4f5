"""The learned baselines of issue 22: the training loop, the saved agent as a policy, the
searched score, and the commands' refusals."""

from __future__ import annotations

import importlib.util
import json
import zipfile

import numpy as np
import pandas as pd
import pytest

import touchdown.learn  # noqa: F401  (registers learned / searched)
from touchdown.belief import Belief
from touchdown.cli import main
from touchdown.engine import batch_spec, run_batch
from touchdown.env import SiteSelectionEnv, belief_of
from touchdown.learn.grids import TUNING_SEED, TuningGrids
from touchdown.learn.observation import ScaledObservation, features
from touchdown.learn.search import TuneSettings, searched_member, tune
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain

SMALL = Params(rows=9, cols=11, z0=8, sensor="gaussian", k=15.0, sigma_noise=5.0)
SMALL_ARGS = ["--rows", "9", "--cols", "11", "--z0", "8"]


def _installed(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):  # a module set to None in sys.modules is "not installed"
        return False


HAVE_RL = _installed("torch") and _installed("stable_baselines3")
needs_cma = pytest.mark.skipif(
    not _installed("cma"), reason="cma (the [rl] or [dev] extra) is not installed"
)
needs_rl = pytest.mark.skipif(
    not HAVE_RL, reason="the [rl] extra (torch, stable-baselines3) is not installed"
)


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_features_are_the_wrapped_observation():
    env = SiteSelectionEnv(**{"rows": 9, "cols": 11, "z0": 8, "sensor": "gaussian"})
    wrapped = ScaledObservation(env)
    obs, _ = wrapped.reset(seed=3)
    for _ in range(4):
        raw = env._observation()
        belief, cell, z = belief_of(raw)
        np.testing.assert_array_equal(obs, features(belief, cell, z, env.params))
        assert wrapped.observation_space.contains(obs)
        obs, *_ = wrapped.step(1)


def test_tuning_grids_share_the_stream():
    n = 3
    envs = [TuningGrids(SiteSelectionEnv(rows=9, cols=11, z0=8), i, n) for i in range(n)]
    played = []
    for _ in range(2):
        for env in envs:
            _, info = env.reset(seed=99)  # the terrain seed is the tuning seed whatever is given
            played.append((info["seed"], info["grid"]))
    assert played == [(TUNING_SEED, g) for g in (0, 1, 2, 3, 4, 5)]


def _policy_weights(path):
    with zipfile.ZipFile(path) as archive:
        return archive.read("policy.pth")


@needs_rl
def test_training_is_deterministic_resumable_and_reloads(tmp_path):
    from touchdown.learn.agent import load_agent
    from touchdown.learn.training import TrainSettings, read_meta, train

    settings = TrainSettings(
        steps=320, seed=5, n_envs=2, episodes_per_rollout=4, checkpoint_every=1
    )
    a, b, c = (tmp_path / f"{n}.zip" for n in "abc")
    meta = train(a, settings, SMALL, quiet=True)
    train(b, settings, SMALL, quiet=True)
    assert meta["state"]["steps"] == 320 and len(meta["state"]["curve"]) == 5
    assert _policy_weights(a) == _policy_weights(b)
    # interrupted after 128 steps, resumed to 320: the same agent as the uninterrupted run
    train(c, TrainSettings(**{**settings.__dict__, "steps": 128}), SMALL, quiet=True)
    train(c, settings, SMALL, resume=True, quiet=True)
    assert _policy_weights(c) == _policy_weights(a)
    assert read_meta(c)["state"]["steps"] == 320
    # the reloaded agent acts as stable-baselines3's own deterministic prediction
    model, _ = load_agent(a)
    spec = PolicySpec.parse(f"learned:path={a}")
    for grid in range(3):
        land = make_terrain(SMALL, 0, grid)
        record = run_episode(spec, land, SMALL)
        env = ScaledObservation(SiteSelectionEnv(rows=9, cols=11, z0=8, sensor="gaussian"))
        obs, _ = env.reset(options={"terrain": land})
        for action in record.actions:
            predicted, _ = model.predict(obs, deterministic=True)
            assert int(predicted) == action
            obs, *_ = env.step(action)
        assert record.landing_value == run_episode(spec, land, SMALL).landing_value


def _move_values_reference(score, cell, z):
    """Plain twin of MoveValues' move values: τ·log Σ exp(s/τ) over the cells within L1
    distance z − 1 of the cell each action (§1 order) leads to, the edge saturating."""
    rows, cols = score.shape
    ii, jj = np.indices(score.shape)
    out = []
    for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)):
        i, j = min(max(cell[0] + di, 0), rows - 1), min(max(cell[1] + dj, 0), cols - 1)
        reach = np.abs(ii - i) + np.abs(jj - j) <= max(z - 1, 0)
        out.append(score[reach])
    return out


@needs_rl
@pytest.mark.parametrize("cell,z", [((0, 0), 8), ((4, 5), 3), ((8, 10), 1), ((2, 9), 5)])
def test_move_values_are_the_soft_maximum_over_each_moves_reachable_cells(cell, z):
    import torch

    from touchdown.learn.net import START_SIGMA, MoveValues, policy_kwargs

    env = ScaledObservation(SiteSelectionEnv(rows=9, cols=11, z0=8, sensor="gaussian"))
    kwargs = policy_kwargs(SMALL)["features_extractor_kwargs"]
    net = MoveValues(env.observation_space, **kwargs)
    rng = np.random.default_rng(7)
    belief = Belief(rng.uniform(-10, 10, SMALL.shape), rng.uniform(0, 5, SMALL.shape))
    obs = torch.from_numpy(features(belief, cell, z, SMALL)[None, :])
    with torch.no_grad():
        score = net.score(obs)[0].numpy().astype(np.float64)
        got = net(obs)[0].numpy()
    # at the start the score is μ − 1.25σ in the problem's units (scaled by the half-range)
    np.testing.assert_allclose(score * 10, belief.mu - START_SIGMA * belief.sigma, atol=1e-4)
    tau = float(np.exp(net.log_tau.item()))
    values = np.array(
        [tau * np.log(np.exp(s / tau).sum()) for s in _move_values_reference(score, cell, z)]
    )
    np.testing.assert_allclose(got[:5], values - values.max(), atol=1e-5)
    np.testing.assert_allclose(got[5], values.max(), atol=1e-5)
    assert got[6] == pytest.approx(z / SMALL.z0)


@needs_rl
def test_the_untrained_moves_network_heads_for_the_best_scored_cell():
    """Before any update the actor takes the move whose reachable cells score best: with one
    cell far above the rest, every greedy step shortens the distance to it."""
    from stable_baselines3 import PPO

    from touchdown.grid import move
    from touchdown.learn import net
    from touchdown.learn.agent import LearnedPolicy

    venv = ScaledObservation(SiteSelectionEnv(rows=9, cols=11, z0=8, sensor="gaussian"))
    fresh = PPO("MlpPolicy", venv, policy_kwargs=net.policy_kwargs(SMALL), device="cpu")
    net.start_actor(fresh.policy)
    policy = LearnedPolicy(fresh, SMALL)
    belief = Belief(np.zeros(SMALL.shape), np.ones(SMALL.shape))
    belief.mu[7, 2] = 9.0
    cell, z = (3, 6), 8  # 4 + 4 = 8 moves from (7, 2): every one must go towards it
    while z > 0:
        nxt = move(cell, policy.act(belief, cell, z), SMALL.shape)
        assert abs(nxt[0] - 7) + abs(nxt[1] - 2) < abs(cell[0] - 7) + abs(cell[1] - 2)
        cell, z = nxt, z - 1
    assert cell == (7, 2)


@needs_rl
def test_train_command_writes_an_agent(tmp_path, capsys):
    out = tmp_path / "agent.zip"
    code, text, err = run(
        capsys, "train", "--steps", 64, "--envs", 2, "--out", out, "--quiet", *SMALL_ARGS
    )
    assert code == 0, err
    assert "learned:path=" in text and out.is_file()
    terrain = tmp_path / "t.npz"
    assert run(capsys, "terrain", "--seed", 0, "--out", terrain, *SMALL_ARGS)[0] == 0
    code, text, err = run(
        capsys, "episode", "--terrain", terrain, "--sensor", "gaussian", "--policy",
        f"learned:path={out}", "--z0", 8, "--json",
    )  # fmt: skip
    assert code == 0, err
    assert len(json.loads(text)["actions"]) == 8


@needs_cma
def test_tune_reproduces_per_seed(tmp_path):
    settings = TuneSettings(grids=40, generations=2, popsize=4, seed=3)
    first = tune(tmp_path / "a.json", settings, SMALL)
    second = tune(tmp_path / "b.json", settings, SMALL)
    assert first["x"] == second["x"] and first["history"] == second["history"]
    other = tune(
        tmp_path / "c.json", TuneSettings(grids=40, generations=2, popsize=4, seed=4), SMALL
    )
    assert other["history"] != first["history"]


@needs_cma
def test_searched_policy_is_the_engine_member(tmp_path):
    tune(tmp_path / "s.json", TuneSettings(grids=30, generations=1, popsize=4, seed=1), SMALL)
    spec = PolicySpec.parse(f"searched:path={tmp_path / 's.json'}")
    member = searched_member(tmp_path / "s.json", SMALL)
    lands = [make_terrain(SMALL, 0, g) for g in range(5)]
    engine = run_batch(batch_spec(member.spec, member.params), lands).landing_value
    runner = [run_episode(spec, land, SMALL).landing_value for land in lands]
    np.testing.assert_array_equal(engine, runner)


@needs_cma
def test_tune_command(tmp_path, capsys):
    out = tmp_path / "score.json"
    code, text, err = run(
        capsys, "tune", "--family", "linear", "--out", out, "--grids", 20, "--generations", 1,
        "--popsize", 2, *SMALL_ARGS,
    )  # fmt: skip
    assert code == 0, err
    assert json.loads(out.read_text())["family"] == "linear"
    assert f"searched:path={out}" in text


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["train", "--algo", "dqn", "--steps", "10", "--out", "x.zip"], "'dqn'"),
        (["tune", "--family", "cubic", "--out", "x.json"], "'cubic'"),
        (["episode", "--terrain", "T", "--policy", "learned:path=missing.zip"], "missing.zip"),
        (["episode", "--terrain", "T", "--policy", "searched:path=missing.json"], "missing.json"),
        (["episode", "--terrain", "T", "--policy", "learned"], "learned:path="),
        (["episode", "--terrain", "T", "--policy", "learned:pth=a.zip"], "'path'"),
    ],
)
def test_bad_input_is_one_line(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    assert run(capsys, "terrain", "--seed", 0, "--out", "T.npz", *SMALL_ARGS)[0] == 0
    code, _, err = run(capsys, *["T.npz" if a == "T" else a for a in args])
    assert code != 0
    assert err.count("\n") == 1 and err.startswith("touchdown: error:") and words in err


def test_a_foreign_file_is_not_an_agent(tmp_path, capsys):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    terrain = tmp_path / "t.npz"
    assert run(capsys, "terrain", "--seed", 0, "--out", terrain, *SMALL_ARGS)[0] == 0
    code, _, err = run(capsys, "episode", "--terrain", terrain, "--policy", f"learned:path={bad}")
    assert code == 2 and "not an agent written by touchdown train" in err


@needs_cma
def test_product_j_reports_the_learned_rows(tmp_path):
    from touchdown.experiments.config import parse_experiment
    from touchdown.experiments.report import write_report
    from touchdown.experiments.runner import run_experiment

    small = {"rows": 9, "cols": 11, "z0": 8, "sensor": "gaussian"}
    score = tmp_path / "score.json"
    tune(score, TuneSettings(grids=20, generations=1, popsize=2, seed=1), Params(**small))
    learned = [f"searched:path={score}"]
    if HAVE_RL:
        from touchdown.learn.training import TrainSettings, train

        agent = tmp_path / "agent.zip"
        train(agent, TrainSettings(steps=64, n_envs=2, episodes_per_rollout=4), Params(**small),
              quiet=True)  # fmt: skip
        learned.append(f"learned:path={agent}")
    common = {"k": [15], "sigma_noise": [5.0], "sensors": ["gaussian"], "block": 4}
    experiment = parse_experiment(
        {
            "name": "learned-small",
            "products": ["j"],
            "params": small,
            "study": [
                {"name": "t", "role": "tuning", "seed": 1, "grids": 4, **common,
                 "policies": ["mean", "entropic-max:explore", "anticipate"]},
                {"name": "e", "seed": 0, "grids": 8, **common,
                 "policies": [*learned, "mean", "entropic-max:explore", "anticipate"]},
            ],
        },
        "learned-small",
    )  # fmt: skip
    out = tmp_path / "run"
    run_experiment(experiment, out, executor="serial", workers=1, progress=False)
    text = write_report(out).read_text()
    assert "(j) Learned baselines" in text
    assert "Searched" in text and "Best deployable planner (tuning rows): Anticipate" in text
    summary = (out / "tables" / "learned_smooth_gaussian_15p0_5p0.csv").read_text()
    assert "cpu_minutes" in summary
    claims = pd.read_csv(out / "tables" / "claims_j.csv")
    searched = claims[claims["claim"].str.contains("at least matches")]
    assert len(searched) == 1  # tested as worded: non-inferiority at the stated margin
    assert (
        "(non-inferiority:" in searched["claim"].item() and "> −0.25)" in searched["claim"].item()
    )
    if HAVE_RL:
        assert (out / "figures" / "learned_curves.png").is_file()
