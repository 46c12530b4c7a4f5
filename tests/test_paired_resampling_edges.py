"""The resampling kernels of :mod:`touchdown.paired` at their edges: the CE along an axis
of a many-column array, a resample that draws none of the grids near the sample's largest
−β·v, and a bootstrap asked for no more than it holds."""

from __future__ import annotations

import numpy as np
import pytest

import touchdown.paired as paired
from touchdown.paired import Growing, certainty_equivalent

BETA = 0.5


def test_ce_along_an_axis_is_the_ce_of_each_column_alone() -> None:
    """Columns far apart (−β·v 1500 apart) each get their own shift; [n, m, 1] keeps [m, 1]."""
    rng = np.random.default_rng(2)
    v = np.stack([rng.normal(0, 1, 50), rng.normal(-3000, 1, 50), rng.normal(5, 2, 50)], 1)
    got = certainty_equivalent(v, BETA, axis=0)
    want = [certainty_equivalent(v[:, j], BETA) for j in range(3)]
    assert got.shape == (3,)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    direct = -np.log(np.mean(np.exp(-BETA * v[:, 2]))) / BETA
    assert got[2] == pytest.approx(direct, rel=1e-12)
    np.testing.assert_allclose(certainty_equivalent(v.T, BETA, axis=1), want, rtol=1e-13)
    deep = certainty_equivalent(v[:, :, None], BETA, axis=0)
    assert deep.shape == (3, 1)
    np.testing.assert_allclose(deep[:, 0], want, rtol=1e-13)
    # single precision in, double precision out
    v32 = v[:, [0, 2]].astype(np.float32)
    exact = certainty_equivalent(v32.astype(np.float64), BETA)
    np.testing.assert_array_equal(certainty_equivalent(v32, BETA), exact)


def test_ce_of_resamples_that_miss_every_grid_near_the_top() -> None:
    """100 grids, the lowest 64 values at −1000 (−β·v = 500): resamples (100 draws each)
    drawing only grids above them have their own maximum 500 below the sample's and are
    shifted by it; each resample's CE equals the CE of its resampled values."""
    v = np.r_[np.full(64, -1000.0), np.arange(36.0)][:, None]
    counts = np.zeros((4, 100))
    counts[0, [0, 70, 99]] = [1, 2, 97]  # draws a grid of the head
    counts[1, [70, 80, 90]] = [1, 3, 96]  # its largest −β·v (grid 70) drawn once
    counts[2, [95]] = 100
    counts[3, [66, 67]] = [50, 50]
    got = paired._resampled_metric(v, counts, "ce", BETA)[:, 0]
    want = [certainty_equivalent(np.repeat(v[:, 0], counts[r].astype(int)), BETA) for r in range(4)]
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_a_bootstrap_asked_for_what_it_holds_draws_nothing() -> None:
    calls: list[tuple[int, int]] = []

    def statistic(start: int, stop: int) -> np.ndarray:
        calls.append((start, stop))
        return np.arange(start, stop, dtype=np.float64)

    grow = Growing(np.arange(5.0), statistic)
    assert np.array_equal(grow(5), np.arange(5.0)) and calls == []
    assert np.array_equal(grow(3), np.arange(3.0)) and calls == []
    assert np.array_equal(grow(8), np.arange(8.0)) and calls == [(5, 8)]


def test_a_fresh_bootstrap_draws_grid_indices_from_its_seeded_stream() -> None:
    """Resample r of n grids is row r of ``default_rng(seed).integers(0, n, (B, n))``, drawn
    in chunks of at most _CHUNK_ELEMENTS counts and never an empty one."""
    import itertools

    rng = np.random.default_rng(11)
    v = rng.normal(10, 3, (10, 2))
    paired._cached_resamples.cache_clear()  # draw here, not from a cache filled elsewhere
    _, boot = paired.bootstrap_metric(v, "mean", BETA, n_boot=25, seed=424242)
    idx = np.random.default_rng(424242).integers(0, 10, size=(25, 10))
    np.testing.assert_allclose(boot, v[idx].mean(axis=1), rtol=1e-13)
    chunks = list(
        itertools.islice(paired._draw(10, 25, np.random.default_rng(1), 1, 0), 5)
    )  # one chunk of 25 resamples, and nothing after it
    assert [c.shape for c in chunks] == [(25, 10)]
    assert np.all(chunks[0].sum(axis=1) == 10) and chunks[0].dtype == np.float64


def test_chunked_draws_cover_the_resamples_once_and_keep_few_states(monkeypatch) -> None:
    """10 grids in chunks of 3 resamples: 25 resamples are 9 chunks, the same resamples as
    one chunk; the stream's state after them is kept under (n, seed, 25), and only the
    newest _MAX_STATES states are kept."""
    import itertools

    whole = next(paired._draw(10, 25, np.random.default_rng(1), 1, 0))
    monkeypatch.setattr(paired, "_CHUNK_ELEMENTS", 30)
    monkeypatch.setattr(paired, "_STATES", {})
    monkeypatch.setattr(paired, "_MAX_STATES", 2)
    chunks = list(itertools.islice(paired._draw(10, 25, np.random.default_rng(1), 1, 0), 20))
    assert [c.shape[0] for c in chunks] == [3] * 8 + [1]
    np.testing.assert_array_equal(np.concatenate(chunks), whole)
    assert list(paired._STATES) == [(10, 1, 25)]
    for seed in (2, 3):
        list(itertools.islice(paired._draw(10, 4, np.random.default_rng(seed), seed, 0), 20))
    assert list(paired._STATES) == [(10, 2, 4), (10, 3, 4)]  # the oldest one dropped


def test_kept_resamples_stay_within_their_byte_budget_and_equal_fresh_draws(monkeypatch):
    """The kept counts are evicted oldest first beyond ``_KEPT_BYTES`` (the newest always
    stays), and a set drawn again after eviction is the same resamples.
    """
    paired._cached_resamples.cache_clear()
    first = [c.copy() for c in paired._resamples(300, 50, seed=4)]
    one_set = paired._cached_resamples.nbytes()
    assert one_set == 300 * 50 * 2  # 16-bit counts
    monkeypatch.setattr(paired, "_KEPT_BYTES", int(1.5 * one_set))
    list(paired._resamples(301, 50, seed=4))
    assert paired._cached_resamples.nbytes() == 301 * 50 * 2  # the older set went
    again = list(paired._resamples(300, 50, seed=4))
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert all(a.dtype == np.float64 for a in again)
    paired._cached_resamples.cache_clear()
