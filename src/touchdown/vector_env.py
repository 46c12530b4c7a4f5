"""The vector entry point of ``touchdown/SiteSelection-v0``: seeds spawned, not offset.

Gymnasium's own vector environments seed sub-environment i with ``s + i``, so the second
environment of ``make_vec(...).reset(seed=123)`` replays the first of ``reset(seed=124)``.
Here an int seed is spawned into independent children (``numpy.random.SeedSequence``), as
the environment's module docstring (:mod:`touchdown.env`) describes. This module is imported
only by ``gymnasium.make_vec`` (it needs ``gymnasium.vector``, which the plugin entry point
must not import while Gymnasium itself is loading).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import SyncVectorEnv

from touchdown.env import SiteSelectionEnv
from touchdown.errors import TouchdownError


def spawn_seeds(seed: int, count: int) -> list[int]:
    """Base seeds of ``count`` sub-environments from one seed: ``SeedSequence(seed).spawn``.

    Child i's base seed is 63 bits of its generated state, so its terrains
    (``SeedSequence(child_seed, spawn_key=(g,))``) share no stream with base seed ``seed``,
    with its neighbours, or with each other.
    """
    children = np.random.SeedSequence(int(seed)).spawn(count)
    return [int(child.generate_state(1, np.uint64)[0] >> np.uint64(1)) for child in children]


class SiteSelectionVectorEnv(SyncVectorEnv):
    """``num_envs`` environments stepped in turn; ``reset(seed=s)`` spawns their seeds.

    An int seed becomes :func:`spawn_seeds` ``(s, num_envs)``; a list of seeds is used as
    given, ``None`` lets each environment take its next grid.
    """

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every sub-environment (see the class docstring for the seeds)."""
        if isinstance(seed, int | np.integer):
            seed = list(spawn_seeds(int(seed), self.num_envs))
        return super().reset(seed=seed, options=options)

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step every sub-environment with its action: ``actions`` holds one per environment."""
        shape = np.shape(actions)
        if shape != (self.num_envs,):
            raise TouchdownError(
                f"step() takes one action per environment: {self.num_envs} actions, "
                f"got an array of shape {shape}"
            )
        return super().step(actions)


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> SiteSelectionVectorEnv:
    """The vector entry point of ``touchdown/SiteSelection-v0`` (``gymnasium.make_vec``).

    Keyword arguments are the environment's (see :class:`SiteSelectionEnv`).
    """
    kwargs.pop("max_episode_steps", None)  # every episode ends after z0 steps by itself
    return SiteSelectionVectorEnv([lambda: SiteSelectionEnv(**kwargs) for _ in range(num_envs)])
