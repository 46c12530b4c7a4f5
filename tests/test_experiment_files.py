"""Experiment files as a user writes them (issue 11): every problem parameter in [params],
explicit regime lists, suggestions for misspellings, resume refusals that say what changed,
the Ctrl-C resume hint and the pilot-calibrated time estimate."""

from __future__ import annotations

import json

import pytest

from touchdown import TouchdownError
from touchdown.cli import main
from touchdown.experiments import runner
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import (
    estimate_seconds,
    fifo_makespan,
    load_episodes,
    plan_tasks,
    run_experiment,
)
from touchdown.policies import HEURISTIC_POLICIES, PolicySpec

STUDY = {"name": "main", "seed": 3, "grids": 4, "block": 2, "policies": ["mean", "oracle-exact"]}
BASE = {"name": "mine", "params": {"rows": 9, "cols": 9, "z0": 8, "z_upd": 6}, "study": [STUDY]}


def _parse(**changes):
    return parse_experiment({**BASE, **changes}, "exp.toml")


def _error(**changes) -> str:
    with pytest.raises(TouchdownError) as info:
        _parse(**changes)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_params_take_k_and_sigma_noise_as_default_regime_lists():
    exp = _parse(params={**BASE["params"], "k": [4, 15], "sigma_noise": 2})
    assert exp.studies[0].regimes == [(4.0, 2.0), (15.0, 2.0)]
    # a study's own list wins over the [params] default
    exp = _parse(
        params={**BASE["params"], "k": [4, 15]}, study=[{**STUDY, "k": [0], "sigma_noise": [5]}]
    )
    assert exp.studies[0].regimes == [(0.0, 5.0)]


def test_every_params_field_is_accepted():
    from dataclasses import fields

    from touchdown.params import Params

    defaults = Params()
    raw = {f.name: getattr(defaults, f.name) for f in fields(Params)}
    raw = {key: value for key, value in raw.items() if value is not None}
    exp = _parse(params=raw)
    assert exp.params == defaults


def test_explicit_regimes_run_exactly_those_pairs(tmp_path):
    exp = _parse(study=[{**STUDY, "regimes": [[4, 2], [15, 5]]}])
    assert exp.studies[0].regimes == [(4.0, 2.0), (15.0, 5.0)]
    run_experiment(exp, tmp_path, executor="serial", progress=False)
    rows = load_episodes(tmp_path)
    assert set(zip(rows["k"], rows["sigma_noise"], strict=True)) == {(4.0, 2.0), (15.0, 5.0)}
    manifest = json.loads((tmp_path / "experiment.json").read_text())
    assert manifest["studies"][0]["regimes"] == [[4.0, 2.0], [15.0, 5.0]]


def test_regimes_and_product_lists_together_are_refused():
    message = _error(study=[{**STUDY, "regimes": [[4, 2]], "sigma_noise": [5]}])
    assert "either regimes or k/sigma_noise" in message and "sigma_noise" in message


@pytest.mark.parametrize(
    ("regimes", "needle"),
    [([], "non-empty"), ([[4]], "[k, sigma_noise]"), ([[4, 2], [4, 2]], "twice"),
     ([[-1, 2]], "negative"), ([["a", 2]], "numbers")],
)  # fmt: skip
def test_bad_regimes_are_one_line(regimes, needle):
    assert needle in _error(study=[{**STUDY, "regimes": regimes}])


def test_problem_options_replace_explicit_regimes():
    exp = _parse(study=[{**STUDY, "regimes": [[4, 2], [15, 5]]}]).with_params({"k": 7.0})
    assert exp.studies[0].regimes == [(7.0, 2.0), (7.0, 5.0)]


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"studdy": []}, "unknown key 'studdy' (did you mean 'study'?)"),
        ({"params": {"z_upp": 3}}, "unknown key 'z_upp' in [params] (did you mean 'z_upd'?)"),
        ({"study": [{**STUDY, "grdis": 3}]}, "unknown key 'grdis' (did you mean 'grids'?)"),
        (
            {"study": [{**STUDY, "policies": ["entropic-mux"]}]},
            "unknown policy 'entropic-mux' (did you mean 'entropic-max'?)",
        ),
        ({"study": [{**STUDY, "policies": ["heuristic"]}]}, "(did you mean 'heuristics'?)"),
    ],
)
def test_misspellings_get_a_suggestion(changes, needle):
    assert needle in _error(**changes)


def test_aliases_expand_in_experiment_files():
    exp = _parse(study=[{**STUDY, "policies": ["heuristics", "oracle-exact"]}])
    keys = [p.key for p in exp.studies[0].policies]
    assert keys[:8] == [PolicySpec.parse(p).key for p in HEURISTIC_POLICIES]
    assert len(exp.studies[0].policies) == 9


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"params": {**BASE["params"], "z0": 7}}, "[params] z0 was 8, now 7"),
        ({"study": [{**STUDY, "grids": 3}]}, "study 'main' grids was 4, now 3"),
        (
            {"study": [{**STUDY, "policies": ["mean"]}]},
            "study 'main' policies was ['mean', 'oracle-exact'], now ['mean']",
        ),
        ({"study": [{**STUDY, "name": "other"}]}, "study 'main' is stored but no longer"),
    ],
)
def test_refused_resume_names_the_field_and_both_values(tmp_path, changes, needle):
    run_experiment(_parse(), tmp_path, executor="serial", progress=False)
    with pytest.raises(TouchdownError) as info:
        run_experiment(_parse(**changes), tmp_path, executor="serial", progress=False, resume=True)
    assert needle in str(info.value) and "resume refused" in str(info.value)


def _ctrl_c() -> None:
    raise KeyboardInterrupt


def _ctrl_c_in_a_kernel() -> None:
    # what Python raises when Ctrl-C reaches a compiled kernel (the serial executor)
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as exc:
        raise SystemError("CPUDispatcher(...) returned a result with an exception set") from exc


@pytest.mark.parametrize("raise_it", [_ctrl_c, _ctrl_c_in_a_kernel])
def test_ctrl_c_prints_the_exact_resume_command(tmp_path, capsys, monkeypatch, raise_it):
    path = tmp_path / "exp.toml"
    path.write_text(
        'name = "mine"\n[params]\nrows = 9\ncols = 9\nz0 = 8\n'
        '[[study]]\nname = "main"\ngrids = 2\npolicies = ["mean"]\n'
    )

    def interrupted(*args, **kwargs):
        raise_it()

    monkeypatch.setattr("touchdown.cli.experiments.run_experiment", interrupted)
    out = tmp_path / "my out"
    code = main(["run", str(path), "--out", str(out), "--executor", "serial"])
    err = capsys.readouterr().err
    assert code == 130
    lines = err.strip().splitlines()
    assert lines[-1] == (
        f"touchdown: interrupted; finished shards are kept, continue with: touchdown run "
        f"{path} --out '{out}' --executor serial --resume"
    )


def test_a_system_error_that_is_not_a_ctrl_c_is_not_taken_for_one(tmp_path, monkeypatch):
    path = tmp_path / "exp.toml"
    path.write_text('name = "mine"\n[[study]]\nname = "main"\ngrids = 2\npolicies = ["mean"]\n')

    def broken(*args, **kwargs):
        raise SystemError("a real fault")

    monkeypatch.setattr("touchdown.cli.experiments.run_experiment", broken)
    with pytest.raises(SystemError, match="a real fault"):
        main(["run", str(path), "--out", str(tmp_path / "o"), "--executor", "serial"])


def test_fifo_makespan_does_not_split_a_task_among_workers():
    assert fifo_makespan([10.0], 4) == 10.0
    assert fifo_makespan([3.0, 1.0, 1.0, 1.0], 2) == 3.0
    assert fifo_makespan([1.0] * 6, 2) == 3.0
    assert fifo_makespan([2.0, 2.0], 1) == 4.0


def test_estimate_comes_from_a_timed_pilot(monkeypatch):
    """Each (policy set, regime) is piloted on one grid and on a few grids as one task: a
    task's fixed cost and its cost per grid, so costs scale as fixed + grids x per grid.
    """
    exp = _parse(study=[{**STUDY, "grids": 12, "block": 4, "k": [0, 15], "sigma_noise": [5]}])
    tasks = plan_tasks(exp)
    piloted: list[tuple[tuple[str, ...], float, int, int]] = []
    clock = [0.0]

    def counting(task):  # stands in for running the episodes: 0.5 s a task + 1 s a grid
        keys = tuple(p.key for p in task.policies)
        piloted.append((keys, task.params.k, task.first, task.last))
        clock[0] += 0.5 + (task.last - task.first)

    monkeypatch.setattr(runner, "run_task", counting)
    monkeypatch.setattr(runner.time, "perf_counter", lambda: clock[0])
    seconds = estimate_seconds(tasks, workers=1, pilot_grids=3)
    both = ("mean", "oracle-exact")
    # one warm-up grid, then grid 0 alone and grids 0-2 as one task, in each regime
    assert piloted == [(both, 0.0, 0, 1)] + [
        (both, k, 0, last) for k in (0.0, 15.0) for last in (1, 3)
    ]
    # 6 tasks of 4 grids, each 0.5 + 4 x 1 s, on one worker
    assert seconds == pytest.approx(6 * 4.5)
    # on 4 workers (of 4 cores): first-in first-out, 4 then 2 tasks: two rounds of 4.5 s
    monkeypatch.setattr(runner.os, "cpu_count", lambda: 4)
    assert estimate_seconds(tasks, workers=4, pilot_grids=3) == pytest.approx(9.0)
    # 4 workers on 2 cores run like 2 workers: 3 rounds of 4.5 s
    monkeypatch.setattr(runner.os, "cpu_count", lambda: 2)
    assert estimate_seconds(tasks, workers=4, pilot_grids=3) == pytest.approx(13.5)


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ("[params]\nz_upp = 3\n", "did you mean 'z_upd'?"),
        ("[[study]]\nname = 'a'\ngrdis = 2\npolicies = ['mean']\n", "did you mean 'grids'?"),
        (
            "[[study]]\nname = 'a'\nk = [1]\nregimes = [[1, 2]]\npolicies = ['mean']\n",
            "either regimes or k/sigma_noise",
        ),
        ("[[study]]\nname = 'a'\npolicies = ['meen']\n", "did you mean 'mean'?"),
    ],
)
def test_run_refuses_a_bad_file_in_one_line_exit_2(tmp_path, capsys, body, needle):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("touchdown: error: ") and needle in lines[0]
    assert not (tmp_path / "out").exists()


def test_run_refuses_a_changed_resume_in_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "exp.toml"
    text = "[params]\nrows = 9\ncols = 9\nz0 = 6\n[[study]]\nname = 'a'\ngrids = 2\n"
    path.write_text(text + "policies = ['mean']\n")
    out = str(tmp_path / "out")
    assert main(["run", str(path), "--out", out, "--executor", "serial"]) == 0
    capsys.readouterr()
    path.write_text(text.replace("z0 = 6", "z0 = 7") + "policies = ['mean']\n")
    code = main(["run", str(path), "--out", out, "--executor", "serial", "--resume"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert "[params] z0 was 6, now 7; resume refused" in lines[0]


def test_include_appends_another_presets_studies_and_paper_large_leaves_them_out():
    from touchdown.experiments.config import load_experiment

    paper, deployable = load_experiment("paper"), load_experiment("deployable")
    names = [s.name for s in deployable.studies]
    assert paper.included == tuple(names)
    assert [s for s in paper.studies if s.name in names] == list(deployable.studies)
    large = load_experiment("paper-large")
    assert not {s.name for s in large.studies} & set(names)
    assert large.included == ()


def test_paper_large_asks_for_the_papers_products_only():
    """Products (i) and (j) stand on studies paper-large leaves out; asked for, the report
    would compute product (i)'s bound over the sensing study's 20,000 gaussian grids."""
    from touchdown.experiments.config import load_experiment
    from touchdown.experiments.report import PAPER_PRODUCTS, product_names

    products = load_experiment("paper-large").products
    assert products == (*PAPER_PRODUCTS, "studies")
    assert set(product_names()) - set(products) == {"i", "j"}


@pytest.mark.parametrize(
    ("include", "needle"),
    [
        ('["nope"]', "'nope' is not a preset"),
        ('["paper-large"]', "'paper-large' is not a preset"),
        ('"quick"', "include must be a list of preset names"),
        ('["quick"]', "study 'primary' of preset quick is defined twice"),
    ],
)
def test_a_bad_include_is_one_line(include, needle):
    import tomllib

    data = tomllib.loads(
        f'name = "mine"\ninclude = {include}\n'
        '[[study]]\nname = "primary"\ngrids = 2\npolicies = ["mean"]\n'
    )
    with pytest.raises(TouchdownError, match=needle.replace("(", r"\(")):
        parse_experiment(data, "mine.toml")
