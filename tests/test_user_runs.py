"""A user's runs as a fresh clone meets them (issue 20, findings 6, 8–10): resume that adds
grids, sensors a study's policies do not run under, Ctrl-C, the pilot, decision timing,
the terrain file's name, vector environments, ``dir(touchdown)`` and the documented keys.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import pandas as pd
import pytest

import touchdown as td
from touchdown.cli import main
from touchdown.errors import TouchdownError
from touchdown.experiments import config, runner
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import load_episodes, plan_tasks, run_experiment

ROOT = Path(__file__).resolve().parents[1]
STUDY = {"name": "main", "seed": 3, "grids": 5, "block": 3, "policies": ["mean", "oracle-exact"]}
BASE = {"name": "mine", "params": {"rows": 9, "cols": 9, "z0": 8, "z_upd": 6}, "study": [STUDY]}


def _exp(**study):
    return parse_experiment({**BASE, "study": [{**STUDY, **study}]}, "exp.toml")


def _stable(rows: pd.DataFrame) -> pd.DataFrame:
    keep = [c for c in rows if c not in runner.TIMING_COLUMNS]
    return rows[keep].sort_values(["grid", "policy"]).reset_index(drop=True)


def test_resume_extends_grids_and_runs_only_the_new_ones(tmp_path):
    out = tmp_path / "out"
    run_experiment(_exp(), out, executor="serial", progress=False)  # grids 0-2, 3-4
    stored = {p.name: p.stat().st_mtime_ns for p in (out / "episodes").glob("*.parquet")}
    assert sorted(stored) == ["main__k15__s5__g00000-00002.parquet",
                              "main__k15__s5__g00003-00004.parquet"]  # fmt: skip
    ran: list[tuple[int, int]] = []
    run_experiment(_exp(grids=9), out, executor="serial", progress=False, resume=True,
                   on_shard=lambda t: ran.append((t.first, t.last)))  # fmt: skip
    assert ran == [(5, 8), (8, 9)]  # the new grids only, in the study's blocks
    for name, mtime in stored.items():  # the stored shards are untouched
        assert (out / "episodes" / name).stat().st_mtime_ns == mtime
    manifest = json.loads((out / "experiment.json").read_text())
    assert manifest["studies"][0]["grids"] == 9
    assert manifest["studies"][0]["extended_from"] == [[5, 3]]
    ran.clear()  # extended again, with another block: every earlier block is kept
    run_experiment(_exp(grids=12, block=2), out, executor="serial", progress=False,
                   resume=True, on_shard=lambda t: ran.append((t.first, t.last)))  # fmt: skip
    assert ran == [(9, 11), (11, 12)]
    whole = tmp_path / "whole"
    run_experiment(_exp(grids=12), whole, executor="serial", progress=False)
    pd.testing.assert_frame_equal(_stable(load_episodes(out)), _stable(load_episodes(whole)))
    assert main(["run", str(tmp_path / "none.toml"), "--out", str(out)]) == 2  # sanity
    # nothing left: the same experiment resumes to no task; fewer grids are refused
    assert runner.pending_tasks(_exp(grids=12, block=2), out) == []
    with pytest.raises(TouchdownError, match="grids was 12, now 4 .*may add grids, not remove"):
        run_experiment(_exp(grids=4), out, executor="serial", progress=False, resume=True)


def test_a_policy_that_runs_under_none_of_a_studys_sensors_is_refused(tmp_path, capsys):
    gaussian = {**BASE["params"], "sensor": "gaussian"}
    with pytest.raises(TouchdownError) as info:
        study = {**STUDY, "policies": ["mean", "decode"]}
        parse_experiment({**BASE, "params": gaussian, "study": [study]}, "e.toml")
    assert "policy 'decode' runs only under sensor designed" in str(info.value)
    with pytest.raises(TouchdownError, match="'decode' runs only under sensor designed"):
        _exp(policies=["mean", "decode"], sensors=["gaussian"])
    both = _exp(policies=["mean", "decode"], sensors=["designed", "gaussian"])  # documented
    assert {t.params.sensor for t in plan_tasks(both) if len(t.policies) == 2} == {"designed"}
    with pytest.raises(TouchdownError, match="'decode' runs only under sensor designed"):
        _exp(policies=["mean", "decode"]).with_params({"sensor": "gaussian"})
    path = tmp_path / "e.toml"
    path.write_text('[params]\nsensor = "gaussian"\n[[study]]\nname = "a"\ngrids = 2\n'
                    'policies = ["mean", "decode"]\n')  # fmt: skip
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "decode" in capsys.readouterr().err and not (tmp_path / "out").exists()
    assert config.check_sensors  # the one check parse and --sensor share


def test_no_pilot_when_the_run_is_shorter_than_the_pilot(tmp_path, capsys, monkeypatch):
    piloted = []
    monkeypatch.setattr(runner, "estimate_seconds", lambda *a, **k: piloted.append(1) or 1.0)
    path = tmp_path / "e.toml"
    path.write_text('[params]\nrows = 8\ncols = 8\nz0 = 6\n[[study]]\nname = "a"\ngrids = 3\n'
                    'policies = ["mean"]\n')  # fmt: skip
    assert main(["run", str(path), "--out", str(tmp_path / "a"), "--executor", "serial"]) == 0
    err = capsys.readouterr().err
    assert piloted == [] and "shorter than its timed pilot would be" in err
    tasks = plan_tasks(_exp(grids=200))
    assert runner.worth_a_pilot(tasks, 1) and not runner.worth_a_pilot(plan_tasks(_exp(grids=3)), 1)


def test_ctrl_c_stops_the_workers_within_a_second(tmp_path):
    spec = tmp_path / "long.toml"
    spec.write_text(
        '[params]\nrows = 20\ncols = 20\nz0 = 20\nz_upd = 14\n[[study]]\nname = "a"\n'
        'grids = 400\nblock = 4\npolicies = ["mean", "mcts-mean:iterations=3000"]\n'
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "touchdown.cli", "run", str(spec), "--out", str(out),
               "--workers", "2"]  # fmt: skip
    # as from a terminal: SIGINT at its default (a shell's background job would ignore it)
    proc = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list((out / "episodes").glob("*.parquet")):
        time.sleep(0.02)
    assert proc.poll() is None, "the run must still be going when Ctrl-C comes"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    took = time.monotonic() - t0
    assert took < 1.0, f"{took:.2f} s"
    assert proc.returncode == 130
    assert (
        err.strip()
        .splitlines()[-1]
        .startswith(
            "touchdown: interrupted; finished shards are kept, continue with: touchdown run"
        )
    )
    assert not list((out / "episodes").glob(".*tmp"))


def test_the_first_decision_is_timed_without_the_warm_up(tmp_path, capsys):
    path = tmp_path / "t.npz"
    assert main(["terrain", "--seed", "0", "--out", str(path)]) == 0
    capsys.readouterr()
    # cvar loads scipy on its first decision: the warm-up takes that, not step_seconds[0]
    assert main(["episode", "--terrain", str(path), "--policy", "cvar:alpha=0.25", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    steps = record["step_seconds"]
    assert "warmup_seconds" in record and len(steps) == 30
    assert steps[0] < 0.01 and steps[0] < 20 * sorted(steps)[len(steps) // 2] + 1e-3


def test_a_terrain_file_is_an_npz(tmp_path, capsys):
    out = tmp_path / "t.txt"
    assert main(["terrain", "--seed", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "name it t.npz" in err and not out.exists()


def test_policy_agent_refuses_a_vector_env_in_one_line():
    from touchdown.env import PolicyAgent

    venv = gym.make_vec("touchdown/SiteSelection-v0", num_envs=2, rows=6, cols=6, z0=4)
    with pytest.raises(TouchdownError, match="not in a vector environment .* per sub-environment"):
        PolicyAgent("mean", venv)
    venv.close()


def test_the_results_api_is_in_dir_touchdown():
    names = dir(td)
    for name in ("compare", "summarize", "load_results", "paired_table", "Params"):
        assert name in names
    assert set(td.__all__) <= set(names)


def test_every_study_key_is_documented():
    text = (ROOT / "docs" / "experiments.md").read_text()
    table = text.split("## `[[study]]`", 1)[1].split("\n\n", 2)[1]
    first_cells = [line.split("|")[1] for line in table.splitlines() if line.startswith("| `")]
    documented = {re.sub(r"^\[study\.|\]$", "", key) for cell in first_cells
                  for key in re.findall(r"`([^`]+)`", cell)}  # fmt: skip
    assert {"terrain", "terrain_params"} <= documented
    assert set(config._STUDY_KEYS) <= documented, set(config._STUDY_KEYS) - documented
