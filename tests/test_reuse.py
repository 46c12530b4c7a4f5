"""Episodes computed once per run: a study takes the rows another study already stored."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pandas as pd

from touchdown.experiments import runner
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import (
    TIMING_COLUMNS,
    load_episodes,
    plan_tasks,
    run_experiment,
    run_task,
)

PARAMS = {"rows": 10, "cols": 10, "z0": 9, "z_upd": 6}
FIRST = {"name": "first", "seed": 2, "grids": 6, "block": 3, "k": [4], "sigma_noise": [2.0],
         "policies": ["mean", "mcts-mean:iterations=30", "oracle-exact"]}  # fmt: skip
# blocks of 2 inside blocks of 3, and a policy of its own
SECOND = {**FIRST, "name": "second", "block": 2,
          "policies": ["entropic-max", "mean", "mcts-mean:iterations=30"]}  # fmt: skip


def experiment(*studies: dict) -> object:
    return parse_experiment({"name": "x", "params": PARAMS, "study": list(studies)}, "t")


def landing(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=[*TIMING_COLUMNS, "study"]).reset_index(drop=True)


def test_a_study_takes_the_rows_an_earlier_study_stored(tmp_path: Path, monkeypatch) -> None:
    computed: list[tuple[str, ...]] = []
    real = runner.episode_rows

    def spy(params, specs, *args, **kwargs):
        computed.append(tuple(s.key for s in specs))
        return real(params, specs, *args, **kwargs)

    monkeypatch.setattr(runner, "episode_rows", spy)
    run_experiment(experiment(FIRST, SECOND), tmp_path / "both", executor="serial",
                   progress=False)  # fmt: skip
    # the second study computed only its own policy, on each of its three blocks
    assert computed[2:] == [("entropic-max",)] * 3
    both = load_episodes(tmp_path / "both")
    second = both[both["study"] == "second"]
    run_experiment(experiment(SECOND), tmp_path / "alone", executor="serial", progress=False)
    alone = load_episodes(tmp_path / "alone")
    pd.testing.assert_frame_equal(landing(second), landing(alone))
    # taken rows carry the first study's measurements, so they are its very rows
    first = both[both["study"] == "first"].set_index(["grid", "policy"])
    taken = second[second["policy"] != "entropic-max"].set_index(["grid", "policy"])
    pd.testing.assert_series_equal(
        taken["step_ms_mean"], first.loc[taken.index, "step_ms_mean"], check_names=False
    )
    # a shard holds its rows grid by grid, in the study's policy order
    shard = pd.read_parquet(tmp_path / "both" / "episodes" /
                            "second__k4__s2__g00002-00003.parquet")  # fmt: skip
    assert list(zip(shard["grid"], shard["policy"], strict=True)) == [
        (g, p) for g in (2, 3) for p in ("entropic-max", "mean", "mcts-mean:iterations=30")
    ]
    assert (
        list(shard["study"].unique()) == ["second"] and list(shard["policy_order"]) == [0, 1, 2] * 2
    )


def test_a_source_not_stored_yet_is_computed(tmp_path: Path) -> None:
    tasks = plan_tasks(experiment(FIRST, SECOND))
    task = next(t for t in tasks if t.study == "second" and t.reuse)
    assert [key for key, _ in task.reuse] == ["mean", "mcts-mean:iterations=30"]
    (tmp_path / "episodes").mkdir()
    unread = run_task(replace(task, reuse_from=str(tmp_path / "episodes")))
    plain = run_task(replace(task, reuse=()))
    pd.testing.assert_frame_equal(landing(unread), landing(plain))


def test_only_the_same_worlds_are_shared() -> None:
    other_seed = {**SECOND, "seed": 3}
    other_regime = {**SECOND, "k": [15]}
    more_grids = {**SECOND, "grids": 8}  # grids 6 and 7 are in no shard of the first study
    tallied = {**SECOND, "calibration": True}
    timed = {**SECOND, "name": "timed", "timed": True, "policies": ["mean"]}
    for study in (other_seed, other_regime, tallied, timed):
        tasks = plan_tasks(experiment(FIRST, study))
        assert not any(t.reuse for t in tasks), study
    tasks = plan_tasks(experiment(FIRST, more_grids))
    assert [t.first for t in tasks if t.study == "second" and t.reuse] == [0, 2, 4]


def test_the_estimate_counts_only_the_policies_a_task_computes(monkeypatch) -> None:
    piloted: list[tuple[str, tuple[str, ...]]] = []
    monkeypatch.setattr(
        runner, "run_task", lambda t: piloted.append((t.study, tuple(p.key for p in t.policies)))
    )
    runner.estimate_seconds(plan_tasks(experiment(FIRST, SECOND)), workers=1)
    assert {keys for study, keys in piloted if study == "second"} == {("entropic-max",)}
