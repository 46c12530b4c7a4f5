"""Gymnasium environment ``touchdown/SiteSelection-v0``: one descent as an episode (SPEC §1–§3).

The environment is a thin wrapper over the model the native runner
(:func:`touchdown.simulate.run_episode`) uses, step for step:

- reset: draw (or take) the terrain, start at ``start_cell`` with altitude z0, initial belief
  (§3), then **sense** at (start, z0) and return that belief;
- step(a): move by T(s, a) (§1, saturated at the edge), lower the altitude by one; if the
  altitude is still positive, **sense** at the new cell and altitude and return that belief,
  otherwise touch down (the landed cell becomes known, σ = 0, μ = Y).

So the observation of every decision is exactly the belief a native policy sees at that
decision: after the sensing of §3, before the action. Rewards are −c_move for each lateral
action (saturated moves included) and the true value Y of the landing cell at touchdown, so
an episode's return is its landing value v (§1).

Seeding: ``reset(seed=s)`` restarts the terrain stream at grid 0 of base seed ``s``; every
later ``reset()`` without a seed takes the next grid, ``g = 1, 2, …``. Grid ``g`` of seed
``s`` is exactly ``make_terrain(params, s, g)`` (§2), the grid a sweep with base seed ``s``
uses, so an environment run and a native sweep land on the same terrains.
``reset(seed=s, options={"grid": g})`` picks grid ``g`` directly, and
``reset(options={"terrain": terrain})`` lands on a given :class:`~touchdown.terrain.Terrain`.
An environment never seeded draws its base seed from fresh OS entropy.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from touchdown.errors import TouchdownError
from touchdown.grid import ACTIONS, is_lateral, move
from touchdown.params import Params
from touchdown.sensing import Belief, sense, touchdown
from touchdown.simulate import landing_value
from touchdown.terrain import Terrain, make_terrain

#: Registered id of the environment (``gymnasium.make("touchdown:touchdown/SiteSelection-v0")``).
ENV_ID = "touchdown/SiteSelection-v0"

Observation = dict[str, Any]


class SiteSelectionEnv(gym.Env[Observation, np.int64]):
    """The landing-site selection descent as a Gymnasium environment (SPEC §1–§3).

    Keyword arguments are the fields of :class:`touchdown.params.Params` (e.g. ``rows=20,
    k=4.0``), plus ``prior`` and ``refinement``, the names of the registered terrain
    generators (§2) used when no terrain is given to :meth:`reset`, or ``generator``, a
    whole-terrain generator (``"lunar"``: DEM terrains, σ_noise from each terrain unless
    given) used instead of them.

    Spaces:
        action: ``Discrete(5)`` in SPEC order: up, down, left, right, none (§1).
        observation: ``Dict`` with ``mu`` and ``sigma`` (float64 ``[rows, cols]``, the belief
            of §3 after sensing at the current cell and altitude), ``position`` (the cell
            (i, j), ``MultiDiscrete([rows, cols])``) and ``altitude`` (``Discrete(z0 + 1)``).

    Info: at touchdown ``landing_cell`` (i, j), ``landing_value`` v (§1), ``lateral_moves``
    and ``true_value`` Y(landing cell); before touchdown it holds no truth, only
    ``lateral_moves`` so far.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        render_mode: str | None = None,
        prior: str = "smooth",
        refinement: str = "gaussian",
        generator: str | None = None,
        **params: Any,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise TouchdownError(
                f"unknown render_mode {render_mode!r} (known: {self.metadata['render_modes']})"
            )
        try:
            self.params = Params(**params)
        except TypeError as exc:
            raise TouchdownError(f"bad environment parameter: {exc}") from None
        self._explicit = frozenset(params)
        self.render_mode = render_mode
        self.prior = prior
        self.refinement = refinement
        #: Whole-terrain generator (e.g. ``"lunar"``) used instead of prior + refinement.
        self.generator = generator
        rows, cols = self.params.shape
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.observation_space = spaces.Dict(
            {
                "mu": spaces.Box(-np.inf, np.inf, shape=(rows, cols), dtype=np.float64),
                "sigma": spaces.Box(0.0, np.inf, shape=(rows, cols), dtype=np.float64),
                "position": spaces.MultiDiscrete([rows, cols]),
                "altitude": spaces.Discrete(self.params.z0 + 1),
            }
        )
        self._base_seed: int | None = None
        self._grid = 0
        #: Grid number of the current terrain, ``None`` when it was given to reset().
        self.grid: int | None = None
        self.terrain: Terrain | None = None
        self.episode_params: Params = self.params
        self.belief: Belief | None = None
        self.cell: tuple[int, int] = self.params.start_cell
        self.altitude = 0
        self.path: list[tuple[int, int]] = []
        self.actions: list[int] = []

    # -- core API ---------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start a descent on a new terrain and sense at (start, z0) (§2, §3).

        Options:
            terrain: a :class:`Terrain` of the environment's grid shape to land on; its
                ``start``/``sigma_noise`` apply unless given as environment parameters.
            grid: the grid number g of the current base seed to draw (default: the next one).
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"terrain", "grid"}
        if unknown:
            raise TouchdownError(f"unknown reset option(s): {', '.join(sorted(unknown))}")
        if seed is not None:
            self._base_seed = int(seed)
            self._grid = 0
        elif self._base_seed is None:
            self._base_seed = int(np.random.SeedSequence().entropy % (2**63))  # type: ignore[operator]
            self._grid = 0
        if "grid" in options:
            self._grid = int(options["grid"])
        terrain = options.get("terrain")
        if terrain is None:
            terrain = make_terrain(
                self.params,
                self._base_seed,
                self._grid,
                self.prior,
                self.refinement,
                generator=self.generator,
            )
            self.grid = self._grid
            self._grid += 1
        else:
            if not isinstance(terrain, Terrain):
                raise TouchdownError(
                    f"options['terrain'] must be a touchdown.Terrain, got {type(terrain).__name__}"
                )
            if terrain.shape != self.params.shape:
                raise TouchdownError(
                    f"terrain shape {terrain.shape} does not match the environment's grid "
                    f"{self.params.shape}; make the environment with rows/cols of the terrain"
                )
            self.grid = None
        self.terrain = terrain
        self.episode_params = terrain.params_for(self.params, self._explicit)
        self.belief = Belief.initial(terrain, self.episode_params)
        self.cell = self.episode_params.start_cell
        self.altitude = self.episode_params.z0
        self.path = [self.cell]
        self.actions = []
        sense(self.belief, terrain, self.cell, self.altitude, self.episode_params)
        return self._observation(), {"lateral_moves": 0}

    def step(self, action: Any) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """Take one decision: move (§1), lower the altitude, then sense or touch down (§3)."""
        if self.terrain is None or self.belief is None:
            raise TouchdownError("call reset() before step()")
        if self.altitude <= 0:
            raise TouchdownError("the episode has ended (touchdown); call reset()")
        a = int(action)
        if not self.action_space.contains(a):
            raise TouchdownError(f"illegal action {action!r}; actions are 0..{len(ACTIONS) - 1}")
        params = self.episode_params
        reward = -params.c_move if is_lateral(a) else 0.0
        self.cell = move(self.cell, a, params.shape)
        self.actions.append(a)
        self.path.append(self.cell)
        self.altitude -= 1
        lateral = self.lateral_moves
        info: dict[str, Any] = {"lateral_moves": lateral}
        terminated = self.altitude == 0
        if terminated:
            touchdown(self.belief, self.terrain, self.cell)
            true_value = float(self.terrain.truth[self.cell])
            reward += true_value
            info["landing_cell"] = self.cell
            info["true_value"] = true_value
            info["landing_value"] = landing_value(self.terrain, self.cell, lateral, params.c_move)
        else:
            sense(self.belief, self.terrain, self.cell, self.altitude, params)
        return self._observation(), float(reward), terminated, False, info

    @property
    def lateral_moves(self) -> int:
        """Lateral actions taken so far in this episode (saturated ones included, §1)."""
        return sum(1 for a in self.actions if is_lateral(a))

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current state as an RGB array ``[H, W, 3]`` (``render_mode="rgb_array"``).

        Belief mean and σ with footprint, reachable set and path; after touchdown also the
        true map and the ``oracle-exact`` site (see :mod:`touchdown.render`).
        """
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self.terrain is None or self.belief is None:
            raise TouchdownError("call reset() before render()")
        from touchdown.render import frame_rgb

        return frame_rgb(
            self.belief,
            self.terrain,
            self.episode_params,
            path=self.path,
            altitude=self.altitude,
            title="touchdown/SiteSelection-v0",
            lateral_moves=self.lateral_moves,
        )

    # -- helpers ----------------------------------------------------------------------------

    def _observation(self) -> Observation:
        assert self.belief is not None
        return {
            "mu": self.belief.mu.copy(),
            "sigma": self.belief.sigma.copy(),
            "position": np.array(self.cell, dtype=np.int64),
            "altitude": int(self.altitude),
        }


def belief_of(observation: Observation) -> tuple[Belief, tuple[int, int], int]:
    """(belief, cell, altitude) of an observation, the arguments of a policy's ``act``.

    Lets any touchdown policy (``touchdown.build_policy``) act in the environment.
    """
    belief = Belief(
        mu=np.array(observation["mu"], dtype=np.float64),
        sigma=np.array(observation["sigma"], dtype=np.float64),
    )
    i, j = (int(v) for v in observation["position"])
    return belief, (i, j), int(observation["altitude"])


def register_env() -> None:
    """Register ``touchdown/SiteSelection-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="touchdown.env:SiteSelectionEnv")


register_env()
