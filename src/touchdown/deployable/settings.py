"""The settings of the deployable planners of model §12, fixed when a policy is built.

Numba-free, so the policy registry can settle a spec's omitted settings without compiling.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from touchdown.errors import TouchdownError

#: Sensors whose predictive law of a look the deployable planners have in compiled form (§12).
PREDICTIVE_SENSORS: tuple[str, ...] = ("designed", "gaussian")


@dataclass(frozen=True)
class LookaheadSettings:
    """How ``lookahead`` searches (§12).

    Attributes:
        depth: Looks whose outcomes are expanded at and below ``z_lookahead``; the last one
            is valued by the knowledge gradient (the expected best reachable certainty
            equivalent after it). ``depth >= z`` is the exact Bayesian decision to touchdown.
        z_lookahead: Altitude at and below which ``depth`` looks are expanded; above it one
            (the one-step knowledge gradient).
        samples: Common-random-number Monte Carlo draws for a look that refines more than one
            cell; a one-cell look uses Gauss–Hermite quadrature with ``nodes`` points.
        nodes: Gauss–Hermite points of a one-cell look.
        objective: ``entropic`` (E[−e^(−βv)], β the metric's) or ``mean`` (E[v]).
        seed: Seed of the policy's own stream (the Monte Carlo draws).

    """

    depth: int = 4
    z_lookahead: int = 4
    samples: int = 32
    nodes: int = 10
    objective: str = "entropic"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.depth < 1 or self.z_lookahead < 0 or self.samples < 1 or self.nodes < 1:
            raise TouchdownError(f"bad lookahead settings {self}")
        if self.objective not in ("entropic", "mean"):
            raise TouchdownError(f"unknown objective {self.objective!r} (known: entropic, mean)")


@dataclass(frozen=True)
class POMCPOWSettings:
    """How ``pomcpow`` searches (§12).

    Attributes:
        iterations: Simulations per decision.
        exploration_constant: UCT constant c, in units of the return's spread (the search
            multiplies it by the root belief's σ scale).
        k_obs, alpha_obs: Progressive widening of observation branches: an action node
            visited N times keeps at most ceil(k_obs·N^alpha_obs) outcome children.
        objective: ``entropic`` or ``mean``, as :class:`LookaheadSettings`.
        seed: Seed of the policy's own stream.

    """

    iterations: int = 700
    exploration_constant: float = 4.0
    k_obs: float = 8.0
    alpha_obs: float = 0.25
    objective: str = "entropic"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.iterations < 1 or not self.exploration_constant >= 0:
            raise TouchdownError(f"bad pomcpow settings {self}")
        if not (self.k_obs > 0 and 0 < self.alpha_obs <= 1):
            raise TouchdownError(f"bad pomcpow widening k_obs={self.k_obs}, {self.alpha_obs}")
        if self.objective not in ("entropic", "mean"):
            raise TouchdownError(f"unknown objective {self.objective!r} (known: entropic, mean)")


class _SpecLike(Protocol):
    """The fields of :class:`touchdown.policies.PolicySpec` the deployable builders read."""

    @property
    def name(self) -> str: ...
    @property
    def iterations(self) -> int | None: ...
    @property
    def exploration_constant(self) -> float | None: ...
    @property
    def policy_seed(self) -> int | None: ...
    @property
    def depth(self) -> int | None: ...
    @property
    def z_lookahead(self) -> int | None: ...
    @property
    def samples(self) -> int | None: ...
    @property
    def objective(self) -> str | None: ...
    @property
    def k_obs(self) -> float | None: ...
    @property
    def alpha_obs(self) -> float | None: ...


def _given(spec: _SpecLike, **fields: str) -> dict[str, object]:
    """Settings keyword → the spec's value, for the spec fields that are set."""
    out = {}
    for setting, field in fields.items():
        value = getattr(spec, field)
        if value is not None:
            out[setting] = value
    return out


#: Defaults of ``anticipate`` that differ from LookaheadSettings' (chosen on tuning grids,
#: docs/model.md §12): its multi-cell looks are only those of z_lookahead's search.
ANTICIPATE_DEFAULTS: dict[str, object] = {"samples": 16}


def lookahead_settings(spec: _SpecLike) -> LookaheadSettings:
    """LookaheadSettings from a spec's ``depth``, ``z_lookahead``, ``samples``, ``objective``
    and ``policy_seed`` (omitted ones at their defaults, ``anticipate``'s own where it has
    them).
    """
    defaults = ANTICIPATE_DEFAULTS if spec.name == "anticipate" else {}
    given = _given(
        spec,
        depth="depth",
        z_lookahead="z_lookahead",
        samples="samples",
        objective="objective",
        seed="policy_seed",
    )
    return LookaheadSettings(**{**defaults, **given})  # type: ignore[arg-type]


def pomcpow_settings(spec: _SpecLike) -> POMCPOWSettings:
    """POMCPOWSettings from a spec (omitted settings at their defaults)."""
    return POMCPOWSettings(
        **_given(  # type: ignore[arg-type]
            spec,
            iterations="iterations",
            exploration_constant="exploration_constant",
            k_obs="k_obs",
            alpha_obs="alpha_obs",
            objective="objective",
            seed="policy_seed",
        )
    )


def settings_from_spec(spec: _SpecLike) -> LookaheadSettings | POMCPOWSettings | None:
    """The settings of a deployable planner's spec, ``None`` for any other policy."""
    if spec.name in ("lookahead", "anticipate"):
        return lookahead_settings(spec)
    if spec.name == "pomcpow":
        return pomcpow_settings(spec)
    return None
