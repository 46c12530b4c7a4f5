"""Product (h)'s claims: paired intervals, each verdict rule three ways (holds, fails, missing)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from touchdown.experiments.report.physical import physical_claims, physical_invariants

POLICIES = (
    "mean",
    "mean:explore",
    "entropic-max:explore",
    "cvar:explore:alpha=0.25",
    "mcts-belief",
    "mcts-blackbox",
)


def lunar_rows(shift: dict[str, float], grids: int = 300, drop: tuple[str, ...] = ()):
    """Rows of one (sensor, k) on lunar terrain: value = base + shift[policy] + small noise."""
    rng = np.random.default_rng(0)
    base = rng.normal(0, 3, size=grids)
    out = []
    for policy in POLICIES:
        if policy in drop:
            continue
        values = base + shift.get(policy, 0.0) + rng.normal(0, 0.05, size=grids)
        for g, v in enumerate(values):
            out.append(
                dict(seed=0, k=15.0, sigma_noise=2.5, sensor="gaussian", terrain="lunar", grid=g,
                     policy=policy, landing_value=v, oracle_value=20.0, role="eval")
            )  # fmt: skip
    return pd.DataFrame(out)


def verdicts(frame):
    return {c.claim.split("] ", 1)[1]: c.verdict for c in physical_claims(frame, 0.5)}


def test_claims_hold_when_rows_say_so():
    v = verdicts(
        lunar_rows(
            {
                "entropic-max:explore": 2,
                "cvar:explore:alpha=0.25": 2,
                "mean:explore": -2,
                "mcts-belief": 1,
                "mcts-blackbox": 3,
            }
        )  # fmt: skip
    )
    assert set(v.values()) == {"holds"}, v


def test_claims_fail_when_rows_say_the_opposite():
    v = verdicts(
        lunar_rows(
            {
                "entropic-max:explore": -2,
                "cvar:explore:alpha=0.25": -2,
                "mean:explore": 2,
                "mcts-belief": 3,
                "mcts-blackbox": 1,
            }
        )  # fmt: skip
    )
    failing = [c for c, verdict in v.items() if verdict == "does not hold"]
    assert len(failing) == 5 == len(v), v  # every paired claim; the invariant is no claim


def test_claims_are_not_tested_without_their_rows_and_unresolved_on_ties():
    v = verdicts(lunar_rows({}, drop=("mcts-belief",)))
    assert v["reading the truth pays: mcts-blackbox beats mcts-belief on CE"].startswith(
        "not tested: no rows of mcts-belief"
    )
    assert v["exploration hurts Mean's tail (Mean expl below Mean on P1)"].startswith(
        "not resolved at 300 grids"
    )


def invariant(frame) -> tuple[str, str]:
    table = physical_invariants(frame)
    assert len(table) == 1
    return table["numbers here"].iloc[0], table["verdict"].iloc[0]


def test_oracle_bound_is_an_invariant_checked_per_episode():
    frame = lunar_rows({})
    assert invariant(frame) == (f"0 of {len(frame)} episodes above it", "holds")
    frame.loc[3, "landing_value"] = 25.0
    assert invariant(frame) == (f"1 of {len(frame)} episodes above it", "does not hold")


def test_oracle_bound_without_oracle_values_is_not_tested():
    frame = lunar_rows({}).assign(oracle_value=np.nan)
    numbers, verdict = invariant(frame)
    assert verdict.startswith("not tested: ") and numbers == ""
    some = lunar_rows({})
    some.loc[:9, "oracle_value"] = np.nan
    numbers, verdict = invariant(some)
    assert verdict == "holds" and numbers.startswith(f"0 of {len(some) - 10} episodes")


def test_at_least_as_well_is_non_inferiority_within_the_margin():
    """Max σ expl a little below mcts-belief (inside the stated margin) is "at least as well";
    beyond the margin it is not."""
    from touchdown.experiments.report.claims import MARGIN

    key = "the best heuristic of the paper (Max σ expl) does at least as well"
    for gap, verdict in ((-0.5 * MARGIN, "holds"), (-2 * MARGIN, "does not hold")):
        v = verdicts(lunar_rows({"entropic-max:explore": gap}))
        assert [x for c, x in v.items() if c.startswith(key)] == [verdict], (gap, v)


def test_report_of_a_physical_study_has_product_h(tmp_path):
    from touchdown.experiments.config import parse_experiment
    from touchdown.experiments.report import write_report
    from touchdown.experiments.runner import run_experiment

    exp = parse_experiment(
        {
            "name": "phys",
            "params": {"rows": 8, "cols": 8, "z0": 8, "z_upd": 6},
            "products": ["h", "studies"],
            "study": [
                {
                    "name": "p",
                    "grids": 4,
                    "block": 4,
                    "k": [15],
                    "terrain": "lunar",
                    "sensors": ["designed", "gaussian"],
                    "policies": ["mean", "entropic-max:explore", "oracle-exact"],
                }
            ],
        },
        "test",
    )
    run_experiment(exp, tmp_path, executor="serial", progress=False)
    text = (write_report(tmp_path)).read_text()
    assert "## (h) Physical terrain" in text
    assert "Claims of product (h)" in text
    assert "[lunar, gaussian, k = 15] entropic-max:explore beats Mean on P1 and CE" in text
    assert (tmp_path / "tables" / "claims_h.csv").is_file()
    invariants = pd.read_csv(tmp_path / "tables" / "invariants_h.csv")
    assert set(invariants["verdict"]) == {"holds"} and len(invariants) == 2
    claims = pd.read_csv(tmp_path / "tables" / "claims_h.csv")
    assert not claims["claim"].str.contains("oracle-exact value").any()
    # σ_noise differs per lunar grid: the per-study tables are one per (sensor, k), not per grid
    studies = sorted(p.name for p in (tmp_path / "tables").glob("study_p__*lunar.csv"))
    assert studies == ["study_p__designed__lunar__k15__lunar.csv",
                       "study_p__gaussian__lunar__k15__lunar.csv"]  # fmt: skip
    from touchdown.results import load_results, paired_table

    versus = paired_table(load_results(tmp_path), "mean", 0.5)
    assert len(versus) == 2 * 2 and (versus["grids"] == 4).all()  # 2 sensors x 2 policies
