"""The one settings dataclass of the UCT baselines (model §6; the paper's hyperparameter table)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from touchdown.errors import TouchdownError
from touchdown.scores import SCORES

#: The five MCTS variants of model §6 and the belief-sampling one of §11, by their suffix
#: after ``mcts-``.
VARIANTS: tuple[str, ...] = ("mean", "cvar", "entropic-max", "oracle", "blackbox", "belief")


@dataclass(frozen=True)
class MCTSSettings:
    """How a UCT baseline searches; fixed when the policy is built.

    Every decision builds a fresh tree, searches to touchdown (depth = altitude), expands one
    node per iteration and finishes the iteration with a greedy rollout (§5). Untried actions
    are tried first, in action order; otherwise the action maximising
    Q(s, a) + c·√(ln N(s) / N(s, a)) is taken, N(s) = Σ_a N(s, a), ties in action order. The
    root action is the highest mean Q, ties in action order. The searches of §6 under the
    designed sensor draw no random numbers; ``mcts-belief`` (§11) and looks of a noisy sensor
    draw from the policy's own stream, seeded by ``seed``.

    Attributes:
        iterations: UCT iterations (simulations) per decision; the paper uses 700.
        exploration_constant: UCT exploration constant c (value units); the paper uses 3.0.
        rollout_score: Score name (§4) of the greedy rollouts of ``mcts-blackbox`` and
            ``mcts-belief``, read on the simulated belief; the other variants roll out on
            their own score.
        seed: Seed of the policy's own random stream (§11).

    """

    iterations: int = 700
    exploration_constant: float = 3.0
    rollout_score: str = "mean"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise TouchdownError(f"iterations must be >= 1, got {self.iterations}")
        if not self.exploration_constant >= 0:
            raise TouchdownError(
                f"exploration constant must be >= 0, got {self.exploration_constant}"
            )
        if self.rollout_score not in SCORES:
            raise TouchdownError(
                f"unknown rollout score {self.rollout_score!r} (known: {', '.join(SCORES)})"
            )


class _SpecLike(Protocol):
    """The fields of :class:`touchdown.policies.PolicySpec` an MCTS builder reads."""

    @property
    def name(self) -> str: ...
    @property
    def alpha(self) -> float | None: ...
    @property
    def iterations(self) -> int | None: ...
    @property
    def exploration_constant(self) -> float | None: ...
    @property
    def score(self) -> str | None: ...
    @property
    def policy_seed(self) -> int | None: ...


def settings_from_spec(spec: _SpecLike) -> MCTSSettings:
    """MCTSSettings from a policy spec's ``iterations``, ``exploration_constant`` and ``score``."""
    defaults = MCTSSettings()
    return MCTSSettings(
        iterations=defaults.iterations if spec.iterations is None else spec.iterations,
        exploration_constant=(
            defaults.exploration_constant
            if spec.exploration_constant is None
            else spec.exploration_constant
        ),
        rollout_score=defaults.rollout_score if spec.score is None else spec.score,
        seed=defaults.seed if spec.policy_seed is None else spec.policy_seed,
    )
