"""Learned baselines through the Gymnasium face (issue 22): a trained agent and a searched
closed-form score, both registered policies.

- :mod:`touchdown.learn.observation` — the scaled flat observation both the trainer and the
  ``learned`` policy read;
- :mod:`touchdown.learn.grids` — the stream of tuning grids (base seed 1) an agent trains on;
- :mod:`touchdown.learn.training` — ``touchdown train``: PPO (stable-baselines3) with
  resumable checkpoints and a learning curve;
- :mod:`touchdown.learn.agent` — a saved agent as the policy ``learned:path=agent.zip``;
- :mod:`touchdown.learn.family` — small parametric score families (``linear``);
- :mod:`touchdown.learn.search` — ``touchdown tune``: CMA-ES over a family on tuning grids,
  the result the policy ``searched:path=score.json``;
- :mod:`touchdown.learn.registry` — registers ``learned`` and ``searched`` through
  :func:`touchdown.policies.register_policy` (importing this package does it).

Only :mod:`~touchdown.learn.training` and :mod:`~touchdown.learn.agent` need the ``[rl]``
extra (stable-baselines3, PyTorch), imported when an agent is trained or first built.
"""

from touchdown.learn import registry as _registry  # noqa: F401  (registers the policies)
from touchdown.learn.family import FAMILIES
from touchdown.learn.grids import TUNING_SEED

__all__ = ["FAMILIES", "TUNING_SEED"]
