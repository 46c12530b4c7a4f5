"""The claims table's helpers at their edges (model §8): paired differences and contrasts
across regimes (seeds, sizes, worlds, refusals), coinciding policies at the tie tolerance,
the settings a tuning key drops, and the claims section itself."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from test_claims import GRIDS, H, at, frame, rows
from touchdown.experiments.report.claims import (
    TOLERANCE,
    coincidence_note,
    coinciding,
    not_tested,
)


def two_policies(n: int = 40, gap: float = 1.0, seed: int = 0) -> pd.DataFrame:
    """Evaluation rows of Mean and Max σ on ``n`` grids, Max σ ``gap`` higher, with noise."""
    rng = np.random.default_rng(seed)
    base = rng.normal(10.0, 3.0, n)
    return pd.DataFrame(
        {"seed": 0, "k": H[0], "sigma_noise": H[1], "grid": np.r_[np.arange(n), np.arange(n)],
         "policy": ["entropic-max"] * n + ["mean"] * n,
         "landing_value": np.r_[base + gap + rng.normal(0, 0.5, n), base]}
    )  # fmt: skip


def test_difference_is_seeded_sized_and_refuses_disjoint_grids() -> None:
    from touchdown.experiments.report.claims import CLAIM_RESAMPLES, difference
    from touchdown.paired import linear_contrast

    data = two_policies()
    e = difference(data, "entropic-max", "mean", "mean", 0.5)
    assert e.sign == 1 and e.threshold == 0.0 and e.what == "Max σ − Mean mean"
    assert e.contrast.boot is not None and e.contrast.boot.size == CLAIM_RESAMPLES
    values = np.stack([data["landing_value"][:40], data["landing_value"][40:]], axis=1)
    for seed in (0, 3):  # the default seed is 0, and a given seed is the one used
        want = linear_contrast(values, [1.0, -1.0], "mean", 0.5, CLAIM_RESAMPLES, seed)
        got = difference(data, "entropic-max", "mean", "mean", 0.5, seed=seed)
        assert got.contrast.boot is not None and np.array_equal(got.contrast.boot, want.boot)
    assert not np.array_equal(
        difference(data, "entropic-max", "mean", "mean", 0.5, seed=3).contrast.boot, e.contrast.boot
    )
    one = two_policies(n=1)
    assert difference(one, "entropic-max", "mean", "mean", 0.5).contrast.n == 1
    with pytest.raises(ValueError, match="^no common grids of entropic-max and cvar$"):
        difference(data, "entropic-max", "cvar", "mean", 0.5)


def regime_rows(n: int, policy: str, k: float, values: np.ndarray, **world) -> pd.DataFrame:
    return pd.DataFrame(
        {"seed": 0, "k": k, "sigma_noise": 5.0, "grid": np.arange(n), "policy": policy,
         "landing_value": values, **world}
    )  # fmt: skip


def test_across_regimes_keys_grids_by_world_and_sums_repeated_terms() -> None:
    from touchdown.experiments.report.claims import CLAIM_RESAMPLES, across_regimes
    from touchdown.paired import linear_contrast

    rng = np.random.default_rng(4)
    a, b = rng.normal(10, 2, 30), rng.normal(9, 2, 30)
    # Grids 0–29 of base seed 0 and of base seed 1 are different worlds; so are those of two
    # sensors and of two terrains: each world is one aligned row.
    parts = []
    for seed in (0, 1):
        for sensor in ("designed", "gaussian"):
            for terrain in ("smooth", "lunar"):
                shift = seed + 2 * (sensor == "gaussian") + 4 * (terrain == "lunar")
                world = {"seed": seed, "sensor": sensor, "terrain": terrain}
                parts.append(regime_rows(30, "mean", 15.0, a + shift, **world))
                parts.append(regime_rows(30, "entropic-max", 4.0, b + shift, **world))
    data = pd.concat(parts, ignore_index=True)
    terms = [(1.0, 15.0, 5.0, "mean"), (-1.0, 4.0, 5.0, "entropic-max")]
    e = across_regimes(data, terms, "mean", 0.5, "gap")
    assert e is not None and e.what == "gap" and e.sign == 1
    assert e.contrast.n == 8 * 30
    assert e.contrast.value == pytest.approx(np.mean(a) - np.mean(b))
    assert e.contrast.boot is not None and e.contrast.boot.size == CLAIM_RESAMPLES
    assert across_regimes(data, terms, "mean", 0.5, "gap", sign=-1).sign == -1
    # the same term twice weighs twice
    twice = across_regimes(data, [terms[0], terms[0], (-2.0, *terms[1][1:])], "mean", 0.5, "x")
    assert twice is not None
    assert twice.contrast.value == pytest.approx(2 * (np.mean(a) - np.mean(b)))
    # seeded: the default is seed 0, a given seed is used
    small = pd.concat(parts[:2], ignore_index=True)
    values = np.stack([a, b], axis=1)
    for seed in (0, 5):
        got = across_regimes(small, terms, "mean", 0.5, "gap", seed=seed)
        want = linear_contrast(values, [1.0, -1.0], "mean", 0.5, CLAIM_RESAMPLES, seed)
        assert got is not None and got.contrast.boot is not None
        assert np.allclose(got.contrast.boot, want.boot, rtol=0, atol=1e-12)
    default = across_regimes(small, terms, "mean", 0.5, "gap")
    assert default is not None and default.contrast.boot is not None
    seed0 = linear_contrast(values, [1.0, -1.0], "mean", 0.5, CLAIM_RESAMPLES, 0).boot
    assert np.allclose(default.contrast.boot, seed0, rtol=0, atol=1e-12)
    assert not np.allclose(default.contrast.boot, got.contrast.boot)  # seed 5's differs
    # only grids every term ran
    short = pd.concat([parts[0], parts[1].iloc[:12]], ignore_index=True)
    inner = across_regimes(short, terms, "mean", 0.5, "gap")
    assert inner is not None and inner.contrast.n == 12
    assert inner.contrast.value == pytest.approx(np.mean(a[:12]) - np.mean(b[:12]))


def test_coincidence_at_exactly_the_tie_tolerance() -> None:
    n = 100
    v = np.arange(n, dtype=np.float64)
    data = pd.DataFrame(
        {"seed": 0, "k": 15.0, "sigma_noise": 5.0, "grid": np.r_[np.arange(n), np.arange(n)],
         "policy": ["mean"] * n + ["entropic-max"] * n,
         "landing_value": np.r_[np.zeros(n), np.full(n, TOLERANCE)] + np.r_[v, v] * 0}
    )  # fmt: skip
    groups = coinciding(data, ["mean", "entropic-max"])
    assert groups == [["mean", "entropic-max"]]  # |difference| = tolerance: alike
    assert "on 100 of 100 grids" in coincidence_note(data, groups)


def test_coincidence_note_names_every_group_after_a_lone_one() -> None:
    n = 20
    v = np.arange(n, dtype=np.float64)
    policies = ["mean", "entropic-max", "entropic-cell", "cvar", "cvar:alpha=0.25"]
    values = [v + 100, v, v, v + 50, v + 50]
    data = pd.DataFrame(
        {"seed": 0, "k": 15.0, "sigma_noise": 5.0, "grid": np.tile(np.arange(n), 5),
         "policy": np.repeat(policies, n), "landing_value": np.concatenate(values)}
    )  # fmt: skip
    groups = coinciding(data, policies)
    assert groups == [["mean"], ["entropic-max", "entropic-cell"], ["cvar", "cvar:alpha=0.25"]]
    assert coincidence_note(data, groups) == (
        "Max σ and C-wise σ coincide (the same landing value on 20 of 20 grids; counted once, "
        "as Max σ); CVaR and CVaR 0.25 coincide (the same landing value on 20 of 20 grids; "
        "counted once, as CVaR)"
    )


def test_same_policy_drops_exactly_the_settings_equal_to_the_problem() -> None:
    from touchdown.experiments.report.claims import as_evaluated, same_policy
    from touchdown.params import Params

    p = Params()
    assert (p.alpha, p.beta, p.lambda_explore) == (0.8, 0.5, 0.03)
    for given, key in (
        ("entropic-max:beta=0.5", "entropic-max"),
        ("entropic-max:beta=1", "entropic-max:beta=1.0"),
        ("cvar:alpha=0.8", "cvar"),
        ("cvar:alpha=0.25", "cvar:alpha=0.25"),
        ("mean:explore:lambda-explore=0.03", "mean:explore"),
        ("mean:explore:lambda-explore=0.1", "mean:explore:lambda-explore=0.1"),
    ):
        assert same_policy(given, p).key == key, given
    tune = frame({(*H, "entropic-max:beta=0.5"): 1.0, (*H, "cvar:alpha=0.05"): 5.0}, "tuning")
    tune.loc[0, "step_ms_mean"] = np.nan  # a missing timing keeps the row
    kept = as_evaluated(tune, ["entropic-max"], p)
    assert set(kept["policy"]) == {"entropic-max"} and len(kept) == GRIDS


def test_claims_table_rows_and_its_section(tmp_path) -> None:
    from touchdown.experiments.report.base import Report
    from touchdown.experiments.report.claims import (
        ClaimResult,
        claims_product,
        evaluate,
        piece_states,
    )

    assert piece_states([]) == []
    seen = []

    def claim(r):
        seen.append(r)
        return ClaimResult("c", "n", "holds")

    data = rows(at(H, mean=0))
    results = evaluate([claim, claim], data)
    assert seen == [data, data] and results[0].to_dict() == {
        "claim": "c",
        "numbers here": "n",
        "verdict": "holds",
    }
    report = Report(tmp_path, 0.5)
    table = claims_product(report, [results[0], not_tested("d", "no rows")], data)
    assert list(table.columns) == ["claim", "numbers here", "verdict"]
    assert table["verdict"].tolist() == ["holds", "not tested: no rows"]
    assert (tmp_path / "tables" / "claims.csv").is_file()
    text = "\n\n".join(report.sections)
    assert text.startswith(
        f"## (f) Claims of the paper, tested here (sensor `{data.sensor}`)\n\n"
        "Each claim is decided by paired differences on the same grids (grids resampled, "
        "10000 paired-bootstrap resamples): each difference has a one-sided bootstrap p-value "
        "for the claimed side and one for the other (a resampled difference within 1e-09 of "
        "the threshold counts against both, and 3 Monte Carlo standard errors (4 while it can "
        "still grow) are added before a p-value is called; a close one doubles its resamples "
        "up to 1,000,000, and one still that close there is borderline and leaves its claim "
        "not resolved), and Holm's procedure over the claim's differences decides each side "
        "at family-wise level 0.025. A claim holds where every difference is decided on the "
        "claimed side, does not hold where one is decided on the other side, and is not "
        "resolved otherwise; a claim without its rows is not tested. Numbers are differences "
        "`value [low, high]` (95 % percentile interval), `vs` a threshold other than 0 "
        '(−0.25, the non-inferiority margin, for claims worded "at least as well"), and `p`, '
        "the Holm-adjusted p-value of the claimed side. Defaults are the model's "
        "(docs/model.md); none was changed to make a claim hold.\n\n"
    )
    assert "(Also as [CSV](tables/claims.csv)" in text and "not tested: no rows" in text
