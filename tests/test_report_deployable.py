"""Product (i) (model §12): the best heuristic chosen on tuning rows, the bound, the claims."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from touchdown.errors import TouchdownError
from touchdown.experiments.report.deployable import best_heuristic


def test_best_heuristic_is_chosen_on_the_rows_it_is_given_and_never_a_planner():
    rng = np.random.default_rng(0)
    rows = []
    for policy, shift in (("mean", 0.0), ("entropic-max:explore", 1.0), ("anticipate", 5.0)):
        for g, v in enumerate(rng.normal(10 + shift, 1, 200)):
            rows.append({"policy": policy, "grid": g, "landing_value": v})
    frame = pd.DataFrame(rows)
    assert best_heuristic(frame, 0.5) == "entropic-max:explore"  # anticipate is no heuristic
    assert best_heuristic(frame[frame["policy"] == "anticipate"], 0.5) is None


@pytest.mark.parametrize(
    "policy",
    ["anticipate", "lookahead:depth=2", "pomcpow", "learned:path=a.zip", "searched", "decode",
     "mcts-belief", "oracle-exact"],
)  # fmt: skip
def test_planners_learned_baselines_and_references_are_no_closed_form_heuristic(policy):
    from touchdown.experiments.report.base import is_heuristic

    assert not is_heuristic(policy)
    assert is_heuristic("cvar:explore:alpha=0.25") and is_heuristic("entropic-max")


def test_sensing_tables_name_the_best_heuristic_not_a_planner_that_beat_it():
    """The sensing product's "best heuristic" is a closed-form one even where ``anticipate``
    (run in the same regime by product (i)) scored higher.
    """
    from touchdown.experiments.report.sensing import best_heuristic as sensing_best

    rng = np.random.default_rng(1)
    rows = [
        {"policy": policy, "grid": g, "seed": 0, "landing_value": v}
        for policy, shift in (("mean", 0.0), ("cvar:explore:alpha=0.25", 1.0), ("anticipate", 3))
        for g, v in enumerate(rng.normal(10 + shift, 1, 100))
    ]
    assert sensing_best(pd.DataFrame(rows), 0.5) == "cvar:explore:alpha=0.25"


def test_report_of_a_deployable_study_has_product_i_only(tmp_path):
    from touchdown.experiments.config import parse_experiment
    from touchdown.experiments.report import write_report
    from touchdown.experiments.runner import run_experiment

    common = {"grids": 6, "block": 6, "k": [15], "sigma_noise": [3.0, 5.0]}
    exp = parse_experiment(
        {
            "name": "dep",
            "products": ["i"],
            "params": {"rows": 8, "cols": 8, "z0": 8, "z_upd": 6, "sensor": "gaussian"},
            "study": [
                {
                    "name": "tune",
                    "role": "tuning",
                    "seed": 1,
                    **common,
                    "policies": ["mean", "entropic-cell"],
                },
                {
                    "name": "eval",
                    **common,
                    "policies": ["anticipate:samples=4", "mean", "entropic-cell", "oracle-exact"],
                },
            ],  # fmt: skip
        },
        "test",
    )
    run_experiment(exp, tmp_path, executor="serial", progress=False)
    text = write_report(tmp_path).read_text()
    assert "## (i) Deployable planners" in text
    assert "## (a)" not in text and "Every study and regime" not in text
    assert "Deployable bound" in text
    assert "Anticipate m=4 beats the best heuristic on CE" in text
    table = pd.read_csv(tmp_path / "tables" / "deployable_smooth_gaussian_15p0_3p0.csv")
    bound = table[table["policy"] == "deployable-bound"]
    oracle = table[table["policy"] == "oracle-exact"]
    assert len(bound) == 1 and bound["n"].item() == 6
    assert np.isnan(bound["mean"].item())  # it bounds the CE, not the mean
    assert bound["ce"].item() <= oracle["ce"].item() + 1e-9  # the relaxation reads less
    assert (tmp_path / "tables" / "deployable_smooth_gaussian_15p0_3p0_base.csv").is_file()
    assert "deployable-bound:keep=3" not in set(table["policy"])  # L = 3 at (15, 5) only
    at_headline = pd.read_csv(tmp_path / "tables" / "deployable_smooth_gaussian_15p0_5p0.csv")
    both = at_headline.set_index("policy").loc[["deployable-bound", "deployable-bound:keep=3"]]
    assert list(both["label"]) == ["Deployable bound (L = 2)", "Deployable bound (L = 3)"]
    assert (both["n"] == 6).all() and both["ce"].notna().all()
    # the bound's values are cached in OUT: a second report reads them, computing nothing
    cached = {p: p.stat().st_mtime_ns for p in (tmp_path / "cache" / "bound").glob("*.npy")}
    assert len(cached) == 3  # L = 2 at σ = 3 and 5, L = 3 at σ = 5: one chunk each
    write_report(tmp_path)
    assert {p: p.stat().st_mtime_ns for p in cached} == cached


def test_unknown_product_is_one_line(tmp_path):
    from touchdown.experiments.config import parse_experiment
    from touchdown.experiments.report import write_report
    from touchdown.experiments.runner import run_experiment

    exp = parse_experiment(
        {
            "name": "x",
            "products": ["z"],
            "params": {"rows": 5, "cols": 5, "z0": 4, "z_upd": 3},
            "study": [{"name": "s", "grids": 2, "block": 2, "policies": ["mean"]}],
        },
        "test",
    )
    run_experiment(exp, tmp_path, executor="serial", progress=False)
    with pytest.raises(TouchdownError, match="unknown report product 'z'"):
        write_report(tmp_path)
    with pytest.raises(TouchdownError, match="products must be a list"):
        parse_experiment(
            {"name": "y", "products": "i", "study": [{"name": "s", "policies": ["mean"]}]}, "t"
        )
