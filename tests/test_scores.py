"""Closed-form cell scores of model §4 against Monte Carlo samples and numeric optimisation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial.hermite_e import hermegauss
from scipy.optimize import minimize_scalar

from conftest import SPEC_SCORES
from touchdown.grid import reachable_mask
from touchdown.scores import SCORES, get_score

N_MC = 400_000
FEW = settings(max_examples=20, deadline=None)

mus = st.floats(-10.0, 10.0)
sigmas = st.floats(0.1, 5.0)
alphas = st.floats(0.05, 0.95)
betas = st.floats(0.05, 1.0)


def one(name, mu, sigma, beta=0.5, alpha=0.8):
    """The score of one cell, through the registry."""
    out = get_score(name)(
        np.array([[mu]]), np.array([[sigma]]), np.ones((1, 1), bool), beta=beta, alpha=alpha
    )
    return float(np.asarray(out)[0, 0])


def samples(mu, sigma, seed=0):
    return np.random.default_rng(seed).normal(mu, sigma, N_MC)


@FEW
@given(mu=mus, sigma=sigmas, beta=betas)
def test_entropic_cell_is_the_certainty_equivalent(mu, sigma, beta):
    # −(1/β) log E[e^{−βX}] for X ~ N(μ, σ²), estimated from samples (βσ kept moderate so
    # the estimator's variance is finite and small).
    sigma = min(sigma, 1.5 / beta)
    x = samples(mu, sigma)
    e = np.exp(-beta * (x - mu))
    ce_mc = mu - math.log(e.mean()) / beta
    se = e.std() / e.mean() / math.sqrt(N_MC) / beta
    assert one("entropic-cell", mu, sigma, beta=beta) == pytest.approx(ce_mc, abs=6 * se + 1e-9)
    assert one("entropic-cell", mu, sigma, beta=beta) == pytest.approx(mu - beta * sigma**2 / 2)


@FEW
@given(mu=mus, sigma=sigmas, alpha=alphas)
def test_cvar_is_the_lower_tail_mean(mu, sigma, alpha):
    # E[X | X <= VaR_α]: the mean of the lowest α fraction of the samples.
    x = np.sort(samples(mu, sigma))
    m = int(alpha * N_MC)
    tail = x[:m]
    se = sigma / math.sqrt(m)
    assert one("cvar", mu, sigma, alpha=alpha) == pytest.approx(tail.mean(), abs=8 * se)


@FEW
@given(mu=mus, sigma=sigmas, alpha=alphas)
def test_evar_is_the_entropic_value_at_risk_of_the_loss(mu, sigma, alpha):
    # EVaR_α(L) = inf_{λ>0} (1/λ)(log E[e^{λL}] − log α) for the loss L = −X; the score is
    # −EVaR_α(L). The expectation is by Gauss–Hermite quadrature, the infimum numeric.
    nodes, weights = hermegauss(120)
    weights = weights / weights.sum()
    loss = -(mu + sigma * nodes)

    def objective(lam):
        a = lam * loss
        top = a.max()
        log_mgf = top + math.log(np.sum(weights * np.exp(a - top)))
        return (log_mgf - math.log(alpha)) / lam

    best = minimize_scalar(
        objective, bounds=(1e-6, 50.0 / sigma), method="bounded", options={"xatol": 1e-10}
    )
    assert one("evar", mu, sigma, alpha=alpha) == pytest.approx(-best.fun, abs=1e-5)


def test_evar_mgf_against_samples():
    # The same infimum with the moment generating function estimated from samples.
    mu, sigma, alpha = 1.0, 2.0, 0.3
    loss = -samples(mu, sigma, seed=1)
    lams = np.linspace(0.05, 2.0, 80)
    values = [(math.log(np.mean(np.exp(lam * loss))) - math.log(alpha)) / lam for lam in lams]
    assert one("evar", mu, sigma, alpha=alpha) == pytest.approx(-min(values), abs=0.05)


def test_cvar_and_evar_closed_forms():
    from scipy.stats import norm

    for alpha in (0.05, 0.25, 0.5, 0.8, 0.95):
        k_cvar = norm.pdf(norm.ppf(alpha)) / alpha
        assert one("cvar", 2.0, 3.0, alpha=alpha) == pytest.approx(2.0 - 3.0 * k_cvar)
        k_evar = math.sqrt(-2 * math.log(alpha))
        assert one("evar", 2.0, 3.0, alpha=alpha) == pytest.approx(2.0 - 3.0 * k_evar)


def test_mean_score_is_mu():
    rng = np.random.default_rng(0)
    mu, sigma = rng.normal(size=(4, 5)), rng.uniform(0, 3, (4, 5))
    out = get_score("mean")(mu, sigma, np.ones((4, 5), bool), beta=0.5, alpha=0.8)
    np.testing.assert_array_equal(out, mu)


@pytest.mark.parametrize(
    ("name", "reduce"),
    [("entropic-max", np.max), ("entropic-mean", np.mean), ("entropic-min", np.min)],
)
def test_reachable_set_entropic_scores_use_sigma_over_reachable_only(name, reduce):
    rng = np.random.default_rng(3)
    shape = (9, 11)
    mu = rng.normal(size=shape)
    sigma = rng.uniform(0.5, 3.0, shape)
    reachable = reachable_mask((4, 6), 3, shape)
    # Outside R_t σ is extreme, both ways: σ_ref must not see it.
    outside = ~reachable
    sigma[outside] = np.where(rng.random(outside.sum()) < 0.5, 100.0, 0.0)
    beta = 0.7
    ref = reduce(sigma[reachable])
    out = SCORES[name](mu, sigma, reachable, beta=beta, alpha=0.8)
    np.testing.assert_allclose(out, mu - 0.5 * beta * ref * sigma, rtol=0, atol=1e-12)


def test_entropic_cell_uses_each_cells_own_sigma():
    rng = np.random.default_rng(4)
    mu, sigma = rng.normal(size=(6, 6)), rng.uniform(0, 4, (6, 6))
    reachable = reachable_mask((2, 2), 2, (6, 6))
    out = SCORES["entropic-cell"](mu, sigma, reachable, beta=0.5, alpha=0.8)
    np.testing.assert_allclose(out, mu - 0.25 * sigma**2, atol=1e-12)


def test_registry_holds_every_spec_score():
    spec_names = set(SPEC_SCORES)
    assert spec_names <= set(SCORES)
    for name in spec_names:
        assert get_score(name) is SCORES[name]
    with pytest.raises(ValueError, match="unknown score"):
        get_score("no-such-score")
