"""The report of any experiment, the results API and the README headline (model §8; issue 9,
issue 11).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import touchdown
from touchdown.experiments.config import load_experiment, parse_experiment
from touchdown.experiments.report import paper_tables, write_report
from touchdown.experiments.report.readme import headline_block, readme_block, update_readme
from touchdown.experiments.runner import run_experiment
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.results import load_results
from touchdown.sweep import episode_rows

ROOT = Path(__file__).resolve().parents[1]
TINY = {"rows": 12, "cols": 12, "z0": 10, "z_upd": 7}


def _run(tmp_path: Path, study: dict, products: list[str] | None = None) -> Path:
    data: dict = {"name": "mine", "params": TINY, "study": [study]}
    if products:
        data["products"] = products
    run_experiment(parse_experiment(data, "mine"), tmp_path, executor="serial", progress=False)
    return tmp_path


def test_load_results_round_trips_the_rows_of_a_run(tmp_path: Path) -> None:
    study = {"name": "s", "seed": 4, "grids": 5, "block": 2, "k": [4], "sigma_noise": [2.0],
             "policies": ["mean", "cvar:explore:alpha=0.25",
                          "mcts-mean:iterations=20"]}  # fmt: skip
    rows = load_results(_run(tmp_path, study), decision_times=True)
    direct = pd.DataFrame(
        episode_rows(
            Params(**TINY, k=4, sigma_noise=2.0),
            [PolicySpec.parse(p) for p in study["policies"]],
            4,
            range(5),
        )
    )
    assert len(rows) == len(direct) == 15
    key = ["grid", "policy"]
    got = rows.sort_values(key).reset_index(drop=True)
    want = direct.sort_values(key).reset_index(drop=True)
    for column in ("landing_value", "oracle_value", "lateral_moves", "landing_i", "landing_j"):
        assert (got[column].to_numpy() == want[column].to_numpy()).all(), column
    assert (got["seed"] == 4).all() and (got["sensor"] == "designed").all()
    # Episodes run decision by decision store every decision's time (z0 of them, their mean
    # the row's mean); the batched engine times blocks, so its rows have none.
    for policy, times, mean in zip(got["policy"], got["step_ms"], got["step_ms_mean"], strict=True):
        if policy.startswith("mcts"):
            assert len(times) == TINY["z0"] and np.isclose(np.mean(times), mean, rtol=1e-4)
        else:
            assert times is None
    # Without decision_times the list column is left out; every column is documented.
    slim = load_results(tmp_path)
    assert "step_ms" not in slim
    documented = set(re.findall(r"^``(\w+)``", touchdown.results.__doc__ or "", re.M))
    assert set(rows.columns) <= documented | {"cover_n_b", "cover_hit_b"}


def test_report_of_two_regimes_without_the_headline(tmp_path: Path) -> None:
    study = {"name": "own", "seed": 0, "grids": 6, "block": 3, "k": [4, 15], "sigma_noise": [2.0],
             "policies": ["mean", "evar", "entropic-max:explore"]}  # fmt: skip
    out = _run(tmp_path, study)
    text = write_report(out, baseline="mean").read_text()
    for k in ("4", "15"):
        name = f"study_own__designed__smooth__k{k}__s2"
        assert f"#### k = {k}, σ_noise = 2, sensor `designed`" in text
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000
        table = pd.read_csv(out / "tables" / f"{name}.csv")
        assert set(table["policy"]) == {"mean", "evar", "entropic-max:explore"}
        assert {"mean_lo", "p1_hi", "ce_lo"} <= set(table.columns)
        versus = pd.read_csv(out / "tables" / f"{name}__vs_baseline.csv")
        assert set(versus["policy"]) == {"evar", "entropic-max:explore"}
        assert (versus["wins"] + versus["ties"] + versus["losses"] == 6).all()
    # Not the paper's setup (12x12): no paper product, no claim, and no "Missing" line.
    assert not (out / "tables" / "claims.csv").exists() and "## (a)" not in text
    assert "Missing" not in text and "not tested" not in text


def test_report_refuses_an_unknown_baseline(tmp_path: Path) -> None:
    study = {"name": "s", "seed": 0, "grids": 2, "block": 2, "k": [4], "sigma_noise": [2.0],
             "policies": ["mean"]}  # fmt: skip
    from touchdown.cli import main

    out = _run(tmp_path, study)
    assert main(["report", str(out), "--baseline", "cvar"]) == 2
    assert not (out / "REPORT.md").exists()


def test_compare_api_pairs_on_grids() -> None:
    result = touchdown.compare(
        ["mean", "entropic-max:explore"],
        grids=12,
        params=Params(**TINY, k=15, sigma_noise=5.0),
        baseline="mean",
        n_boot=200,
    )
    assert list(result.summary["policy"]) == ["mean", "entropic-max:explore"]
    row = result.paired.iloc[0]
    wide = result.rows.pivot(index="grid", columns="policy", values="landing_value")
    diff = wide["entropic-max:explore"] - wide["mean"]
    assert row["grids"] == 12 and row["mean"] == pytest.approx(diff.mean())
    assert (row["wins"], row["ties"], row["losses"]) == (
        int((diff > 1e-9).sum()),
        int((diff.abs() <= 1e-9).sum()),
        int((diff < -1e-9).sum()),
    )
    assert row["mean_lo"] <= row["mean"] <= row["mean_hi"]
    table = touchdown.summarize(result.rows, beta=0.5)
    assert table["n"].tolist() == [12, 12]
    assert isinstance(touchdown.summarize(np.arange(5.0), 0.5), touchdown.Summary)
    # one policy twice (its rows would pool as one) or one grid twice is refused
    with pytest.raises(touchdown.TouchdownError, match="'cvar:alpha=0.8' is listed twice"):
        touchdown.compare(["cvar:alpha=0.8", "cvar:alpha=0.80"], grids=2)
    with pytest.raises(touchdown.TouchdownError, match="a grid is listed twice"):
        touchdown.compare(["mean"], grids=[0, 1, 0])
    # ... and so is a default spelt out: the same settings once the omitted ones are filled
    for twice in (["cvar", "cvar:alpha=0.8"], ["mcts-blackbox", "mcts-blackbox:iterations=700"]):
        with pytest.raises(touchdown.TouchdownError, match=f"'{twice[1]}' is listed twice"):
            touchdown.compare(twice, grids=1)
    tiny = Params(**TINY, alpha=0.25)  # under another problem alpha they are two policies
    assert len(touchdown.compare(["cvar", "cvar:alpha=0.8"], grids=1, params=tiny).summary) == 2


def test_format_paired_names_the_regime_of_each_row() -> None:
    from touchdown.results import format_paired, paired_table

    runs = [
        touchdown.compare(["mean", "cvar:alpha=0.8"], grids=4, params=Params(**TINY, k=k))
        for k in (4.0, 15.0)
    ]
    text = format_paired(paired_table(pd.concat([r.rows for r in runs]), "mean", n_boot=50))
    head, _, *lines = text.splitlines()
    assert head.split()[:2] == ["k", "policy"]
    assert [line.split()[:3] for line in lines] == [["4", "CVaR", "0.80"], ["15", "CVaR", "0.80"]]
    single = format_paired(paired_table(runs[0].rows, "mean", n_boot=50))
    assert single.split()[0] == "policy"  # one regime: no regime column


def test_summarize_counts_an_episode_once_and_keeps_regimes_apart(tmp_path: Path) -> None:
    data = {
        "name": "mine",
        "params": TINY,
        "study": [
            {"name": "a", "grids": 6, "k": [4, 15], "sigma_noise": [2.0],
             "policies": ["mean", "cvar:alpha=0.8"]},
            {"name": "b", "grids": 3, "k": [15], "sigma_noise": [2.0], "policies": ["mean"]},
        ],
    }  # fmt: skip
    run_experiment(parse_experiment(data, "mine"), tmp_path, executor="serial", progress=False)
    rows = load_results(tmp_path)
    assert len(rows) == 6 * 2 * 2 + 3  # study b's 3 episodes are stored twice
    table = touchdown.summarize(rows)  # by the regime column that varies, then policy
    assert list(table.columns[:2]) == ["k", "policy"] and len(table) == 4
    own = rows[rows["study"] == "a"]
    for row in table.itertuples():
        values = own[(own["k"] == row.k) & (own["policy"] == row.policy)]["landing_value"]
        assert row.n == 6 and row.mean == pytest.approx(values.mean())
    # told the studies apart, each study's episodes are its own
    by_study = touchdown.summarize(rows, by=["study", "k", "policy"])
    assert by_study["n"].tolist() == [6, 6, 6, 6, 3]


def test_summarize_keeps_apart_what_the_rows_do_not_name() -> None:
    runs = [
        touchdown.compare(["mean"], grids=5, params=Params(**TINY, sigma_noise=s)).rows
        for s in (1.0, 2.0)
    ]
    # rows without a terrain column (concatenated by hand) are the default terrain
    bare = pd.concat([r.drop(columns=["terrain"]) for r in runs], ignore_index=True)
    assert touchdown.summarize(bare)["n"].tolist() == [5, 5]
    # the same worlds under a parameter the rows do not record (α): refused, not merged
    one, other = (
        touchdown.compare(["cvar"], grids=40, params=Params(**TINY, alpha=a)).rows
        for a in (0.8, 0.3)
    )
    same = one["landing_value"].to_numpy() == other["landing_value"].to_numpy()
    assert same.any() and not same.all()  # merging the equal ones would count the rest twice
    with pytest.raises(touchdown.TouchdownError, match="two different episodes of policy 'cvar'"):
        touchdown.summarize(pd.concat([one, other]))
    told = touchdown.summarize(pd.concat([one.assign(study="a"), other.assign(study="b")]),
                               by=["study", "policy"])  # fmt: skip
    assert told["n"].tolist() == [40, 40]
    # tuning rows are not pooled with evaluation rows
    tuning = runs[0].assign(role="tuning", seed=1)
    table = touchdown.summarize(pd.concat([runs[0], tuning]))
    assert table["role"].tolist() == ["eval", "tuning"] and table["n"].tolist() == [5, 5]


def test_a_users_policy_is_told_apart_by_its_key_alone() -> None:
    from touchdown.policies import POLICY_BUILDERS, distinct_policies

    touchdown.register_policy("td-test-mine", lambda spec, params, terrain: None)
    try:
        # its own default iterations are not touchdown's 700: the two are two policies
        distinct_policies(
            [PolicySpec.parse(p) for p in ("td-test-mine", "td-test-mine:iterations=700")]
        )
        with pytest.raises(touchdown.TouchdownError, match="listed twice"):
            distinct_policies([PolicySpec.parse("td-test-mine")] * 2)
    finally:
        POLICY_BUILDERS.pop("td-test-mine", None)


@pytest.mark.slow
def test_paper_large_tiny_end_to_end(tmp_path: Path) -> None:
    """``paper-large`` scaled down to 2 heuristic grids and 1 MCTS grid, run and reported."""
    from touchdown.cli import main

    large = load_experiment("paper-large")
    by_name = {s.name: s for s in large.studies}
    assert by_name["heuristics"].grids == 20_000 and by_name["mcts"].grids == 1000
    assert by_name["beta-sweep"].grids == 20_000 and by_name["alpha-sweep"].grids == 20_000
    out = tmp_path / "large"
    argv = ["reproduce", "--preset", "paper-large", "--grid-scale", "0.0001", "--z0", "8",
            "--z-upd", "6", "--rows", "10", "--cols", "10", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    rows = load_results(out)
    grids = rows.groupby("study")["grid"].nunique()
    assert grids["heuristics"] == 2 and grids["mcts"] == 1
    text = (out / "REPORT.md").read_text()
    for heading in ("## (a)", "## (b)", "## (c)", "## (d)", "## (e)", "## (f)", "## (g)",
                    "## Entropic β sweep", "## Every study and regime"):  # fmt: skip
        assert heading in text
    claims = pd.read_csv(out / "tables" / "claims.csv")
    beta_claim = claims[claims["claim"].str.startswith("Entropic tail selection")]
    assert not beta_claim["verdict"].iloc[0].startswith("not tested")
    assert (out / "tables" / "beta_spread.csv").is_file()


def test_readme_headline_is_generated_from_the_committed_results() -> None:
    assert readme_block(ROOT / "README.md") == headline_block(ROOT / "docs" / "results")


def test_readme_deployable_block_is_generated_from_the_committed_results(tmp_path: Path) -> None:
    from touchdown.experiments.report.readme import (
        DEPLOYABLE_END,
        DEPLOYABLE_START,
        deployable_block,
    )

    results = ROOT / "docs" / "results"  # the paper preset includes product (i)
    block = deployable_block(results)
    assert readme_block(ROOT / "README.md", DEPLOYABLE_START, DEPLOYABLE_END) == block
    assert "(best deployable planner on these grids)" in block and "Deployable bound" in block
    # the sentence under the table quotes the paired table: the tightest bound's room above
    # the best heuristic and the share of it the best planner closes
    paired = pd.read_csv(results / "tables" / "deployable_smooth_gaussian_15p0_5p0_paired.csv")
    room = paired.set_index("label").loc["Deployable bound (L = 3)"]
    assert f"the bound lies {room['ce']:+.2f} [{room['ce_lo']:+.2f}, {room['ce_hi']:+.2f}]" in block
    readme = tmp_path / "README.md"  # one report rewrites the headline and product (i)'s block
    headline = headline_block(results)
    readme.write_text(f"{headline}\n\n{DEPLOYABLE_START}\n{DEPLOYABLE_END}\n")
    assert update_readme(readme, results)
    assert readme.read_text() == f"{headline}\n\n{block}\n"


def test_update_readme_rewrites_only_the_block(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    block = headline_block(ROOT / "docs" / "results")
    stale = block.replace("| Mean |", "| Mean | 0 |", 1)
    readme.write_text(f"before\n\n{stale}\n\nafter\n")
    assert update_readme(readme, ROOT / "docs" / "results")
    assert readme.read_text() == f"before\n\n{block}\n\nafter\n"
    assert not update_readme(readme, ROOT / "docs" / "results")


def test_the_papers_tables_are_read_from_its_latex() -> None:
    gap = paper_tables.gap().set_index(["k", "sigma_noise"])
    assert len(gap) == 9
    assert gap.loc[(15.0, 5.0), "Oracle P1"] == 9.10
    assert gap.loc[(0.0, 5.0), "Blackbox P1"] == -0.317
    assert gap.loc[(4.0, 2.0), "paper best"] == "cvar:explore:alpha=0.25"
    compute = paper_tables.compute_time().set_index("policy")
    assert compute.loc["mcts-mean", "paper mean ms"] == 30.69
    assert compute.loc["entropic-max", "paper median ms"] == 0.48
    assert len(compute) == 9


def test_sensing_product_under_both_sensors(tmp_path: Path) -> None:
    data = {
        "name": "sensing",
        "params": TINY,
        "study": [
            {"name": "sensing", "seed": 0, "grids": 6, "block": 3, "k": [15], "sigma_noise": [5.0],
             "sensors": ["designed", "gaussian"], "calibration": True,
             "policies": ["mean", "entropic-max:explore", "mcts-belief:iterations=20",
                          "mcts-blackbox:iterations=20", "oracle-exact"]},
            {"name": "leak", "seed": 0, "grids": 6, "block": 3, "k": [15], "sigma_noise": [5.0],
             "policies": ["decode", "mean", "mcts-blackbox:iterations=20"]},
        ],
    }  # fmt: skip
    data["products"] = ["a", "b", "c", "d", "e", "f", "g", "studies"]  # not the paper's setup
    run_experiment(parse_experiment(data, "s"), tmp_path, executor="serial", progress=False)
    text = write_report(tmp_path).read_text()
    assert "## (g) Sensing" in text and "Missing: no rows under" not in text
    # asked for, the paper's products come under a heading that says they compare with it
    assert text.index("## Compared with the paper") < text.index("### (a) Primary results")
    tables = tmp_path / "tables"
    primary = pd.read_csv(tables / "primary_gaussian.csv")
    rows = load_results(tmp_path)
    gauss = rows[(rows["sensor"] == "gaussian") & (rows["policy"] == "mean")]
    assert np.isclose(
        primary.set_index("policy").loc["mean", "mean"], gauss["landing_value"].mean()
    )
    gap = pd.read_csv(tables / "sensing_gap.csv")
    assert set(gap["sensor"]) == {"designed", "gaussian"}
    assert (gap["Exact CE"] >= 0).all()
    # the searches are found by name whatever their settings (mcts-belief:iterations=20)
    assert gap["MCTS belief CE"].notna().all()
    assert "### (g) Primary results" in (tmp_path / "REPORT.md").read_text()
    leak = pd.read_csv(tables / "sensing_leak.csv")
    assert len(leak) == 1 and leak["decode CE"].notna().all()
    calibration = pd.read_csv(tables / "sensing_calibration.csv")
    assert set(calibration["sensor"]) == {"designed", "gaussian"}
    assert ((calibration["coverage"] >= 0) & (calibration["coverage"] <= 1)).all()
    # (f) shows the claims tested here, (g) re-tests those; the others (all, on 6 grids of
    # these policies) are listed once, at the end
    assert not (tables / "claims.csv").exists() and not (tables / "claims_gaussian.csv").exists()
    assert text.count("claims_not_tested.csv") == 1
    assert len(pd.read_csv(tables / "claims_not_tested.csv")) > 10


def test_cli_compare_and_report_with_a_baseline(tmp_path: Path, capsys) -> None:
    from touchdown.cli import main

    argv = ["compare", "--policies", "mean,entropic-max:explore", "--grids", "8", "--rows", "12",
            "--cols", "12", "--z0", "10", "--z-upd", "7", "--baseline", "mean"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "paired against Mean" in out
    line = [x for x in out.splitlines() if x.startswith("Max σ expl") and "/" in x][-1]
    wins, ties, losses = (int(n) for n in line.split()[3].split("/"))
    assert wins + ties + losses == 8
    assert main([*argv[:-1], "cvar"]) == 2  # a baseline that is not among the policies
    readme = tmp_path / "README.md"
    readme.write_text(f"x\n{headline_block(ROOT / 'docs' / 'results')}\n")
    study = {"name": "s", "seed": 0, "grids": 2, "block": 2, "k": [15], "sigma_noise": [5.0],
             "policies": ["mean", "oracle-exact"]}  # fmt: skip
    out_dir = _run(tmp_path / "run", study, products=["a", "studies"])
    assert main(["report", str(out_dir), "--readme", str(readme), "--baseline", "mean"]) == 0
    assert "over 2 grids" in readme_block(readme) and "| Mean |" in readme_block(readme)


def test_compute_time_median_is_over_all_decisions(tmp_path: Path) -> None:
    study = {"name": "t", "seed": 0, "grids": 4, "block": 2, "k": [15], "sigma_noise": [5.0],
             "policies": ["mean", "mcts-mean:iterations=30"]}  # fmt: skip
    out = _run(tmp_path, study, products=["b"])
    write_report(out)
    table = pd.read_csv(out / "tables" / "compute_time.csv").set_index("policy")
    rows = load_results(out, decision_times=True)
    mcts = rows[rows["policy"] == "mcts-mean:iterations=30"]
    every = np.concatenate([np.asarray(v) for v in mcts["step_ms"]])
    assert len(every) == 4 * TINY["z0"]
    assert table.loc["mcts-mean:iterations=30", "median_ms"] == pytest.approx(np.median(every))
    assert table.loc["mcts-mean:iterations=30", "median of"] == "all decisions (timed one by one)"
    assert table.loc["mean", "median of"] == "batched block time per decision, looks included"


def test_report_without_the_per_study_section(tmp_path: Path, capsys) -> None:
    from touchdown.cli import main

    out = _run(tmp_path, {"name": "s", "grids": 3, "block": 3, "regimes": [[4, 2]],
                          "policies": ["mean", "cvar"]}, products=["a", "studies"])  # fmt: skip
    assert main(["report", str(out), "--no-studies"]) == 0
    text = (out / "REPORT.md").read_text()
    assert "## Every study and regime" not in text
    # (a) at (15, 5) has no rows here: left out, and listed once at the end
    assert "## (a)" not in text and text.count("(a) Primary results") == 1
    assert text.index("## Not in this report") < text.index("- (a) Primary results")
    assert not list((out / "tables").glob("study_*"))
    assert main(["report", str(out)]) == 0
    assert "## Every study and regime" in (out / "REPORT.md").read_text()
