"""Paired comparisons on the same grids (model §7, §8): coverage, ties, pairing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from touchdown.metrics import certainty_equivalent, p1
from touchdown.paired import (
    linear_contrast,
    metric,
    paired_compare,
    spread_difference,
)

BETA = 0.5


def test_metrics_match_the_package_metrics() -> None:
    v = np.random.default_rng(3).normal(10, 4, 500)
    assert metric(v, "mean", BETA) == pytest.approx(v.mean())
    assert metric(v, "p1", BETA) == pytest.approx(p1(v))
    assert metric(v, "ce", BETA) == pytest.approx(certainty_equivalent(v, BETA))


def test_paired_intervals_cover_the_true_difference_at_the_nominal_rate() -> None:
    """a = b + d + e with b ~ N(0, 1), e ~ N(0, s²): a ~ N(d, 1 + s²), so the true differences
    are d (mean), d + z_0.01·(√(1+s²) − 1) (P1) and d − β s²/2 (CE of normals).
    """
    d, s, n, repeats = 0.3, 0.5, 800, 100
    truth = {
        "mean": d,
        "p1": d + norm.ppf(0.01) * (np.sqrt(1 + s * s) - 1),
        "ce": d - BETA * s * s / 2,
    }
    rng = np.random.default_rng(12)
    covered = dict.fromkeys(truth, 0)
    for rep in range(repeats):
        b = rng.standard_normal(n)
        a = b + d + s * rng.standard_normal(n)
        result = paired_compare(a, b, BETA, n_boot=300, seed=rep)
        for name, true in truth.items():
            _, lo, hi = result.bounds(name)
            covered[name] += lo <= true <= hi
    # 95 % nominal over 100 draws: binomial sd ≈ 2.2, so ≥ 88 is about 3 sd below.
    for name, count in covered.items():
        assert 88 <= count <= 100, (name, count)


def test_pairing_narrows_the_interval_of_correlated_policies() -> None:
    rng = np.random.default_rng(0)
    b = rng.normal(10, 5, 400)
    a = b + 0.2 + 0.1 * rng.standard_normal(400)
    result = paired_compare(a, b, BETA)
    assert result.mean_lo > 0.1 and result.mean_hi < 0.3  # unpaired: ± ≈ 0.7
    assert result.mean == pytest.approx(np.mean(a - b))


def test_ties_count_as_ties() -> None:
    a = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    b = np.array([1.0, 2.5, 3.0, 3.0, 5.0 + 1e-12])
    result = paired_compare(a, b, BETA, n_boot=50)
    assert (result.wins, result.ties, result.losses) == (1, 3, 1)
    same = paired_compare(a, a, BETA, n_boot=50)
    assert same.ties == 5 and same.mean_lo == same.mean_hi == 0.0


def test_resampling_is_seeded_and_joint() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=300), rng.normal(size=300)
    assert paired_compare(a, b, BETA, seed=4) == paired_compare(a, b, BETA, seed=4)
    assert paired_compare(a, b, BETA, seed=4) != paired_compare(a, b, BETA, seed=5)
    # Contrast with weights (1, -1) is the paired difference, the same resamples.
    contrast = linear_contrast(np.stack([a, b], 1), [1, -1], "ce", BETA, seed=4)
    direct = paired_compare(a, b, BETA, seed=4)
    assert (contrast.value, contrast.lo, contrast.hi) == pytest.approx(
        (direct.ce, direct.ce_lo, direct.ce_hi)
    )


def test_spread_difference_separates_a_flat_family_from_a_steep_one() -> None:
    rng = np.random.default_rng(2)
    base = rng.normal(10, 3, (2000, 1))
    flat = base + np.array([0.0, 0.05, 0.1]) + 0.1 * rng.standard_normal((2000, 3))
    steep = base + np.array([0.0, 1.0, 2.0]) + 0.1 * rng.standard_normal((2000, 3))
    s_flat, s_steep, diff = spread_difference(flat, steep, "mean", BETA, n_boot=300)
    assert s_steep.value == pytest.approx(2.0, abs=0.05)
    assert s_flat.lo <= 0.1 + 0.02 and diff.hi < 0 < s_flat.value < s_steep.value


def test_score_beta_is_a_policy_option_separate_from_the_metric_beta() -> None:
    from touchdown import Params, PolicySpec, make_terrain, run_episode
    from touchdown.errors import TouchdownError
    from touchdown.policies import spec_params

    spec = PolicySpec.parse("entropic-max:explore:beta=1")
    assert spec.beta == 1.0 and "β=1" in spec.label and PolicySpec.parse(spec.key) == spec
    params = Params(k=15, sigma_noise=5)
    assert spec_params(spec, params).beta == 1.0 and params.beta == 0.5
    terrain = make_terrain(params, 0, 1)  # a grid where β = 0.1 and β = 0.5 land apart
    low = run_episode("entropic-max:beta=0.1", terrain, params).landing_value
    assert low != run_episode("entropic-max", terrain, params).landing_value
    assert run_episode("entropic-max:beta=0.5", terrain, params).landing_value == (
        run_episode("entropic-max", terrain, params).landing_value
    )
    for bad in ("entropic-max:beta=0", "mcts-mean:beta=1", "entropic-max:beta=-1"):
        with pytest.raises(TouchdownError):
            PolicySpec.parse(bad)


def test_resampled_metrics_equal_the_metrics_of_the_resampled_values(monkeypatch) -> None:
    """The bootstrap works on resample counts; it must equal the metric of the resampled
    values themselves, chunked or not, whatever the number of columns.
    """
    import touchdown.paired as paired

    rng = np.random.default_rng(7)
    v = rng.normal(10, 4, size=(257, 3))
    v[:, 2] = np.round(v[:, 2])  # ties in the ranks
    idx = np.random.default_rng(3).integers(0, 257, size=(40, 257))
    for name, direct in (
        ("mean", v[idx].mean(axis=1)),
        ("p1", np.percentile(v[idx], 1, axis=1)),
        (
            "ce",
            np.stack([certainty_equivalent(v[idx][:, :, j], BETA, axis=1) for j in range(3)], 1),
        ),
    ):
        _, boot = paired.bootstrap_metric(v, name, BETA, n_boot=40, seed=3)
        assert np.allclose(boot, direct, rtol=1e-12, atol=1e-12), name
        monkeypatch.setattr(paired, "_CHUNK_ELEMENTS", 1000)  # many small chunks
        paired._cached_resamples.cache_clear()
        _, chunked = paired.bootstrap_metric(v, name, BETA, n_boot=40, seed=3)
        _, one = paired.bootstrap_metric(v[:, :1], name, BETA, n_boot=40, seed=3)
        monkeypatch.undo()
        paired._cached_resamples.cache_clear()
        assert np.allclose(chunked, direct, rtol=1e-12, atol=1e-12), name
        assert np.allclose(one[:, 0], direct[:, 0], rtol=1e-12, atol=1e-12), name


def test_p1_of_resamples_that_draw_the_lowest_grids_rarely() -> None:
    """A resample whose lowest values sit far down the sorted column takes the full count."""
    import touchdown.paired as paired

    v = np.arange(500.0)[:, None]
    counts = np.zeros((2, 500))
    counts[0, 400:] = 5.0  # nothing below 400: the head of the column holds no draws
    counts[1] = 1.0
    got = paired._resampled_metric(v, counts, "p1", BETA)[:, 0]
    want = [np.percentile(np.repeat(v[:, 0], counts[r].astype(int)), 1) for r in range(2)]
    assert np.allclose(got, want)


def test_ce_of_a_resample_shifts_by_its_own_maximum() -> None:
    """Issue 19: a resample missing the grid of the sample's largest −β·v got exp(·) = 0 and
    CE = ∞ with one shift for the whole sample; shifted per resample it is finite and equals
    the CE of the resampled values themselves."""
    import touchdown.paired as paired

    v = np.array([[3000.0], [0.0], [-3000.0]])
    _, boot = paired.bootstrap_metric(v, "ce", BETA, n_boot=200, seed=3)
    assert np.isfinite(boot).all()
    idx = np.random.default_rng(3).integers(0, 3, size=(200, 3))
    direct = certainty_equivalent(v[idx][:, :, 0], BETA, axis=1)
    assert np.allclose(boot[:, 0], direct, rtol=1e-12, atol=1e-9)
    assert (idx != 2).all(axis=1).any()  # some resample did miss the lowest grid


def test_sign_pvalues_count_ties_against_both_sides() -> None:
    from touchdown.paired import TIE_TOLERANCE, sign_pvalues

    boot = np.r_[np.zeros(9), np.ones(90)]  # 9 ties at 0 among 99
    assert sign_pvalues(boot) == pytest.approx((10 / 100, 100 / 100))
    assert sign_pvalues(-boot) == pytest.approx((100 / 100, 10 / 100))
    near = np.r_[np.full(9, 0.5 * TIE_TOLERANCE), np.ones(90)]
    assert sign_pvalues(near) == pytest.approx((10 / 100, 100 / 100))  # within: a tie
    far = np.r_[np.full(9, 2 * TIE_TOLERANCE), np.ones(90)]
    assert sign_pvalues(far)[0] == pytest.approx(1 / 100)  # outside: above
    assert sign_pvalues(np.full(99, 3.0), threshold=2.0) == pytest.approx((0.01, 1.0))
    with pytest.raises(ValueError):
        sign_pvalues(np.array([]))


def test_holm_adjusts_step_down() -> None:
    from touchdown.paired import holm

    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.001, 0.02]) == pytest.approx([0.002, 0.02])
    assert holm([0.6, 0.9]) == pytest.approx([1.0, 1.0])  # capped, and monotone
    assert holm([]).size == 0


def test_a_bootstrap_grows_without_redrawing() -> None:
    """Model §8's sequential refinement: resample r is the same whatever the number drawn, so
    a bootstrap of B resamples begins with the one of fewer, and a contrast's ``more(B)``
    (drawing only the resamples it lacks, from the kept generator state) is the bootstrap of
    B resamples — for every metric, and for the spread difference too."""
    from touchdown.paired import Growing, bootstrap_metric

    rng = np.random.default_rng(8)
    v = rng.normal(10, 3, size=(101, 3))
    v[:, 2] = np.round(v[:, 2])
    w = np.array([1.0, -0.5, -0.5])
    for name in ("mean", "p1", "ce"):
        big = bootstrap_metric(v, name, BETA, n_boot=25_000, seed=6)[1]
        small = bootstrap_metric(v, name, BETA, n_boot=10_000, seed=6)[1]
        assert np.allclose(small, big[:10_000], rtol=0, atol=1e-12), name  # BLAS rounding
        contrast = linear_contrast(v, w, name, BETA, n_boot=10_000, seed=6)
        assert isinstance(contrast.more, Growing)
        assert np.allclose(contrast.more(17_000), big[:17_000] @ w, rtol=0, atol=1e-12), name
        assert np.allclose(contrast.more(25_000), big @ w, rtol=0, atol=1e-12), name
        assert np.array_equal(contrast.more(10_000), contrast.boot), name
        _, _, diff = spread_difference(v[:, :2], v[:, 1:], name, BETA, n_boot=10_000, seed=6)
        assert diff.more is not None
        spreads = np.ptp(big[:, :2], axis=1) - np.ptp(big[:, 1:], axis=1)
        assert np.allclose(diff.more(25_000), spreads, rtol=0, atol=1e-12), name
    other = linear_contrast(v, w, "mean", BETA, n_boot=10_000, seed=7)
    assert other.more is not None
    seed6 = bootstrap_metric(v, "mean", BETA, n_boot=20_000, seed=6)[1] @ w
    assert not np.allclose(other.more(20_000)[10_000:], seed6[10_000:])  # seed 7: its own
