"""The predictive law of a look, as the deployable planners of model §12 read it.

A look at altitude z from cell s refines every cell c of the footprint F(s, z). Its outcome,
as the lander can predict it from its belief alone, moves the mean and shrinks the variance:

    σ'(c)² = predicted variance after the look (the sensor model's ``predicted_sigma``, §10),
    μ'(c)  = μ(c) + a(c)·ξ(c),   ξ(c) ~ N(0, 1) independently per cell,

with the move's sd a(c) the sensor's (:func:`innovation_sd`). For ``gaussian``
a = √(σ² − σ'²), and the law is exact: the outcome o(c) ~ N(μ(c), σ(c)² + s(z)²) and the
Kalman update make μ' Gaussian with the preposterior variance σ² − σ'² (the law of total
variance). For ``designed`` the update is not a posterior: a look sets μ = prior + w(z)·Δ, so
its move is (w(z) − w(z_prev))·Δ with Δ ~ N(0, σ_noise²) (§2), of sd
σ_noise·(w(z) − w(z_prev)) = σ − σ' with the designed σ' = min(σ, σ_new(z)). The planners take
a = σ − σ': each move's exact marginal law, the moves of one cell taken as independent (their
correlation — every move a multiple of the same Δ — is what ``decode`` reads, §11). It is
misspecified there, as ``mcts-belief``'s world model is (docs/model.md §12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown.deployable.settings import PREDICTIVE_SENSORS
from touchdown.errors import TouchdownError
from touchdown.kernels import njit_plain
from touchdown.params import Params
from touchdown.sensing import sigma_after
from touchdown.sensors import measurement_variance

Array = NDArray[np.float64]

#: Law codes of the compiled searches: the designed min rule and the Kalman rule.
LAW_DESIGNED, LAW_GAUSSIAN = 0, 1


@dataclass(frozen=True)
class LookLaw:
    """The predictive law of a look at each altitude z = 0 … z0.

    Attributes:
        code: :data:`LAW_DESIGNED` or :data:`LAW_GAUSSIAN`.
        variance: ``[z0 + 1]`` measurement variance s(z)² (gaussian; ``inf`` where a look
            carries nothing, 0 at z = 0); unused (``inf``) for designed.
        sigma_new: ``[z0 + 1]`` σ_new(z) = σ_noise·(1 − w(z)) (designed; §3).

    """

    code: int
    variance: Array
    sigma_new: Array

    def posterior_var(self, var: Array | float, z: int) -> Array:
        """σ'² after one look at altitude ``z``, elementwise on ``var`` = σ² (§10, §12)."""
        v = np.asarray(var, dtype=np.float64)
        if self.code == LAW_DESIGNED:
            return np.minimum(v, self.sigma_new[z] ** 2)
        s2 = float(self.variance[z])
        if math.isinf(s2):
            return v.copy()
        if s2 == 0.0:
            return np.zeros_like(v)
        return v * s2 / (v + s2)

    def innovation_sd(self, var: Array | float, var_post: Array | float) -> Array:
        """The sd a of μ's move in a look that takes σ² = ``var`` to σ'² = ``var_post``,
        elementwise (module docstring).
        """
        v = np.asarray(var, dtype=np.float64)
        vp = np.asarray(var_post, dtype=np.float64)
        if self.code == LAW_DESIGNED:
            return np.sqrt(v) - np.sqrt(vp)
        return np.sqrt(np.maximum(v - vp, 0.0))


@njit_plain
def innovation_sd(code: int, var: float, var_post: float) -> float:
    """Compiled :meth:`LookLaw.innovation_sd` of one cell: σ − σ' (designed) or √(σ² − σ'²)."""
    if code == LAW_DESIGNED:
        return math.sqrt(var) - math.sqrt(var_post)
    return math.sqrt(max(var - var_post, 0.0))


@njit_plain
def posterior_var(code: int, var: float, s2: float, sn2: float) -> float:
    """Compiled :meth:`LookLaw.posterior_var` of one cell: σ'² after a look of measurement
    variance ``s2`` (gaussian) or with σ_new² = ``sn2`` (designed).
    """
    if code == LAW_DESIGNED:
        return min(var, sn2)
    if math.isinf(s2):
        return var
    if s2 == 0.0:
        return 0.0
    return var * s2 / (var + s2)


def gauss_hermite(nodes: int) -> tuple[Array, Array]:
    """Probabilists' Gauss–Hermite nodes ξ_q and weights summing to 1: E[f(ξ)] ≈ Σ w_q f(ξ_q)."""
    x, w = np.polynomial.hermite_e.hermegauss(nodes)
    return np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(w / w.sum())


def one_cell_looks(params: Params, cap: int) -> int:
    """The largest L ≤ ``cap`` such that every look at altitude 1 … L sees one cell (§3):
    z·tan θ + 1e-9 < 1 (L = 2 at θ = π/8).
    """
    tan = math.tan(params.theta)
    looks = 0
    while looks < cap and (looks + 1) * tan + 1e-9 < 1.0:
        looks += 1
    return looks


def look_law(params: Params, who: str = "this planner") -> LookLaw:
    """The predictive law of ``params.sensor``; refused in one line under a sensor without one."""
    if params.sensor not in PREDICTIVE_SENSORS:
        raise TouchdownError(
            f"{who} needs the predictive law of a look, which sensor {params.sensor!r} does not "
            f"give (sensors with one: {', '.join(PREDICTIVE_SENSORS)})"
        )
    sigma_new = np.array([sigma_after(z, params) for z in range(params.z0 + 1)])
    if params.sensor == "gaussian":
        return LookLaw(LAW_GAUSSIAN, measurement_variance(params), sigma_new)
    return LookLaw(LAW_DESIGNED, np.full(params.z0 + 1, np.inf), sigma_new)
