"""touchdown: risk-averse landing-site selection under altitude-limited information."""

from typing import Any

from touchdown.env import SiteSelectionEnv
from touchdown.errors import TouchdownError
from touchdown.grid import ACTIONS
from touchdown.metrics import Summary, certainty_equivalent, register_metric
from touchdown.params import Params
from touchdown.planners import OneStepPlanner, OracleExact, Policy, oracle_exact_target
from touchdown.policies import PolicySpec, build_policy, policy_names, register_policy
from touchdown.scores import SCORES, get_score, register_score
from touchdown.sensing import Belief, schedule, sense
from touchdown.simulate import EpisodeRecord, run_episode
from touchdown.terrain import (
    Terrain,
    load_terrain,
    make_terrain,
    register_prior,
    register_refinement,
    save_terrain,
)

__version__ = "0.1.0"

#: Drawing functions of :mod:`touchdown.render`, imported on first use (matplotlib is slow
#: to import and most runs draw nothing).
_RENDER_EXPORTS = ("frame_rgb", "replay_beliefs", "save_episode_picture", "summary_figure")
#: The results API of :mod:`touchdown.results`, imported on first use (it needs pandas).
_RESULTS_EXPORTS = ("Comparison", "compare", "load_results", "paired_table", "summarize")
#: The viewer of :mod:`touchdown.viewer` (HTML pages), imported on first use.
_VIEWER_EXPORTS = ("View", "view", "view_results")


def __getattr__(name: str) -> Any:
    if name in _RENDER_EXPORTS:
        from touchdown import render

        return getattr(render, name)
    if name in _RESULTS_EXPORTS:
        from touchdown import results

        return getattr(results, name)
    if name in _VIEWER_EXPORTS:
        from touchdown import viewer

        return getattr(viewer, name)
    raise AttributeError(f"module 'touchdown' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the lazily imported ones of ``__all__`` (``compare``, …)."""
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "ACTIONS",
    "Comparison",
    "Belief",
    "EpisodeRecord",
    "OneStepPlanner",
    "OracleExact",
    "Params",
    "Policy",
    "PolicySpec",
    "SCORES",
    "SiteSelectionEnv",
    "Summary",
    "Terrain",
    "TouchdownError",
    "View",
    "build_policy",
    "certainty_equivalent",
    "compare",
    "frame_rgb",
    "get_score",
    "load_results",
    "load_terrain",
    "make_terrain",
    "oracle_exact_target",
    "paired_table",
    "policy_names",
    "register_metric",
    "register_policy",
    "register_prior",
    "register_refinement",
    "register_score",
    "replay_beliefs",
    "run_episode",
    "save_episode_picture",
    "save_terrain",
    "schedule",
    "sense",
    "summarize",
    "summary_figure",
    "view",
    "view_results",
]
