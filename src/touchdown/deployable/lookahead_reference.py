"""The plain twin of :mod:`touchdown.deployable.lookahead`: the same recursion, written as one.

Slow and readable; a test holds the compiled search equal to it (same actions, Q to 1e-9),
given the same belief, settings and common random numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from touchdown.deployable.predictive import LookLaw
from touchdown.grid import ACTIONS, NONE, footprint_offsets, is_lateral, move
from touchdown.params import Params

Array = NDArray[np.float64]


def _ce(values: list[float], weights: list[float], beta: float, entropic: bool) -> float:
    """CE_β of a discrete law (−(1/β) log Σ w e^(−βv), by log-sum-exp), or its mean."""
    if not entropic:
        return float(sum(w * v for w, v in zip(weights, values, strict=True)))
    exps = [-beta * v + math.log(w) for v, w in zip(values, weights, strict=True)]
    top = max(exps)
    return -(top + math.log(sum(math.exp(e - top) for e in exps))) / beta


class ReferenceLookahead:
    """W and Q of the module docstring of :mod:`touchdown.deployable.lookahead`, recursively."""

    def __init__(
        self, params: Params, law: LookLaw, gh: tuple[Array, Array], entropic: bool = True
    ):
        self.p = params
        self.law = law
        self.gh_x, self.gh_w = gh
        self.entropic = entropic
        self.half_beta = 0.5 * params.beta if entropic else 0.0
        self.offsets = footprint_offsets(params.z0, params.theta, max(params.rows, params.cols) - 1)

    def term(self, mu: Array, var: Array, c: tuple[int, int]) -> float:
        """A landed cell's CE μ − (β/2)σ² (μ for the mean objective)."""
        return float(mu[c] - self.half_beta * var[c])

    def refined(
        self, var: Array, s: tuple[int, int], zp: int, reach: int | None = None
    ) -> list[tuple[tuple[int, int], float]]:
        """The cells a look at (s, zp) refines, footprint order, with their σ'² (only those
        within L1 distance ``reach`` of s, if given).
        """
        ptr, di, dj = self.offsets
        out = []
        for k in range(ptr[zp], ptr[zp + 1]):
            if reach is not None and abs(int(di[k])) + abs(int(dj[k])) > reach:
                continue
            c = (s[0] + int(di[k]), s[1] + int(dj[k]))
            if 0 <= c[0] < self.p.rows and 0 <= c[1] < self.p.cols:
                vp = float(self.law.posterior_var(var[c], zp))
                if vp < var[c]:
                    out.append((c, vp))
        return out

    def outcomes(
        self, mu: Array, var: Array, s: tuple[int, int], zp: int, xi: Array,
        reach: int | None = None,
    ) -> list[tuple[float, Array, Array]]:  # fmt: skip
        """(weight, μ', σ'²) for each outcome of the look at (s, zp) (one, if it refines
        nothing; Gauss–Hermite nodes for one cell; the rows of ``xi`` for several); with
        ``reach``, only the refined cells within it count.
        """
        cells = self.refined(var, s, zp, reach)
        if not cells:
            return [(1.0, mu, var)]
        draws: list[tuple[float, list[float]]]
        if len(cells) == 1:
            draws = [(float(w), [float(x)]) for x, w in zip(self.gh_x, self.gh_w, strict=True)]
        else:
            draws = [(1.0 / xi.shape[0], [float(v) for v in row]) for row in xi]
        out = []
        for weight, row in draws:
            mu2, var2 = mu.copy(), var.copy()
            for k, (c, vp) in enumerate(cells):
                mu2[c] = mu[c] + float(self.law.innovation_sd(var[c], vp)) * row[k]
                var2[c] = vp
            out.append((weight, mu2, var2))
        return out

    def kg(self, mu: Array, var: Array, s: tuple[int, int], zp: int, xi_kg: Array) -> float:
        """W(b, s, zp, 1): the knowledge gradient over the look at (s, zp)."""
        values, weights = [], []
        for weight, mu2, var2 in self.outcomes(mu, var, s, zp, xi_kg, reach=zp):
            best = -math.inf
            for i in range(self.p.rows):
                for j in range(self.p.cols):
                    d = abs(i - s[0]) + abs(j - s[1])
                    if d <= zp:
                        best = max(best, self.term(mu2, var2, (i, j)) - self.p.c_move * d)
            values.append(best)
            weights.append(weight)
        return _ce(values, weights, self.p.beta, self.entropic)

    def w(
        self, mu: Array, var: Array, s: tuple[int, int], zp: int, d: int,
        xi_tree: Array, xi_kg: Array, level: int = 0,
    ) -> float:  # fmt: skip
        """W(b, s, zp, d)."""
        if zp == 0:
            return self.term(mu, var, s)
        if d == 1:
            return self.kg(mu, var, s, zp, xi_kg)
        values, weights = [], []
        for weight, mu2, var2 in self.outcomes(mu, var, s, zp, xi_tree[level]):
            best = -math.inf
            for a in range(len(ACTIONS)):
                nxt = move(s, a, (self.p.rows, self.p.cols))
                cost = self.p.c_move if is_lateral(a) else 0.0
                best = max(
                    best, self.w(mu2, var2, nxt, zp - 1, d - 1, xi_tree, xi_kg, level + 1) - cost
                )
            values.append(best)
            weights.append(weight)
        return _ce(values, weights, self.p.beta, self.entropic)

    def search(
        self, mu: Array, var: Array, s: tuple[int, int], z: int, d: int,
        xi_tree: Array, xi_kg: Array,
    ) -> tuple[int, Array]:  # fmt: skip
        """(action, Q) of one decision; ``mu``, ``var`` are ``[rows, cols]``."""
        q = np.empty(len(ACTIONS))
        for a in range(len(ACTIONS)):
            nxt = move(s, a, (self.p.rows, self.p.cols))
            cost = self.p.c_move if is_lateral(a) else 0.0
            q[a] = self.w(mu, var, nxt, z - 1, d, xi_tree, xi_kg) - cost
        best = NONE
        for a in range(NONE):
            if q[a] > q[best]:
                best = a
        return best, q
