"""Small parametric families of closed-form one-step rules (model §4, §5) whose weights
``touchdown tune`` searches.

``linear``: target c* = argmax over R_t of μ(c) − a·σ(c) + b·G_t(a(c)) − c·d_t(c), the
exploratory planner of §5 on the linear score μ − a·σ. That score is ``cvar`` at the level α
with φ(Φ⁻¹(α))/α = a (model §4), so a member of the family is the built-in exploratory
``cvar`` planner with α, λ_explore = b and λ_travel = c, and the batched engine runs it.
The search runs in unconstrained coordinates x (a = eˣ⁰, b = eˣ¹, c = eˣ²), so every
member is a valid planner.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.scores import cvar_coefficient


@dataclass(frozen=True)
class Member:
    """One member of a family: the built-in planner and the problem it sees.

    Attributes:
        spec: The built-in policy (a score of §4, exploratory or not).
        params: The problem with the member's λ_travel (and α, λ_explore) in it.
        weights: The family's named weights, for the record.

    """

    spec: PolicySpec
    params: Params
    weights: dict[str, float]


def alpha_for(a: float) -> float:
    """The CVaR level α with φ(Φ⁻¹(α))/α = a (the coefficient falls from ∞ to 0 on (0, 1))."""
    from scipy.optimize import brentq  # imported on first use: scipy is slow to import

    lo, hi = 1e-9, 1 - 1e-12
    a = min(max(a, cvar_coefficient(hi) * 1.0000001), cvar_coefficient(lo) * 0.9999999)
    return float(brentq(lambda x: cvar_coefficient(x) - a, lo, hi, xtol=1e-14, rtol=1e-12))


def linear_member(x: Sequence[float], params: Params) -> Member:
    """The ``linear`` family's member at unconstrained coordinates ``x`` (a, b, c = eˣ)."""
    a, b, c = (math.exp(float(v)) for v in x)
    alpha = alpha_for(a)
    spec = PolicySpec("cvar", explore=True, alpha=alpha, lambda_explore=b)
    return Member(spec, params.with_(lambda_travel=c), {"a": a, "b": b, "c": c, "alpha": alpha})


@dataclass(frozen=True)
class Family:
    """A family: its member at coordinates x, its starting point and step size.

    Attributes:
        member: Coordinates and problem → member.
        x0: Where the search starts.
        sigma0: CMA-ES's initial step size in those coordinates.
        names: The coordinates' names.

    """

    member: Callable[[Sequence[float], Params], Member]
    x0: tuple[float, ...]
    sigma0: float
    names: tuple[str, ...]


#: name → family. ``linear`` starts at a = 1, b = 0.1, c = c_move's default 0.01.
FAMILIES: dict[str, Family] = {
    "linear": Family(linear_member, (0.0, math.log(0.1), math.log(0.01)), 1.0, ("a", "b", "c")),
}
