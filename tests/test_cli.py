"""The command-line contract of model §9, in-process and through the installed script."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from touchdown.cli import main
from touchdown.params import Params
from touchdown.simulate import run_episode
from touchdown.terrain import load_terrain

SCRIPT = Path(sys.executable).parent / "touchdown"
SMALL = ["--rows", "9", "--cols", "11", "--z0", "8"]
FIELDS = {
    "policy",
    "landing_cell",
    "landing_value",
    "lateral_moves",
    "actions",
    "path",
    "step_seconds",
}


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def terrain_file(tmp_path, capsys):
    path = tmp_path / "t.npz"
    code, out, err = run(
        capsys, "terrain", "--seed", 3, "--out", path, *SMALL, "--sigma-noise", 2.0, "--start", 2, 3
    )
    assert code == 0, err
    assert path.is_file() and err == ""
    return path


def episode_json(capsys, path, *args):
    code, out, err = run(capsys, "episode", "--terrain", path, "--json", *args)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 1
    return json.loads(lines[0])


@pytest.mark.parametrize("policy", ["mean", "cvar", "entropic-max", "oracle-exact"])
def test_episode_json_fields(capsys, terrain_file, policy):
    rec = episode_json(capsys, terrain_file, "--policy", policy, "--z0", 8)
    assert FIELDS <= set(rec)
    assert rec["policy"].split(":")[0] == policy
    assert len(rec["path"]) == 9 and len(rec["step_seconds"]) == 8 and len(rec["actions"]) == 8
    assert rec["path"][0] == [2, 3]  # the file's start
    assert rec["path"][-1] == rec["landing_cell"]
    assert set(rec["actions"]) <= {"up", "down", "left", "right", "none"}
    assert rec["lateral_moves"] == sum(a != "none" for a in rec["actions"])
    land = load_terrain(terrain_file)
    y = land.prior + land.refinement
    i, j = rec["landing_cell"]
    assert rec["landing_value"] == pytest.approx(y[i, j] - 0.01 * rec["lateral_moves"])


def test_episode_matches_the_library(capsys, terrain_file):
    rec = episode_json(
        capsys, terrain_file, "--policy", "cvar", "--alpha", 0.25, "--explore", "--z0", 8
    )
    land = load_terrain(terrain_file)
    params = land.params_for(Params(z0=8, alpha=0.25))
    lib = run_episode("cvar:explore:alpha=0.25", land, params)
    assert rec["actions"] == lib.action_names
    assert rec["landing_value"] == lib.landing_value


def test_command_line_overrides_the_files_start_and_sigma_noise(capsys, terrain_file):
    rec = episode_json(capsys, terrain_file, "--policy", "mean", "--z0", 8, "--start", 7, 1)
    assert rec["path"][0] == [7, 1]
    land = load_terrain(terrain_file)
    assert land.sigma_noise == 2.0 and land.start == (2, 3)
    for sigma in (0.3, 4.0):
        rec = episode_json(
            capsys, terrain_file, "--policy", "entropic-cell", "--z0", 8, "--sigma-noise", sigma
        )
        lib = run_episode(
            "entropic-cell",
            land,
            land.params_for(Params(z0=8, sigma_noise=sigma), frozenset({"sigma_noise"})),
        )
        assert rec["actions"] == lib.action_names
    from_file = run_episode("entropic-cell", land, land.params_for(Params(z0=8)))
    assert from_file.action_names != lib.action_names  # σ_noise 4 really changed the episode


def test_terrain_command_writes_what_make_terrain_draws(tmp_path, capsys):
    from touchdown.terrain import make_terrain

    path = tmp_path / "a.npz"
    code, _, err = run(capsys, "terrain", "--seed", 5, "--grid", 2, "--out", path, *SMALL)
    assert code == 0, err
    t = load_terrain(path)
    ref = make_terrain(Params(rows=9, cols=11, z0=8), 5, 2)
    np.testing.assert_array_equal(t.prior, ref.prior)
    np.testing.assert_array_equal(t.refinement, ref.refinement)
    assert t.start is None


def _bad_cases(tmp_path, terrain_file):
    malformed = tmp_path / "malformed.npz"
    malformed.write_bytes(b"not a zip")
    nokey = tmp_path / "nokey.npz"
    np.savez(nokey, prior=np.zeros((3, 3)))
    return {
        "missing file": (
            ["episode", "--terrain", tmp_path / "absent.npz", "--policy", "mean"],
            "absent.npz",
        ),
        "malformed file": (["episode", "--terrain", malformed, "--policy", "mean"], "npz"),
        "file without refinement": (
            ["episode", "--terrain", nokey, "--policy", "mean"],
            "refinement",
        ),
        "unknown policy": (["episode", "--terrain", terrain_file, "--policy", "nope"], "nope"),
        "alpha out of range": (
            ["episode", "--terrain", terrain_file, "--policy", "cvar", "--alpha", 1.5],
            "alpha",
        ),
        "alpha zero": (
            ["episode", "--terrain", terrain_file, "--policy", "cvar", "--alpha", 0],
            "alpha",
        ),
        "start outside grid": (
            ["episode", "--terrain", terrain_file, "--policy", "mean", "--start", 9, 0],
            "start",
        ),
        "policy missing": (["episode", "--terrain", terrain_file], "--policy"),
        "alpha not a number": (
            ["episode", "--terrain", terrain_file, "--policy", "cvar", "--alpha", "abc"],
            "alpha",
        ),
        "bad policy option": (
            ["episode", "--terrain", terrain_file, "--policy", "cvar:bogus=1"],
            "bogus",
        ),
        "terrain start outside grid": (
            ["terrain", "--seed", 1, "--out", tmp_path / "x.npz", *SMALL, "--start", 0, 11],
            "start",
        ),
        "rows contradict the file": (
            ["episode", "--terrain", terrain_file, "--policy", "mean", "--rows", 99],
            "--rows 99",
        ),
        "mcts setting on a one-step policy": (
            ["episode", "--terrain", terrain_file, "--policy", "mean", "--iterations", 5],
            "iterations does not apply to policy 'mean'",
        ),
        "rollout score on a non-blackbox policy": (
            ["episode", "--terrain", terrain_file, "--policy", "mcts-mean", "--score", "cvar"],
            "score does not apply to policy 'mcts-mean'",
        ),
        "negative seed": (["terrain", "--seed", -1, "--out", tmp_path / "n.npz"], "--seed"),
        "compare figure of unknown type": (
            ["compare", "--grids", 1, "--figure", tmp_path / "f.xyz"],
            "xyz",
        ),
        "unknown experiment": (["run", "nowhere.toml", "--out", tmp_path / "o"], "nowhere"),
        "report of an empty folder": (["report", tmp_path], "no episode shards"),
    }


CASES = [
    "missing file",
    "malformed file",
    "file without refinement",
    "unknown policy",
    "alpha out of range",
    "alpha zero",
    "start outside grid",
    "policy missing",
    "alpha not a number",
    "bad policy option",
    "terrain start outside grid",
    "rows contradict the file",
    "mcts setting on a one-step policy",
    "rollout score on a non-blackbox policy",
    "negative seed",
    "compare figure of unknown type",
    "unknown experiment",
    "report of an empty folder",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_stderr_line_and_nothing_written(tmp_path, capsys, terrain_file, case):
    args, word = _bad_cases(tmp_path, terrain_file)[case]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = run(capsys, *args)
    assert code != 0
    assert out == ""
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0], err
    assert word in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_installed_script(tmp_path):
    path = tmp_path / "s.npz"
    done = subprocess.run(
        [SCRIPT, "terrain", "--seed", "0", "--out", path, *SMALL],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    done = subprocess.run(
        [SCRIPT, "episode", "--terrain", path, "--policy", "mean", "--json", "--z0", "8"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    rec = json.loads(done.stdout)
    assert FIELDS <= set(rec)
    assert len(rec["path"]) == 9 and len(rec["step_seconds"]) == 8
    assert rec["path"][0] == [4, 5]


def test_installed_script_bad_input(tmp_path):
    done = subprocess.run(
        [SCRIPT, "episode", "--terrain", tmp_path / "absent.npz", "--policy", "mean"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode != 0
    assert done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1
    assert "absent.npz" in done.stderr
    assert list(tmp_path.iterdir()) == []


def _policy_refusals(terrain_file):
    episode = ["episode", "--terrain", terrain_file]
    return {
        "option contradicts the spec": (
            [*episode, "--policy", "cvar:alpha=0.25", "--alpha", 0.5],
            "--alpha 0.5 contradicts alpha=0.25",
        ),
        "alpha on mean": (
            [*episode, "--policy", "mean", "--alpha", 0.5],
            "alpha does not apply to policy 'mean'",
        ),
        "alpha on an exploratory entropic planner": (
            [*episode, "--policy", "entropic-max:explore", "--alpha", 0.5],
            "alpha does not apply to policy 'entropic-max'",
        ),
        "alpha in the spec of mcts-mean": (
            [*episode, "--policy", "mcts-mean:alpha=0.3"],
            "alpha does not apply to policy 'mcts-mean'",
        ),
        "the score's beta on mean": (
            [*episode, "--policy", "mean:beta=1"],
            "beta does not apply to policy 'mean'",
        ),
        "the score's beta on cvar": (
            [*episode, "--policy", "cvar:explore:beta=1"],
            "beta does not apply to policy 'cvar'",
        ),
        "a policy listed twice in compare": (
            ["compare", "--grids", 1, "--policies", "cvar:alpha=0.8,mean,cvar:alpha=0.80"],
            "policy 'cvar:alpha=0.8' is listed twice",
        ),
        "iterations on mean": (
            [*episode, "--policy", "mean", "--iterations", 5],
            "iterations does not apply to policy 'mean'",
        ),
        "exploration constant on cvar": (
            [*episode, "--policy", "cvar", "--exploration-constant", 1],
            "exploration-constant does not apply to policy 'cvar'",
        ),
        "explore on an MCTS policy": (
            [*episode, "--policy", "mcts-oracle", "--explore"],
            "explore does not apply to policy 'mcts-oracle'",
        ),
        "misspelt policy": ([*episode, "--policy", "entropic-mux"], "did you mean 'entropic-max'"),
        "misspelt policy in compare": (
            ["compare", "--grids", 1, "--policies", "heuristcs"],
            "did you mean 'heuristics'",
        ),
    }


@pytest.mark.parametrize(
    "case",
    [
        "option contradicts the spec",
        "alpha on mean",
        "alpha on an exploratory entropic planner",
        "alpha in the spec of mcts-mean",
        "the score's beta on mean",
        "the score's beta on cvar",
        "a policy listed twice in compare",
        "iterations on mean",
        "exploration constant on cvar",
        "explore on an MCTS policy",
        "misspelt policy",
        "misspelt policy in compare",
    ],
)
def test_policy_option_refusals_are_one_line_exit_2(capsys, terrain_file, case):
    args, words = _policy_refusals(terrain_file)[case]
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0].startswith("touchdown: error: "), err
    assert words in lines[0]


def test_alpha_applies_where_a_score_reads_it(capsys, terrain_file):
    assert episode_json(capsys, terrain_file, "--policy", "cvar:alpha=0.25", "--alpha", 0.25)
    rec = episode_json(capsys, terrain_file, "--policy", "evar", "--alpha", 0.3)
    assert rec["policy"] == "evar:alpha=0.3"
    rec = episode_json(
        capsys,
        terrain_file,
        "--policy",
        "mcts-blackbox:score=cvar",
        "--alpha",
        0.3,
        "--iterations",
        3,
    )
    assert "alpha=0.3" in rec["policy"]


def test_policies_lists_aliases_and_unknown_policy_names_them(capsys, terrain_file):
    from touchdown.policies import POLICY_ALIASES

    code, out, _ = run(capsys, "policies")
    assert code == 0
    listed = {line.split()[0] for line in out.splitlines() if line.strip()}
    assert set(POLICY_ALIASES) <= listed and "heuristics" in listed
    code, _, err = run(capsys, "episode", "--terrain", terrain_file, "--policy", "nope")
    assert code == 2 and "aliases: heuristics" in err


def test_bare_touchdown_prints_the_whole_help(capsys):
    code, out, err = run(capsys)
    assert code == 0 and err == ""  # asking for the help, as --help does: not bad input
    lines = out.splitlines()
    assert lines[0].startswith("Usage: touchdown") and "Commands:" in lines
    assert any(line.split()[:1] == ["reproduce"] for line in lines)


def test_compare_expands_an_alias(capsys):
    code, out, err = run(capsys, "compare", "--grids", 1, "--policies", "heuristics", *SMALL)
    assert code == 0, err
    assert sum(1 for line in out.splitlines() if " expl " in f"{line} ") == 4


def test_terrain_repr_is_short_and_says_what_matters():
    from touchdown.terrain import make_terrain

    params = Params(rows=40, cols=50)
    t = make_terrain(params, 3, 2)
    text = repr(t)
    assert "\n" not in text and len(text) < 200
    assert "shape=(40, 50)" in text
    assert f"{t.truth.min():.3g}" in text and f"{t.truth.max():.3g}" in text
    assert "start=" in text and "sigma_noise=" in text
    assert "seed=3" in text and "grid=2" in text
    bare = repr(type(t)(t.prior, t.refinement, start=(1, 2), sigma_noise=2.0))
    assert "start=(1, 2)" in bare and "sigma_noise=2.0" in bare and "seed=" not in bare
