"""A trained agent as a policy: ``learned:path=agent.zip`` (issue 22).

The policy feeds :func:`touchdown.learn.observation.features` of (belief, cell, z) — the
vector the agent saw in training — to the saved network and takes its most probable action
(deterministic). Agents are loaded once per process and file (keyed by path, size and
modification time), so building the policy for every episode costs nothing. PyTorch runs on
one thread, as §7's per-decision times are single-threaded.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from touchdown.errors import TouchdownError
from touchdown.learn.observation import features
from touchdown.learn.training import read_meta, require_rl
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.sensing import Belief
from touchdown.terrain import Terrain

_LOADED: dict[tuple[str, int, int], tuple[Any, dict[str, Any]]] = {}


def load_agent(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """(stable-baselines3 model, touchdown metadata) of a saved agent, cached per file."""
    path = Path(path)
    meta = read_meta(path)  # a missing or foreign file: one clear line, before torch loads
    stat = path.stat()
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _LOADED:
        require_rl()
        import torch
        from stable_baselines3 import PPO

        torch.set_num_threads(1)
        if meta.get("algo") != "ppo":
            raise TouchdownError(f"agent {str(path)!r}: unknown algorithm {meta.get('algo')!r}")
        _LOADED[key] = (PPO.load(path, device="cpu"), meta)
    return _LOADED[key]


class LearnedPolicy:
    """The saved agent's deterministic action on the scaled flat observation."""

    def __init__(self, model: Any, params: Params):
        import torch

        self.params = params
        self.net = model.policy
        self.net.set_training_mode(False)
        self._torch = torch
        self.last_target: int | None = None

    def act(self, belief: Belief, cell: tuple[int, int], z: int) -> int:
        """The most probable action of the agent's policy network."""
        x = self._torch.from_numpy(features(belief, cell, z, self.params)[None, :])
        with self._torch.no_grad():
            logits = self.net.action_net(self.net.mlp_extractor.forward_actor(
                self.net.extract_features(x, self.net.pi_features_extractor)
            ))  # fmt: skip
        return int(np.argmax(logits.numpy()[0]))


#: Problem fields an agent's input layout depends on (the network cannot run otherwise).
_SHAPE_FIELDS = ("rows", "cols", "z0")


def build_learned(spec: PolicySpec, params: Params, terrain: Terrain) -> LearnedPolicy:
    """Build ``learned:path=FILE`` for one episode (the file is loaded once per process)."""
    path = str(spec.option("path"))
    if not path:
        raise TouchdownError("policy 'learned' needs the agent file: learned:path=agent.zip")
    model, meta = load_agent(os.path.expanduser(path))
    trained = Params.from_dict(meta["params"])
    for name in _SHAPE_FIELDS:
        if getattr(trained, name) != getattr(params, name):
            raise TouchdownError(
                f"agent {path!r} was trained with {name} = {getattr(trained, name)}, "
                f"this problem has {getattr(params, name)}"
            )
    return LearnedPolicy(model, params)
