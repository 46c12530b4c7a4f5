"""The sensing options of the command line (model §9–§11): JSON fields and one-line refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from test_cli import run
from touchdown.terrain import load_terrain

SMALL = ("--rows", 12, "--cols", 12, "--z0", 12, "--z-upd", 9)


@pytest.fixture
def terrain_file(tmp_path, capsys):
    path = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--seed", 5, "--grid", 2, "--out", path, *SMALL)
    assert code == 0, err
    return path


def test_terrain_writes_seed_and_grid_and_episode_reports_the_noise(terrain_file, capsys):
    t = load_terrain(terrain_file)
    assert (t.seed, t.grid) == (5, 2)
    code, out, err = run(
        capsys, "episode", "--terrain", terrain_file, "--json", "--policy", "mean",
        "--sensor", "gaussian", *SMALL[4:],
    )  # fmt: skip
    assert code == 0, err
    record = json.loads(out)
    assert record["sensor"] == "gaussian"
    assert record["noise_seed"] == [5, 2]
    code, out, _ = run(
        capsys, "episode", "--terrain", terrain_file, "--json", "--policy", "mean", *SMALL[4:]
    )
    assert json.loads(out)["sensor"] == "designed"


def test_mcts_belief_same_policy_seed_same_actions(terrain_file, capsys):
    outs = []
    for seed in (4, 4, 9):
        code, out, err = run(
            capsys, "episode", "--terrain", terrain_file, "--json", "--policy", "mcts-belief",
            "--iterations", 60, "--policy-seed", seed, *SMALL[4:],
        )  # fmt: skip
        assert code == 0, err
        outs.append(json.loads(out))
    assert outs[0]["actions"] == outs[1]["actions"]
    assert outs[0]["policy"] == "mcts-belief:iterations=60:policy-seed=4"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--policy", "mean", "--sensor", "sonar"), "unknown sensor 'sonar'"),
        (("--policy", "decode", "--sensor", "gaussian"), "applies only under sensor 'designed'"),
        (("--policy", "mcts-belief", "--policy-seed", -2), "policy seed must be >= 0"),
        (("--policy", "mean", "--policy-seed", 1), "policy-seed"),
    ],
)
def test_refusals_are_one_line(terrain_file, capsys, args, needle):
    code, out, err = run(capsys, "episode", "--terrain", terrain_file, "--json", *args)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert needle in err


@pytest.mark.parametrize(
    ("key", "value"), [("seed", np.array(-1)), ("grid", np.array(2.5)), ("grid", np.array([1, 2]))]
)
def test_terrain_file_with_bad_seed_or_grid_is_one_line(tmp_path, capsys, key, value):
    path = tmp_path / "bad.npz"
    np.savez(path, prior=np.zeros((4, 4)), refinement=np.zeros((4, 4)), **{key: value})
    code, out, err = run(capsys, "episode", "--terrain", path, "--policy", "mean", "--json")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert f"'{key}' must be one non-negative integer" in err
