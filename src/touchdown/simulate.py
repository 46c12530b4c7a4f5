"""The episode runner: one policy, one terrain, z0 decisions, one landing (model §1, §3)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from touchdown.errors import TouchdownError
from touchdown.grid import ACTIONS, is_lateral, move, unravel
from touchdown.params import Params
from touchdown.planners import Policy
from touchdown.policies import PolicySpec, build_policy
from touchdown.sensing import Belief, touchdown
from touchdown.sensors import sensor_for
from touchdown.terrain import Terrain


@dataclass(frozen=True)
class EpisodeRecord:
    """What happened in one episode.

    Attributes:
        policy: The policy's name (its spec key).
        path: Cells from the start to the landing cell, ``z0 + 1`` entries.
        actions: Action indices into ACTIONS, ``z0`` entries.
        targets: Each decision's target cell, or ``None`` where the policy has none.
        step_seconds: Wall time of each decision alone (sensing and motion excluded).
        landing_cell: Where the lander touched down.
        landing_value: v = Y(landing) − c_move × lateral_moves (§1).
        lateral_moves: Number of lateral actions, saturated ones included.
        load_seconds: Wall time of building the policy (loading compiled kernels included),
            kept out of ``step_seconds``; 0 for a policy object built by the caller.
        sensor: The sensor model of the episode (§10).
        noise_seed: (seed, grid) of the observation noise the episode's world used (§10).

    """

    policy: str
    path: tuple[tuple[int, int], ...]
    actions: tuple[int, ...]
    targets: tuple[tuple[int, int] | None, ...]
    step_seconds: tuple[float, ...]
    landing_cell: tuple[int, int]
    landing_value: float
    lateral_moves: int
    load_seconds: float = 0.0
    sensor: str = "designed"
    noise_seed: tuple[int, int] = (0, 0)

    @property
    def action_names(self) -> list[str]:
        """The actions by name."""
        return [ACTIONS[a] for a in self.actions]

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``touchdown episode --json`` (model §9)."""
        return {
            "policy": self.policy,
            "landing_cell": list(self.landing_cell),
            "landing_value": self.landing_value,
            "lateral_moves": self.lateral_moves,
            "actions": self.action_names,
            "path": [list(c) for c in self.path],
            "targets": [None if t is None else list(t) for t in self.targets],
            "step_seconds": list(self.step_seconds),
            "load_seconds": self.load_seconds,
            "sensor": self.sensor,
            "noise_seed": list(self.noise_seed),
        }


def landing_value(
    terrain: Terrain, cell: tuple[int, int], lateral_moves: int, c_move: float
) -> float:
    """V = Y(i_T, j_T) − c_move × (number of lateral actions) (§1)."""
    return float(terrain.truth[cell]) - c_move * lateral_moves


def run_episode(
    policy: PolicySpec | str | Policy,
    terrain: Terrain,
    params: Params,
    belief: Belief | None = None,
    observe: Callable[[Belief, tuple[int, int], int], None] | None = None,
) -> EpisodeRecord:
    """Run one episode: at z = z0, …, 1 sense, decide (timed), move; then touch down.

    ``policy`` is a spec (built here for this terrain) or a ready policy object. ``params``
    must match the terrain's shape (see :meth:`Terrain.params_for`); its ``sensor`` makes the
    looks (§10). ``observe(belief, cell, z)``, if given, is called after every look.
    """
    load_seconds = 0.0
    if isinstance(policy, (PolicySpec, str)):
        spec = PolicySpec.parse(policy) if isinstance(policy, str) else policy
        name = spec.key
        t0 = time.perf_counter()
        agent = build_policy(spec, params, terrain)
        load_seconds = time.perf_counter() - t0
    else:
        name = getattr(policy, "name", type(policy).__name__)
        agent = policy
    if terrain.shape != params.shape:
        raise TouchdownError(f"terrain shape {terrain.shape} does not match params {params.shape}")
    # From the initial belief, a look above z_upd provably changes nothing for a sensor that
    # says so (designed: w = 0 writes μ = prior, σ = σ_noise; gaussian: no information).
    fresh = belief is None
    belief = Belief.initial(terrain, params) if belief is None else belief
    sensor = sensor_for(params)
    quiet = getattr(sensor, "silent_above_z_upd", False)
    shape = params.shape
    cell = params.start_cell
    path = [cell]
    actions: list[int] = []
    targets: list[tuple[int, int] | None] = []
    seconds: list[float] = []
    clock = time.perf_counter
    for z in range(params.z0, 0, -1):
        if not (fresh and quiet and z > params.z_upd):
            sensor.sense(belief, terrain, cell, z)
        if observe is not None:
            observe(belief, cell, z)
        t0 = clock()
        action = agent.act(belief, cell, z)
        seconds.append(clock() - t0)
        targets.append(_target_cell(getattr(agent, "last_target", None), shape, name))
        if not isinstance(action, int | np.integer) or not 0 <= action < len(ACTIONS):
            raise TouchdownError(
                f"policy {name} returned an illegal action {action!r} (an action is an integer "
                f"0..{len(ACTIONS) - 1}: {', '.join(ACTIONS)})"
            )
        action = int(action)
        actions.append(action)
        cell = move(cell, action, shape)
        path.append(cell)
    touchdown(belief, terrain, cell)
    lateral = sum(1 for a in actions if is_lateral(a))
    return EpisodeRecord(
        policy=name,
        path=tuple(path),
        actions=tuple(actions),
        targets=tuple(targets),
        step_seconds=tuple(seconds),
        landing_cell=cell,
        landing_value=landing_value(terrain, cell, lateral, params.c_move),
        lateral_moves=lateral,
        load_seconds=load_seconds,
        sensor=params.sensor,
        noise_seed=terrain.noise_seed,
    )


def step_ms(record: EpisodeRecord) -> tuple[float, float]:
    """(mean, median) decision time of an episode in milliseconds."""
    ms = np.asarray(record.step_seconds) * 1e3
    return float(ms.mean()), float(np.median(ms))


def _target_cell(target: Any, shape: tuple[int, int], name: str) -> tuple[int, int] | None:
    """A policy's ``last_target`` as a cell: a row-major flat index, an (i, j) pair or None."""
    if target is None:
        return None
    if isinstance(target, np.ndarray) and target.ndim == 0:
        target = target.item()
    whole = (int, np.integer)
    if isinstance(target, bool | np.bool_):
        pass  # a flag is not a cell
    elif isinstance(target, whole) and 0 <= target < shape[0] * shape[1]:
        return unravel(int(target), shape)
    elif (
        isinstance(target, tuple | list | np.ndarray)
        and len(target) == 2
        and all(isinstance(x, whole) and not isinstance(x, bool | np.bool_) for x in target)
        and 0 <= target[0] < shape[0]
        and 0 <= target[1] < shape[1]
    ):
        return int(target[0]), int(target[1])
    raise TouchdownError(
        f"policy {name} set last_target to {target!r}: it is a cell of the {shape[0]}x{shape[1]} "
        "grid, as a row-major flat index or an (i, j) pair, or None"
    )
