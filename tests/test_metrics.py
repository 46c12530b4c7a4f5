"""Metrics over landing values (model §7)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from touchdown.metrics import certainty_equivalent, p1, summarize

values = arrays(np.float64, st.integers(1, 60), elements=st.floats(-50, 50))


@pytest.mark.parametrize("v", [-5000.0, -3.5, 0.0, 2.0, 5000.0])
@pytest.mark.parametrize("beta", [0.5, 1.0, 4.0])
def test_ce_of_a_constant_is_the_constant_even_when_beta_v_is_huge(v, beta):
    with warnings.catch_warnings(), np.errstate(over="raise", invalid="raise", divide="raise"):
        warnings.simplefilter("error")
        ce = certainty_equivalent(np.full(100, v), beta)
    assert ce == pytest.approx(v, abs=1e-9 * max(1.0, abs(v)))


def test_ce_stable_with_large_spread():
    # β·v in the thousands: e^{−βv} overflows/underflows if computed directly.
    with warnings.catch_warnings(), np.errstate(over="raise", invalid="raise", divide="raise"):
        warnings.simplefilter("error")
        a = certainty_equivalent(np.array([0.0, 5000.0]), 1.0)
        b = certainty_equivalent(np.array([-3000.0, 0.0]), 0.5)
    assert a == pytest.approx(math.log(2.0))  # −log((1 + e^{−5000}) / 2)
    assert b == pytest.approx(-3000.0 + math.log(2.0) / 0.5)
    assert np.isfinite(a) and np.isfinite(b)


@settings(max_examples=60, deadline=None)
@given(v=values, beta=st.floats(0.01, 5.0))
def test_ce_bounds(v, beta):
    ce = certainty_equivalent(v, beta)
    assert ce <= v.mean() + 1e-9 * (1 + abs(v.mean()))  # Jensen
    assert ce >= v.min() - 1e-9 * (1 + abs(v.min()))


@settings(max_examples=40, deadline=None)
@given(v=arrays(np.float64, st.integers(1, 40), elements=st.floats(-5, 5)), beta=st.floats(0.1, 2))
def test_ce_matches_the_definition_where_direct_is_safe(v, beta):
    direct = -math.log(np.mean(np.exp(-beta * v))) / beta
    assert certainty_equivalent(v, beta) == pytest.approx(direct, rel=1e-10, abs=1e-10)


def test_ce_along_an_axis():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(7, 30))
    rows = certainty_equivalent(v, 0.5, axis=1)
    np.testing.assert_allclose(rows, [certainty_equivalent(r, 0.5) for r in v], rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 7, 50, 101, 1000])
def test_p1_is_linear_interpolation(n):
    v = np.random.default_rng(n).normal(size=n)
    s = np.sort(v)
    h = (n - 1) * 0.01
    lo = int(math.floor(h))
    hi = min(lo + 1, n - 1)
    expected = s[lo] + (h - lo) * (s[hi] - s[lo])
    assert p1(v) == pytest.approx(expected, abs=1e-12)
    assert p1(v) == np.percentile(v, 1)


def test_summary_fields_and_intervals_contain_the_estimate():
    rng = np.random.default_rng(1)
    for _ in range(5):
        v = rng.normal(3.0, 2.0, size=300)
        s = summarize(v, beta=0.5, n_boot=400, seed=0)
        assert s.n == 300
        assert s.mean == pytest.approx(v.mean())
        assert s.p1 == np.percentile(v, 1)
        assert s.p5 == np.percentile(v, 5)
        assert s.minimum == v.min()
        assert s.std == pytest.approx(v.std(ddof=1))
        assert s.ce == pytest.approx(certainty_equivalent(v, 0.5))
        assert s.mean_lo <= s.mean <= s.mean_hi
        assert s.ce_lo <= s.ce <= s.ce_hi
        assert s.p1_lo <= s.p1_hi
        # The mean's interval has roughly the normal-theory width 2·1.96·sd/√n.
        width = s.mean_hi - s.mean_lo
        assert width == pytest.approx(2 * 1.96 * v.std(ddof=1) / math.sqrt(300), rel=0.25)


def test_summary_is_reproducible_for_a_seed():
    v = np.random.default_rng(2).normal(size=100)
    assert summarize(v, 0.5, n_boot=200, seed=3) == summarize(v, 0.5, n_boot=200, seed=3)


def test_summary_of_one_value_and_refusals():
    s = summarize([4.0], beta=0.5, n_boot=50)
    assert s.mean == s.ce == s.p1 == s.minimum == 4.0 and s.std == 0.0
    with pytest.raises(ValueError):
        summarize([], beta=0.5)
