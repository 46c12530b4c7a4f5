"""A ``timed`` study times every decision alone (model §7), which product (b) and the speed
claim read; the batched engine's block times never stand in for decision times."""

from __future__ import annotations

from touchdown.experiments.config import parse_experiment
from touchdown.experiments.report.base import Rows
from touchdown.experiments.report.compute import claim_heuristics_faster, compute_table
from touchdown.experiments.runner import run_experiment
from touchdown.results import load_results


def experiment(*studies):
    return parse_experiment(
        {"name": "t", "params": {"rows": 10, "cols": 10, "z0": 8, "z_upd": 6},
         "study": list(studies)},
        "test",
    )  # fmt: skip


BASE = {"seed": 0, "grids": 4, "block": 4, "k": [15], "sigma_noise": [5.0]}
MCTS = ["mcts-mean:iterations=20", "mcts-cvar:alpha=0.8:iterations=20",
        "mcts-entropic-max:iterations=20"]  # fmt: skip


def test_timed_study_stores_decision_times_and_the_claim_reads_only_them(tmp_path):
    plain = {**BASE, "name": "plain", "policies": ["mean", *MCTS]}
    run_experiment(experiment(plain), tmp_path / "a", executor="serial", progress=False)
    frame = load_results(tmp_path / "a", decision_times=True)
    assert frame.loc[frame.policy == "mean", "step_ms"].isna().all()  # engine: blocks only
    rows = Rows.from_frame(load_results(tmp_path / "a"), 0.5, tmp_path / "a", {})
    # the MCTS policies here are not the paper's exact keys, so the claim is not tested ...
    verdict = claim_heuristics_faster(rows).verdict
    assert verdict.startswith("not tested")

    timed = {**BASE, "name": "timing", "timed": True, "policies": ["mean", "cvar:alpha=0.8"]}
    run_experiment(experiment(plain, timed), tmp_path / "b", executor="serial", progress=False)
    frame = load_results(tmp_path / "b", decision_times=True)
    mine = frame[(frame.study == "timing")]
    assert mine["step_ms"].map(len).eq(8).all()  # z0 decisions, each timed alone
    rows = Rows.from_frame(load_results(tmp_path / "b"), 0.5, tmp_path / "b", {})
    table, _ = compute_table(rows)
    by = table.set_index("policy")["median of"]
    assert by["mean"] == "all decisions (timed one by one)"
