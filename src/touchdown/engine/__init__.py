"""The batched episode engine: closed-form policies over blocks of grids in one compiled
kernel (:mod:`touchdown.engine.batch`), bit-identical to :func:`touchdown.simulate.run_episode`.

:func:`batch_spec` says whether the engine runs a policy under given parameters (every
built-in score of model §4, greedy or exploratory; ``decode``; ``oracle-exact``; sensors
``designed`` and ``gaussian``); :func:`run_batch` runs it on a list of terrains. Anything
else — a custom score, a re-registered name, an MCTS policy, another sensor — goes through
``run_episode``, which stays the readable reference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from touchdown import kernels
from touchdown.calibration import BANDS, Z90
from touchdown.engine import batch
from touchdown.errors import TouchdownError
from touchdown.grid import footprint_offsets
from touchdown.params import Params
from touchdown.policies import BUILTIN_BUILDERS, POLICY_BUILDERS, PolicySpec, spec_params
from touchdown.scores import BUILTIN_SCORES, SCORES
from touchdown.sensing import schedule, sigma_after
from touchdown.sensors import SENSORS, DesignedSensor, GaussianSensor, measurement_variance
from touchdown.terrain import Terrain

SCORE_KINDS = kernels.SCORE_KINDS


@dataclass(frozen=True)
class BatchSpec:
    """A policy as the kernel runs it: mode, score kind and the numbers it reads.

    Attributes:
        mode: ``batch.MODE_*``.
        kind: Score kind (``touchdown.kernels.KIND_*``) of a one-step planner.
        explore: Exploratory planner.
        sensor: ``batch.SENSOR_*``.
        params: The problem as the policy sees it (its own α and λ_explore applied).
        coef: k(α) of ``cvar`` / ``evar``, else 0.

    """

    mode: int
    kind: int
    explore: bool
    sensor: int
    params: Params
    coef: float


@dataclass(frozen=True)
class BatchResult:
    """One policy on a block of G grids.

    Attributes:
        landing_cell: ``[G, 2]`` (i, j) of each landing.
        landing_value: ``[G]`` v = Y(landing) − c_move × lateral moves (§1).
        lateral_moves: ``[G]`` lateral actions, saturated ones included.
        seconds: Wall time of the kernel call (all G episodes, looks included).
        tally: ``[G, 2 · BANDS]`` calibration counts of each episode's looks, the
            ``looked`` then the ``covered`` of :class:`touchdown.calibration.CoverageTally`
            (``run_batch(..., calibration=True)``), else ``None``.

    """

    landing_cell: NDArray[np.int64]
    landing_value: NDArray[np.float64]
    lateral_moves: NDArray[np.int64]
    seconds: float
    tally: NDArray[np.int64] | None = None


def _sensor_code(params: Params) -> int | None:
    cls = SENSORS.get(params.sensor)
    if cls is DesignedSensor:
        return batch.SENSOR_DESIGNED
    if cls is GaussianSensor:
        return batch.SENSOR_GAUSSIAN
    return None


def batch_spec(spec: PolicySpec, params: Params) -> BatchSpec | None:
    """How the kernel runs ``spec`` under ``params``, or ``None`` if it does not."""
    sensor = _sensor_code(params)
    if sensor is None:
        return None
    name = spec.name
    if POLICY_BUILDERS.get(name) is not BUILTIN_BUILDERS.get(name):
        return None  # re-registered by the user
    p = spec_params(spec, params)
    if name == "oracle-exact":
        return BatchSpec(batch.MODE_ORACLE, 0, False, sensor, p, 0.0)
    if name == "decode":
        if sensor != batch.SENSOR_DESIGNED:
            return None  # refused by the policy itself, in run_episode's words
        return BatchSpec(batch.MODE_DECODE, kernels.KIND_MEAN, False, sensor, p, 0.0)
    if name in POLICY_BUILDERS or name not in SCORE_KINDS:
        return None
    if SCORES.get(name) not in BUILTIN_SCORES:
        return None
    coef = kernels.linear_coefficient(name, p.alpha)
    return BatchSpec(batch.MODE_PLANNER, SCORE_KINDS[name], spec.explore, sensor, p, coef)


def _stack(terrains: list[Terrain], field: str) -> NDArray[np.float64]:
    return np.stack([np.ascontiguousarray(getattr(t, field), dtype=np.float64).ravel()
                     for t in terrains])  # fmt: skip


@dataclass(frozen=True)
class Block:
    """A block of G terrains as the kernel reads them, stacked once for every policy.

    Attributes:
        terrains: The terrains, in order.
        prior: ``[G, rows * cols]`` μ_init.
        refinement: ``[G, rows * cols]`` Δ.
        truth: ``[G, rows * cols]`` Y.

    """

    terrains: tuple[Terrain, ...]
    prior: NDArray[np.float64]
    refinement: NDArray[np.float64]
    truth: NDArray[np.float64]
    _noise: dict[int, NDArray[np.float64]] = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, terrains: list[Terrain] | tuple[Terrain, ...]) -> Block:
        """Stack ``terrains`` (all of one shape)."""
        items = list(terrains)
        return cls(
            tuple(items), _stack(items, "prior"), _stack(items, "refinement"),
            _stack(items, "truth"),
        )  # fmt: skip

    def noise(self, z0: int) -> NDArray[np.float64]:
        """``[G, z0, rows * cols]`` observation noise of §10 (drawn by each terrain, cached)."""
        if z0 not in self._noise:
            n = self.prior.shape[1]
            stacked = [t.observation_noise(z0).reshape(z0, n) for t in self.terrains]
            self._noise[z0] = np.stack(stacked)
        return self._noise[z0]


def _kernel_args(plan: BatchSpec, block: Block, calibration: bool = False) -> tuple[Any, ...]:
    p = plan.params
    looks = plan.mode != batch.MODE_ORACLE or calibration
    if plan.sensor == batch.SENSOR_GAUSSIAN and looks:
        noise = block.noise(p.z0)
    else:
        noise = np.zeros((len(block.terrains), 1, 1))
    off_ptr, off_di, off_dj = footprint_offsets(p.z0, p.theta, max(p.rows, p.cols) - 1)
    weight = np.array([schedule(z, p.z_upd, p.k) for z in range(p.z0 + 1)])
    sigma_new = np.array([sigma_after(z, p) for z in range(p.z0 + 1)])
    variance = measurement_variance(p)
    return (
        plan.mode, plan.kind, plan.explore, plan.sensor, block.prior, block.refinement,
        block.truth, noise, p.rows, p.cols, p.z0, p.z_upd,
        p.start_cell[0] * p.cols + p.start_cell[1], float(p.c_move), float(p.travel_weight),
        float(p.lambda_explore), float(plan.coef), 0.5 * p.beta, float(p.sigma_noise), off_ptr,
        off_di, off_dj, weight, sigma_new, variance, np.sqrt(variance),
        np.zeros((len(block.terrains), 2 * BANDS if calibration else 0), dtype=np.int64), Z90,
    )  # fmt: skip


_LOADED = False


def load_kernels() -> None:
    """Load (or compile) the kernel once per process, on a 2 × 2 grid, so that no timed
    block includes it.
    """
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    params = Params(rows=2, cols=2, z0=2, z_upd=2)
    terrain = Terrain(prior=np.zeros((2, 2)), refinement=np.ones((2, 2)))
    plan = batch_spec(PolicySpec("mean"), params)
    assert plan is not None
    block = Block.of([terrain])
    batch.run_block(*_kernel_args(plan, block))
    batch.oracle_values(block.truth, 2, 2, 0, 2, 0.01)


def run_batch(
    plan: BatchSpec, terrains: list[Terrain] | Block, calibration: bool = False
) -> BatchResult:
    """Run the policy ``plan`` on every terrain (each of ``plan.params``' shape); a
    :class:`Block` saves restacking the terrains for every policy. With ``calibration`` the
    result also carries each episode's calibration tallies (model §10), as
    ``run_episode(..., observe=CoverageTally(...))`` counts them.
    """
    load_kernels()
    p = plan.params
    block = terrains if isinstance(terrains, Block) else Block.of(terrains)
    for t in block.terrains:
        if t.shape != p.shape:
            raise TouchdownError(f"terrain shape {t.shape} does not match params {p.shape}")
    args = _kernel_args(plan, block, calibration)
    t0 = time.perf_counter()
    land, value, lateral = batch.run_block(*args)
    seconds = time.perf_counter() - t0
    cells = np.stack([land // p.cols, land % p.cols], axis=1)
    return BatchResult(cells, value, lateral, seconds, args[-2] if calibration else None)


def oracle_values(terrains: list[Terrain] | Block, params: Params) -> NDArray[np.float64]:
    """``[G]`` oracle-exact values (§6) of the terrains, as
    :func:`touchdown.planners.oracle_exact_target` gives them.
    """
    load_kernels()
    start = params.start_cell[0] * params.cols + params.start_cell[1]
    truth = (terrains if isinstance(terrains, Block) else Block.of(terrains)).truth
    return batch.oracle_values(
        truth, params.rows, params.cols, start, params.z0, float(params.c_move)
    )
