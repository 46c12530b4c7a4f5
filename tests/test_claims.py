"""Every verdict rule of the claims table, three ways: rows built so the claim holds, so it
fails, and with its rows missing (model §8; issue 9 items 5 and 7).

Rows are built as landing value = base(grid) + offset(regime, policy), so every paired
difference is exactly the difference of offsets and every interval is that number.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
import pytest

from touchdown.experiments.report import CLAIMS, alpha, compute, gap, heatmap, primary, tuning
from touchdown.experiments.report.base import GAP_REGIMES, Rows
from touchdown.experiments.report.claims import (
    Evidence,
    decide,
    not_tested,
)
from touchdown.paired import Contrast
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


FIVE = at(H, mean=0, cell_x=1, max_x=1, cvar_x=1, cvar=1)
SPEED = at(H, mean=0, m_mean=0, m_cvar=0, m_max=0)
MCTS_OK = at(H, mean_x=1, m_mean=0, cvar_x=1, m_cvar=2, max_x=1, m_max=0)
K_PAIRS = [(k, s) for s in (0.5, 2.0, 5.0) for k in (0.0, 15.0)]
S_PAIRS = [(k, s) for k in (0.0, 4.0, 15.0) for s in (0.5, 5.0)]

CASES: list[tuple[Callable[[Rows], object], Rows, Rows, Rows]] = [
    (primary.claim_risk_averse_beat_mean, rows(FIVE), rows({**FIVE, (*H, "cvar:alpha=0.8"): -1}),
     rows({k: v for k, v in FIVE.items() if k[2] != "entropic-cell:explore"})),
    (primary.claim_mean_fares_well_on_average, rows(at(H, mean=1, max=0, cell=0)),
     rows(at(H, mean=0, max=1)), rows(at(H, max=1))),
    (primary.claim_mean_weaker_in_tail, rows(at(H, mean=0, max=1)), rows(at(H, mean=1, max=0)),
     rows(at(H, mean=0))),
    (primary.claim_exploration_hinders_mean, rows(at(H, mean=1, mean_x=0)),
     rows(at(H, mean=0, mean_x=1)), rows(at(H, mean=1))),
    (primary.claim_strongest_heuristics, rows(at(H, max_x=2, cvar_x=2.5, mean=0, cell=1)),
     rows(at(H, max_x=2, cvar_x=2.5, mean=0, cell=3)), rows(at(H, max_x=2, mean=0))),
    (primary.claim_max_beats_cell_headline, rows(at(H, max=1, cell=0, max_x=1, cell_x=0)),
     rows(at(H, max=0, cell=1, max_x=1, cell_x=0)), rows(at(H, max=1, cell=0))),
    (primary.claim_only_mcts_cvar, rows(MCTS_OK), rows({**MCTS_OK, (*H, "mcts-mean"): 2}),
     rows({k: v for k, v in MCTS_OK.items() if k[2] != "mcts-mean"})),
    (primary.claim_heuristics_match_mcts, rows(at(H, max_x=3, m_mean=0, m_cvar=1, m_max=2)),
     rows(at(H, max_x=0, m_mean=2, m_cvar=1, m_max=1)), rows(at(H, max_x=3, m_mean=0))),
    (heatmap.claim_max_beats_cell_everywhere,
     rows({**at(H, max=1, cell=0), **at((4.0, 2.0), max_x=1, cell_x=0)}),
     rows({**at(H, max=1, cell=0), **at((4.0, 2.0), max_x=0, cell_x=1)}),
     rows(at(H, max=1, cell=0))),
    (heatmap.claim_gain_largest_headline,
     rows({**at(H, mean=0, max=2), **at((4.0, 2.0), mean=0, max=1)}),
     rows({**at(H, mean=0, max=1), **at((4.0, 2.0), mean=0, max=2)}),
     rows(at(H, mean=0, max=2))),
    (compute.claim_heuristics_faster,
     rows(SPEED, ms={"mean": 0.01, "mcts-mean": 1.0, "mcts-cvar:alpha=0.8": 1.0,
                     "mcts-entropic-max": 1.0}),
     rows(SPEED, ms={"mean": 0.01, "mcts-mean": 0.05, "mcts-cvar:alpha=0.8": 0.05,
                     "mcts-entropic-max": 0.05}),
     rows(at(H, mean=0, m_mean=0))),
    (gap.claim_gap_grows_with_k,
     rows(gap_spec({r: 2.0 if r[0] == 15 else 1.0 for r in K_PAIRS}, K_PAIRS)),
     rows(gap_spec({**{r: 2.0 if r[0] == 15 else 1.0 for r in K_PAIRS}, (0.0, 0.5): 3.0},
                   K_PAIRS)),
     rows(gap_spec({}, [r for r in K_PAIRS if r != (0.0, 0.5)]))),
    (gap.claim_gap_grows_with_sigma,
     rows(gap_spec({r: 2.0 if r[1] == 5 else 1.0 for r in S_PAIRS}, S_PAIRS)),
     rows(gap_spec({**{r: 2.0 if r[1] == 5 else 1.0 for r in S_PAIRS}, (4.0, 5.0): 0.5},
                   S_PAIRS)),
     rows(gap_spec({}, [r for r in S_PAIRS if r != (4.0, 5.0)]))),
    (gap.claim_largest_gap_headline, rows(gap_spec({H: 5.0}, GAP_REGIMES)),
     rows(gap_spec({(4.0, 2.0): 5.0}, GAP_REGIMES)),
     rows(gap_spec({H: 5.0}, GAP_REGIMES[1:]))),
    (alpha.claim_alpha_regime_dependent, rows(tune=alpha_spec({7.0: 0.9, 15.0: 0.25})),
     rows(tune=alpha_spec({7.0: 0.25, 15.0: 0.25})),
     rows(tune={k: v for k, v in alpha_spec({7.0: 0.9, 15.0: 0.25}).items() if k[0] == 15})),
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
    """Two policies with the same mean, one with noise: the interval of the mean straddles 0."""
    rng = np.random.default_rng(5)
    data = frame(at(H, mean=0, max=0))
    noisy = data["policy"] == "entropic-max"
    data.loc[noisy, "landing_value"] += rng.normal(0, 0.5, int(noisy.sum()))
    result = primary.claim_mean_fares_well_on_average(Rows.from_frame(data, 0.5))
    assert result.verdict == f"not resolved at {GRIDS} grids"


def test_decision_rule_combines_pieces() -> None:
    def piece(lo: float, hi: float, sign: int = 1) -> Evidence:
        return Evidence("x", Contrast(10, (lo + hi) / 2, lo, hi), sign)

    assert decide("c", [piece(0.1, 1), piece(0.2, 2)]).verdict == "holds"
    assert decide("c", [piece(0.1, 1), piece(-2, -0.1)]).verdict == "does not hold"
    assert decide("c", [piece(0.1, 1), piece(-1, 1)]).verdict == "not resolved at 10 grids"
    assert decide("c", [piece(-1, -0.1, sign=-1)]).verdict == "holds"
    assert decide("c", [piece(0.1, 1), piece(-2, -1)], any_of=True).verdict == "holds"
    assert decide("c", [piece(-2, -1), piece(-2, -1)], any_of=True).verdict == "does not hold"
    assert decide("c", []).verdict.startswith("not tested")
    assert not_tested("c", "no rows").verdict == "not tested: no rows"
    threshold = Evidence("r", Contrast(10, 12, 11, 13), 1, threshold=10)
    assert threshold.state == "holds"
