"""Experiment files, the runner's executors, kill-and-resume, and reports (model §8)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from touchdown import TouchdownError, summarize
from touchdown.experiments.config import load_experiment, parse_experiment
from touchdown.experiments.report import write_report
from touchdown.experiments.runner import (
    TIMING_COLUMNS,
    load_episodes,
    plan_tasks,
    run_experiment,
)

SMALL = {
    "name": "small",
    "params": {"rows": 12, "cols": 12, "z0": 10, "z_upd": 7},
    "study": [
        {
            "name": "main",
            "seed": 3,
            "grids": 6,
            "block": 3,
            "k": [0, 15],
            "sigma_noise": [5.0],
            "policies": ["mean", "entropic-max:explore", "oracle-exact"],
        }
    ],
}

TOML = """
name = "killable"
[params]
rows = 20
cols = 20
z0 = 20
z_upd = 14
[[study]]
name = "main"
seed = 5
grids = 120
block = 6
k = [15]
sigma_noise = [5.0]
policies = ["mean", "mean:explore", "entropic-max", "entropic-max:explore",
            "cvar:explore:alpha=0.25", "oracle-exact"]
"""


def _stable(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=list(TIMING_COLUMNS)).reset_index(drop=True)


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"bogus": 1}, "unknown key 'bogus'"),
        ({"params": {"rows": 0}}, "rows must be >= 1"),
        ({"params": {"nope": 1}}, "unknown key 'nope' in [params]"),
        ({"study": [{**SMALL["study"][0], "policies": ["mean", "teleport"]}]}, "teleport"),
        ({"study": [{**SMALL["study"][0], "grids": 0}]}, "grids must be >= 1"),
        ({"study": [{**SMALL["study"][0], "k": [-1]}]}, "k must be >= 0"),
        ({"study": [{**SMALL["study"][0], "extra": 2}]}, "unknown key 'extra'"),
        ({"study": [{**SMALL["study"][0], "role": "x"}]}, "role must be one of"),
    ],
)
def test_bad_experiment_is_one_clear_error(change: dict, needle: str) -> None:
    with pytest.raises(TouchdownError) as info:
        parse_experiment({**SMALL, **change}, "exp.toml")
    message = str(info.value)
    assert needle in message
    assert "\n" not in message


def test_presets_load_and_cover_spec_products() -> None:
    quick = load_experiment("quick")
    assert [len(s.policies) for s in quick.studies] == [14]
    assert quick.studies[0].regimes == [(15.0, 5.0)] and quick.studies[0].grids == 200
    paper = load_experiment("paper")
    heuristics = paper.studies[0]
    assert len(heuristics.regimes) == 30 and heuristics.grids == 1000
    roles = {s.name: s.role for s in paper.studies}
    assert roles["alpha-sweep"] == "tuning" and roles["lambda-sweep"] == "tuning"
    assert all(s.seed != 0 for s in paper.studies if s.role == "tuning")


def test_executors_and_worker_counts_give_identical_tables(tmp_path: Path) -> None:
    experiment = parse_experiment(SMALL, "small")
    tables = []
    for executor, workers in (("serial", 1), ("processes", 2), ("processes", 1)):
        out = tmp_path / f"{executor}{workers}"
        run_experiment(experiment, out, executor=executor, workers=workers, progress=False)
        tables.append(_stable(load_episodes(out)))
    assert len(tables[0]) == 2 * 6 * 3
    for other in tables[1:]:
        pd.testing.assert_frame_equal(tables[0], other)


def test_dask_local_cluster_gives_the_same_table(tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    experiment = parse_experiment(SMALL, "small")
    run_experiment(experiment, tmp_path / "serial", executor="serial", progress=False)
    run_experiment(experiment, tmp_path / "dask", executor="dask", workers=2, progress=False)
    pd.testing.assert_frame_equal(
        _stable(load_episodes(tmp_path / "serial")), _stable(load_episodes(tmp_path / "dask"))
    )


def test_dask_address_joins_a_running_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    experiment = parse_experiment(SMALL, "small")
    run_experiment(experiment, tmp_path / "serial", executor="serial", progress=False)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        run_experiment(
            experiment, tmp_path / "joined", executor="dask", address=cluster.scheduler_address,
            progress=False,
        )  # fmt: skip
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1")
    pd.testing.assert_frame_equal(
        _stable(load_episodes(tmp_path / "serial")), _stable(load_episodes(tmp_path / "joined"))
    )


def test_an_unreachable_scheduler_is_refused_before_the_estimate_or_any_file(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    distributed = pytest.importorskip("dask.distributed")
    from touchdown.cli import main

    def refuse(address, timeout):
        raise OSError(f"connection to {address} refused")

    monkeypatch.setattr(distributed, "Client", refuse)
    toml = tmp_path / "small.toml"
    toml.write_text(
        'name = "small"\n[[study]]\nname = "a"\ngrids = 2\nk = [4]\n'
        'sigma_noise = [2]\npolicies = ["mean"]\n'
    )
    out = tmp_path / "out"
    args = ["run", str(toml), "--out", str(out), "--executor", "dask"]
    assert main([*args, "--address", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:1" in err
    assert "estimated time" not in err  # refused before the timed pilot
    assert not out.exists()


def test_import_brings_a_users_score_to_the_command_line_and_to_dask_workers(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    pytest.importorskip("dask.distributed")
    import sys

    from touchdown import plugins
    from touchdown.cli import main
    from touchdown.scores import SCORES

    (tmp_path / "td_plugin_lcb.py").write_text(
        "import touchdown as td\n\n"
        "@td.register_score('lcb-two')\n"
        "def lcb(mu, sigma, reachable, *, beta, alpha):\n"
        "    return mu - 2.0 * sigma\n"
    )
    (tmp_path / "s.toml").write_text(
        'name = "s"\n[[study]]\nname = "a"\ngrids = 3\nk = [4]\nsigma_noise = [2]\n'
        'policies = ["lcb-two", "mean"]\n'
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(plugins, "LOADED", [])
    monkeypatch.setattr(plugins, "DIGESTS", {})
    try:
        run = ["run", "s.toml", "--executor", "dask", "--workers", "1"]
        assert main([*run, "--out", "without"]) == 2
        assert "unknown policy 'lcb-two'" in capsys.readouterr().err
        # the Dask worker is a fresh interpreter: it knows the score only by importing it
        assert main(["--import", "td_plugin_lcb", *run, "--out", "with"]) == 0
        rows = load_episodes(tmp_path / "with")
        assert sorted(set(rows["policy"])) == ["lcb-two", "mean"] and len(rows) == 6
        assert main(["--import", "no_such_module_here", *run, "--out", "x"]) == 2
        err = capsys.readouterr().err
        assert "cannot import module 'no_such_module_here' given to --import" in err
        # a worker that imported another version of the module refuses the run's tasks,
        # and says which worker it is
        from touchdown.experiments.runner import _run_in_worker, plan_tasks

        task = plan_tasks(parse_experiment(SMALL, "small"))[0]
        with pytest.raises(TouchdownError, match=r"^worker on .* another version of module"):
            _run_in_worker(task, {"td_plugin_lcb": "0" * 64})
        # the module changed (a new command imports it afresh): its stored rows are another
        # code's, so a resume into them is refused
        (tmp_path / "td_plugin_lcb.py").write_text(
            (tmp_path / "td_plugin_lcb.py").read_text().replace("2.0", "3.0")
        )
        SCORES.pop("lcb-two", None)
        sys.modules.pop("td_plugin_lcb", None)
        plugins.LOADED.clear()
        plugins.DIGESTS.clear()
        assert main(["--import", "td_plugin_lcb", *run, "--out", "with", "--resume"]) == 2
        err = capsys.readouterr().err
        assert "module 'td_plugin_lcb' given to --import changed since the stored shards" in err
        # a resume that leaves the module out keeps its digest, so the check still holds after
        stored = json.loads((tmp_path / "with" / "experiment.json").read_text())["imports"]
        plugins.LOADED.clear()
        assert main([*run, "--out", "with", "--resume"]) == 0
        kept = json.loads((tmp_path / "with" / "experiment.json").read_text())["imports"]
        assert kept == stored
    finally:
        SCORES.pop("lcb-two", None)
        sys.modules.pop("td_plugin_lcb", None)


def test_existing_results_need_resume(tmp_path: Path) -> None:
    experiment = parse_experiment(SMALL, "small")
    run_experiment(experiment, tmp_path, executor="serial", progress=False)
    with pytest.raises(TouchdownError, match="--resume"):
        run_experiment(experiment, tmp_path, executor="serial", progress=False)
    other = experiment.with_grids(3)
    with pytest.raises(TouchdownError, match="different experiment"):
        run_experiment(other, tmp_path, executor="serial", progress=False, resume=True)
    before = load_episodes(tmp_path)
    added = {**SMALL, "study": [*SMALL["study"], {**SMALL["study"][0], "name": "extra"}]}
    run_experiment(parse_experiment(added, "a"), tmp_path, executor="serial", progress=False,
                   resume=True)  # fmt: skip
    after = load_episodes(tmp_path)
    assert len(after) == 2 * len(before)
    pd.testing.assert_frame_equal(
        _stable(after[after["study"] == "main"]), _stable(before), check_index_type=False
    )


def test_sigkill_midway_then_resume_loses_and_doubles_nothing(tmp_path: Path) -> None:
    spec = tmp_path / "exp.toml"
    spec.write_text(TOML)
    total = len(plan_tasks(load_experiment(spec)))
    killed = tmp_path / "killed"
    command = [
        sys.executable, "-m", "touchdown.cli", "run", str(spec), "--out", str(killed),
        "--executor", "serial",
    ]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    shards = killed / "episodes"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if shards.is_dir() and len(list(shards.glob("*.parquet"))) >= 2:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(shards.glob("*.parquet")))
    assert 2 <= done < total, "the kill must land midway for this test to mean anything"
    subprocess.run([*command, "--resume"], check=True, capture_output=True)
    assert not list(shards.glob(".*tmp"))
    resumed = load_episodes(killed)
    whole = tmp_path / "whole"
    run_experiment(load_experiment(spec), whole, executor="processes", workers=2, progress=False)
    uninterrupted = load_episodes(whole)
    assert len(resumed) == len(uninterrupted) == 120 * 6
    assert not resumed.duplicated(["k", "sigma_noise", "grid", "policy"]).any()
    pd.testing.assert_frame_equal(_stable(resumed), _stable(uninterrupted))


def test_report_is_built_from_the_stored_rows(tmp_path: Path) -> None:
    data = {
        **SMALL,
        "products": ["a", "b", "c", "d", "e", "f"],  # 12x12 is not the paper's setup: asked for
        "study": [
            {**SMALL["study"][0], "k": [0, 15], "sigma_noise": [2.0, 5.0], "grids": 20,
             "block": 10,
             "policies": ["mean", "mean:explore", "entropic-cell", "entropic-cell:explore",
                          "entropic-max", "entropic-max:explore", "cvar:alpha=0.8",
                          "cvar:explore:alpha=0.25", "oracle-exact"]},
            {"name": "alpha", "role": "tuning", "seed": 9, "grids": 10, "k": [7, 15],
             "sigma_noise": [5.0],
             "policies": ["cvar:alpha=0.2", "cvar:alpha=0.9", "cvar:explore:alpha=0.2",
                          "cvar:explore:alpha=0.9"]},
        ],
    }  # fmt: skip
    run_experiment(parse_experiment(data, "r"), tmp_path, executor="serial", progress=False)
    path = write_report(tmp_path)
    text = path.read_text()
    for heading in ("## (a)", "## (b)", "## (c)", "## (d)", "## (e)", "## (f)"):
        assert heading in text
    for name in ("primary", "alpha_sweep", "heatmap_gain", "heatmap_ce_gap"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (tmp_path / "figures" / f"{name}.pdf").is_file()
    primary = pd.read_csv(tmp_path / "tables" / "primary.csv")
    rows = load_episodes(tmp_path)
    mean_rows = rows[(rows["k"] == 15) & (rows["sigma_noise"] == 5) & (rows["policy"] == "mean")]
    expected = summarize(mean_rows["landing_value"].to_numpy(), 0.5)
    got = primary[primary["policy"] == "mean"].iloc[0]
    assert np.isclose(got["ce"], expected.ce) and np.isclose(got["p1"], expected.p1)
    assert (tmp_path / "tables" / "claims.tex").read_text().startswith("\\begin{tabular}")
    gap = pd.read_csv(tmp_path / "tables" / "gap.csv")
    assert (gap["Exact CE"] >= 0).all()  # nothing beats oracle-exact


def test_reproduce_quick_end_to_end_and_resume(tmp_path: Path, capsys) -> None:
    from touchdown.cli import main

    out = tmp_path / "quick"
    argv = ["reproduce", "--preset", "quick", "--grids", "2", "--executor", "serial"]
    assert main([*argv, "--out", str(out)]) == 0
    printed = capsys.readouterr()
    for label in ("Mean expl", "CVaR 0.25 expl", "MCTS Blackbox", "Oracle exact"):
        assert label in printed.out
    assert "estimated time" in printed.err
    assert "ETA" in printed.err and "ETA" not in printed.out  # the progress bar is status
    assert (out / "REPORT.md").is_file() and (out / "figures" / "primary.png").is_file()
    assert len(load_episodes(out)) == 2 * 14
    assert main([*argv, "--out", str(out)]) == 2  # refuses to overwrite
    assert "--resume" in capsys.readouterr().err
    assert main([*argv, "--out", str(out), "--resume"]) == 0  # nothing left to run
    assert len(load_episodes(out)) == 2 * 14
    assert "## Every study and regime" in (out / "REPORT.md").read_text()
    assert main([*argv, "--out", str(out), "--resume", "--no-studies"]) == 0
    assert "## Every study and regime" not in (out / "REPORT.md").read_text()


def test_report_of_an_experiment_without_the_papers_policies(tmp_path: Path) -> None:
    data = {**SMALL, "products": ["e", "f", "studies"],
            "study": [{**SMALL["study"][0], "sigma_noise": [1.0, 5.0],
                       "policies": ["evar"]}]}  # fmt: skip
    run_experiment(parse_experiment(data, "e"), tmp_path, executor="serial", progress=False)
    text = write_report(tmp_path).read_text()
    # the sections and claims without their rows are listed once, at the end, not printed
    assert "Missing" not in text and "not tested:" not in text and "## (e)" not in text
    closing = text[text.index("## Not in this report") :]
    assert "(e) Heat maps over k × σ_noise: needs `mean`" in closing
    untested = pd.read_csv(tmp_path / "tables" / "claims_not_tested.csv")
    assert untested["verdict"].str.contains("no rows of mean").any()


def test_resume_with_another_block_size_is_refused(tmp_path: Path) -> None:
    experiment = parse_experiment(SMALL, "small")
    run_experiment(experiment, tmp_path, executor="serial", progress=False)
    reblocked = {**SMALL, "study": [{**SMALL["study"][0], "block": 2}]}
    with pytest.raises(TouchdownError, match="different experiment"):
        run_experiment(parse_experiment(reblocked, "b"), tmp_path, executor="serial",
                       progress=False, resume=True)  # fmt: skip


def test_problem_options_override_the_experiment() -> None:
    paper = load_experiment("paper").with_params({"z0": 20, "k": 4.0})
    assert paper.params.z0 == 20
    assert all(s.k == (4.0,) for s in paper.studies)
    assert paper.studies[0].sigma_noise == (0.5, 1.0, 2.0, 3.0, 5.0)
