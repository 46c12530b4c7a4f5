"""The five UCT baselines of model §6 as ordinary policies (``act(belief, cell, z)``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from touchdown import kernels
from touchdown.errors import TouchdownError
from touchdown.grid import footprint_offsets, l1_window, reachable_mask, reachable_window
from touchdown.mcts.blackbox import search_blackbox
from touchdown.mcts.blackbox_local import search_blackbox_local
from touchdown.mcts.frozen import search_frozen
from touchdown.mcts.settings import VARIANTS, MCTSSettings, _SpecLike, settings_from_spec
from touchdown.mcts.world import World
from touchdown.params import Params
from touchdown.scores import BUILTIN_SCORES, get_score
from touchdown.sensing import Belief, schedule, sigma_after
from touchdown.sensors import measurement_variance
from touchdown.terrain import Terrain

Array = NDArray[np.float64]

#: Rollout scores the look-simulating searches have compiled: name → kind (model §4).
SCORE_KINDS = kernels.SCORE_KINDS

#: Sensors whose looks the sampling searches simulate in compiled form (§10, §11).
COMPILED_SENSORS: tuple[str, ...] = ("designed", "gaussian")

#: The frozen-belief variants and the §4 score each searches on.
FROZEN_SCORES: dict[str, str] = {"mean": "mean", "cvar": "cvar", "entropic-max": "entropic-max"}


@dataclass(frozen=True)
class SearchResult:
    """One decision's search at the root.

    Attributes:
        action: The chosen action (highest mean Q, ties in action order).
        q: ``[5]`` mean return Q(root, a) per action (0 where untried).
        visits: ``[5]`` N(root, a) per action.

    """

    action: int
    q: Array
    visits: NDArray[np.int64]


def footprint_spans(
    off_ptr: NDArray[np.int64], off_di: NDArray[np.int64], off_dj: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The footprints of :func:`footprint_offsets` as row spans, for writing them row by row.

    Returns ``(ptr, di, lo, hi)``: altitude z's footprint is the cells (i + di[k], j + dj) with
    lo[k] ≤ dj ≤ hi[k], for k in ``ptr[z]:ptr[z + 1]``. Each row of a disc is one span, and
    the spans of an altitude come in increasing di, so a walk over them is row-major (the
    searches' ties to the lower index rely on it).
    """
    ptr = [0]
    all_di: list[int] = []
    all_lo: list[int] = []
    all_hi: list[int] = []
    for z in range(len(off_ptr) - 1):
        di = off_di[off_ptr[z] : off_ptr[z + 1]]
        dj = off_dj[off_ptr[z] : off_ptr[z + 1]]
        for row in np.unique(di):
            cols = dj[di == row]
            if not np.array_equal(cols, np.arange(cols.min(), cols.max() + 1)):
                raise AssertionError(f"footprint row {row} at altitude {z} is not one span")
            all_di.append(int(row))
            all_lo.append(int(cols.min()))
            all_hi.append(int(cols.max()))
        ptr.append(len(all_di))
    as_int = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    return as_int(ptr), as_int(all_di), as_int(all_lo), as_int(all_hi)


#: Kernels already loaded (or compiled) in this process, by variant family.
_LOADED: set[str] = set()


def load_kernels(variant: str) -> None:
    """Load (or compile) the compiled search ``variant`` uses, once per process (model §7).

    numba loads a kernel from its on-disk cache at its first call; doing that here, on a
    3 × 3 problem with the argument types of a real decision, keeps the load out of the
    first decision's wall time. ``blackbox`` loads both of its kernels.
    """
    family = "blackbox" if variant == "blackbox" else "frozen"
    if family in _LOADED:
        return
    _LOADED.add(family)
    params = Params(rows=3, cols=3, z0=2, z_upd=2)
    terrain = Terrain(prior=np.zeros((3, 3)), refinement=np.ones((3, 3)))
    belief = Belief.initial(terrain, params)
    scores = ("mean", "entropic-max") if family == "blackbox" else ("mean",)
    for score in scores:
        settings = MCTSSettings(iterations=3, rollout_score=score)
        policy = MCTSPolicy(variant, params, terrain, settings, load=False)
        policy.search(belief, params.start_cell, params.z0)


class MCTSPolicy:
    """A UCT baseline of §6: a fresh tree per decision, searched to touchdown.

    ``variant`` is one of :data:`touchdown.mcts.settings.VARIANTS`. ``mean``, ``cvar`` and
    ``entropic-max`` search on the decision's belief, frozen, with the score of the same name
    (σ_ref of entropic-max fixed on the root's reachable set) as rollout target and landing
    value; ``oracle`` uses Y for both; ``blackbox`` senses its simulated belief with the true
    refinement (§3) after every simulated step, rolls out greedily on ``settings.rollout_score``
    of that belief and values a landing by Y; ``belief`` (§11) does the same on a world drawn
    per iteration from the decision's belief and never reads Y. Under the ``gaussian`` sensor
    the simulated looks of ``blackbox`` and ``belief`` are noisy measurements with fresh
    simulated noise. ``last_result`` holds the last root statistics. Building the policy
    loads its compiled kernels (:func:`load_kernels`) unless ``load`` is false, so a
    decision's wall time is the search alone.
    """

    def __init__(
        self,
        variant: str,
        params: Params,
        terrain: Terrain | None = None,
        settings: MCTSSettings | None = None,
        load: bool = True,
    ):
        if variant not in VARIANTS:
            raise TouchdownError(f"unknown MCTS variant {variant!r} (known: {', '.join(VARIANTS)})")
        self.variant = variant
        self.params = params
        self.settings = MCTSSettings() if settings is None else settings
        self.last_target: int | None = None
        self.last_result: SearchResult | None = None
        self._rng = np.random.default_rng(self.settings.seed)
        #: The key of the last search's draws (§11), 0 when it drew nothing.
        self.last_key = 0
        if variant in ("oracle", "blackbox", "belief"):
            if terrain is None:
                raise TouchdownError(f"mcts-{variant} needs the terrain")
            self._prior = np.ascontiguousarray(terrain.prior, dtype=np.float64).ravel()
            if variant == "belief":  # the public prior only: Y and Δ are never read
                self._refinement = np.zeros_like(self._prior)
                self._truth = np.zeros_like(self._prior)
            else:
                self._refinement = np.ascontiguousarray(terrain.refinement, dtype=np.float64)
                self._refinement = self._refinement.ravel()
                self._truth = np.ascontiguousarray(terrain.truth, dtype=np.float64).ravel()
        if variant in ("blackbox", "belief"):
            self._setup_blackbox()
        if load:
            load_kernels(variant)

    def _setup_blackbox(self) -> None:
        name = self.settings.rollout_score
        if name not in SCORE_KINDS:
            raise TouchdownError(
                f"mcts-{self.variant} cannot roll out on score {name!r}: compiled scores are "
                f"{', '.join(SCORE_KINDS)}"
            )
        p = self.params
        if p.sensor not in COMPILED_SENSORS:
            raise TouchdownError(
                f"mcts-{self.variant} simulates the sensors {', '.join(COMPILED_SENSORS)} in "
                f"compiled form, not {p.sensor!r}"
            )
        self._sampled = self.variant == "belief"
        self._gaussian = p.sensor == "gaussian"
        self._variance = measurement_variance(p) if self._gaussian else np.full(p.z0 + 1, np.inf)
        self._kind = SCORE_KINDS[name]
        self._coef = kernels.linear_coefficient(name, p.alpha)
        self._off_ptr, self._off_di, self._off_dj = footprint_offsets(
            p.z0, p.theta, max(p.rows, p.cols) - 1
        )
        self._spans = footprint_spans(self._off_ptr, self._off_di, self._off_dj)
        self._weight = np.array([schedule(z, p.z_upd, p.k) for z in range(p.z0 + 1)])
        self._sigma_new = np.array([sigma_after(z, p) for z in range(p.z0 + 1)])
        # footprint argmax per (cell, altitude), filled lazily by the search, kept per episode
        n_keys = (p.z0 + 1) * p.rows * p.cols
        self._fb_idx = np.full(n_keys, -1, dtype=np.int64)
        self._fb_val = np.zeros(n_keys, dtype=np.float64)

    def _lazy_belief(self, sigma: Array, z: int, rows: int, cols: int) -> bool:
        """Whether :func:`touchdown.mcts.blackbox_local.search_blackbox_local` applies: a cell-local
        score, and every footprint sensed at a simulated altitude alt < z ends at σ = σ_new(alt)
        exactly (σ0 is nowhere below σ_new(alt) and σ_new does not rise as alt falls; the mean
        ignores σ).
        """
        if self._gaussian:
            return False  # the lazy belief assumes the designed looks
        if self._kind not in (kernels.KIND_MEAN, kernels.KIND_LINEAR, kernels.KIND_ENTROPIC_CELL):
            return False
        if self._fb_idx.shape[0] != (self.params.z0 + 1) * rows * cols:
            return False
        if self._kind == kernels.KIND_MEAN or z <= 1:
            return True
        sim = self._sigma_new[1:z]
        return bool(np.all(np.diff(sim) >= 0.0)) and bool(sigma.min() >= sim.max())

    def search(self, belief: Belief, cell: tuple[int, int], z: int) -> SearchResult:
        """Run one decision's search and return the root statistics."""
        p = self.params
        rows, cols = belief.mu.shape
        root = cell[0] * cols + cell[1]
        s = self.settings
        args = (s.iterations, s.exploration_constant, p.c_move, p.travel_weight)
        if self.variant in ("blackbox", "belief"):
            if z > p.z0:
                raise ValueError(f"altitude {z} above z0 = {p.z0}")
            mu = np.ascontiguousarray(belief.mu, dtype=np.float64).ravel()
            sigma = np.ascontiguousarray(belief.sigma, dtype=np.float64).ravel()
            pristine = bool(np.array_equal(mu, self._prior)) and bool(
                np.all(sigma <= p.sigma_noise)
            )
            if self._gaussian:
                skip = np.isinf(self._variance)
            else:
                skip = (self._weight == 0.0) & pristine
            common = (mu, sigma, self._prior, self._refinement, self._truth, rows, cols, root, z)
            score_args = (self._kind, self._coef, 0.5 * p.beta)
            footprints = (self._off_ptr, self._off_di, self._off_dj)
            key = int(self._rng.integers(0, 2**62)) if self._sampled or self._gaussian else 0
            world = World(self._sampled, self._gaussian, key, self._variance)
            self.last_key = key
            if self._lazy_belief(sigma, z, rows, cols):
                action, q, n = search_blackbox_local(
                    *common, *args, *score_args, *footprints, *self._spans,
                    self._weight, self._sigma_new, skip, self._fb_idx, self._fb_val, world,
                )  # fmt: skip
            else:
                action, q, n = search_blackbox(
                    *common, *args, *score_args, *self._spans,
                    self._weight, self._sigma_new, skip, world,
                )  # fmt: skip
        else:
            if self.variant == "oracle":
                score = self._truth
            else:
                score = self._frozen_score(belief, cell, z)
            action, q, n = search_frozen(score, score, rows, cols, root, z, *args)
        return SearchResult(int(action), q, n)

    def _frozen_score(self, belief: Belief, cell: tuple[int, int], z: int) -> Array:
        """``[rows * cols]`` score of the frozen variants, σ_ref on the root's R_t (§6).

        A built-in score is computed on R_t's bounding window only: every state the search
        reaches, and every cell its rollouts target, lies in R_t, so the rest of the array is
        never read and is left unwritten.
        """
        p = self.params
        rows, cols = belief.mu.shape
        fn = get_score(FROZEN_SCORES[self.variant])
        if fn not in BUILTIN_SCORES:
            reachable = reachable_mask(cell, z, (rows, cols))
            values = fn(belief.mu, belief.sigma, reachable, beta=p.beta, alpha=p.alpha)
            return np.ascontiguousarray(values, dtype=np.float64).ravel()
        win_rows, win_cols = reachable_window(cell, z, (rows, cols))
        reachable = l1_window(cell, win_rows, win_cols) <= z
        mu = belief.mu[win_rows, win_cols]
        sigma = belief.sigma[win_rows, win_cols]
        score = np.empty(rows * cols, dtype=np.float64)
        view = score.reshape(rows, cols)
        view[win_rows, win_cols] = fn(mu, sigma, reachable, beta=p.beta, alpha=p.alpha)
        return score

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """Search a fresh tree from (cell, z) and return its root action."""
        self.last_result = self.search(belief, cell, z)
        return self.last_result.action


def build_mcts_policy(spec: _SpecLike, params: Params, terrain: Terrain) -> MCTSPolicy:
    """The policy builder registered for ``mcts-<variant>`` (its α is the spec's, if given)."""
    variant = spec.name.removeprefix("mcts-")
    if spec.alpha is not None:
        params = params.with_(alpha=spec.alpha)
    return MCTSPolicy(variant, params, terrain, settings_from_spec(spec))
