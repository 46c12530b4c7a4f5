"""Paired comparisons (model §7, §8) at their edges: integer and one-grid input, the tie and
sign boundaries, refused input, default seeds, and what every contrast carries."""

from __future__ import annotations

import numpy as np
import pytest

from touchdown.paired import paired_compare, spread_difference

BETA = 0.5


def test_paired_compare_counts_and_sizes_from_unsigned_integer_values() -> None:
    """Wins, ties and losses are per-grid signs of a − b, counted in floating point even from
    unsigned integers (where a − b would wrap around), and ``n`` is the number of grids."""
    a = np.array([1, 5, 3, 0], dtype=np.uint8)
    b = np.array([2, 5, 1, 1], dtype=np.uint8)
    result = paired_compare(a, b, BETA, n_boot=50)
    assert (result.n, result.wins, result.ties, result.losses) == (4, 1, 1, 2)
    assert result.mean == pytest.approx((-1 + 0 + 2 - 1) / 4)
    assert paired_compare(b, a, BETA, n_boot=50).wins == 2


def test_paired_compare_win_loss_and_tie_boundaries() -> None:
    # wins of 0.5 and 2 and a loss of 2: a loss is a negative difference, not one below 1
    result = paired_compare([1.0, 3.0, 0.0], [0.5, 1.0, 2.0], BETA, n_boot=50)
    assert (result.wins, result.ties, result.losses) == (2, 0, 1)
    # a difference of exactly TIE_TOLERANCE is still a tie, one of twice it is not
    from touchdown.paired import TIE_TOLERANCE

    edge = paired_compare([TIE_TOLERANCE, 2 * TIE_TOLERANCE], [0.0, 0.0], BETA, n_boot=50)
    assert (edge.wins, edge.ties, edge.losses) == (1, 1, 0)


def test_paired_compare_of_one_grid_and_its_dict() -> None:
    result = paired_compare([3.0], [1.0], BETA, n_boot=20)
    assert result.n == 1 and result.wins == 1
    assert result.bounds("mean") == (2.0, 2.0, 2.0)  # one grid: every resample is that grid
    d = result.to_dict()
    assert list(d) == [
        "n", "wins", "ties", "losses", "mean", "mean_lo", "mean_hi",
        "p1", "p1_lo", "p1_hi", "ce", "ce_lo", "ce_hi",
    ]  # fmt: skip
    assert d["n"] == 1 and d["mean"] == 2.0 and d["ce"] == pytest.approx(2.0)


@pytest.mark.parametrize(
    "a, b",
    [
        ([1.0, 2.0], [1.0, 2.0, 3.0]),  # different lengths
        ([[1.0, 2.0], [3.0, 4.0]], [[1.0, 2.0], [3.0, 4.0]]),  # 2-D, same shape
        ([], []),  # empty
    ],
)
def test_paired_compare_refuses_unaligned_input(a, b) -> None:
    with pytest.raises(
        ValueError, match="^paired_compare needs two non-empty 1-D arrays of the same length$"
    ):
        paired_compare(a, b, BETA, n_boot=10)


def test_default_seed_is_zero() -> None:
    from touchdown.paired import spread

    rng = np.random.default_rng(5)
    v = rng.normal(size=(40, 2))
    assert paired_compare(v[:, 0], v[:, 1], BETA, n_boot=200) == paired_compare(
        v[:, 0], v[:, 1], BETA, n_boot=200, seed=0
    )
    assert paired_compare(v[:, 0], v[:, 1], BETA, n_boot=200) != paired_compare(
        v[:, 0], v[:, 1], BETA, n_boot=200, seed=1
    )
    got, boot = spread(v, "mean", BETA, n_boot=200)
    want, boot0 = spread(v, "mean", BETA, n_boot=200, seed=0)
    assert got == want and np.array_equal(boot, boot0)
    first = spread_difference(v, v[:, :1] * 2, "mean", BETA, n_boot=200)
    zero = spread_difference(v, v[:, :1] * 2, "mean", BETA, n_boot=200, seed=0)
    for x, y in zip(first, zero, strict=True):
        assert np.array_equal(x.boot, y.boot)


def test_spread_difference_contrasts_carry_sizes_samples_and_intervals() -> None:
    from touchdown.paired import bootstrap_metric, interval

    rng = np.random.default_rng(9)
    base = rng.normal(10, 3, (30, 1))
    first = base + np.array([0.0, 1.0, 3.0]) + 0.5 * rng.standard_normal((30, 3))
    second = base + np.array([0.0, 0.5]) + 0.5 * rng.standard_normal((30, 2))
    a, b, diff = spread_difference(first, second, "mean", BETA, n_boot=300, seed=2)
    for c, values in ((a, first), (b, second)):
        point, boot = bootstrap_metric(values, "mean", BETA, n_boot=300, seed=2)
        assert c.n == 30
        assert c.value == pytest.approx(point.max() - point.min())
        assert c.boot is not None and np.allclose(c.boot, boot.max(axis=1) - boot.min(axis=1))
        assert (c.lo, c.hi) == interval(c.boot)
    assert diff.n == 30 and a.value > b.value
    assert diff.value == pytest.approx(a.value - b.value)
    assert diff.boot is not None and np.allclose(diff.boot, a.boot - b.boot)
    assert (diff.lo, diff.hi) == interval(diff.boot)
    with pytest.raises(
        ValueError, match="^spread_difference needs the same grids \\(rows\\) for both families$"
    ):
        spread_difference(first, second[:-1], "mean", BETA, n_boot=10)
