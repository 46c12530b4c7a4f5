"""Metrics over a set of landing values (model §7), and the one name → metric registry.

A metric is a pure function ``metric(values, *, beta, tau)`` of a ``[..., n]`` array of landing
values that reduces the last axis (``[...]`` out): the mean, the first percentile P1, the
certainty equivalent CE_β and the hazard rate P(v ≤ τ) are registered here, and a new one is
one function plus one :func:`register_metric` line. Summaries (:func:`summarize`,
:func:`touchdown.results.summarize`), paired tables (:func:`touchdown.results.paired_table`)
and the report all read :data:`METRICS`, so a registered metric gets its column (with a 95 %
bootstrap interval) in every one of them::

    import numpy as np
    from touchdown.metrics import register_metric

    @register_metric("p10", label="P10")
    def p10(values, *, beta, tau):
        return np.percentile(values, 10, axis=-1)

**The hazard threshold τ.** ``hazard-rate`` is the fraction of episodes whose landing value is
at most τ. On a DEM terrain (``lunar``, ``dem``, …) the hazard mapping gives a pad at or
beyond its slope or roughness limit Y = −10 (:data:`touchdown.dem.value.HAZARDOUS`), so there
τ = −10: the probability of landing on a hazard. The default terrain (model §2) has no
hazards; there τ = 0, the midpoint of the prior's range [−10, 10] and the value the linear
hazard mapping gives a pad at half of either limit (:func:`hazard_threshold`). A caller may
pass its own ``tau``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: τ of ``hazard-rate`` on the default terrain (model §2): the midpoint of the prior's range.
HAZARD_TAU_SMOOTH = 0.0
#: τ of ``hazard-rate`` on a DEM terrain: the value of a hazardous pad (model §2, DEMs).
HAZARD_TAU_DEM = -10.0
#: Resampled values held at once by a bootstrap (bounds its memory to about 64 MB).
_CHUNK_ELEMENTS = 8_000_000


class MetricFunction(Protocol):
    """A metric: ``[..., n]`` landing values in, ``[...]`` out (the last axis reduced)."""

    def __call__(self, values: Array, *, beta: float, tau: float) -> Array:
        """The metric of each row of ``values``."""
        ...


@dataclass(frozen=True)
class Metric:
    """A registered metric.

    Attributes:
        name: Its registry name, e.g. ``hazard-rate`` (what ``metrics=[...]`` lists).
        fn: The function (:class:`MetricFunction`).
        label: Its name in a table's header and a figure, e.g. ``P1``.
        higher_is_better: False for a metric to keep low (the hazard rate).

    """

    name: str
    fn: MetricFunction
    label: str
    higher_is_better: bool = True

    @property
    def column(self) -> str:
        """Its column in tables: the name with ``-`` as ``_`` (``hazard_rate``); the
        interval's bounds are ``{column}_lo`` and ``{column}_hi``.
        """
        return self.name.replace("-", "_")

    def __call__(self, values: ArrayLike, beta: float, tau: float) -> Array:
        """The metric along the last axis of ``values``."""
        return np.asarray(self.fn(np.asarray(values, dtype=np.float64), beta=beta, tau=tau))


#: Every metric, in the order of a table's columns.
METRICS: dict[str, Metric] = {}


def register_metric(
    name: str, label: str | None = None, higher_is_better: bool = True
) -> Callable[[MetricFunction], MetricFunction]:
    """Register ``fn`` under ``name`` so summaries, paired tables and reports show it.

    Registering a name again replaces it (in its place in the order).
    """

    def decorate(fn: MetricFunction) -> MetricFunction:
        METRICS[name] = Metric(name, fn, label or name, higher_is_better)
        return fn

    return decorate


def get_metric(name: str) -> Metric:
    """Look a metric up by name (or by its column); an unknown name raises a ValueError
    listing the known ones.
    """
    for metric in METRICS.values():
        if name in (metric.name, metric.column):
            return metric
    raise ValueError(f"unknown metric {name!r} (known: {', '.join(METRICS)})")


def chosen_metrics(names: Iterable[str] | None = None) -> list[Metric]:
    """The metrics ``names`` lists (every registered one if None), in registry order, each
    once.
    """
    if names is None:
        return list(METRICS.values())
    if isinstance(names, str):
        names = [names]
    picked = {get_metric(n).name for n in names}
    if not picked:
        raise ValueError("no metrics given")
    return [m for m in METRICS.values() if m.name in picked]


def hazard_threshold(terrains: Iterable[str] = ("smooth",)) -> float:
    """τ of ``hazard-rate`` for rows of these terrains (module docstring): 0 on the default
    terrain, −10 on DEM terrains.

    Raises:
        ValueError: The terrains mix the two (pooled rows have no one τ; pass ``tau``).

    """
    taus = {
        HAZARD_TAU_SMOOTH if str(t).split("(")[0] == "smooth" else HAZARD_TAU_DEM for t in terrains
    }
    if len(taus) > 1:
        raise ValueError(
            "rows of the default terrain and of a DEM terrain have different hazard "
            "thresholds (0 and -10): summarize them apart (by terrain) or give tau"
        )
    return taus.pop() if taus else HAZARD_TAU_SMOOTH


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


@register_metric("mean", label="mean")
def mean_metric(values: Array, *, beta: float, tau: float) -> Array:
    """The mean landing value (§7)."""
    return np.asarray(np.mean(values, axis=-1))


@register_metric("p1", label="P1")
def p1_metric(values: Array, *, beta: float, tau: float) -> Array:
    """P1 = ``numpy.percentile(v, 1)``, linear interpolation (§7)."""
    return np.asarray(np.percentile(values, 1, axis=-1))


@register_metric("ce", label="CE")
def ce_metric(values: Array, *, beta: float, tau: float) -> Array:
    """CE_β by log-sum-exp (§7)."""
    return np.asarray(certainty_equivalent(values, beta, axis=-1))


@register_metric("hazard-rate", label="hazard rate", higher_is_better=False)
def hazard_rate(values: Array, *, beta: float, tau: float) -> Array:
    """P(v ≤ τ): the fraction of episodes that landed at or below the hazard threshold τ
    (module docstring).
    """
    return np.asarray(np.mean(values <= tau, axis=-1))


def _resample_chunks(n: int, n_boot: int, seed: int) -> Iterable[NDArray[np.intp]]:
    """Bootstrap index resamples ``[chunk, n]`` of n values, from one seeded stream (the
    same seed gives the same resamples to every metric and to both sides of a pair).
    """
    rng = np.random.default_rng(seed)
    chunk = max(1, min(n_boot, _CHUNK_ELEMENTS // max(1, n)))
    done = 0
    while done < n_boot:
        size = min(chunk, n_boot - done)
        yield rng.integers(0, n, size=(size, n))
        done += size


def bootstrap(
    values: ArrayLike,
    metrics: Sequence[Metric],
    beta: float,
    tau: float,
    n_boot: int = 1000,
    seed: int = 0,
) -> dict[str, Array]:
    """Each metric of ``values`` ``[m, n]`` (m aligned samples, e.g. two policies on the same
    n grids) under the same ``n_boot`` resamples of the n positions: ``{name: [n_boot, m]}``.
    """
    v = np.atleast_2d(np.asarray(values, dtype=np.float64))
    out: dict[str, list[Array]] = {m.name: [] for m in metrics}
    for idx in _resample_chunks(v.shape[1], n_boot, seed):
        resampled = v[:, idx]  # [m, chunk, n]
        for m in metrics:
            out[m.name].append(np.moveaxis(m(resampled, beta, tau), 0, -1))
    return {name: np.concatenate(parts, axis=0) for name, parts in out.items()}


def interval(boot: ArrayLike, level: float = 0.95) -> tuple[float, float]:
    """Percentile interval of a bootstrap sample."""
    tail = 50.0 * (1.0 - level)
    lo, hi = np.percentile(np.asarray(boot, dtype=np.float64), [tail, 100.0 - tail])
    return float(lo), float(hi)


@dataclass(frozen=True)
class Summary:
    """The §7 metrics of one policy's landing values: every registered metric (or those
    asked for) with a 95 % percentile-bootstrap interval, and P5, minimum and std.

    Attributes read as ``s.mean``, ``s.p1_lo``, ``s.hazard_rate_hi``, … (a metric's column,
    :attr:`Metric.column`); :meth:`to_dict` is the row of a table.
    """

    n: int
    estimates: Mapping[str, tuple[float, float, float]]
    p5: float
    minimum: float
    std: float
    tau: float = field(default=HAZARD_TAU_SMOOTH)

    def __getattr__(self, name: str) -> float:
        estimates = self.__dict__.get("estimates", {})
        for suffix, at in (("_lo", 1), ("_hi", 2), ("", 0)):
            base = name[: len(name) - len(suffix)] if suffix else name
            if name.endswith(suffix) and base in estimates:
                return estimates[base][at]
        raise AttributeError(name)

    def to_dict(self) -> dict[str, float]:
        """Plain dict, for tables: n, each metric and its bounds, P5, minimum, std."""
        row: dict[str, float] = {"n": self.n}
        for column, (value, lo, hi) in self.estimates.items():
            row.update({column: value, f"{column}_lo": lo, f"{column}_hi": hi})
        row.update(p5=self.p5, minimum=self.minimum, std=self.std)
        return row


def summarize(
    values: ArrayLike,
    beta: float,
    n_boot: int = 1000,
    seed: int = 0,
    tau: float = HAZARD_TAU_SMOOTH,
    metrics: Iterable[str] | None = None,
) -> Summary:
    """All §7 metrics of ``values``, each with a percentile-bootstrap 95 % interval.

    Args:
        values: Landing values ``[n]``.
        beta: β of the CE (model §7).
        n_boot: Bootstrap resamples.
        seed: Seed of the resampling: a summary is reproducible.
        tau: Hazard threshold of ``hazard-rate`` (module docstring).
        metrics: Names of registered metrics (every one if None).

    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size == 0:
        raise ValueError("summarize needs a non-empty 1-D array of landing values")
    chosen = chosen_metrics(metrics)
    boots = bootstrap(v, chosen, beta, tau, n_boot, seed)
    estimates = {}
    for m in chosen:
        point = float(m(v, beta, tau))
        estimates[m.column] = (point, *interval(boots[m.name][:, 0]))
    return Summary(
        n=int(v.size),
        estimates=estimates,
        p5=float(np.percentile(v, 5)),
        minimum=float(v.min()),
        std=float(v.std(ddof=1)) if v.size > 1 else 0.0,
        tau=float(tau),
    )


def summary_columns(present: Iterable[str] | None = None, intervals: bool = True) -> list[str]:
    """The metric columns of a summary table in registry order (each with ``_lo``/``_hi``
    unless ``intervals`` is False), then P5, minimum, std; only those in ``present`` if given.
    """
    columns = []
    for m in METRICS.values():
        columns += [m.column, f"{m.column}_lo", f"{m.column}_hi"] if intervals else [m.column]
    columns += ["p5", "minimum", "std"]
    if present is None:
        return columns
    have = set(present)
    return [c for c in columns if c in have]


def paired_difference(
    a: ArrayLike,
    b: ArrayLike,
    beta: float,
    tau: float,
    n_boot: int = 2000,
    seed: int = 0,
    metrics: Iterable[str] | None = None,
) -> dict[str, float]:
    """metric(a) − metric(b) of two policies on the same grids (``a[i]``, ``b[i]`` on grid i)
    for each metric, with a paired-bootstrap 95 % interval (grids resampled for both):
    ``{column: diff, column_lo: …, column_hi: …}``.
    """
    both = np.stack([np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)])
    chosen = chosen_metrics(metrics)
    boots = bootstrap(both, chosen, beta, tau, n_boot, seed)
    out: dict[str, float] = {}
    for m in chosen:
        point = m(both, beta, tau)
        lo, hi = interval(boots[m.name][:, 0] - boots[m.name][:, 1])
        out.update({m.column: float(point[0] - point[1]), f"{m.column}_lo": lo,
                    f"{m.column}_hi": hi})  # fmt: skip
    return out
