"""Policy names (model §4, §6), policy specs and the one name → builder registry.

A :class:`PolicySpec` names a policy and fixes its settings; ``build_policy(spec, params,
terrain)`` makes the per-episode policy object. Specs have a compact text form used by the
CLI and experiment files: ``NAME[:explore][:alpha=A][:iterations=N]...``, e.g.
``cvar:explore:alpha=0.25``.
"""

from __future__ import annotations

import dis
import inspect
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

from touchdown.decode import DecodePlanner
from touchdown.deployable.settings import settings_from_spec as deployable_settings
from touchdown.errors import TouchdownError, did_you_mean
from touchdown.params import Params
from touchdown.planners import OneStepPlanner, OracleExact, Policy
from touchdown.scores import BUILTIN_SCORES, SCORES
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
        score: Rollout score of ``mcts-blackbox`` and ``mcts-belief``; ``None`` means ``mean``.
        lambda_explore: λ_explore of an exploratory planner; ``None`` means the problem's.
        policy_seed: Seed of the policy's own random stream (``mcts-belief``, and
            ``mcts-blackbox`` under a noisy sensor); ``None`` means 0 (§11).
        beta: β of the planner's score (the entropic scores of model §4), separate from the
            metric's β of §7 that the report uses; ``None`` means the problem's ``beta``.
        depth: Looks whose outcomes ``lookahead`` expands below ``z_lookahead`` (§12).
        z_lookahead: Altitude at and below which ``lookahead`` expands ``depth`` looks
            (above it one look, the knowledge gradient) (§12).
        samples: Common-random-number Monte Carlo draws of a multi-cell look (``lookahead``)
            (§12).
        objective: ``entropic`` (the metric's utility, the default) or ``mean`` for the
            deployable planners of §12.
        k_obs, alpha_obs: Progressive widening of ``pomcpow``'s observation branches: a node
            visited N times has at most ceil(k_obs·N^alpha_obs) outcome children (§12).

    """

    name: str
    explore: bool = False
    alpha: float | None = None
    iterations: int | None = None
    exploration_constant: float | None = None
    score: str | None = None
    lambda_explore: float | None = None
    policy_seed: int | None = None
    beta: float | None = None
    depth: int | None = None
    z_lookahead: int | None = None
    samples: int | None = None
    objective: str | None = None
    k_obs: float | None = None
    alpha_obs: float | None = None
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.name not in POLICY_BUILDERS and self.name not in SCORES:
            raise TouchdownError(unknown_policy_message(self.name))
        self._check_options()
        if self.alpha is not None and not 0 < self.alpha < 1:
            raise TouchdownError(f"alpha must be in (0, 1), got {self.alpha}")
        if self.iterations is not None and self.iterations < 1:
            raise TouchdownError(f"iterations must be >= 1, got {self.iterations}")
        if self.exploration_constant is not None and self.exploration_constant < 0:
            raise TouchdownError(
                f"exploration constant must be >= 0, got {self.exploration_constant}"
            )
        if self.score is not None and self.score not in SCORES:
            raise TouchdownError(
                f"unknown score {self.score!r}{did_you_mean(self.score, SCORES)} "
                f"(known: {', '.join(SCORES)})"
            )
        if self.lambda_explore is not None and self.lambda_explore < 0:
            raise TouchdownError(f"lambda_explore must be >= 0, got {self.lambda_explore}")
        if self.beta is not None and not (math.isfinite(self.beta) and self.beta > 0):
            raise TouchdownError(f"beta must be > 0, got {self.beta}")
        if self.policy_seed is not None and self.policy_seed < 0:
            raise TouchdownError(f"policy seed must be >= 0, got {self.policy_seed}")
        for setting, low in (("depth", 1), ("z_lookahead", 0), ("samples", 1)):
            value = getattr(self, setting)
            if value is not None and value < low:
                raise TouchdownError(f"{setting.replace('_', '-')} must be >= {low}, got {value}")
        if self.objective is not None and self.objective not in OBJECTIVES:
            raise TouchdownError(
                f"unknown objective {self.objective!r}{did_you_mean(self.objective, OBJECTIVES)}"
                f" (known: {', '.join(OBJECTIVES)})"
            )
        if self.k_obs is not None and not (math.isfinite(self.k_obs) and self.k_obs > 0):
            raise TouchdownError(f"k-obs must be > 0, got {self.k_obs}")
        if self.alpha_obs is not None and not 0 < self.alpha_obs <= 1:
            raise TouchdownError(f"alpha-obs must be in (0, 1], got {self.alpha_obs}")
        for setting, (applies, where) in _SETTING_APPLIES.items():
            value = getattr(self, setting)
            if value not in (None, False) and not applies(self):
                own = _own_settings(self.name)
                if own is not None:
                    where = f"its own settings: {', '.join(own) or 'none'}"
                elif setting in ("alpha", "beta") and _user_score(self) is not None:
                    where = f"your score {_user_score(self)!r} never reads {setting}"
                raise TouchdownError(
                    f"{setting.replace('_', '-')} does not apply to policy {self.name!r} ({where})"
                )

    def _check_options(self) -> None:
        """The settings a user's policy declared (``register_policy(..., settings=...)``):
        each given key must be one of them, and its value of the declared default's type.
        """
        options = tuple(self.options.items()) if isinstance(self.options, dict) else self.options
        own = _own_settings(self.name) or {}
        checked: dict[str, Any] = {}
        for key, value in options:
            if key not in own:
                known = list(own)
                raise TouchdownError(
                    f"policy {self.name!r} takes no setting {key!r}{did_you_mean(key, known)} "
                    f"(its settings: {', '.join(known) or 'none'})"
                )
            if key in checked:
                raise TouchdownError(f"setting {key!r} of policy {self.name!r} is given twice")
            checked[key] = _setting_value(self.name, key, value, own[key])
        object.__setattr__(self, "options", tuple(sorted(checked.items())))

    def option(self, key: str) -> Any:
        """The value of a setting the policy declared: the spec's, else its default."""
        own = _own_settings(self.name) or {}
        field = key.replace("-", "_")
        if field in _SPEC_FIELDS and field in own:  # a built-in setting it declared
            value = getattr(self, field)
            return own[field] if value is None else value
        if key not in own:
            raise TouchdownError(f"policy {self.name!r} declares no setting {key!r}")
        return dict(self.options).get(key, own[key])

    @classmethod
    def parse(cls, text: str) -> PolicySpec:
        """Parse ``NAME[:explore][:key=value]...``; bad text raises one clear TouchdownError."""
        name, *parts = text.strip().split(":")
        if not name:
            raise TouchdownError(f"policy spec {text!r} has no policy name")
        kwargs: dict[str, Any] = {}
        own = _own_settings(name) or {}
        options: dict[str, Any] = {}
        types = {f.name: f.type for f in fields(cls) if f.name not in ("name", "options")}
        for part in parts:
            if part == "explore":
                if "explore" in kwargs:
                    raise TouchdownError(f"option 'explore' is given twice in {text!r}")
                kwargs["explore"] = True
                continue
            key, sep, value = part.partition("=")
            field = key.replace("-", "_")
            if field in kwargs or key in options:
                raise TouchdownError(f"option {key!r} is given twice in {text!r}")
            if key in own and field not in types:
                if not sep or not value:
                    raise TouchdownError(f"setting {key!r} in {text!r} needs a value: {key}=VALUE")
                options[key] = value
                continue
            if field in types and field != "explore" and (not sep or not value):
                raise TouchdownError(
                    f"policy option {key!r} in {text!r} needs a value: {key}=VALUE"
                )
            if not sep or field not in types or field == "explore":
                keys = [k.replace("_", "-") for k in types if k != "explore"]
                hint = did_you_mean(key, [*own, *keys, "explore"])
                raise TouchdownError(f"bad policy option {part!r} in {text!r}{hint}")
            key = field
            try:
                if key in ("score", "objective"):
                    kwargs[key] = value
                elif key in ("iterations", "policy_seed", "depth", "z_lookahead", "samples"):
                    kwargs[key] = int(value)
                else:
                    kwargs[key] = float(value)
            except ValueError:
                raise TouchdownError(f"bad value {value!r} for {key} in {text!r}") from None
        if options:
            kwargs["options"] = tuple(options.items())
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
            "policy_seed",
            "beta",
            "depth",
            "z_lookahead",
            "samples",
            "objective",
            "k_obs",
            "alpha_obs",
        ):
            value = getattr(self, field)
            if value is not None:
                parts.append(f"{field.replace('_', '-')}={value}")
        parts.extend(f"{key}={value}" for key, value in self.options)
        return ":".join(parts)

    @property
    def label(self) -> str:
        """A short human name in the paper's words, e.g. ``CVaR 0.25 expl``."""
        base = LABELS.get(self.name, self.name)
        if self.name in ("cvar", "evar", "mcts-cvar") and self.alpha is not None:
            base = f"{base} {self.alpha:.2f}"
        if self.score is not None and self.name in SAMPLING_POLICIES:
            base = f"{base} ({self.score})"
        if self.name not in ("cvar", "evar", "mcts-cvar") and self.alpha is not None:
            base = f"{base} α={self.alpha:g}"  # a rollout score's or a user score's α
        if self.iterations is not None:
            base = f"{base} n={self.iterations}"
        if self.beta is not None:
            base = f"{base} β={self.beta:g}"
        if self.lambda_explore is not None:
            base = f"{base} λ={self.lambda_explore:g}"
        for field, short in (
            ("depth", "d"),
            ("z_lookahead", "zl"),
            ("samples", "m"),
            ("k_obs", "k_obs"),
            ("alpha_obs", "α_obs"),
        ):
            value = getattr(self, field)
            if value is not None:
                base = f"{base} {short}={value:g}"
        if self.objective is not None:
            base = f"{base} ({self.objective})"
        if self.policy_seed is not None:
            base = f"{base} seed={self.policy_seed}"
        for key, value in self.options:
            base = f"{base} {key}={value}"
        return f"{base} expl" if self.explore else base


#: The settings fields of a spec (besides its name and a user policy's own ``options``).
_SPEC_FIELDS = frozenset(f.name for f in fields(PolicySpec)) - {"name", "options"}
#: The built-in settings a user's policy may declare as its own.
_USER_FIELDS = ("alpha", "iterations", "exploration_constant", "beta")

#: Built-in scores that never read α (so ``alpha`` does not apply to a policy using them).
_ALPHA_FREE_SCORES = frozenset(
    {"mean", "entropic-cell", "entropic-max", "entropic-mean", "entropic-min"}
)
#: Built-in policies that use no score at all (they act on the truth or on a decoded map).
_SCORELESS = frozenset({"oracle-exact", "mcts-oracle", "decode"})


def policy_score(spec: PolicySpec) -> str | None:
    """The score a policy ranks cells with (§4), ``None`` for a policy that uses none."""
    if spec.name in _SCORELESS:
        return None
    if spec.name in SAMPLING_POLICIES:  # the rollout score is a setting (``score=``)
        return spec.score or "mean"
    if spec.name.startswith("mcts-"):
        return spec.name.removeprefix("mcts-")
    return spec.name


def _is_custom(spec: PolicySpec) -> bool:
    """A policy registered by a user: its builder may read settings touchdown does not know."""
    return spec.name in POLICY_BUILDERS and spec.name not in _BUILTIN_POLICIES


def _own_settings(name: str) -> dict[str, Any] | None:
    """The settings a user's policy declared (key → default), ``None`` if it declared none."""
    return POLICY_SETTINGS.get(name)


def _custom_reads(spec: PolicySpec, setting: str) -> bool:
    """Whether a user's policy takes the built-in ``setting``: one that declared its settings
    takes only those; one that declared none may read any (touchdown cannot tell).
    """
    own = _own_settings(spec.name)
    return own is None or setting in own


def _user_score(spec: PolicySpec) -> str | None:
    """The name of the user's own score ``spec`` ranks cells with, if it is one."""
    score = policy_score(spec)
    if score is None or score not in SCORES or SCORES[score] in BUILTIN_SCORES:
        return None
    return score


def reads_argument(fn: Callable[..., Any], name: str) -> bool:
    """Whether the function ``fn`` ever reads its argument ``name`` (from its byte code): a
    score of the user's own is called with ``alpha`` and ``beta`` and may ignore either. A
    callable whose code cannot be read, or that takes ``**kwargs``, may read anything.
    """
    code = getattr(fn, "__code__", None)
    if code is None:
        code = getattr(vars(type(fn)).get("__call__"), "__code__", None)
    if code is None or code.co_flags & inspect.CO_VARKEYWORDS:
        return True
    if name in code.co_cellvars:  # read by a nested function
        return True
    for ins in dis.get_instructions(code):
        if ins.opname.startswith(("LOAD_FAST", "LOAD_DEREF", "LOAD_CLOSURE", "DELETE_FAST")):
            value = ins.argval
            if value == name or (isinstance(value, tuple) and name in value):
                return True
    return False


def _score_reads(spec: PolicySpec, setting: str) -> bool:
    score = _user_score(spec)
    return score is not None and reads_argument(SCORES[score], setting)


def _alpha_applies(spec: PolicySpec) -> bool:
    if _is_custom(spec):
        return _custom_reads(spec, "alpha")
    if _user_score(spec) is not None:
        return _score_reads(spec, "alpha")
    score = policy_score(spec)
    return score is not None and score not in _ALPHA_FREE_SCORES


#: Built-in scores that read β (the entropic certainty-equivalents of §4).
_BETA_SCORES = _ALPHA_FREE_SCORES - {"mean"}


def _beta_applies(spec: PolicySpec) -> bool:
    if _is_custom(spec):
        return "beta" in (_own_settings(spec.name) or {})  # only when declared, as before
    return spec.name in _BETA_SCORES or (
        spec.name in SCORES
        and SCORES[spec.name] not in BUILTIN_SCORES
        and _score_reads(spec, "beta")
    )


def _mcts(spec: PolicySpec) -> bool:
    return spec.name.startswith("mcts-") or spec.name == "pomcpow"


def _iterations_apply(spec: PolicySpec) -> bool:
    return _custom_reads(spec, "iterations") if _is_custom(spec) else _mcts(spec)


def _constant_applies(spec: PolicySpec) -> bool:
    if _is_custom(spec):
        return _custom_reads(spec, "exploration_constant")
    return _mcts(spec)


#: The objectives of the deployable planners of §12: the metric's entropic utility of v, or
#: its expectation.
OBJECTIVES: tuple[str, ...] = ("entropic", "mean")
#: The planners that read the lookahead settings (depth, z_lookahead, samples).
_LOOKAHEADS = ("lookahead", "anticipate")
#: The deployable belief-space planners of model §12.
DEPLOYABLE_POLICIES: tuple[str, ...] = ("lookahead", "anticipate", "pomcpow")


#: Each optional setting of a spec: when it applies, and the words that say so. A setting
#: given to a policy it does not apply to is refused with the same one line for every setting.
_SETTING_APPLIES: dict[str, tuple[Callable[[PolicySpec], bool], str]] = {
    "explore": (lambda s: s.name in SCORES, "one-step planners: the score names of model §4"),
    "alpha": (
        _alpha_applies,
        "cvar, evar, mcts-cvar, and mcts-blackbox/mcts-belief with score=cvar or evar",
    ),
    "iterations": (_iterations_apply, "mcts-* policies and pomcpow"),
    "exploration_constant": (_constant_applies, "mcts-* policies and pomcpow"),
    "score": (lambda s: s.name in SAMPLING_POLICIES, "mcts-blackbox and mcts-belief"),
    "policy_seed": (
        lambda s: s.name in SAMPLING_POLICIES or s.name in DEPLOYABLE_POLICIES,
        "mcts-blackbox, mcts-belief, lookahead and pomcpow",
    ),
    "lambda_explore": (lambda s: s.explore, "exploratory planners (NAME:explore)"),
    "beta": (
        lambda s: _beta_applies(s) or s.name in DEPLOYABLE_POLICIES,
        "one-step planners on an entropic score, a score of your own, lookahead and pomcpow",
    ),
    "depth": (lambda s: s.name == "lookahead", "lookahead"),
    "z_lookahead": (lambda s: s.name in _LOOKAHEADS, "lookahead and anticipate"),
    "samples": (lambda s: s.name in _LOOKAHEADS, "lookahead and anticipate"),
    "objective": (lambda s: s.name in DEPLOYABLE_POLICIES, "lookahead and pomcpow"),
    "k_obs": (lambda s: s.name == "pomcpow", "pomcpow"),
    "alpha_obs": (lambda s: s.name == "pomcpow", "pomcpow"),
}


def unknown_policy_message(name: str) -> str:
    """The one line that refuses an unknown policy name: a suggestion, names and aliases."""
    known = policy_names()
    hint = did_you_mean(name, [*known, *POLICY_ALIASES])
    own = (
        ""
        if hint
        else "; a policy of your own is known once its module is imported: --import MODULE"
    )
    return (
        f"unknown policy {name!r}{hint} "
        f"(known: {', '.join(known)}; aliases: {', '.join(POLICY_ALIASES)}{own})"
    )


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
    "mcts-belief": "MCTS Belief",
    "decode": "Decode",
    "lookahead": "Lookahead",
    "anticipate": "Anticipate",
    "pomcpow": "POMCPOW",
}

#: Policies that read ``score`` (their rollout score) and ``policy_seed`` (§6, §11).
SAMPLING_POLICIES: tuple[str, ...] = ("mcts-blackbox", "mcts-belief")

#: Builds the per-episode policy from its spec, the problem and the (true) terrain.
Builder = Callable[[PolicySpec, Params, Terrain], Policy]
POLICY_BUILDERS: dict[str, Builder] = {}


#: Policies that apply only under some sensor models (§10, §11): name → those sensors.
POLICY_SENSORS: dict[str, tuple[str, ...]] = {}
#: The settings a user's policy declared: name → {key: default}.
POLICY_SETTINGS: dict[str, dict[str, Any]] = {}
#: Types a declared setting's default may have (its spec value is read as that type).
_SETTING_TYPES = (bool, int, float, str)


def register_policy(
    name: str,
    builder: Builder,
    label: str | None = None,
    sensors: tuple[str, ...] | None = None,
    settings: Mapping[str, Any] | None = None,
) -> None:
    """Register a policy name (one line per new planner); ``sensors`` names the only sensor
    models it applies under (``None``: every sensor).

    ``settings`` declares the policy's own keys with their defaults, e.g.
    ``settings={"width": 1}``: the spec ``NAME:width=2`` then builds it with
    ``spec.option("width") == 2`` (read as the default's type: bool, int, float or str), a
    misspelt key is refused with a suggestion, and a built-in setting (``alpha``,
    ``iterations``, ``exploration_constant``, ``beta``) applies only if declared too (its
    value is then the spec's field, e.g. ``spec.alpha``). Without ``settings`` the policy takes
    no keys of its own, and ``alpha``, ``iterations`` and ``exploration_constant``.
    """
    if settings is not None:
        declared = dict(settings)
        for key, default in declared.items():
            if not isinstance(key, str) or not key or any(c in key for c in ":=,"):
                raise TouchdownError(f"policy {name!r}: bad setting name {key!r}")
            field = key.replace("-", "_")
            if field in _SPEC_FIELDS:
                if field not in _USER_FIELDS:
                    raise TouchdownError(
                        f"policy {name!r}: setting {key!r} is touchdown's own; a policy of "
                        f"your own may declare {', '.join(_USER_FIELDS)} among its settings"
                    )
                continue
            if default is not None and not isinstance(default, _SETTING_TYPES):
                raise TouchdownError(
                    f"policy {name!r}: the default of setting {key!r} must be a bool, int, "
                    f"float or str, got {type(default).__name__}"
                )
        POLICY_SETTINGS[name] = {
            (k.replace("-", "_") if k.replace("-", "_") in _SPEC_FIELDS else k): v
            for k, v in declared.items()
        }
    else:
        POLICY_SETTINGS.pop(name, None)
    POLICY_BUILDERS[name] = builder
    if label is not None:
        LABELS[name] = label
    if sensors is not None:
        POLICY_SENSORS[name] = tuple(sensors)


def _setting_value(policy: str, key: str, value: Any, default: Any) -> Any:
    """A declared setting's value, read as its default's type (text from a spec is parsed)."""
    kind = type(default) if default is not None else str
    if isinstance(value, str) and kind is not str:
        text = value.strip().lower()
        try:
            if kind is bool:
                if text not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(value)
                return text in ("true", "1", "yes")
            return kind(value)
        except ValueError:
            raise TouchdownError(
                f"bad value {value!r} for setting {key!r} of policy {policy!r} "
                f"({'an' if kind is int else 'a'} {kind.__name__}, like its default {default!r})"
            ) from None
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise TouchdownError(
            f"bad value {value!r} for setting {key!r} of policy {policy!r} "
            f"({'an' if kind is int else 'a'} {kind.__name__}, like its default {default!r})"
        )
    return value


def applies_under(spec: PolicySpec, sensor: str) -> bool:
    """Whether the policy of ``spec`` runs under the sensor model ``sensor``."""
    return sensor in POLICY_SENSORS.get(spec.name, (sensor,))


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
register_policy(
    "decode", lambda spec, params, terrain: DecodePlanner(params, terrain), sensors=("designed",)
)

#: The eight heuristic policies of the paper's figures (model §8), α as the paper used them.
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

# The UCT baselines of model §6 (touchdown.mcts imports the model, never this module's users).
# Their names are registered here; the compiled search (and numba) is imported when the
# first one is built.
from touchdown.mcts.settings import VARIANTS as _MCTS_VARIANTS  # noqa: E402


def _build_mcts(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Build ``mcts-<variant>`` (imports the compiled search on first use)."""
    from touchdown.mcts.policies import build_mcts_policy

    return build_mcts_policy(spec, params, terrain)


for _variant in _MCTS_VARIANTS:
    register_policy(f"mcts-{_variant}", _build_mcts)


def _build_lookahead(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Build ``lookahead`` (§12; imports the compiled search on first use)."""
    from touchdown.deployable.lookahead import build_lookahead

    return build_lookahead(spec, spec_params(spec, params), terrain)


def _build_pomcpow(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Build ``pomcpow`` (§12; imports the compiled search on first use)."""
    from touchdown.deployable.pomcpow import build_pomcpow

    return build_pomcpow(spec, spec_params(spec, params), terrain)


def _build_anticipate(spec: PolicySpec, params: Params, terrain: Terrain) -> Policy:
    """Build ``anticipate`` (§12; imports the compiled search on first use)."""
    from touchdown.deployable.anticipate import build_anticipate

    return build_anticipate(spec, spec_params(spec, params), terrain)


register_policy("lookahead", _build_lookahead, sensors=("designed", "gaussian"))
register_policy("anticipate", _build_anticipate, sensors=("designed", "gaussian"))
register_policy("pomcpow", _build_pomcpow, sensors=("designed", "gaussian"))

#: The five MCTS policies of the paper's figures (model §6, §8).
MCTS_POLICIES: tuple[str, ...] = (
    "mcts-mean",
    "mcts-cvar:alpha=0.8",
    "mcts-entropic-max",
    "mcts-oracle",
    "mcts-blackbox",
)
#: The paper's 13 policies in its figure order, then the exact oracle (model §8).
PAPER_POLICIES: tuple[str, ...] = (*HEURISTIC_POLICIES, *MCTS_POLICIES, "oracle-exact")

#: Names that stand for a list of policies wherever a list of policies is read
#: (``compare --policies``, experiment ``policies``).
POLICY_ALIASES: dict[str, tuple[str, ...]] = {
    "heuristics": HEURISTIC_POLICIES,
    "mcts": MCTS_POLICIES,
    "paper": PAPER_POLICIES,
}

#: Every policy registered by touchdown itself (a later registration is a user's).
_BUILTIN_POLICIES = frozenset(POLICY_BUILDERS) | {"decode", "mcts-belief"}


def expand_policies(items: Iterable[str]) -> list[PolicySpec]:
    """Policy specs from text items, each alias of :data:`POLICY_ALIASES` expanded in place."""
    specs: list[PolicySpec] = []
    for item in (str(part).strip() for part in items):
        if not item:
            raise TouchdownError("an empty policy spec in the list (a stray comma?)")
        if item in POLICY_ALIASES:
            specs.extend(PolicySpec.parse(p) for p in POLICY_ALIASES[item])
        else:
            specs.append(PolicySpec.parse(item))
    return specs


def distinct_policies(specs: Sequence[PolicySpec], params: Params | None = None) -> None:
    """Refuse a policy listed twice: its rows would be pooled as one policy's.

    Two specs are one policy when every setting is the same once the omitted ones take their
    defaults (the problem's ``alpha``, ``beta`` and ``lambda_explore``, the MCTS settings of
    model §6): ``cvar``, ``cvar:alpha=0.8`` and ``cvar:alpha=0.80`` are one policy under the
    default α = 0.8. A policy registered by a user is compared by its key alone.
    """
    seen: dict[tuple[object, ...], str] = {}
    for spec in specs:
        # a user's policy has defaults of its own, which touchdown does not know
        settled = (spec.key,) if _is_custom(spec) else _settled(spec, params or Params())
        if settled in seen:
            same = "" if seen[settled] == spec.key else f" (as {seen[settled]!r})"
            raise TouchdownError(f"policy {spec.key!r} is listed twice{same}")
        seen[settled] = spec.key


def _settled(spec: PolicySpec, params: Params) -> tuple[object, ...]:
    """Every setting of ``spec``, the omitted ones at the defaults its builders give them:
    the problem's α, λ_explore and β (:func:`spec_params`) and the MCTS settings of §6.
    """
    from touchdown.mcts.settings import settings_from_spec

    seen = spec_params(spec, params)
    if spec.name in DEPLOYABLE_POLICIES:
        return (spec.name, seen.beta, deployable_settings(spec))
    mcts = settings_from_spec(spec)
    return (spec.name, spec.explore, seen.alpha, seen.lambda_explore, seen.beta, mcts)


#: The builders registered by this module, before any user registration: a name whose
#: builder is still this one is the built-in policy (the batched engine runs those).
BUILTIN_BUILDERS: dict[str, Builder] = dict(POLICY_BUILDERS)
