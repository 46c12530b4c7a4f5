"""Registers the policies ``learned:path=agent.zip`` and ``searched:path=score.json`` through
:func:`touchdown.policies.register_policy`, as a user's own policy would be. Their builders
import the agent (and PyTorch) or read the score file when first built.
"""

from __future__ import annotations

from touchdown.params import Params
from touchdown.planners import Policy
from touchdown.policies import PolicySpec, register_policy
from touchdown.terrain import Terrain


def _build_learned(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    from touchdown.learn.agent import build_learned

    return build_learned(spec, params, terrain)


def _build_searched(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    from touchdown.learn.search import build_searched

    return build_searched(spec, params, terrain)


register_policy("learned", _build_learned, label="Learned", settings={"path": ""})
register_policy("searched", _build_searched, label="Searched", settings={"path": ""})
