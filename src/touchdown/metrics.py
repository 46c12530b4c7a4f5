"""Metrics over a set of landing values (model §7)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


def certainty_equivalent(
    values: ArrayLike, beta: float, axis: int | None = None
) -> NDArray[np.float64] | float:
    """CE_β = −(1/β)·log((1/N)·Σ e^(−β v)), by log-sum-exp so it never overflows (§7)."""
    from scipy.special import logsumexp  # imported on first use: scipy is slow to import

    v = np.asarray(values, dtype=np.float64)
    n = v.shape[axis] if axis is not None else v.size
    ce = -(logsumexp(-beta * v, axis=axis) - math.log(n)) / beta
    return float(ce) if np.ndim(ce) == 0 else np.asarray(ce)


def p1(values: ArrayLike) -> float:
    """First percentile with linear interpolation (numpy's default), §7."""
    return float(np.percentile(np.asarray(values, dtype=np.float64), 1))


@dataclass(frozen=True)
class Summary:
    """The §7 metrics of one policy's landing values; ``*_lo``/``*_hi`` bound 95 % bootstrap
    intervals.
    """

    n: int
    mean: float
    mean_lo: float
    mean_hi: float
    p1: float
    p1_lo: float
    p1_hi: float
    p5: float
    minimum: float
    std: float
    ce: float
    ce_lo: float
    ce_hi: float

    def to_dict(self) -> dict[str, float]:
        """Plain dict, for tables."""
        return asdict(self)


def summarize(values: ArrayLike, beta: float, n_boot: int = 1000, seed: int = 0) -> Summary:
    """All §7 metrics, with percentile-bootstrap 95 % intervals of mean, P1 and CE.

    The bootstrap is seeded (``seed``), so a summary is reproducible.
    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size == 0:
        raise ValueError("summarize needs a non-empty 1-D array of landing values")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, v.size, size=(n_boot, v.size))
    resampled = v[idx]
    boot_mean = resampled.mean(axis=1)
    boot_ce = np.asarray(certainty_equivalent(resampled, beta, axis=1))
    mean_lo, mean_hi = np.percentile(boot_mean, [2.5, 97.5])
    ce_lo, ce_hi = np.percentile(boot_ce, [2.5, 97.5])
    p1_lo, p1_hi = np.percentile(np.percentile(resampled, 1, axis=1), [2.5, 97.5])
    return Summary(
        n=int(v.size),
        mean=float(v.mean()),
        mean_lo=float(mean_lo),
        mean_hi=float(mean_hi),
        p1=p1(v),
        p1_lo=float(p1_lo),
        p1_hi=float(p1_hi),
        p5=float(np.percentile(v, 5)),
        minimum=float(v.min()),
        std=float(v.std(ddof=1)) if v.size > 1 else 0.0,
        ce=float(certainty_equivalent(v, beta)),
        ce_lo=float(ce_lo),
        ce_hi=float(ce_hi),
    )
