"""Studies under several sensor models (model §10): rows, shards, calibration, resume."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from touchdown import TouchdownError
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import load_episodes, run_experiment
from touchdown.sweep import CALIBRATION_COLUMNS


def experiment(**study):
    base = {
        "name": "s",
        "seed": 2,
        "grids": 6,
        "block": 3,
        "regimes": [[4, 5.0]],
        "policies": ["mean", "decode", "cvar:explore:alpha=0.25"],
    }
    return parse_experiment(
        {"name": "sensing", "params": {"rows": 12, "cols": 12}, "study": [{**base, **study}]},
        "test",
    )


def test_both_sensors_rows_and_decode_only_designed(tmp_path: Path) -> None:
    exp = experiment(sensors=["designed", "gaussian"], calibration=True)
    run_experiment(exp, tmp_path / "o", executor="serial", progress=False)
    rows = load_episodes(tmp_path / "o")
    counts = rows.groupby(["sensor", "policy"]).size().to_dict()
    assert counts == {
        ("designed", "mean"): 6,
        ("designed", "decode"): 6,
        ("designed", "cvar:explore:alpha=0.25"): 6,
        ("gaussian", "mean"): 6,
        ("gaussian", "cvar:explore:alpha=0.25"): 6,
    }
    assert set(CALIBRATION_COLUMNS) <= set(rows.columns)
    assert (rows["cover_n_0"] > 0).all()
    assert (
        rows[list(CALIBRATION_COLUMNS[4:])].to_numpy()
        <= rows[list(CALIBRATION_COLUMNS[:4])].to_numpy()
    ).all()
    names = sorted(p.name for p in (tmp_path / "o" / "episodes").glob("*.parquet"))
    assert any("__gaussian__" in n for n in names) and any("s__k4" in n for n in names)
    # the designed rows are exactly a designed-only run's, and the sensors differ
    alone = experiment()
    run_experiment(alone, tmp_path / "d", executor="serial", progress=False)
    designed = load_episodes(tmp_path / "d")
    both = rows[rows["sensor"] == "designed"].reset_index(drop=True)
    np.testing.assert_array_equal(both["landing_value"], designed["landing_value"])
    gauss = rows[(rows["sensor"] == "gaussian") & (rows["policy"] == "mean")]["landing_value"]
    assert not np.array_equal(
        gauss.to_numpy(), designed[designed["policy"] == "mean"]["landing_value"].to_numpy()
    )


def test_resume_adds_a_sensor_only_as_a_new_study(tmp_path: Path) -> None:
    run_experiment(experiment(), tmp_path / "o", executor="serial", progress=False)
    with pytest.raises(TouchdownError, match="sensors"):
        run_experiment(
            experiment(sensors=["designed", "gaussian"]),
            tmp_path / "o",
            executor="serial",
            progress=False,
            resume=True,
        )


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        (["sonar"], "unknown sensor 'sonar'"),
        (["gausian"], "did you mean 'gaussian'"),
        ([], "non-empty list"),
        (["designed", "designed"], "listed twice"),
    ],
)
def test_bad_sensors_key_is_one_line(value, needle) -> None:
    with pytest.raises(TouchdownError, match=needle):
        experiment(sensors=value)


def test_calibration_must_be_a_bool() -> None:
    with pytest.raises(TouchdownError, match="calibration must be true or false"):
        experiment(calibration="yes")


def test_a_study_that_runs_nothing_is_refused() -> None:
    with pytest.raises(TouchdownError, match="'decode' runs only under sensor designed"):
        experiment(sensors=["gaussian"], policies=["decode"])
    # nor is a policy dropped silently from a study that runs others (issue 20, finding 8)
    with pytest.raises(TouchdownError, match="'decode' runs only under sensor designed"):
        experiment(sensors=["gaussian"])


def test_shards_written_before_a_column_existed_read_with_its_default(tmp_path: Path) -> None:
    import pandas as pd

    from touchdown.results import load_results

    run_experiment(experiment(sensors=["gaussian"], policies=["mean"]), tmp_path / "o",
                   executor="serial", progress=False)  # fmt: skip
    shard = sorted((tmp_path / "o" / "episodes").glob("*.parquet"))[0]
    pd.read_parquet(shard).drop(columns=["terrain"]).to_parquet(shard, index=False)
    rows = load_results(tmp_path / "o")
    assert rows["terrain"].notna().all() and set(rows["terrain"]) == {"smooth"}
    assert set(rows["sensor"]) == {"gaussian"}
