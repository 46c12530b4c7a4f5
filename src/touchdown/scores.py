"""Closed-form cell scores ρ(μ, σ) of model §4, and the one name → function registry.

Every score is a pure, vectorised function ``score(mu, sigma, reachable, *, beta, alpha)``
of whole ``[rows, cols]`` arrays returning a ``[rows, cols]`` array. ``reachable`` is the
boolean mask of the current reachable set R_t (only the reachable-set entropic variants read
it). A new score is one function plus one :func:`register_score` line; this module imports
nothing but numpy and scipy.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


class Score(Protocol):
    """A cell score: ``[rows, cols]`` arrays in, ``[rows, cols]`` scores out."""

    def __call__(
        self, mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float
    ) -> Array:
        """Score every cell."""
        ...


SCORES: dict[str, Score] = {}


def register_score(name: str) -> Callable[[Score], Score]:
    """Register ``fn`` under ``name`` so planners, MCTS, the CLI and experiments see it."""

    def decorate(fn: Score) -> Score:
        SCORES[name] = fn
        return fn

    return decorate


def get_score(name: str) -> Score:
    """Look a score up by name; an unknown name raises a ValueError listing the known ones."""
    try:
        return SCORES[name]
    except KeyError:
        raise ValueError(f"unknown score {name!r} (known: {', '.join(SCORES)})") from None


@lru_cache(maxsize=256)
def cvar_coefficient(alpha: float) -> float:
    """k(α) = φ(Φ⁻¹(α))/α of the Gaussian lower-tail CVaR (§4)."""
    from scipy.special import ndtri  # imported on first use: scipy is slow to import

    z = float(ndtri(alpha))
    return math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi) / alpha


@lru_cache(maxsize=256)
def evar_coefficient(alpha: float) -> float:
    """k(α) = √(−2 ln α) of the Gaussian EVaR (§4)."""
    return math.sqrt(-2.0 * math.log(alpha))


def entropic(mu: Array, sigma: Array, sigma_ref: Array | float, beta: float) -> Array:
    """The entropic quantile score μ − (β/2)·σ_ref·σ (§4; the CE μ − βσ²/2 when σ_ref = σ)."""
    return mu - (0.5 * beta) * sigma_ref * sigma


@register_score("mean")
def mean_score(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """ρ = μ."""
    return mu


@register_score("entropic-cell")
def entropic_cell(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """σ_ref = σ of the cell itself: the Gaussian certainty equivalent μ − βσ²/2."""
    return entropic(mu, sigma, sigma, beta)


@register_score("entropic-max")
def entropic_max(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """σ_ref = max of σ over the reachable set R_t."""
    ref = float(np.max(sigma, where=reachable, initial=0.0))
    return entropic(mu, sigma, ref, beta)


@register_score("entropic-mean")
def entropic_mean(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """σ_ref = mean of σ over the reachable set R_t."""
    ref = float(np.mean(sigma[reachable]))  # pairwise sum of R_t in row-major order, / |R_t|
    return entropic(mu, sigma, ref, beta)


@register_score("entropic-min")
def entropic_min(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """σ_ref = min of σ over the reachable set R_t."""
    ref = float(np.min(sigma, where=reachable, initial=np.inf))
    return entropic(mu, sigma, ref, beta)


@register_score("cvar")
def cvar(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """Gaussian lower-tail CVaR_α = μ − σ·φ(Φ⁻¹(α))/α."""
    return mu - cvar_coefficient(alpha) * sigma


@register_score("evar")
def evar(mu: Array, sigma: Array, reachable: Mask, *, beta: float, alpha: float) -> Array:
    """Gaussian EVaR_α = μ − σ·√(−2 ln α)."""
    return mu - evar_coefficient(alpha) * sigma


#: The score functions of §4's table, which are elementwise apart from reductions over R_t
#: (planners may evaluate them on R_t's bounding window alone).
BUILTIN_SCORES: frozenset[Score] = frozenset(SCORES.values())
