"""A report framed by what ran, the metric registry, paired tables against a study's
baseline, heat maps over full products only, and ``compare --csv/--paired-csv`` (issue 20,
issue 19 item 3).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import touchdown  # noqa: E402
from touchdown.experiments.config import parse_experiment  # noqa: E402
from touchdown.experiments.report import write_report  # noqa: E402
from touchdown.experiments.report.base import Report, Rows, markdown_table  # noqa: E402
from touchdown.experiments.runner import run_experiment  # noqa: E402
from touchdown.metrics import METRICS, hazard_threshold, register_metric  # noqa: E402
from touchdown.params import Params  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"rows": 6, "cols": 6, "z0": 5, "z_upd": 4}
POLICIES = ["mean", "entropic-max:explore", "cvar:explore:alpha=0.25", "oracle-exact"]


def _own(tmp_path: Path, changes: dict | None = None, grids: int | None = None) -> Path:
    data = {
        "name": "own",
        "description": "Both regimes (k = 15, sigma_noise = 5) on 200 grids.",
        "params": SMALL,
        "study": [
            {"name": "main", "seed": 3, "grids": 8, "block": 4, "regimes": [[4, 2], [15, 5]],
             "baseline": "entropic-max:explore", "policies": POLICIES},
        ],
    }  # fmt: skip
    experiment = parse_experiment(data, "own")
    if changes:
        experiment = experiment.with_params(changes)
    if grids:
        experiment = experiment.with_grids(grids)
    run_experiment(experiment, tmp_path, executor="serial", progress=False)
    return tmp_path


def test_the_report_of_a_users_experiment_is_its_own(tmp_path: Path) -> None:
    out = _own(tmp_path)
    text = write_report(out).read_text()
    head = text[: text.index("## Every study and regime")]
    # title and header from the manifest: its name, every parameter off its default, the
    # regimes, sensors, terrain, grids and seed of each study, and the baseline
    assert head.startswith("# Report of the experiment `own`")
    for part in ("rows = 6 (default 30)", "cols = 6 (default 30)", "z0 = 5 (default 30)",
                 "z_upd = 4 (default 20)", "(4, 2), (15, 5)", "| designed ", "| smooth ",
                 "entropic-max:explore"):  # fmt: skip
        assert part in head, part
    assert re.search(r"\|\s+8\s+\|\s+3\s+\|", head)  # 8 grids per regime, seed 3
    assert "theta" not in head and "c_move" not in head  # at their defaults: not listed
    assert "reproduction" not in text and "paper's Table" not in text
    # no paper product, no claims, no "Missing" noise, no NaN cell anywhere
    for absent in ("## (a)", "## (b)", "## (e)", "## (f)", "Missing", "not tested", "nan"):
        assert absent not in text, absent
    for table in (out / "tables").glob("*.md"):
        cells = table.read_text()
        assert not re.search(r"\bnan\b", cells), table.name
    # listed once, at the end: the paper's products, left out as the setup is not the paper's
    assert text.count("## Not in this report") == 1
    assert text.rindex("The paper's products (a)–(h)") > text.index("## Not in this report")
    # per regime a summary and a paired table and figure against the study's baseline
    for name in ("study_main__designed__smooth__k4__s2", "study_main__designed__smooth__k15__s5"):
        summary = pd.read_csv(out / "tables" / f"{name}.csv")
        assert {"hazard_rate", "hazard_rate_lo", "hazard_rate_hi"} <= set(summary.columns)
        versus = pd.read_csv(out / "tables" / f"{name}__vs_baseline.csv")
        assert set(versus["policy"]) == set(POLICIES) - {"entropic-max:explore"}
        assert (versus["wins"] + versus["ties"] + versus["losses"] == 8).all()
        assert {"hazard_rate", "hazard_rate_lo", "ce_hi"} <= set(versus.columns)
        assert (out / "figures" / f"{name}__vs_baseline.png").stat().st_size > 5_000
        md = (out / "tables" / f"{name}__vs_baseline.md").read_text()
        assert re.search(r"\|\s+8\s+\|", md) and "8.000" not in md  # integers as integers
    assert "baseline Max σ expl" in text
    # report --baseline replaces the study's baseline where it ran
    text = write_report(out, baseline="mean").read_text()
    assert "baseline Mean" in text and "Against Mean (`mean`)" in text


def test_the_header_says_what_the_command_line_changed(tmp_path: Path) -> None:
    out = _own(tmp_path, changes={"k": 4.0}, grids=3)
    manifest = json.loads((out / "experiment.json").read_text())
    assert manifest["changed"] == ["k", "grids"]
    text = write_report(out).read_text()
    # the file's description no longer says what ran: it is left out, and the header is
    # generated from what did run
    assert "200 grids" not in text and "k = 15" not in text
    assert "the command line changed `k`, `grids`" in text
    assert "(4, 2), (4, 5)" in text and re.search(r"\|\s+3\s+\|\s+3\s+\|", text)


def test_the_papers_setup_keeps_its_products_and_lists_what_is_absent(tmp_path: Path) -> None:
    data = {"name": "quickish", "study": [
        {"name": "primary", "grids": 3, "block": 3, "k": [15], "sigma_noise": [5.0],
         "policies": ["heuristics", "oracle-exact"]}]}  # fmt: skip
    run_experiment(parse_experiment(data, "q"), tmp_path, executor="serial", progress=False)
    text = write_report(tmp_path).read_text()
    assert text.startswith("# touchdown reproduction report: `quickish`")
    assert "the model's defaults (docs/model.md), the paper's setup" in text
    assert "## (a) Primary results" in text and "## (f) Claims" in text
    assert "Missing" not in text and "not tested:" not in text
    closing = text[text.index("## Not in this report") :]
    for section in ("(d) CVaR α sweep", "(e) Heat maps", "of the paper's claims"):
        assert section in closing, section
        assert text.count(section) == 1, section
    primary = pd.read_csv(tmp_path / "tables" / "primary.csv")
    assert "hazard_rate" in primary and (primary["hazard_rate"].between(0, 1)).all()


def _regime_rows(regimes: list[tuple[float, float]], drop: tuple | None = None) -> Rows:
    frames = []
    for k, sigma in regimes:
        params = Params(**SMALL, k=k, sigma_noise=sigma)
        frames.append(touchdown.compare(POLICIES, grids=3, params=params).rows)
    frame = pd.concat(frames, ignore_index=True)
    if drop is not None:  # one policy did not run in one regime
        policy, k, sigma = drop
        gone = (frame["policy"] == policy) & (frame["k"] == k) & (frame["sigma_noise"] == sigma)
        frame = frame[~gone]
    return Rows.from_frame(frame, 0.5)


def test_heat_maps_only_over_full_products_and_hatch_what_did_not_run(tmp_path: Path) -> None:
    from touchdown.experiments.report import heatmap

    report = Report(tmp_path, 0.5)
    heatmap.heatmap_product(report, _regime_rows([(4.0, 2.0), (15.0, 5.0)]))
    assert not report.sections and "not a full k × σ_noise product" in report.omitted[0][1]
    assert not (tmp_path / "figures").exists()

    full = [(k, s) for k in (4.0, 15.0) for s in (2.0, 5.0)]
    rows = _regime_rows(full, drop=("cvar:explore:alpha=0.25", 4.0, 2.0))
    report = Report(tmp_path, 0.5)
    heatmap.heatmap_product(report, rows)
    assert (tmp_path / "figures" / "heatmap_gain.png").is_file()
    assert "nan" not in report.sections[0]
    # a panel: the cell that did not run is hatched grey, never given a colour or a number
    fig, ax = plt.subplots()
    data = np.array([[0.5, np.nan], [1.0, 2.0]])
    image = heatmap.draw_map(ax, data, "RdBu", -2.0, 2.0, "+.2f")
    hatched = [p for p in ax.patches if p.get_hatch() == "///"]
    assert len(hatched) == 1 and hatched[0].get_xy() == (0.5, -0.5)
    assert sorted(t.get_text() for t in ax.texts) == ["+0.50", "+1.00", "+2.00"]
    assert np.ma.is_masked(image.get_array()[0, 1])
    plt.close(fig)


def test_metrics_are_a_registry_a_user_metric_joins(tmp_path: Path) -> None:
    assert list(METRICS)[:4] == ["mean", "p1", "ce", "hazard-rate"]
    v = np.array([-12.0, -10.0, -3.0, 0.0, 4.0, 9.0])
    s = touchdown.summarize(v, 0.5, tau=-10.0)
    assert s.hazard_rate == pytest.approx(2 / 6) and s.hazard_rate_lo <= s.hazard_rate_hi
    assert touchdown.summarize(v, 0.5).hazard_rate == pytest.approx(4 / 6)  # τ = 0 default
    assert hazard_threshold(["smooth"]) == 0.0 and hazard_threshold(["lunar"]) == -10.0
    assert hazard_threshold(["lunar(rock_abundance=0.05)"]) == -10.0
    with pytest.raises(ValueError, match="different hazard thresholds"):
        hazard_threshold(["smooth", "lunar"])

    rows = touchdown.compare(POLICIES, grids=6, params=Params(**SMALL)).rows

    @register_metric("td-test-p10", label="P10")
    def p10(values, *, beta, tau):
        return np.percentile(values, 10, axis=-1)

    try:
        table = touchdown.summarize(rows)
        for policy, group in rows.groupby("policy"):
            row = table.set_index("policy").loc[policy]
            assert row["td_test_p10"] == pytest.approx(np.percentile(group["landing_value"], 10))
            assert row["td_test_p10_lo"] <= row["td_test_p10"] <= row["td_test_p10_hi"]
            assert row["hazard_rate"] == pytest.approx((group["landing_value"] <= 0).mean())
        versus = touchdown.paired_table(rows, "mean", n_boot=200)
        assert {"td_test_p10", "td_test_p10_lo", "hazard_rate"} <= set(versus.columns)
        assert "ΔP10" in touchdown.results.format_paired(versus)
        # metrics= picks some, in registry order
        some = touchdown.summarize(rows, metrics=["hazard-rate", "mean"])
        assert [c for c in some.columns if c.endswith("_lo")] == ["mean_lo", "hazard_rate_lo"]
        with pytest.raises(touchdown.TouchdownError, match="unknown metric 'p99'"):
            touchdown.summarize(rows, metrics=["p99"])
    finally:
        METRICS.pop("td-test-p10")
    assert "td_test_p10" not in touchdown.summarize(rows)


def test_compare_writes_the_summary_and_the_paired_table(tmp_path: Path, capsys) -> None:
    from touchdown.cli import main

    summary, paired = tmp_path / "summary.csv", tmp_path / "paired.csv"
    argv = ["compare", "--policies", "mean,entropic-max:explore", "--grids", "5", "--rows", "6",
            "--cols", "6", "--z0", "5", "--z-upd", "4", "--baseline", "mean", "--csv",
            str(summary), "--paired-csv", str(paired)]  # fmt: skip
    assert main(argv) == 0
    assert "hazard rate [95% CI]" in capsys.readouterr().out
    s, p = pd.read_csv(summary), pd.read_csv(paired)
    assert list(s["policy"]) == ["mean", "entropic-max:explore"] and "hazard_rate" in s
    assert list(p["policy"]) == ["entropic-max:explore"] and p["baseline"].item() == "mean"
    assert {"wins", "ties", "losses", "ce_lo", "hazard_rate_hi"} <= set(p.columns)
    assert p["grids"].item() == 5
    # a paired table needs a baseline: refused before anything runs
    assert main([*argv[:-6], "--paired-csv", str(tmp_path / "x.csv")]) == 2
    assert "--paired-csv needs --baseline" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_a_study_baseline_must_be_one_of_its_policies() -> None:
    data = {"name": "x", "study": [{"name": "s", "policies": ["mean", "cvar:alpha=0.25"],
                                    "baseline": "cvar:alpha=0.250"}]}  # fmt: skip
    assert parse_experiment(data, "x").studies[0].baseline == "cvar:alpha=0.25"
    data["study"][0]["baseline"] = "evar"
    with pytest.raises(touchdown.TouchdownError, match="baseline 'evar' is not among"):
        parse_experiment(data, "x")


def test_tables_print_integers_as_integers() -> None:
    frame = pd.DataFrame([{"terrains": 100, "std": 2.5, "empty": np.nan}])
    text = markdown_table(frame)
    assert re.search(r"\|\s+100\s+\|", text)
    assert "100.000" not in text and "2.500" in text and "nan" not in text


def test_the_primary_figure_names_only_the_kinds_it_draws(tmp_path: Path, monkeypatch) -> None:
    from matplotlib.figure import Figure

    from touchdown.plots import primary_figure
    from touchdown.sweep import summary_table

    seen: list[list[str]] = []
    legend = Figure.legend

    def record(self, handles, labels, **kwargs):
        seen.append(list(labels))
        return legend(self, handles, labels, **kwargs)

    monkeypatch.setattr(Figure, "legend", record)
    rows = touchdown.compare(["mean", "cvar", "oracle-exact"], grids=3, params=Params(**SMALL))
    table = summary_table(rows.rows, 0.5)
    primary_figure(table, tmp_path / "p.png", "t")
    assert seen[-1] == ["closed-form heuristic", "high-information reference",
                        "Mean (greedy) baseline"]  # fmt: skip


def test_readme_claims_summary_is_generated_from_the_claims_tables(tmp_path: Path) -> None:
    from touchdown.experiments.report.readme import (
        CLAIMS_END,
        CLAIMS_START,
        LARGE_END,
        LARGE_START,
        claims_block,
        headline_block,
        readme_block,
        update_readme,
    )

    results, large = ROOT / "docs" / "results", ROOT / "docs" / "results-large"
    readme = ROOT / "README.md"
    assert readme_block(readme, CLAIMS_START, CLAIMS_END) == claims_block(results)
    assert readme_block(readme, LARGE_START, LARGE_END) == claims_block(large)
    # the block states every claim of the table with its verdict
    claims = pd.read_csv(results / "tables" / "claims.csv")
    block = claims_block(results)
    for claim, verdict in zip(claims["claim"], claims["verdict"], strict=True):
        line = next(x for x in block.splitlines() if claim.rstrip(".") in x)
        assert line.startswith(f"- **{verdict}**")
    # a report rewrites the headline and the claims summary together; a paper-large run
    # rewrites its own block and leaves the headline alone
    copy = tmp_path / "README.md"
    stale = readme.read_text().replace("7 hold,", "8 hold,").replace("9 hold,", "1 hold,")
    copy.write_text(stale)
    assert update_readme(copy, results)
    assert readme_block(copy, CLAIMS_START, CLAIMS_END) == claims_block(results)
    assert readme_block(copy, LARGE_START, LARGE_END) != claims_block(large)
    assert update_readme(copy, large)
    assert readme_block(copy) == headline_block(results)
    assert copy.read_text() == readme.read_text()


def test_readme_paragraph_past_the_paper_is_generated_from_the_committed_tables(
    tmp_path: Path,
) -> None:
    """The README's paragraph on products (g) and (h) is the generated block; it quotes the
    leak row and the headline tables, and its wording follows them.
    """
    from touchdown.experiments.report.readme import headline_block, readme_block, update_readme
    from touchdown.experiments.report.readme_past import PAST_END, PAST_START, past_block

    results = ROOT / "docs" / "results"
    block = past_block(results)
    assert readme_block(ROOT / "README.md", PAST_START, PAST_END) == block
    leak = pd.read_csv(results / "tables" / "sensing_leak.csv")
    row = leak[(leak["k"] == 15) & (leak["sigma_noise"] == 5)].iloc[0]
    assert f"reaches CE {row['decode CE']:.2f} at (15, 5)" in block
    gaussian = pd.read_csv(results / "tables" / "primary_gaussian.csv").set_index("policy")
    assert f"{gaussian.loc['mcts-belief', 'ce']:.2f} gaussian" in block
    # built tables: mcts-belief above Mean under one sensor is "not below", no lunar table
    tables = tmp_path / "out" / "tables"
    tables.mkdir(parents=True)
    for name in ("primary", "primary_gaussian"):
        frame = pd.read_csv(results / "tables" / f"{name}.csv")
        frame.loc[frame["policy"] == "mcts-belief", "ce"] = 99.0 if name == "primary" else 1.0
        frame.to_csv(tables / f"{name}.csv", index=False)
    leak.to_csv(tables / "sensing_leak.csv", index=False)
    built = past_block(tmp_path / "out")
    assert "lands not below greedy Mean" in built and "CE 99.00 designed" in built
    assert "lunar" not in built
    readme = tmp_path / "README.md"  # a report rewrites the paragraph with the headline
    headline = headline_block(tmp_path / "out")
    readme.write_text(f"{headline}\n\n{PAST_START}\nstale\n{PAST_END}\n")
    assert update_readme(readme, tmp_path / "out")
    assert readme.read_text() == f"{headline}\n\n{built}\n"
