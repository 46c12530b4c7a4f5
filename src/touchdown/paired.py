"""Paired comparisons of policies run on the same grids (model §7, §8).

Two policies run on the same grids (same terrain, same observation noise) give two aligned
vectors of landing values, and what a claim cares about is the difference of a metric
between them. Resampling *grids* (the same bootstrap index for both vectors) keeps the
pairing, so the interval of the difference is as narrow as the correlation between the two
policies allows — far narrower than two independent intervals when they often land alike.

Everything here is numpy only. The metrics are those of model §7: the mean, the first
percentile P1 (linear interpolation) and the certainty equivalent
CE_β = −(1/β)·log((1/N)·Σ e^(−β v)).

Shapes: ``values`` is ``[n_grids, m]`` (one column per policy, rows aligned by grid); a
bootstrap is ``[n_boot, m]`` of the metric of every column under each resample of grids.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: The metrics a paired comparison reports, in order.
METRICS = ("mean", "p1", "ce")
#: Landing values closer than this count as a tie (the same cell gives the same value).
TIE_TOLERANCE = 1e-9
#: Resamples of the bootstrap by default.
N_BOOT = 2000
#: Resample counts held at once (bounds the memory of a bootstrap to about 64 MB).
_CHUNK_ELEMENTS = 8_000_000


def certainty_equivalent(values: ArrayLike, beta: float, axis: int = 0) -> Array:
    """CE_β along ``axis`` by a stable log-sum-exp (§7)."""
    v = np.asarray(values, dtype=np.float64)
    x = -beta * v
    top = np.max(x, axis=axis, keepdims=True)
    lse = np.log(np.mean(np.exp(x - top), axis=axis)) + np.squeeze(top, axis=axis)
    return np.asarray(-lse / beta)


def metric(values: ArrayLike, name: str, beta: float, axis: int = 0) -> Array:
    """One §7 metric (``mean``, ``p1`` or ``ce``) of ``values`` along ``axis``."""
    v = np.asarray(values, dtype=np.float64)
    if name == "mean":
        return np.asarray(np.mean(v, axis=axis))
    if name == "p1":
        return np.asarray(np.percentile(v, 1, axis=axis))
    if name == "ce":
        return certainty_equivalent(v, beta, axis=axis)
    raise ValueError(f"unknown metric {name!r} (known: {', '.join(METRICS)})")


def _resamples(n: int, n_boot: int, seed: int) -> tuple[NDArray[np.float64], ...]:
    """Bootstrap resamples of n grids as counts ``[chunk, n]`` (how often each grid is drawn),
    from one seeded stream of grid indices drawn in chunks that depend on ``n`` only, so every
    metric and every set of columns of the same grids sees the same resamples. The last two
    (n, n_boot, seed) are kept: a report evaluates many contrasts on the same grids.
    """
    return _cached_resamples(n, n_boot, seed)


@functools.lru_cache(maxsize=2)
def _cached_resamples(n: int, n_boot: int, seed: int) -> tuple[NDArray[np.float64], ...]:
    chunks = tuple(_draw_resamples(n, n_boot, seed))
    for chunk in chunks:
        chunk.flags.writeable = False
    return chunks


def _draw_resamples(n: int, n_boot: int, seed: int) -> Iterator[NDArray[np.float64]]:
    rng = np.random.default_rng(seed)
    chunk = max(1, min(n_boot, _CHUNK_ELEMENTS // max(1, n)))
    done = 0
    while done < n_boot:
        size = min(chunk, n_boot - done)
        drawn = rng.integers(0, n, size=(size, n))
        flat = (drawn + n * np.arange(size)[:, None]).ravel()
        yield np.bincount(flat, minlength=size * n).reshape(size, n).astype(np.float64)
        done += size


def _resampled_metric(v: Array, counts: Array, name: str, beta: float) -> Array:
    """The metric of every column of ``v`` ``[n, m]`` under each resample ``counts``
    ``[B, n]``: ``[B, m]``, equal to the metric of the resampled values themselves (the
    percentile with numpy's linear interpolation), without building them.
    """
    n = v.shape[0]
    if name == "mean":
        return np.asarray(counts @ v / n)
    if name == "ce":
        x = -beta * v
        top = x.max(axis=0)
        lse = np.log(counts @ np.exp(x - top) / n) + top
        return np.asarray(-lse / beta)
    if name == "p1":
        h = 0.01 * (n - 1)
        lo = int(np.floor(h))
        hi = min(lo + 1, n - 1)
        out = np.empty((counts.shape[0], v.shape[1]))
        # The rank-hi value of a resample lies among the lowest values of the column: count
        # draws over the lowest `head` sorted grids first, all of them only where that is short.
        head = min(n, 2 * hi + 64)
        for j in range(v.shape[1]):
            order = np.argsort(v[:, j], kind="stable")
            ranked = v[order, j]
            cum = np.cumsum(counts[:, order[:head]], axis=1)
            short = cum[:, -1] <= hi
            if short.any():
                full = np.cumsum(counts[np.ix_(short, order)], axis=1)
            low = np.minimum((cum <= lo).sum(axis=1), n - 1)
            high = np.minimum((cum <= hi).sum(axis=1), n - 1)
            if short.any():
                low[short] = np.minimum((full <= lo).sum(axis=1), n - 1)
                high[short] = np.minimum((full <= hi).sum(axis=1), n - 1)
            out[:, j] = ranked[low] + (h - lo) * (ranked[high] - ranked[low])
        return out
    raise ValueError(f"unknown metric {name!r} (known: {', '.join(METRICS)})")


def bootstrap_metric(
    values: ArrayLike, name: str, beta: float, n_boot: int = N_BOOT, seed: int = 0
) -> tuple[Array, Array]:
    """The metric of every column, and of every column under each paired resample of grids.

    Args:
        values: ``[n_grids, m]`` landing values, rows aligned by grid.
        name: ``mean``, ``p1`` or ``ce``.
        beta: β of the CE (the metric's β, model §7).
        n_boot: Number of resamples.
        seed: Seed of the resampling (the same seed gives the same resamples for every
            metric and every set of columns of the same length).

    Returns:
        ``(point [m], boot [n_boot, m])``.

    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]
    if v.ndim != 2 or v.shape[0] == 0:
        raise ValueError("paired values must be a non-empty [n_grids, m] array")
    point = metric(v, name, beta, axis=0)
    boots = [_resampled_metric(v, c, name, beta) for c in _resamples(v.shape[0], n_boot, seed)]
    return point, np.concatenate(boots, axis=0)


def interval(boot: ArrayLike, level: float = 0.95) -> tuple[float, float]:
    """Percentile interval of a bootstrap sample of a statistic."""
    tail = 50.0 * (1.0 - level)
    lo, hi = np.percentile(np.asarray(boot, dtype=np.float64), [tail, 100.0 - tail])
    return float(lo), float(hi)


@dataclass(frozen=True)
class PairedComparison:
    """Policy A against policy B on the same ``n`` grids; every difference is A − B.

    ``wins``/``ties``/``losses`` count grids where A landed higher / equal (within
    :data:`TIE_TOLERANCE`) / lower. ``*_lo``/``*_hi`` bound paired-bootstrap 95 % intervals.
    """

    n: int
    wins: int
    ties: int
    losses: int
    mean: float
    mean_lo: float
    mean_hi: float
    p1: float
    p1_lo: float
    p1_hi: float
    ce: float
    ce_lo: float
    ce_hi: float

    def to_dict(self) -> dict[str, float]:
        """Plain dict, for tables."""
        return asdict(self)

    def bounds(self, name: str) -> tuple[float, float, float]:
        """(difference, low, high) of one metric."""
        return getattr(self, name), getattr(self, f"{name}_lo"), getattr(self, f"{name}_hi")


def paired_compare(
    a: ArrayLike, b: ArrayLike, beta: float, n_boot: int = N_BOOT, seed: int = 0
) -> PairedComparison:
    """Compare landing values ``a`` and ``b`` of two policies on the same grids (``a[i]`` and
    ``b[i]`` on grid i): per-grid win/tie/loss and paired-bootstrap intervals of the
    difference of mean, P1 and CE (CE at the metric's ``beta``).
    """
    va = np.asarray(a, dtype=np.float64)
    vb = np.asarray(b, dtype=np.float64)
    if va.shape != vb.shape or va.ndim != 1 or va.size == 0:
        raise ValueError("paired_compare needs two non-empty 1-D arrays of the same length")
    diff = va - vb
    ties = np.abs(diff) <= TIE_TOLERANCE
    out: dict[str, float] = {}
    both = np.stack([va, vb], axis=1)
    for name in METRICS:
        point, boot = bootstrap_metric(both, name, beta, n_boot, seed)
        lo, hi = interval(boot[:, 0] - boot[:, 1])
        out[name], out[f"{name}_lo"], out[f"{name}_hi"] = float(point[0] - point[1]), lo, hi
    return PairedComparison(
        n=int(va.size),
        wins=int(np.sum((diff > 0) & ~ties)),
        ties=int(np.sum(ties)),
        losses=int(np.sum((diff < 0) & ~ties)),
        **out,
    )


@dataclass(frozen=True)
class Contrast:
    """A statistic of several aligned policies with its paired-bootstrap 95 % interval."""

    n: int
    value: float
    lo: float
    hi: float


def linear_contrast(
    values: ArrayLike,
    weights: ArrayLike,
    name: str,
    beta: float,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> Contrast:
    """Σ_j w_j·metric(column j), e.g. a gap in one regime minus the gap in another, with a
    bootstrap that resamples grids jointly for every column.
    """
    w = np.asarray(weights, dtype=np.float64)
    point, boot = bootstrap_metric(values, name, beta, n_boot, seed)
    lo, hi = interval(boot @ w)
    return Contrast(int(np.asarray(values).shape[0]), float(point @ w), lo, hi)


def spread(
    values: ArrayLike, name: str, beta: float, n_boot: int = N_BOOT, seed: int = 0
) -> tuple[float, Array]:
    """Max − min of the metric over the columns (one column per parameter value) and its
    bootstrap sample ``[n_boot]`` (grids resampled jointly).
    """
    point, boot = bootstrap_metric(values, name, beta, n_boot, seed)
    return float(point.max() - point.min()), boot.max(axis=1) - boot.min(axis=1)


def spread_difference(
    first: ArrayLike, second: ArrayLike, name: str, beta: float, n_boot: int = N_BOOT, seed: int = 0
) -> tuple[Contrast, Contrast, Contrast]:
    """The spread over its parameter of ``first`` ``[n, m1]`` and of ``second`` ``[n, m2]`` (the
    same grids), and spread(first) − spread(second), each with a paired-bootstrap interval.
    """
    a = np.asarray(first, dtype=np.float64)
    b = np.asarray(second, dtype=np.float64)
    if a.shape[0] != b.shape[0]:
        raise ValueError("spread_difference needs the same grids (rows) for both families")
    spread_a, boot_a = spread(a, name, beta, n_boot, seed)
    spread_b, boot_b = spread(b, name, beta, n_boot, seed)  # same seed: the same resamples
    n = int(a.shape[0])
    return (
        Contrast(n, spread_a, *interval(boot_a)),
        Contrast(n, spread_b, *interval(boot_b)),
        Contrast(n, spread_a - spread_b, *interval(boot_a - boot_b)),
    )
