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

from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: The metrics a paired comparison reports, in order.
METRICS = ("mean", "p1", "ce")
#: Landing values closer than this count as a tie (the same cell gives the same value).
TIE_TOLERANCE = 1e-9
#: Resamples of the bootstrap by default.
N_BOOT = 2000
#: Resample counts held at once (8 MB: a chunk that stays in cache draws and counts several
#: times faster than a large one; the chunking never changes the resamples, see _draw).
_CHUNK_ELEMENTS = 1_000_000
#: Resample sets of at most this many counts are kept between calls (:class:`_KeptResamples`).
_CACHE_ELEMENTS = 200_000_000
#: Bytes of kept resample counts, in all.
_KEPT_BYTES = 1_000_000_000
#: A resample whose own largest −β·v lies more than this below the whole sample's gets its
#: log-sum-exp shifted by its own maximum (below it the shared shift cannot underflow: every
#: term that matters is above e^(−300 − 40), a normal double).
_LSE_GUARD = 300.0
#: Generator states of the resampling streams after some resamples, per (n, seed, resamples
#: drawn), so a larger bootstrap continues where a smaller one stopped (:func:`resampled`).
_STATES: dict[tuple[int, int, int], dict[str, Any]] = {}
#: Most states kept (each a few hundred bytes).
_MAX_STATES = 4096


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


def _resamples(n: int, stop: int, seed: int, start: int = 0) -> Iterator[NDArray[np.float64]]:
    """Resamples ``start`` … ``stop`` − 1 of n grids as counts ``[chunk, n]`` (how often each
    grid is drawn), from one seeded stream of grid indices (``default_rng(seed)``), so every
    metric and every set of columns of the same grids sees the same resamples, and resample r
    is the same whatever ``start`` and ``stop``: a bootstrap of B' resamples begins with the
    one of B < B'. The latest (n, n_boot, seed) from 0 up to :data:`_CACHE_ELEMENTS` counts
    are kept, :data:`_KEPT_BYTES` in all (a report evaluates many contrasts on the same
    grids); larger ones, and the continuations of a bootstrap, are drawn chunk by chunk, never
    held whole.
    """
    if start == 0 and n * stop <= _CACHE_ELEMENTS:
        for kept in _cached_resamples(n, stop, seed):
            yield kept.astype(np.float64)
        return
    rng = np.random.default_rng(seed)
    done = 0
    known = [d for (m, s, d) in _STATES if m == n and s == seed and d <= start]
    if known:  # continue the stream from the furthest state at or before ``start``
        done = max(known)
        rng.bit_generator.state = _STATES[(n, seed, done)]
    for chunk in _draw(n, stop - done, rng, seed, done):
        size = chunk.shape[0]
        if done + size > start:
            yield chunk[max(0, start - done) :]
        done += size


class _KeptResamples:
    """The resample counts of the last (n, n_boot, seed) asked for, up to
    :data:`_KEPT_BYTES` in all (the newest always kept), as the smallest unsigned integers
    that hold n: ``paper-large``'s 10,000 resamples of 20,000 grids take 8 s to draw, 400 MB
    to keep and under 0.2 s to widen back to floats.
    """

    def __init__(self) -> None:
        self._kept: OrderedDict[tuple[int, int, int], tuple[NDArray[np.integer], ...]] = (
            OrderedDict()
        )

    def __call__(self, n: int, n_boot: int, seed: int) -> tuple[NDArray[np.integer], ...]:
        key = (n, n_boot, seed)
        if key in self._kept:
            self._kept.move_to_end(key)
            return self._kept[key]
        kind: type[np.integer] = np.uint16 if n < 2**16 else np.uint32
        drawn = _draw(n, n_boot, np.random.default_rng(seed), seed, 0)
        chunks: tuple[NDArray[np.integer], ...] = tuple(c.astype(kind) for c in drawn)
        for chunk in chunks:
            chunk.flags.writeable = False
        self._kept[key] = chunks
        while len(self._kept) > 1 and self.nbytes() > _KEPT_BYTES:
            self._kept.popitem(last=False)
        return chunks

    def nbytes(self) -> int:
        """Bytes held."""
        return sum(c.nbytes for chunks in self._kept.values() for c in chunks)

    def cache_clear(self) -> None:
        """Forget every kept resample set."""
        self._kept.clear()


_cached_resamples = _KeptResamples()


def _draw(
    n: int, n_boot: int, rng: np.random.Generator, seed: int, done: int
) -> Iterator[NDArray[np.float64]]:
    """``n_boot`` resamples from ``rng`` (``done`` resamples into the stream of (n, seed)), in
    chunks of at most :data:`_CHUNK_ELEMENTS` counts. The stream's values do not depend on
    the chunks (the generator hands out the same integers in one call or several), and its
    state after the last chunk is kept in :data:`_STATES`.
    """
    chunk = max(1, min(n_boot, _CHUNK_ELEMENTS // max(1, n)))
    end = done + n_boot
    while done < end:
        size = min(chunk, end - done)
        drawn = rng.integers(0, n, size=(size, n))
        flat = (drawn + n * np.arange(size)[:, None]).ravel()
        yield np.bincount(flat, minlength=size * n).reshape(size, n).astype(np.float64)
        done += size
    if len(_STATES) >= _MAX_STATES:
        _STATES.pop(next(iter(_STATES)))
    _STATES[(n, seed, done)] = dict(rng.bit_generator.state)


def _resampled_metric(
    v: Array, counts: Array, name: str, beta: float, orders: list[NDArray[np.intp]] | None = None
) -> Array:
    """The metric of every column of ``v`` ``[n, m]`` under each resample ``counts``
    ``[B, n]``: ``[B, m]``, equal to the metric of the resampled values themselves (the
    percentile with numpy's linear interpolation), without building them. ``orders``: each
    column's stable ascending argsort, for ``p1`` (computed here when not given).
    """
    n = v.shape[0]
    if name == "mean":
        return np.asarray(counts @ v / n)
    if name == "ce":
        # log-sum-exp per resample: one matrix product shifted by the sample's maximum, and a
        # resample that misses the grids near that maximum (its own maximum far below it,
        # where the shared shift would underflow to log 0 = CE ∞) shifted by its own maximum
        x = -beta * v
        top = x.max(axis=0)
        with np.errstate(divide="ignore"):
            lse = np.log(counts @ np.exp(x - top) / n) + top
        for j in range(v.shape[1]):
            if top[j] - x[:, j].min() <= _LSE_GUARD:
                continue  # every resample's own maximum is within the guard of the shared one
            own = _resample_max(x[:, j], counts)
            far = np.flatnonzero(top[j] - own > _LSE_GUARD)
            if far.size:
                # undrawn grids above a resample's maximum have count 0: clip, never overflow
                terms = counts[far] * np.exp(np.minimum(x[None, :, j] - own[far, None], 0.0))
                lse[far, j] = np.log(terms.sum(axis=1) / n) + own[far]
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
            order = orders[j] if orders is not None else np.argsort(v[:, j], kind="stable")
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


def _resample_max(x: Array, counts: Array) -> Array:
    """The largest value of ``x`` ``[n]`` drawn by each resample ``counts`` ``[B, n]``: ``[B]``
    (the first drawn grid in descending order; the top 64 grids settle almost every resample).
    """
    order = np.argsort(-x, kind="stable")
    head = min(x.size, 64)
    drawn = counts[:, order[:head]] > 0
    first = np.argmax(drawn, axis=1)
    short = ~drawn.any(axis=1)
    if short.any():
        first[short] = np.argmax(counts[np.ix_(short, order)] > 0, axis=1)
    return np.asarray(x[order[first]])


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
    return metric(v, name, beta, axis=0), resampled(v, name, beta, 0, n_boot, seed)


def resampled(values: Array, name: str, beta: float, start: int, stop: int, seed: int) -> Array:
    """The metric of every column of ``values`` ``[n, m]`` under resamples ``start`` …
    ``stop`` − 1 of the seeded stream of :func:`bootstrap_metric`: ``[stop − start, m]``,
    rows ``start`` … ``stop`` − 1 of ``bootstrap_metric(values, …, n_boot=stop, seed)[1]``
    (the stream continues from a kept state, so a bootstrap grows without redrawing).
    """
    n = values.shape[0]
    orders = None
    if name == "p1":  # the columns' order, once for every chunk
        orders = [np.argsort(values[:, j], kind="stable") for j in range(values.shape[1])]
    chunks = [
        _resampled_metric(values, c, name, beta, orders) for c in _resamples(n, stop, seed, start)
    ]
    return np.concatenate(chunks, axis=0) if chunks else np.empty((0, values.shape[1]))


class Growing:
    """A bootstrap sample of a statistic that grows on demand (:attr:`Contrast.more`).

    ``statistic(start, stop)`` gives the statistic under resamples ``start`` … ``stop`` − 1
    (``[stop − start]``); calling the object with B returns the sample of the first B
    resamples, drawing only those not drawn yet — so doubling B up to 10⁶ costs about as much
    as one bootstrap of 10⁶, and the sample of B is the one a bootstrap of B resamples gives.
    """

    def __init__(self, first: Array, statistic: Callable[[int, int], Array]) -> None:
        self._sample = np.asarray(first, dtype=np.float64)
        self._statistic = statistic

    def __call__(self, n_boot: int) -> Array:
        """The sample of the first ``n_boot`` resamples ``[n_boot]``."""
        have = self._sample.size
        if n_boot > have:
            extra = np.asarray(self._statistic(have, n_boot), dtype=np.float64)
            self._sample = np.concatenate([self._sample, extra])
        return self._sample[:n_boot]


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
    """A statistic of several aligned policies with its paired-bootstrap 95 % interval.

    ``boot`` ``[n_boot]`` is the statistic under each resample of grids (what a verdict is
    decided on, :func:`sign_pvalues`); None for a contrast known without resampling.
    ``more(n_boot)``, where given, returns the same statistic's bootstrap sample of
    ``n_boot`` resamples (same seed; the first ``boot.size`` are ``boot``, only the rest are
    drawn, :class:`Growing`), for a p-value too close to its threshold to call (model §8).
    """

    n: int
    value: float
    lo: float
    hi: float
    boot: Array | None = field(default=None, compare=False, repr=False)
    more: Callable[[int], Array] | None = field(default=None, compare=False, repr=False)


def sign_pvalues(
    boot: ArrayLike, threshold: float = 0.0, tolerance: float = TIE_TOLERANCE
) -> tuple[float, float]:
    """One-sided bootstrap p-values of a statistic against ``threshold``: ``(above, below)``.

    ``above`` = (1 + #{b: D_b ≤ t + tol}) / (B + 1), small when nearly every resample lies
    above t; ``below`` = (1 + #{b: D_b ≥ t − tol}) / (B + 1). A resample within ``tolerance``
    of t (a P1 difference of two policies that landed alike on the grids that set it is
    exactly 0 on many resamples) counts *against* both sides, so a point mass at the
    threshold can never decide a side. They are the p-values the percentile interval
    inverts: the central 95 % interval lies above t + tol exactly when ``above`` < 0.025
    (up to the +1, which keeps a p-value from being 0).
    """
    d = np.asarray(boot, dtype=np.float64)
    if d.ndim != 1 or d.size == 0:
        raise ValueError("sign_pvalues needs a non-empty 1-D bootstrap sample")
    b = d.size
    above = (1.0 + np.count_nonzero(d <= threshold + tolerance)) / (b + 1.0)
    below = (1.0 + np.count_nonzero(d >= threshold - tolerance)) / (b + 1.0)
    return float(above), float(below)


def holm(pvalues: Sequence[float] | ArrayLike) -> Array:
    """Holm's step-down adjusted p-values (family-wise error at level α: reject where the
    adjusted p-value is ≤ α). The i-th smallest of m is multiplied by m − i + 1, then made
    non-decreasing in that order and capped at 1.
    """
    p = np.asarray(pvalues, dtype=np.float64)
    if p.ndim != 1:
        raise ValueError("holm needs a 1-D array of p-values")
    m = p.size
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(scaled) if m else scaled
    return adjusted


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
    sample = boot @ w
    lo, hi = interval(sample)
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]

    def statistic(start: int, stop: int) -> Array:  # the same statistic, further resamples
        return np.asarray(resampled(v, name, beta, start, stop, seed) @ w)

    more = Growing(sample, statistic)
    return Contrast(int(v.shape[0]), float(point @ w), lo, hi, sample, more)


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
    diff = boot_a - boot_b

    both = np.concatenate([a, b], axis=1)  # one pass over the resamples for both families

    def statistic(start: int, stop: int) -> Array:  # spread(first) − spread(second), further
        boot = resampled(both, name, beta, start, stop, seed)
        first_, second_ = boot[:, : a.shape[1]], boot[:, a.shape[1] :]
        return (first_.max(axis=1) - first_.min(axis=1)) - (
            second_.max(axis=1) - second_.min(axis=1)
        )

    more = Growing(diff, statistic)
    return (
        Contrast(n, spread_a, *interval(boot_a), boot_a),
        Contrast(n, spread_b, *interval(boot_b), boot_b),
        Contrast(n, spread_a - spread_b, *interval(diff), diff, more),
    )
