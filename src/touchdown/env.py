"""Gymnasium environment ``touchdown/SiteSelection-v0``: one descent as an episode (model §1–§3).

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

Vector environments: ``gymnasium.make_vec(ENV_ID, num_envs=n)`` builds
:class:`touchdown.vector_env.SiteSelectionVectorEnv` (the registered vector entry point).
Its ``reset(seed=s)`` gives sub-environment i the base seed ``spawn_seeds(s, n)[i]``,
drawn from ``SeedSequence(s).spawn(n)``: independent streams, none of them the stream of base
seed s or of a neighbouring seed, unlike Gymnasium's default ``s + i`` (with which
``make_vec(seed=123)``'s second environment would replay ``make_vec(seed=124)``'s first).
A list of seeds is used as given. Every info says which ``seed`` and ``grid`` it came from,
so ``make_terrain(params, info["seed"], info["grid"])`` redraws its terrain.

Agents: :class:`PolicyAgent` runs any registered policy (``touchdown policies``) on the
observations, exactly as the native runner would; :class:`FlatObservation` flattens the
observation to one float vector for standard RL libraries.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from touchdown.errors import TouchdownError
from touchdown.grid import ACTIONS, is_lateral, move
from touchdown.params import Params
from touchdown.planners import Policy, oracle_exact_target
from touchdown.policies import PolicySpec, applies_under, build_policy
from touchdown.registration import ENV_ID, register_env
from touchdown.sensing import Belief, sense, touchdown
from touchdown.simulate import landing_value
from touchdown.terrain import Terrain, check_generator_options, generator_named, make_terrain

Observation = dict[str, Any]
#: ``seed`` / ``grid`` in an info when the terrain was given to reset() and does not say.
UNKNOWN = -1


class SiteSelectionEnv(gym.Env[Observation, np.int64]):
    """The landing-site selection descent as a Gymnasium environment (model §1–§3).

    Keyword arguments are the fields of :class:`touchdown.params.Params` (e.g. ``rows=20,
    k=4.0``), plus ``prior`` and ``refinement``, the names of the registered terrain
    generators (§2) used when no terrain is given to :meth:`reset`, or ``generator``, a
    whole-terrain generator (``"lunar"``: DEM terrains, σ_noise from each terrain unless
    given) used instead of them, with ``terrain_params`` its options (a dict, as a study's
    ``[study.terrain_params]``).

    Spaces:
        action: ``Discrete(5)`` in the action order of §1: up, down, left, right, none (§1).
        observation: ``Dict`` with ``mu`` and ``sigma`` (float64 ``[rows, cols]``, the belief
            of §3 after sensing at the current cell and altitude), ``position`` (the cell
            (i, j), ``MultiDiscrete([rows, cols])``) and ``altitude`` (``Discrete(z0 + 1)``).

    Info (every value numeric or a string, so vector environments batch it into numeric
    arrays): every step has ``lateral_moves`` so far, ``seed`` and ``grid`` (where the
    terrain was drawn, §2; −1 for a given terrain that does not say) and ``sensor`` (§10).
    At touchdown also ``landing_cell`` (int64 array [i, j]), ``landing_value`` v (§1),
    ``true_value`` Y(landing cell), ``oracle_value`` (the ``oracle-exact`` optimum of §6 on
    this terrain) and ``regret`` = oracle_value − return (≥ 0; the return is v). Before
    touchdown it holds no truth.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        render_mode: str | None = None,
        prior: str = "smooth",
        refinement: str = "gaussian",
        generator: str | None = None,
        terrain_params: dict[str, Any] | None = None,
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
        # unknown generators refused when the environment is made, not at the first reset
        if generator is not None:
            check_generator_options(generator, terrain_params or {}, self.params)
        elif terrain_params:
            raise TouchdownError("terrain_params are the options of a generator: give generator")
        generator_named("prior", prior)
        generator_named("refinement", refinement)
        self.render_mode = render_mode
        self.prior = prior
        self.refinement = refinement
        #: Whole-terrain generator (e.g. ``"lunar"``) used instead of prior + refinement.
        self.generator = generator
        #: The whole-terrain generator's options.
        self.terrain_params = dict(terrain_params or {})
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
        #: Number of resets so far (a :class:`PolicyAgent` rebuilds its policy on a new one).
        self.episode = 0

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
            grid = options["grid"]
            if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 0:
                raise TouchdownError(f"options['grid'] must be an integer >= 0, got {grid!r}")
            self._grid = int(grid)
        terrain = options.get("terrain")
        if terrain is None:
            terrain = make_terrain(
                self.params,
                self._base_seed,
                self._grid,
                self.prior,
                self.refinement,
                generator=self.generator,
                **self.terrain_params,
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
            self.grid = getattr(terrain, "grid", None)
        self.terrain = terrain
        self.episode += 1
        self.episode_params = terrain.params_for(self.params, self._explicit)
        self.belief = Belief.initial(terrain, self.episode_params)
        self.cell = self.episode_params.start_cell
        self.altitude = self.episode_params.z0
        self.path = [self.cell]
        self.actions = []
        sense(self.belief, terrain, self.cell, self.altitude, self.episode_params)
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """Take one decision: move (§1), lower the altitude, then sense or touch down (§3)."""
        if self.terrain is None or self.belief is None:
            raise TouchdownError("call reset() before step()")
        if self.altitude <= 0:
            raise TouchdownError("the episode has ended (touchdown); call reset()")
        if not self.action_space.contains(action):
            raise TouchdownError(
                f"illegal action {action!r}; an action is an integer 0..{len(ACTIONS) - 1} "
                f"({', '.join(ACTIONS)})"
            )
        a = int(action)
        params = self.episode_params
        reward = -params.c_move if is_lateral(a) else 0.0
        self.cell = move(self.cell, a, params.shape)
        self.actions.append(a)
        self.path.append(self.cell)
        self.altitude -= 1
        lateral = self.lateral_moves
        info = self._info()
        terminated = self.altitude == 0
        if terminated:
            touchdown(self.belief, self.terrain, self.cell)
            true_value = float(self.terrain.truth[self.cell])
            reward += true_value
            value = landing_value(self.terrain, self.cell, lateral, params.c_move)
            oracle = oracle_exact_target(self.terrain, params)[1]
            info["landing_cell"] = np.array(self.cell, dtype=np.int64)
            info["true_value"] = true_value
            info["landing_value"] = value
            info["oracle_value"] = oracle
            info["regret"] = oracle - value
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
        from touchdown.frames import frame

        return frame(
            self.belief,
            self.terrain,
            self.episode_params,
            path=self.path,
            altitude=self.altitude,
            title=ENV_ID,
        )

    # -- helpers ----------------------------------------------------------------------------

    def _info(self) -> dict[str, Any]:
        seed = getattr(self.terrain, "seed", None)
        if seed is None and self.grid is not None:
            seed = self._base_seed
        return {
            "lateral_moves": self.lateral_moves,
            "seed": UNKNOWN if seed is None else int(seed),
            "grid": UNKNOWN if self.grid is None else int(self.grid),
            "sensor": self.episode_params.sensor,
        }

    def _observation(self) -> Observation:
        assert self.belief is not None
        return {
            "mu": self.belief.mu.copy(),
            "sigma": self.belief.sigma.copy(),
            "position": np.array(self.cell, dtype=np.int64),
            "altitude": int(self.altitude),
        }


def belief_of(observation: Observation) -> tuple[Belief, tuple[int, int], int]:
    """(belief, cell, altitude) of an observation: the arguments of a policy's ``act``.

    The belief is a copy, so a policy may not change the observation through it.
    """
    belief = Belief(
        mu=np.array(observation["mu"], dtype=np.float64),
        sigma=np.array(observation["sigma"], dtype=np.float64),
    )
    i, j = (int(v) for v in observation["position"])
    return belief, (i, j), int(observation["altitude"])


class PolicyAgent:
    """Any registered policy (a spec such as ``"cvar:explore:alpha=0.25"``) as an agent.

    ``agent.act(observation)`` returns the action the policy takes on that observation's
    belief, position and altitude: the same action the native runner's policy takes on the
    same terrain (the observation is the belief after sensing, §3). The policy is built for
    each episode from the environment's current terrain and parameters (``oracle-exact`` and
    ``mcts-oracle``/``mcts-blackbox`` read the truth through it, as they do natively), so one
    agent serves every episode of ``env``; pass the environment as ``gymnasium.make`` returns
    it (wrappers are looked through).
    """

    def __init__(self, policy: PolicySpec | str, env: gym.Env[Any, Any]):
        self.spec = PolicySpec.parse(policy) if isinstance(policy, str) else policy
        from gymnasium.vector import VectorEnv  # not while Gymnasium loads (the plugin hook)

        if isinstance(env, VectorEnv):
            raise TouchdownError(
                f"PolicyAgent acts in one SiteSelectionEnv, not in a vector environment "
                f"({type(env).__name__} of {env.num_envs}); make one agent per "
                "sub-environment, e.g. [PolicyAgent(spec, e) for e in venv.envs]"
            )
        self.env = env
        base = env.unwrapped
        if not isinstance(base, SiteSelectionEnv):
            raise TouchdownError(
                f"PolicyAgent acts in a SiteSelectionEnv, got {type(base).__name__}"
            )
        if isinstance(base, SiteSelectionEnv) and not applies_under(self.spec, base.params.sensor):
            raise TouchdownError(
                f"policy {self.spec.key!r} does not run under the environment's sensor "
                f"{base.params.sensor!r}"
            )
        self._episode: int | None = None
        self._policy: Policy | None = None

    @property
    def policy(self) -> Policy:
        """The policy object of the current episode (built on first use)."""
        base = self.env.unwrapped
        if not isinstance(base, SiteSelectionEnv) or base.terrain is None:
            raise TouchdownError("PolicyAgent needs a reset() SiteSelectionEnv")
        if self._policy is None or self._episode != base.episode:
            self._policy = build_policy(self.spec, base.episode_params, base.terrain)
            self._episode = base.episode
        return self._policy

    def act(self, observation: Observation) -> int:
        """The policy's action (an index into ``touchdown.ACTIONS``) for ``observation``."""
        belief, cell, z = belief_of(observation)
        return int(self.policy.act(belief, cell, z))


class FlatObservation(
    gym.ObservationWrapper[np.ndarray, np.int64, Observation], gym.utils.RecordConstructorArgs
):
    """The observation as one float64 vector, for RL libraries that want a flat ``Box``.

    Layout: ``mu`` row-major (rows·cols values), ``sigma`` row-major (rows·cols), then the
    position i, j and the altitude z: length 2·rows·cols + 3.
    """

    def __init__(self, env: gym.Env[Observation, np.int64]):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        base = env.unwrapped
        if not isinstance(base, SiteSelectionEnv):
            raise TouchdownError(
                f"FlatObservation wraps a SiteSelectionEnv, got {type(base).__name__}"
            )
        rows, cols = base.params.shape
        n = rows * cols
        low = np.concatenate([np.full(n, -np.inf), np.zeros(n), np.zeros(3)])
        high = np.concatenate(
            [np.full(2 * n, np.inf), np.array([rows - 1, cols - 1, base.params.z0], float)]
        )
        self.observation_space = spaces.Box(low, high, dtype=np.float64)

    def observation(self, observation: Observation) -> np.ndarray:
        """Flatten one observation (see the class docstring for the layout)."""
        return np.concatenate(
            [
                np.ravel(observation["mu"]),
                np.ravel(observation["sigma"]),
                np.asarray(observation["position"], dtype=np.float64),
                [float(observation["altitude"])],
            ]
        )


register_env()
