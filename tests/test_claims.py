"""Every verdict rule of the claims table, three ways: rows built so the claim holds, so it
fails, and with its rows missing (model §8; issue 9 items 5 and 7); and the rule itself at
its boundaries, both ways (issue 19: tolerance, level, Holm, groups, picks on tuning grids,
non-inferiority margins, coinciding policies).

Rows are built as landing value = base(grid) + offset(regime, policy), so every paired
difference is exactly the difference of offsets and every interval is that number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from touchdown.experiments.report import CLAIMS, alpha, compute, gap, heatmap, primary, tuning
from touchdown.experiments.report.base import GAP_REGIMES, Rows
from touchdown.experiments.report.claims import (
    LEVEL,
    MARGIN,
    MAX_RESAMPLES,
    TOLERANCE,
    Evidence,
    _classify,
    coincidence_note,
    coinciding,
    decide,
    not_tested,
    resolve,
)
from touchdown.experiments.report.sensing import changes
from touchdown.paired import Contrast
from touchdown.params import TUNED_LAMBDA_EXPLORE
from touchdown.policies import PolicySpec

H = (15.0, 5.0)
GRIDS = 60
Spec = dict[tuple[float, float, str], float]


def frame(spec: Spec, role: str = "eval", ms: dict[str, float] | None = None) -> pd.DataFrame:
    base = np.random.default_rng(0).normal(10.0, 3.0, GRIDS)
    parts = []
    for (k, sigma, policy), offset in spec.items():
        key = PolicySpec.parse(policy).key
        step = (ms or {}).get(key, 0.01)
        parts.append(
            pd.DataFrame(
                {
                    "study": role,
                    "role": role,
                    "seed": 0 if role == "eval" else 1,
                    "k": k,
                    "sigma_noise": sigma,
                    "grid": np.arange(GRIDS),
                    "policy": key,
                    "label": PolicySpec.parse(key).label,
                    "landing_value": base + offset,
                    "step_ms_mean": step,
                    "step_ms_median": step,
                    "step_ms": [np.full(4, step)] * GRIDS,
                    "policy_order": 0,
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


def rows(evals: Spec | None = None, tune: Spec | None = None, ms=None) -> Rows:
    parts = []
    if evals:
        parts.append(frame(evals, "eval", ms))
    if tune:
        parts.append(frame(tune, "tuning"))
    if not parts:
        parts.append(frame({(*H, "mean"): 0.0}).iloc[:0])
    return Rows.from_frame(pd.concat(parts, ignore_index=True), beta=0.5)


def at(regime: tuple[float, float], **offsets: float) -> Spec:
    """{(k, σ, policy): offset} with policy names written with _ for : and - (see NAMES)."""
    return {(*regime, NAMES[name]): value for name, value in offsets.items()}


NAMES = {
    "mean": "mean",
    "mean_x": "mean:explore",
    "cell": "entropic-cell",
    "cell_x": "entropic-cell:explore",
    "max": "entropic-max",
    "max_x": "entropic-max:explore",
    "cvar": "cvar:alpha=0.8",
    "cvar_x": "cvar:explore:alpha=0.25",
    "m_mean": "mcts-mean",
    "m_cvar": "mcts-cvar:alpha=0.8",
    "m_max": "mcts-entropic-max",
    "oracle": "mcts-oracle",
}


def grid_of(regimes, **by_regime: dict[str, float]) -> Spec:
    out: Spec = {}
    for r in regimes:
        out.update(at(r, **by_regime.get(f"{r[0]:g}_{r[1]:g}", by_regime["default"])))
    return out


def gap_spec(oracle: dict[tuple[float, float], float], regimes) -> Spec:
    out: Spec = {}
    for r in regimes:
        out.update(at(r, mean=0.0, oracle=oracle.get(r, 1.0)))
    return out


def tune_mean(regimes) -> Spec:
    """Tuning rows of Mean alone in each regime: the gap claims' pick (model §8)."""
    return {(*r, "mean"): 0.0 for r in regimes}


def alpha_spec(picks: dict[float, float]) -> Spec:
    """CVaR α = 0.25 and 0.9 at k = 7 and 15; ``picks[k]`` is the α that leads by 1."""
    return {
        (k, 5.0, f"cvar:alpha={a}"): (1.0 if picks[k] == a else 0.0)
        for k in (7.0, 15.0)
        for a in (0.25, 0.9)
    }


def beta_spec(beta_offsets: tuple[float, float], alpha_offsets: tuple[float, float]) -> Spec:
    spec: Spec = {}
    for b, v in zip((0.1, 4.0), beta_offsets, strict=True):
        spec[(*H, f"entropic-max:beta={b}")] = v
    for a, v in zip((0.1, 0.9), alpha_offsets, strict=True):
        spec[(*H, f"cvar:alpha={a}")] = v
    return spec


FIVE = at(H, mean=0, cell_x=1, max_x=1, cvar_x=1.5, cvar=1)
#: Tuning rows where Max σ is the best risk-averse heuristic (under the tuning sweep's key
#: for the same policy, entropic-max:beta=0.5) and C-wise σ is not.
TUNE_MAX = {(*H, "entropic-max:beta=0.5"): 1.0, (*H, "entropic-cell"): 0.0}
#: Tuning rows where Max σ expl (the λ sweep's key at the default λ) is the best heuristic.
TUNE_MAX_X = {
    (*H, f"entropic-max:explore:lambda-explore={TUNED_LAMBDA_EXPLORE}"): 1.0,
    (*H, "mean"): 0.0,
}
#: Tuning rows where Max σ is the best risk-averse heuristic at H and at (4, 2).
TUNE_GAIN = {**at(H, mean=0, max=1, cell=0), **at((4.0, 2.0), mean=0, max=1, cell=0)}
SPEED = at(H, mean=0, m_mean=0, m_cvar=0, m_max=0)
MCTS_OK = at(H, mean_x=1, m_mean=0, cvar_x=1, m_cvar=2, max_x=1, m_max=0)
K_PAIRS = [(k, s) for s in (0.5, 2.0, 5.0) for k in (0.0, 15.0)]
S_PAIRS = [(k, s) for k in (0.0, 4.0, 15.0) for s in (0.5, 5.0)]

CASES: list[tuple[Callable[[Rows], object], Rows, Rows, Rows]] = [
    (primary.claim_risk_averse_beat_mean, rows(FIVE), rows({**FIVE, (*H, "cvar:alpha=0.8"): -1}),
     rows({k: v for k, v in FIVE.items() if k[2] != "entropic-cell:explore"})),
    (primary.claim_mean_fares_well_on_average,
     rows(at(H, mean=0, max=0.1, cell=0), tune=TUNE_MAX),
     rows(at(H, mean=0, max=1, cell=0), tune=TUNE_MAX), rows(at(H, mean=0, max=1))),
    (primary.claim_mean_weaker_in_tail, rows(at(H, mean=0, max=1, cell=0), tune=TUNE_MAX),
     rows(at(H, mean=1, max=0, cell=2), tune=TUNE_MAX), rows(at(H, mean=0, max=1))),
    (primary.claim_exploration_hinders_mean, rows(at(H, mean=1, mean_x=0)),
     rows(at(H, mean=0, mean_x=1)), rows(at(H, mean=1))),
    (primary.claim_strongest_heuristics, rows(at(H, max_x=2, cvar_x=2.5, mean=0, cell=1)),
     rows(at(H, max_x=2, cvar_x=2.5, mean=0, cell=3)), rows(at(H, max_x=2, mean=0))),
    (primary.claim_max_beats_cell_headline, rows(at(H, max=1, cell=0, max_x=1, cell_x=0)),
     rows(at(H, max=0, cell=1, max_x=1, cell_x=0)), rows(at(H, max=1, cell=0))),
    (primary.claim_only_mcts_cvar, rows(MCTS_OK), rows({**MCTS_OK, (*H, "mcts-mean"): 2}),
     rows({k: v for k, v in MCTS_OK.items() if k[2] != "mcts-mean"})),
    (primary.claim_heuristics_match_mcts,
     rows(at(H, max_x=0, m_mean=0, m_cvar=0.1, m_max=-1), tune=TUNE_MAX_X),
     rows(at(H, max_x=0, m_mean=0, m_cvar=1, m_max=0), tune=TUNE_MAX_X),
     rows(at(H, max_x=3, m_mean=0, m_cvar=0, m_max=0))),
    (heatmap.claim_max_beats_cell_everywhere,
     rows({**at(H, max=1, cell=0), **at((4.0, 2.0), max_x=1, cell_x=0)}),
     rows({**at(H, max=1, cell=0), **at((4.0, 2.0), max_x=0, cell_x=1)}),
     rows(at(H, max=1, cell=0))),
    (heatmap.claim_gain_largest_headline,
     rows({**at(H, mean=0, max=2), **at((4.0, 2.0), mean=0, max=1)}, tune=TUNE_GAIN),
     rows({**at(H, mean=0, max=1), **at((4.0, 2.0), mean=0, max=2)}, tune=TUNE_GAIN),
     rows({**at(H, mean=0, max=2), **at((4.0, 2.0), mean=0, max=1)})),
    (compute.claim_heuristics_faster,
     rows(SPEED, ms={"mean": 0.01, "mcts-mean": 1.0, "mcts-cvar:alpha=0.8": 1.0,
                     "mcts-entropic-max": 1.0}),
     rows(SPEED, ms={"mean": 0.01, "mcts-mean": 0.05, "mcts-cvar:alpha=0.8": 0.05,
                     "mcts-entropic-max": 0.05}),
     rows(at(H, mean=0, m_mean=0))),
    (gap.claim_gap_grows_with_k,
     rows(gap_spec({r: 2.0 if r[0] == 15 else 1.0 for r in K_PAIRS}, K_PAIRS),
          tune=tune_mean(K_PAIRS)),
     rows(gap_spec({**{r: 2.0 if r[0] == 15 else 1.0 for r in K_PAIRS}, (0.0, 0.5): 3.0},
                   K_PAIRS), tune=tune_mean(K_PAIRS)),
     rows(gap_spec({}, [r for r in K_PAIRS if r != (0.0, 0.5)]), tune=tune_mean(K_PAIRS))),
    (gap.claim_gap_grows_with_sigma,
     rows(gap_spec({r: 2.0 if r[1] == 5 else 1.0 for r in S_PAIRS}, S_PAIRS),
          tune=tune_mean(S_PAIRS)),
     rows(gap_spec({**{r: 2.0 if r[1] == 5 else 1.0 for r in S_PAIRS}, (4.0, 5.0): 0.5},
                   S_PAIRS), tune=tune_mean(S_PAIRS)),
     rows(gap_spec({}, S_PAIRS))),
    (gap.claim_largest_gap_headline,
     rows(gap_spec({H: 5.0}, GAP_REGIMES), tune=tune_mean(GAP_REGIMES)),
     rows(gap_spec({(4.0, 2.0): 5.0}, GAP_REGIMES), tune=tune_mean(GAP_REGIMES)),
     rows(gap_spec({H: 5.0}, GAP_REGIMES), tune=tune_mean(GAP_REGIMES[1:]))),
    (alpha.claim_alpha_regime_dependent,
     rows(alpha_spec({7.0: 0.9, 15.0: 0.25}), tune=alpha_spec({7.0: 0.9, 15.0: 0.25})),
     rows(alpha_spec({7.0: 0.25, 15.0: 0.25}), tune=alpha_spec({7.0: 0.25, 15.0: 0.25})),
     rows(tune=alpha_spec({7.0: 0.9, 15.0: 0.25}))),
    (alpha.claim_exploration_and_alpha,
     rows(tune={(*H, "cvar:alpha=0.25"): 0, (*H, "cvar:explore:alpha=0.25"): 1,
                (*H, "cvar:alpha=0.95"): 1, (*H, "cvar:explore:alpha=0.95"): 0}),
     rows(tune={(*H, "cvar:alpha=0.25"): 1, (*H, "cvar:explore:alpha=0.25"): 0,
                (*H, "cvar:alpha=0.95"): 1, (*H, "cvar:explore:alpha=0.95"): 0}),
     rows(tune={(*H, "cvar:alpha=0.25"): 0, (*H, "cvar:explore:alpha=0.25"): 1})),
    (tuning.claim_entropic_less_sensitive, rows(tune=beta_spec((0.0, 0.1), (0.0, 1.0))),
     rows(tune=beta_spec((0.0, 2.0), (0.0, 1.0))),
     rows(tune={k: v for k, v in beta_spec((0.0, 0.1), (0.0, 1.0)).items()
                if k[2].startswith("cvar")})),
]  # fmt: skip


def test_every_declared_claim_has_its_three_cases() -> None:
    assert {c[0] for c in CASES} == set(CLAIMS)


@pytest.mark.parametrize("claim,holds,fails,missing", CASES, ids=[c[0].__name__ for c in CASES])
def test_claim_verdict_three_ways(claim, holds, fails, missing) -> None:
    assert claim(holds).verdict == "holds", claim(holds)
    assert claim(fails).verdict == "does not hold", claim(fails)
    verdict = claim(missing).verdict
    assert verdict.startswith("not tested: "), verdict
    assert len(verdict) > len("not tested: ") + 5  # says what is missing


def test_no_claim_holds_without_rows() -> None:
    empty = rows()
    for claim in CLAIMS:
        assert claim(empty).verdict.startswith("not tested: "), claim.__name__


def test_a_close_call_is_not_resolved() -> None:
    """Two policies with the same mean, one with noise: the interval straddles the margin."""
    rng = np.random.default_rng(5)
    data = frame(at(H, mean=0, max=MARGIN))  # Mean − Max σ at the margin, give or take noise
    noisy = data["policy"] == "entropic-max"
    data.loc[noisy, "landing_value"] += rng.normal(0, 0.5, int(noisy.sum()))
    data = pd.concat([data, frame(TUNE_MAX, "tuning")], ignore_index=True)
    result = primary.claim_mean_fares_well_on_average(Rows.from_frame(data, 0.5))
    assert result.verdict == f"not resolved at {GRIDS} grids"


def sample(values: list[float] | np.ndarray, n: int = 10) -> Evidence:
    """A piece whose bootstrap sample is ``values`` (claimed side: above 0)."""
    boot = np.asarray(values, dtype=np.float64)
    return Evidence(
        "x", Contrast(n, float(np.median(boot)), *np.percentile(boot, [2.5, 97.5]), boot)
    )


def with_p(p: float, side: int = 1, size: int = 99_999) -> np.ndarray:
    """A bootstrap sample of ``size`` whose claimed-side p-value (1 + c)/(size + 1) is ``p``
    (c resamples at −1, the rest at +1), mirrored when ``side`` is −1 (a failing piece)."""
    c = round(p * (size + 1)) - 1
    boot = np.ones(size)
    boot[:c] = -1.0
    return side * boot


def test_decision_rule_combines_pieces() -> None:
    up, down, flat = with_p(0.001), with_p(0.001, -1), np.r_[-np.ones(500), np.ones(499)]
    assert decide("c", [sample(up), sample(up)]).verdict == "holds"
    assert decide("c", [sample(up), sample(down)]).verdict == "does not hold"
    assert decide("c", [sample(up), sample(flat)]).verdict == "not resolved at 10 grids"
    below = Evidence("x", Contrast(10, -1, -1, -1, -np.ones(99_999)), sign=-1)
    assert below.state == "holds"
    assert decide("c", [sample(up), sample(down)], any_of=True).verdict == "holds"
    assert decide("c", [sample(down), sample(down)], any_of=True).verdict == "does not hold"
    assert decide("c", []).verdict.startswith("not tested")
    assert not_tested("c", "no rows").verdict == "not tested: no rows"
    threshold = Evidence("r", Contrast(10, 12, 11, 13, np.full(99_999, 12.0)), 1, threshold=10)
    assert threshold.state == "holds"
    assert Evidence("r", threshold.contrast, 1, threshold=12.5).state == "fails"
    with pytest.raises(ValueError):
        _ = Evidence("r", Contrast(10, 1, 1, 1)).state  # no sample: nothing to decide on


def test_level_boundary_both_ways() -> None:
    """A (Monte Carlo–corrected) p-value exactly at LEVEL decides (≤), the next double above
    it does not: a mutant ``<``, or a strict interval rule turned into ``>=``, fails one."""
    above = np.nextafter(LEVEL, 1.0)
    assert _classify(np.array([[LEVEL, 1.0]])) == ["holds"]
    assert _classify(np.array([[above, 1.0]])) == ["unresolved"]
    assert _classify(np.array([[1.0, LEVEL]])) == ["fails"]
    assert _classify(np.array([[1.0, above]])) == ["unresolved"]


def test_monte_carlo_error_is_added_before_a_p_value_is_called() -> None:
    """p̂ = 0.022 from 999 resamples is within 3 Monte Carlo errors of 0.025: not called; from
    99 999 it is. A piece that can draw more resamples doubles them until it is called."""
    assert sample(with_p(0.022, size=999)).state == "unresolved"
    assert sample(with_p(0.022, size=99_999)).state == "holds"
    drawn: list[int] = []

    def more(n: int) -> np.ndarray:
        drawn.append(n)
        return with_p(0.022, size=n)

    piece = Evidence("x", Contrast(10, 1.0, 0.5, 1.5, with_p(0.022, size=10_000), more))
    pieces, states = resolve([piece])
    # 3 SE at 20 000 resamples is 0.0031 (0.022 + 0.0031 > 0.025), at 40 000 0.0022
    assert states == ["holds"] and drawn == [20_000, 40_000]
    assert np.size(pieces[0].contrast.boot) == 40_000
    assert resolve([replace(piece, contrast=replace(piece.contrast, more=None))])[1] == [
        "unresolved"
    ]


def growing(p: float, drawn: list[int]) -> Evidence:
    """A piece whose claimed-side p-value is ``p`` at every size, recording what it draws."""

    def more(n: int) -> np.ndarray:
        drawn.append(n)
        return with_p(p, size=n)

    return Evidence("x", Contrast(10, 1.0, 0.5, 1.5, with_p(p, size=10_000), more))


def test_refinement_doubles_near_the_threshold_and_stops_at_the_cap() -> None:
    """Sequential refinement (model §8): a piece whose p-value is near its threshold doubles its
    resamples up to MAX_RESAMPLES and no further; one far from it is never re-drawn; a piece
    still within Monte Carlo error at the cap leaves its claim not resolved, marked
    borderline, whichever side of the line its p-value is."""
    assert MAX_RESAMPLES >= 1_000_000
    far: list[int] = []
    assert resolve([growing(0.001, far)])[1] == ["holds"] and far == []
    assert resolve([growing(0.2, far)])[1] == ["unresolved"] and far == []
    near: list[int] = []  # 3 SE is 5.8e-4 at 640 000 resamples, 4.7e-4 < 5e-4 at 10⁶
    assert resolve([growing(0.0245, near)])[1] == ["holds"]
    assert near == [20_000, 40_000, 80_000, 160_000, 320_000, 640_000, 1_000_000]
    for p in (LEVEL - 1e-4, LEVEL, LEVEL + 1e-4):  # within 3 SE (4.7e-4) at the cap
        capped: list[int] = []
        result = decide("c", [growing(p, capped)])
        assert capped[-1] == MAX_RESAMPLES and max(capped) == MAX_RESAMPLES, p
        assert result.verdict == "not resolved at 10 grids", p
        assert f"(borderline at {MAX_RESAMPLES:,} resamples)" in result.numbers, p
    assert "borderline" not in decide("c", [growing(0.001, [])]).numbers
    # while a piece can grow it is charged MC_Z_LOOK = 4 errors, at the cap MC_Z = 3: p̂ = 0.0205
    # at 10 000 (3 SE = 0.0043, 4 SE = 0.0057) is called only by a piece that cannot grow
    early: list[int] = []
    assert resolve([growing(0.0205, early)])[1] == ["holds"] and early[0] == 20_000
    assert sample(with_p(0.0205, size=10_000)).state == "holds"


def test_refinement_honours_a_lower_cap(monkeypatch) -> None:
    from touchdown.experiments.report import claims

    monkeypatch.setattr(claims, "MAX_RESAMPLES", 30_000)
    drawn: list[int] = []
    result = claims.decide("c", [growing(0.0245, drawn)])
    assert drawn == [20_000, 30_000]
    assert result.verdict.startswith("not resolved")
    assert "(borderline at 30,000 resamples)" in result.numbers


def test_refinement_of_real_contrasts_reproduces_per_seed() -> None:
    """A paired mean difference whose p-value sits near the line grows its own bootstrap: the
    grown sample is the bootstrap of that many resamples (its first 10 000 those of the
    default), the same for the same seed, and a far piece of the same claim keeps 10 000."""
    from touchdown.experiments.report.claims import CLAIM_RESAMPLES
    from touchdown.paired import bootstrap_metric, linear_contrast

    rng = np.random.default_rng(4)
    d = rng.standard_normal(200)
    d = (d - d.mean()) / d.std() + 1.94 / np.sqrt(200)  # z ≈ 1.94: p ≈ 0.026, near 0.025
    base = rng.normal(10.0, 3.0, 200)
    values = np.stack([base + d, base, base + 1.0], axis=1)

    def pieces(seed: int) -> list[Evidence]:
        near = linear_contrast(values[:, :2], [1, -1], "mean", 0.5, CLAIM_RESAMPLES, seed)
        far = linear_contrast(values[:, 1:], [-1, 1], "mean", 0.5, CLAIM_RESAMPLES, seed)
        return [Evidence("near", near), Evidence("far", far)]

    for seed in (0, 1):
        first, states = resolve(pieces(seed))
        again, states_again = resolve(pieces(seed))
        assert states == states_again
        assert np.array_equal(first[0].contrast.boot, again[0].contrast.boot)
        grown = np.size(first[0].contrast.boot)
        assert CLAIM_RESAMPLES < grown <= MAX_RESAMPLES, seed
        assert np.size(first[1].contrast.boot) == CLAIM_RESAMPLES  # far: never re-drawn
        direct = bootstrap_metric(values[:, :2], "mean", 0.5, grown, seed)[1] @ [1.0, -1.0]
        assert np.allclose(first[0].contrast.boot, direct, rtol=0, atol=1e-12)
        assert states[1] == "holds"


def test_a_point_mass_at_the_threshold_never_decides() -> None:
    """P1 differences of policies landing alike sit at exactly 0 on many resamples, and within
    TOLERANCE of it after a sum: counted against both sides, they cannot make a side."""
    for zero in (0.0, 0.5 * TOLERANCE, -0.5 * TOLERANCE):
        boot = np.r_[np.full(40, zero), np.ones(960)]  # 4 % of resamples tie
        assert sample(boot).state == "unresolved", zero
        assert sample(-boot).state == "unresolved", zero
        assert sample(np.r_[np.full(10, zero), np.ones(990)]).state == "holds", zero  # 1 %
    # just outside the tolerance a resample is on a side
    assert sample(np.r_[np.full(40, 2 * TOLERANCE), np.ones(960)]).state == "holds"
    # an all-zero sample (two identical policies) is unresolved, never "holds"
    assert sample(np.zeros(1000)).state == "unresolved"


def test_holm_controls_both_sides() -> None:
    """Two pieces at p = 0.02 each decide alone but not together (Holm: 2 × 0.02 > LEVEL), on
    the "holds" and on the "does not hold" side; Holm's step-down lets the second of
    (0.001, 0.02) through, where Bonferroni (2 × 0.02) would not."""
    p = 0.02
    assert decide("c", [sample(with_p(p))]).verdict == "holds"
    assert decide("c", [sample(with_p(p)), sample(with_p(p))]).verdict.startswith("not resolved")
    assert decide("c", [sample(with_p(p, -1))]).verdict == "does not hold"
    # Holm counts every piece of the claim: one failing at 0.02 beside one holding is not
    # enough to fail it (2 × 0.02 > LEVEL); failing at 0.001 among three is (3 × 0.001)
    fail_one = [sample(with_p(0.001)), sample(with_p(p, -1))]
    assert decide("c", fail_one).verdict.startswith("not resolved")
    fail_strong = [sample(with_p(p)), sample(with_p(0.001, -1)), sample(with_p(0.001))]
    assert decide("c", fail_strong).verdict == "does not hold"
    assert decide("c", [sample(with_p(0.001)), sample(with_p(p))]).verdict == "holds"
    # three failing at 0.02: the smallest needs 3 × 0.02 ≤ LEVEL; not there
    weak = [sample(with_p(p, -1)) for _ in range(3)]
    assert decide("c", weak).verdict.startswith("not resolved")
    # any_of: one piece at 0.02 among three does not make the claim hold (3 × 0.02 > LEVEL)
    flat = np.r_[-np.ones(500), np.ones(499)]
    any3 = [sample(with_p(p)), sample(flat), sample(flat)]
    assert decide("c", any3, any_of=True).verdict.startswith("not resolved")
    assert decide("c", any3[:1], any_of=True).verdict == "holds"


def test_groups_need_all_within_and_any_across() -> None:
    up, flat = with_p(0.001), np.r_[-np.ones(500), np.ones(499)]
    down = with_p(0.001, -1)
    pieces = [sample(up), sample(flat), sample(flat), sample(up)]
    assert decide("c", pieces, groups=[0, 1, 1, 0]).verdict == "holds"  # group 0 holds
    assert decide("c", pieces, groups=[0, 0, 1, 1]).verdict.startswith("not resolved")
    pieces = [sample(up), sample(down), sample(down), sample(up)]
    assert decide("c", pieces, groups=[0, 0, 1, 1]).verdict == "does not hold"
    assert decide("c", pieces, groups=[0, 1, 2, 3]).verdict == "holds"
    with pytest.raises(ValueError):
        decide("c", pieces, groups=[0, 1])


def test_regime_dependence_needs_both_regimes_of_a_mode() -> None:
    """Issue 19: α = 0.9 truly wins at k = 7, the two α are identical at k = 15: one piece is
    not "regime-dependent" (it was "holds" with any_of across all pieces)."""
    tune = alpha_spec({7.0: 0.9, 15.0: 0.25})
    evals = {**tune, (15.0, 5.0, "cvar:alpha=0.25"): 0.0, (15.0, 5.0, "cvar:alpha=0.9"): 0.0}
    verdict = alpha.claim_alpha_regime_dependent(rows(evals, tune=tune)).verdict
    assert verdict.startswith("not resolved"), verdict


def test_picks_are_made_on_tuning_grids_and_tested_on_evaluation_grids() -> None:
    """On the evaluation grids C-wise σ is the best risk-averse heuristic and beats Mean, Max σ
    does not; the tuning grids pick Max σ, so the claim tests Max σ and does not hold."""
    result = primary.claim_mean_weaker_in_tail(rows(at(H, mean=0, max=-1, cell=1), tune=TUNE_MAX))
    assert result.verdict == "does not hold" and "Max σ" in result.numbers, result
    assert "tuning grids (seed 1)" in result.numbers
    flipped = {(*H, "entropic-max:beta=0.5"): 0.0, (*H, "entropic-cell"): 1.0}
    result = primary.claim_mean_weaker_in_tail(rows(at(H, mean=0, max=-1, cell=1), tune=flipped))
    assert result.verdict == "holds", result
    # the α regime claim: picks without evaluation rows are not tested, never tested on tuning
    tune = alpha_spec({7.0: 0.9, 15.0: 0.25})
    result = alpha.claim_alpha_regime_dependent(rows(at(H, mean=0), tune=tune))
    assert result.verdict.startswith("not tested: no evaluation rows of the tuning picks")


def test_heatmap_and_gap_claims_pick_each_regime_on_its_tuning_grids() -> None:
    """The evaluation grids make Max σ the best risk-averse heuristic at (15, 5), with the
    largest gain; the tuning grids pick C-wise σ there, whose gain is smaller, so the claim
    tested as worded does not hold. The gap claims likewise measure from the tuning pick."""
    evals = {**at(H, mean=0, max=3, cell=0.5), **at((4.0, 2.0), mean=0, max=1, cell=0)}
    tune = {**at(H, mean=0, max=0, cell=1), **at((4.0, 2.0), mean=0, max=1, cell=0)}
    result = heatmap.claim_gain_largest_headline(rows(evals, tune=tune))
    assert result.verdict == "does not hold", result
    assert "picked by CE on its tuning grids" in result.numbers
    assert heatmap.claim_gain_largest_headline(rows(evals, tune=TUNE_GAIN)).verdict == "holds"
    # gap: Mean is best on the evaluation grids of every regime (equal gaps: not resolved),
    # but the tuning grids pick Max σ (1 below Mean on evaluation) at H, which makes the P1 gap
    # there the largest
    spec = {**gap_spec({}, GAP_REGIMES), **at(H, max=-1.0)}
    tune_h = {**tune_mean(GAP_REGIMES), (*H, "entropic-max"): 1.0}
    assert gap.claim_largest_gap_headline(rows(spec, tune=tune_h)).verdict == "holds"
    equal = gap.claim_largest_gap_headline(rows(spec, tune=tune_mean(GAP_REGIMES)))
    assert equal.verdict.startswith("not resolved"), equal


@pytest.mark.parametrize("gap,verdict", [(-0.5, "holds"), (-1.5, "does not hold")])
def test_non_inferiority_uses_the_stated_margin(gap: float, verdict: str) -> None:
    """Mean a little below the best (inside the margin) is "at least" it; beyond, not."""
    result = primary.claim_mean_fares_well_on_average(
        rows(at(H, mean=0, max=-gap * MARGIN, cell=-10), tune=TUNE_MAX)
    )
    assert result.verdict == verdict, result
    assert f"−{MARGIN:g}" in result.claim and f"vs {-MARGIN:+g}" in result.numbers


def test_coinciding_policies_are_named_and_counted_once() -> None:
    result = primary.claim_strongest_heuristics(rows(at(H, max_x=2, cvar_x=2, mean=0, cell=1)))
    assert result.verdict == "holds"
    assert "Max σ expl and CVaR 0.25 expl coincide (the same landing value on 60 of 60" in (
        result.numbers
    )
    assert result.numbers.count("− Mean CE") == 1  # tested once, as Max σ expl
    apart = primary.claim_strongest_heuristics(rows(at(H, max_x=2, cvar_x=2.5, mean=0, cell=1)))
    assert "coincide" not in apart.numbers and apart.numbers.count("− Mean CE") == 2


@pytest.mark.parametrize("differ,together", [(2, True), (3, False)])
def test_coinciding_threshold_is_99_percent(differ: int, together: bool) -> None:
    """Landing alike on 198 of 200 grids (99 %) coincides, on 197 of 200 does not."""
    n = 200
    v = np.arange(n, dtype=np.float64)
    w = v.copy()
    w[:differ] += 1.0
    data = pd.DataFrame(
        {"seed": 0, "k": 15.0, "sigma_noise": 5.0, "grid": np.r_[np.arange(n), np.arange(n)],
         "policy": ["mean"] * n + ["entropic-max"] * n, "landing_value": np.r_[v, w]}
    )  # fmt: skip
    groups = coinciding(data, ["mean", "entropic-max"])
    assert (groups == [["mean", "entropic-max"]]) is together
    assert (coincidence_note(data, groups) != "") is together


def test_changes_only_between_two_decided_verdicts() -> None:
    assert changes("holds", "does not hold") == "yes"
    assert changes("does not hold", "does not hold") == "no"
    assert changes("holds", "not tested: no rows") == "n/a"
    assert changes("not resolved at 10 grids", "holds") == "n/a"
    assert changes("not tested: a", "not tested: b") == "n/a"


def test_verdicts_do_not_depend_on_the_bootstrap_seed() -> None:
    """A P1 difference with a point mass at 0 (the policies land alike on most grids): the
    verdict is the same under seeds 0–4 (it flipped with the strict interval rule)."""
    rng = np.random.default_rng(11)
    base = rng.normal(0, 3, 300)
    other = base.copy()
    low = np.argsort(base)[:12]
    other[low[::2]] -= 2.0  # Mean expl lower on half of the tail grids
    data = pd.DataFrame(
        {"study": "e", "role": "eval", "seed": 0, "k": H[0], "sigma_noise": H[1],
         "grid": np.r_[np.arange(300), np.arange(300)],
         "policy": ["mean"] * 300 + ["mean:explore"] * 300,
         "label": ["Mean"] * 300 + ["Mean expl"] * 300,
         "landing_value": np.r_[base, other], "step_ms_mean": 0.01, "step_ms_median": 0.01,
         "policy_order": 0}
    )  # fmt: skip
    base_rows = Rows.from_frame(data, 0.5)
    verdicts = {
        primary.claim_exploration_hinders_mean(replace(base_rows, seed=s)).verdict for s in range(5)
    }
    assert len(verdicts) == 1, verdicts


def test_a_mode_that_picks_one_alpha_in_both_regimes_only_tells_against() -> None:
    """Tuning picks α = 0.25 at both k. On the evaluation grids: the runner-up winning in both
    regimes still is no evidence of regime dependence (never "holds"); the pick winning in
    one regime only is not enough to refute it; winning in both refutes it."""
    tune = alpha_spec({7.0: 0.25, 15.0: 0.25})
    runner_up = alpha_spec({7.0: 0.9, 15.0: 0.9})
    one = {**tune, (15.0, 5.0, "cvar:alpha=0.9"): 1.0}  # at k = 15 the two α tie
    for evals, want in ((runner_up, "not resolved"), (one, "not resolved"), (tune, "does not")):
        verdict = alpha.claim_alpha_regime_dependent(rows(evals, tune=tune)).verdict
        assert verdict.startswith(want), (evals, verdict)


def test_a_baseline_picked_on_tuning_rows_is_one_the_evaluation_ran() -> None:
    """(i)'s best heuristic: the tuning sweep's key for an evaluated policy stands for it, and
    a tuning policy the evaluation never ran is never the baseline (it crashed product (i)
    on the paper's rows)."""
    from touchdown.experiments.report.deployable import _tuning_of, best_heuristic
    from touchdown.params import Params

    tune = frame({(*H, "entropic-max:beta=0.5"): 1.0, (*H, "cvar:alpha=0.05"): 5.0}, "tuning")
    evals = frame(at(H, max=0.0, mean=0.0))
    key = ("smooth", "designed", *H)
    tune = tune.assign(terrain="smooth", sensor="designed")
    picked = best_heuristic(_tuning_of(tune, key, evals, Params()), 0.5)
    assert picked == "entropic-max"
    assert best_heuristic(tune, 0.5) == "cvar:alpha=0.05"  # unmapped, it would be this
