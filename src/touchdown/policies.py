"""Policy names (SPEC §4, §6), policy specs and the one name → builder registry.

A :class:`PolicySpec` names a policy and fixes its settings; ``build_policy(spec, params,
terrain)`` makes the per-episode policy object. Specs have a compact text form used by the
CLI and experiment files: ``NAME[:explore][:alpha=A][:iterations=N]...``, e.g.
``cvar:explore:alpha=0.25``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any

from touchdown.errors import TouchdownError
from touchdown.params import Params
from touchdown.planners import OneStepPlanner, OracleExact, Policy
from touchdown.scores import SCORES
from touchdown.terrain import Terrain


@dataclass(frozen=True)
class PolicySpec:
    """A policy name and its settings, fixed when the policy is built.

    Attributes:
        name: A score name of §4 (a one-step planner on that score) or a name of §6.
        explore: Use the exploratory planner of §5 (one-step planners only).
        alpha: CVaR/EVaR level; ``None`` means the problem's ``alpha``.
        iterations: MCTS iterations per decision; ``None`` means the MCTS default.
        exploration_constant: MCTS UCT constant; ``None`` means the MCTS default.
        score: Rollout score of ``mcts-blackbox``; ``None`` means ``mean``.
        lambda_explore: λ_explore of an exploratory planner; ``None`` means the problem's.
        beta: β of the planner's score (the entropic scores of SPEC §4), separate from the
            metric's β of §7 that the report uses; ``None`` means the problem's ``beta``.

    """

    name: str
    explore: bool = False
    alpha: float | None = None
    iterations: int | None = None
    exploration_constant: float | None = None
    score: str | None = None
    lambda_explore: float | None = None
    beta: float | None = None

    def __post_init__(self) -> None:
        if self.name not in POLICY_BUILDERS and self.name not in SCORES:
            raise TouchdownError(
                f"unknown policy {self.name!r} (known: {', '.join(policy_names())})"
            )
        if self.alpha is not None and not 0 < self.alpha < 1:
            raise TouchdownError(f"alpha must be in (0, 1), got {self.alpha}")
        if self.iterations is not None and self.iterations < 1:
            raise TouchdownError(f"iterations must be >= 1, got {self.iterations}")
        if self.exploration_constant is not None and self.exploration_constant < 0:
            raise TouchdownError(
                f"exploration constant must be >= 0, got {self.exploration_constant}"
            )
        if self.score is not None and self.score not in SCORES:
            raise TouchdownError(f"unknown score {self.score!r} (known: {', '.join(SCORES)})")
        if self.lambda_explore is not None and self.lambda_explore < 0:
            raise TouchdownError(f"lambda_explore must be >= 0, got {self.lambda_explore}")
        if self.beta is not None and not (math.isfinite(self.beta) and self.beta > 0):
            raise TouchdownError(f"beta must be > 0, got {self.beta}")
        if self.beta is not None and self.name not in SCORES:
            raise TouchdownError(f"beta applies to one-step planners on a score, not {self.name!r}")
        is_mcts = self.name.startswith("mcts-")
        if not is_mcts and (self.iterations is not None or self.exploration_constant is not None):
            raise TouchdownError(
                f"--iterations and --exploration-constant apply to mcts-* policies, "
                f"not {self.name!r}"
            )
        if self.score is not None and self.name != "mcts-blackbox":
            raise TouchdownError(f"--score applies to mcts-blackbox, not {self.name!r}")
        if self.lambda_explore is not None and not self.explore:
            raise TouchdownError(
                f"lambda_explore applies to exploratory planners ({self.name}:explore)"
            )
        if self.explore and self.name not in SCORES:
            raise TouchdownError(f"--explore applies to one-step planners, not {self.name!r}")

    @classmethod
    def parse(cls, text: str) -> PolicySpec:
        """Parse ``NAME[:explore][:key=value]...``; bad text raises one clear TouchdownError."""
        name, *parts = text.strip().split(":")
        kwargs: dict[str, Any] = {}
        types = {f.name: f.type for f in fields(cls)}
        for part in parts:
            if part == "explore":
                kwargs["explore"] = True
                continue
            key, sep, value = part.partition("=")
            key = key.replace("-", "_")
            if not sep or key not in types or key in ("name", "explore"):
                raise TouchdownError(f"bad policy option {part!r} in {text!r}")
            try:
                if key == "score":
                    kwargs[key] = value
                elif key == "iterations":
                    kwargs[key] = int(value)
                else:
                    kwargs[key] = float(value)
            except ValueError:
                raise TouchdownError(f"bad value {value!r} for {key} in {text!r}") from None
        return cls(name=name, **kwargs)

    def with_(self, **changes: Any) -> PolicySpec:
        """A copy with some settings replaced."""
        return replace(self, **changes)

    @property
    def key(self) -> str:
        """The canonical text form, which :meth:`parse` reads back."""
        parts = [self.name]
        if self.explore:
            parts.append("explore")
        for field in (
            "alpha",
            "iterations",
            "exploration_constant",
            "score",
            "lambda_explore",
            "beta",
        ):
            value = getattr(self, field)
            if value is not None:
                parts.append(f"{field.replace('_', '-')}={value}")
        return ":".join(parts)

    @property
    def label(self) -> str:
        """A short human name in the paper's words, e.g. ``CVaR 0.25 expl``."""
        base = LABELS.get(self.name, self.name)
        if self.name in ("cvar", "evar", "mcts-cvar") and self.alpha is not None:
            base = f"{base} {self.alpha:.2f}"
        if self.score is not None and self.name == "mcts-blackbox":
            base = f"{base} ({self.score})"
        if self.iterations is not None:
            base = f"{base} n={self.iterations}"
        if self.beta is not None:
            base = f"{base} β={self.beta:g}"
        if self.lambda_explore is not None:
            base = f"{base} λ={self.lambda_explore:g}"
        return f"{base} expl" if self.explore else base


LABELS: dict[str, str] = {
    "mean": "Mean",
    "entropic-cell": "C-wise σ",
    "entropic-max": "Max σ",
    "entropic-mean": "Mean σ",
    "entropic-min": "Min σ",
    "cvar": "CVaR",
    "evar": "EVaR",
    "oracle-exact": "Oracle exact",
    "mcts-mean": "MCTS Mean",
    "mcts-cvar": "MCTS CVaR",
    "mcts-entropic-max": "MCTS Max σ",
    "mcts-oracle": "MCTS Oracle",
    "mcts-blackbox": "MCTS Blackbox",
}

#: Builds the per-episode policy from its spec, the problem and the (true) terrain.
Builder = Callable[[PolicySpec, Params, Terrain], Policy]
POLICY_BUILDERS: dict[str, Builder] = {}


def register_policy(name: str, builder: Builder, label: str | None = None) -> None:
    """Register a policy name (one line per new planner)."""
    POLICY_BUILDERS[name] = builder
    if label is not None:
        LABELS[name] = label


def policy_names() -> list[str]:
    """Every policy name: each registered score (a one-step planner on it) and each builder."""
    return list(SCORES) + [name for name in POLICY_BUILDERS if name not in SCORES]


def spec_params(spec: PolicySpec, params: Params) -> Params:
    """The problem parameters as the policy sees them (its own α, λ_explore and score β, if
    set).
    """
    changes = {
        name: value
        for name, value in (
            ("alpha", spec.alpha),
            ("lambda_explore", spec.lambda_explore),
            ("beta", spec.beta),
        )
        if value is not None
    }
    return params.with_(**changes) if changes else params


def build_policy(spec: PolicySpec | str, params: Params, terrain: Terrain) -> Policy:
    """Make the policy object for one episode on ``terrain``."""
    if isinstance(spec, str):
        spec = PolicySpec.parse(spec)
    builder = POLICY_BUILDERS.get(spec.name, _one_step)
    return builder(spec, params, terrain)


def _one_step(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Any score name of the registry is a one-step planner on that score (§5)."""
    return OneStepPlanner(spec_params(spec, params), score=spec.name, explore=spec.explore)


register_policy("oracle-exact", lambda spec, params, terrain: OracleExact(params, terrain))

#: The eight heuristic policies of the paper's figures (SPEC §8), α as the paper used them.
HEURISTIC_POLICIES: tuple[str, ...] = (
    "mean",
    "mean:explore",
    "entropic-cell",
    "entropic-cell:explore",
    "entropic-max",
    "entropic-max:explore",
    "cvar:alpha=0.8",
    "cvar:explore:alpha=0.25",
)

# The UCT baselines of SPEC §6 (touchdown.mcts imports the model, never this module's users).
from touchdown.mcts import VARIANTS as _MCTS_VARIANTS  # noqa: E402
from touchdown.mcts import build_mcts_policy as _build_mcts_policy  # noqa: E402

for _variant in _MCTS_VARIANTS:
    register_policy(f"mcts-{_variant}", _build_mcts_policy)

#: The five MCTS policies of the paper's figures (SPEC §6, §8).
MCTS_POLICIES: tuple[str, ...] = (
    "mcts-mean",
    "mcts-cvar:alpha=0.8",
    "mcts-entropic-max",
    "mcts-oracle",
    "mcts-blackbox",
)
#: The paper's 13 policies in its figure order, then the exact oracle (SPEC §8).
PAPER_POLICIES: tuple[str, ...] = (*HEURISTIC_POLICIES, *MCTS_POLICIES, "oracle-exact")
