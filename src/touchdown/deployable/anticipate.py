"""``anticipate``: target the cell whose last looks are worth most, then look ahead exactly.

A deployable planner (model §12) past the paper's one-step rules. ``lookahead`` with its
one-step knowledge-gradient leaf is indifferent to *when* it reaches a cell — the leaf counts
only the next look, and the travel cost is the same now or later — so at high altitude it
holds (``none`` wins the ties) and reaches its target late, and the looks that matter, the
single-cell looks of the last altitudes, land on cells it does not land on (measured in
docs/model.md §12). ``anticipate`` scores each cell c by

    J(c) = W(b, c, z_a, z_a),

the exact certainty equivalent of standing at c at altitude z_a (``z-anticipate``, default the
number of single-cell looks, 2 at θ = π/8) before its look and playing the last z_a looks
optimally — a cell's value *with* the option of switching to a neighbour after seeing it —
and, above ``z-lookahead``, steps toward the first row-major maximiser of J(c) − c_move·d(c)
over the cells it can reach by altitude z_a (the step rule of §5). At and below
``z-lookahead`` it is the exact lookahead (depth = altitude). J is recomputed only where
the belief changed within distance z_a of a cell since the last decision.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import binary_dilation

from touchdown.deployable.lookahead import LookaheadPolicy, load_kernels, two_look_values
from touchdown.deployable.predictive import one_cell_looks
from touchdown.deployable.settings import LookaheadSettings, _SpecLike, lookahead_settings
from touchdown.grid import step_toward, unravel
from touchdown.params import Params
from touchdown.sensing import Belief
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


def single_cell_looks(params: Params) -> int:
    """The largest altitude z_a ≤ z0 such that every look at 1 … z_a sees one cell (§3)."""
    return max(one_cell_looks(params, params.z0), 1)


def dependence(params: Params, z_a: int) -> NDArray[np.bool_]:
    """The offsets whose belief J(c) reads: the landing cells within L1 distance z_a when
    every look at 1 … z_a sees one cell, else also the footprints of those looks (a square
    of half-width z_a + ⌈r(z_a)⌉, generous).
    """
    radius = z_a * float(np.tan(params.theta))
    if radius + 1e-9 < 1.0:
        offsets = np.arange(-z_a, z_a + 1)
        return np.abs(offsets[:, None]) + np.abs(offsets[None, :]) <= z_a
    half = z_a + int(np.ceil(radius))
    return np.ones((2 * half + 1, 2 * half + 1), dtype=bool)


class AnticipatePolicy(LookaheadPolicy):
    """``anticipate`` (module docstring); ``last_target`` the cell it steps toward."""

    def __init__(self, params: Params, settings: LookaheadSettings | None = None):
        super().__init__(params, settings)
        self.z_a = min(single_cell_looks(params), params.z0)
        shape = (params.rows, params.cols)
        self._value = np.zeros(params.rows * params.cols)
        self._seen_mu: Array | None = None
        self._seen_var = np.zeros(shape)
        self._diamond = dependence(params, self.z_a)
        # the draws of J's multi-cell looks (none at θ = π/8) are fixed for the episode
        # J looks at altitudes z_a … 1: the widest of those footprints
        width = int(np.max(np.diff(self._off_ptr[: self.z_a + 2]), initial=1))
        m = self.settings.samples
        self._xi_tree = self._rng.standard_normal((max(self.z_a - 1, 1), m, width))
        self._xi_kg = self._rng.standard_normal((m, width))

    def horizon(self, z: int) -> int:
        """At and below ``z_lookahead`` the whole way to touchdown."""
        return z

    def anticipated(self, mu: Array, var: Array) -> Array:
        """J(c) of every cell, ``[rows * cols]``, recomputed where the belief changed."""
        p = self.params
        shape = (p.rows, p.cols)
        if self._seen_mu is None:
            dirty = np.ones(shape, dtype=bool)
        else:
            changed = (mu.reshape(shape) != self._seen_mu) | (var.reshape(shape) != self._seen_var)
            dirty = binary_dilation(changed, self._diamond) if changed.any() else changed
        self._seen_mu = mu.reshape(shape).copy()
        self._seen_var = var.reshape(shape).copy()
        cells = np.flatnonzero(dirty)
        if cells.size:
            self._value[cells] = two_look_values(
                mu, var, cells, self.z_a, p.rows, p.cols,
                self._off_ptr, self._off_di, self._off_dj,
                self.law.code, self.law.variance, self.law.sigma_new,
                p.c_move, p.beta, self.settings.objective == "entropic",
                self._gh_x, self._gh_w, self._xi_tree, self._xi_kg,
            )  # fmt: skip
        return self._value

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Exact lookahead at and below ``z_lookahead``, else a step toward argmax J − c·d."""
        if z <= max(self.settings.z_lookahead, self.z_a):
            return super().act(belief, cell, z)
        p = self.params
        rows, cols = belief.mu.shape
        mu = np.array(belief.mu, dtype=np.float64).ravel()
        var = np.square(np.asarray(belief.sigma, dtype=np.float64)).ravel()
        value = self.anticipated(mu, var)
        ii, jj = np.divmod(np.arange(rows * cols), cols)
        dist = np.abs(ii - cell[0]) + np.abs(jj - cell[1])
        objective = np.where(dist <= z - self.z_a, value - p.c_move * dist, -np.inf)
        target = int(np.argmax(objective))
        self.last_target = target
        self.last_q = None
        return step_toward(cell, unravel(target, (rows, cols)), (rows, cols))


def build_anticipate(spec: _SpecLike, params: Params, terrain: Terrain) -> AnticipatePolicy:
    """The builder registered for ``anticipate``: reads the spec and the problem, not Y."""
    del terrain  # a deployable planner never reads the world (§12)
    policy = AnticipatePolicy(params, lookahead_settings(spec))
    load_kernels()
    return policy


__all__ = ["AnticipatePolicy", "build_anticipate", "single_cell_looks"]
