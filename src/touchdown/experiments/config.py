"""Experiment files (TOML) and the presets shipped with the package (model §8).

An experiment is a list of studies. A study runs a set of policies on the same grids of
every regime (k, σ_noise) it lists::

    name = "quick"
    [params]                 # optional: any touchdown.Params field
    z0 = 30
    k = [4, 15]              # k and sigma_noise here are the default regime lists
    [[study]]
    name = "primary"
    seed = 0                 # base seed of the grids (model §2)
    grids = 200
    sigma_noise = [5.0]      # regimes: every k × every sigma_noise ...
    policies = ["mean", "cvar:explore:alpha=0.25", "mcts-oracle"]
    [[study]]
    name = "pairs"
    regimes = [[4, 2], [15, 5]]   # ... or an explicit list of (k, sigma_noise) pairs
    policies = ["heuristics"]     # aliases expand (touchdown policies lists them)

Every key is documented in ``docs/experiments.md``. Every defect (unknown key, value out of
range, unknown policy) is one TouchdownError line, with a "did you mean" for a misspelt key or
policy name.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

from touchdown.errors import TouchdownError, did_you_mean
from touchdown.experiments.large import paper_large
from touchdown.params import Params
from touchdown.policies import (
    POLICY_SENSORS,
    PolicySpec,
    applies_under,
    distinct_policies,
    expand_policies,
)
from touchdown.sensor_names import check_sensor_name

PRESETS = ("quick", "paper", "paper-large", "deployable", "learned")
_STUDY_KEYS = {
    "name",
    "seed",
    "grids",
    "k",
    "sigma_noise",
    "regimes",
    "policies",
    "block",
    "role",
    "sensors",
    "calibration",
    "timed",
    "terrain",
    "terrain_params",
    "baseline",
}
_TOP_KEYS = {"name", "description", "params", "products", "include", "study"}
#: What a study is for in the report: "eval" (figures, tables), "tuning" (chooses λ, α).
ROLES = ("eval", "tuning")


@dataclass(frozen=True)
class Study:
    """Policies × regimes × grids, all policies on the same grids.

    Attributes:
        name: Unique name; shard files start with it.
        seed: Base seed of its grids.
        grids: Number of grids per regime (grid numbers 0 … grids − 1).
        k: Schedule sharpness values.
        sigma_noise: σ_noise values.
        policies: Policy specs (text form of :class:`touchdown.PolicySpec`).
        block: Grids per task (and per shard).
        role: ``eval`` or ``tuning``.
        pairs: An explicit list of (k, σ_noise) regimes (the file's ``regimes``); ``None``
            means the product of ``k`` and ``sigma_noise``.
        sensors: Sensor models to run every regime under (model §10); ``None`` means the
            experiment's ``sensor`` parameter. A policy that applies only under some sensors
            (``decode``) runs only under those.
        calibration: Add the calibration tallies (``cover_n_*``, ``cover_hit_*``) to the rows.
        timed: Run every episode through ``run_episode``, so each decision is timed alone
            (model §7; the batched engine times whole blocks): the rows the compute-time
            product reads for the closed-form policies.
        terrain: Whole-terrain generator of its grids (``smooth``: model §2's default;
            ``lunar``: synthetic DEMs, σ_noise from each terrain's refinement; ``dem``: the
            windows, start cells and noise seeds of one DEM file, :mod:`touchdown.dem.site`).
        terrain_params: The generator's parameters, as sorted (name, value) pairs.
        baseline: The policy its paired tables compare every other one with in the report
            (a canonical key among ``policies``); ``None``: ``mean`` if it runs, else the
            first policy.

    """

    name: str
    seed: int
    grids: int
    k: tuple[float, ...]
    sigma_noise: tuple[float, ...]
    policies: tuple[PolicySpec, ...]
    block: int = 50
    role: str = "eval"
    pairs: tuple[tuple[float, float], ...] | None = None
    sensors: tuple[str, ...] | None = None
    calibration: bool = False
    timed: bool = False
    terrain: str = "smooth"
    terrain_params: tuple[tuple[str, Any], ...] = ()
    baseline: str | None = None

    @property
    def regimes(self) -> list[tuple[float, float]]:
        """Every (k, σ_noise) regime: the explicit pairs, or the product k-major."""
        if self.pairs is not None:
            return list(self.pairs)
        return [(k, s) for k in self.k for s in self.sigma_noise]


@dataclass(frozen=True)
class Experiment:
    """A named set of studies sharing one base parameter set."""

    name: str
    params: Params
    studies: tuple[Study, ...]
    description: str = ""
    #: Report products to write (their letters, e.g. ``("i",)``); empty: every product.
    products: tuple[str, ...] = ()
    #: What the command line changed since the file (``grids``, ``k``, …), for the report.
    changed: tuple[str, ...] = ()
    #: The studies taken from the presets of the ``include`` key (their names, in order).
    included: tuple[str, ...] = ()

    def with_params(self, changes: dict[str, Any]) -> Experiment:
        """Problem options applied to every study: ``k`` and ``sigma_noise`` replace each
        study's regime lists, every other field replaces the experiment's ``[params]``.
        """
        regime: dict[str, Any] = {
            key: (float(changes[key]),) for key in ("k", "sigma_noise") if key in changes
        }
        rest = {key: value for key, value in changes.items() if key not in regime}
        params = self.params.with_(**rest) if rest else self.params
        studies = tuple(_with_regime(s, regime) for s in self.studies)
        if "sensor" in rest:
            for study in studies:
                if study.sensors is None:
                    check_sensors(study.policies, (params.sensor,), f"study {study.name!r}")
        changed = tuple(dict.fromkeys([*self.changed, *changes]))
        return dataclasses.replace(self, params=params, studies=studies, changed=changed)

    def scale_grids(self, factor: float) -> Experiment:
        """Every study's grids per regime multiplied by ``factor`` (rounded, at least 1)."""
        if not factor > 0:
            raise TouchdownError(f"grid scale must be > 0, got {factor:g}")
        studies = []
        for s in self.studies:
            grids = max(1, round(s.grids * factor))
            studies.append(Study(**{**_as_dict(s), "grids": grids, "block": min(s.block, grids)}))
        changed = tuple(dict.fromkeys([*self.changed, "grid_scale"]))
        return dataclasses.replace(self, studies=tuple(studies), changed=changed)

    def with_grids(self, grids: int) -> Experiment:
        """Every study cut (or grown) to ``grids`` grids per regime."""
        studies = tuple(
            Study(**{**_as_dict(s), "grids": grids, "block": min(s.block, grids)})
            for s in self.studies
        )
        changed = tuple(dict.fromkeys([*self.changed, "grids"]))
        return dataclasses.replace(self, studies=studies, changed=changed)


def check_sensors(policies: tuple[PolicySpec, ...], sensors: tuple[str, ...], where: str) -> None:
    """Refuse a policy that applies under none of the sensors a study runs (``decode`` in a
    ``gaussian``-only study): it would be dropped silently, as ``compare`` refuses it.
    """
    for policy in policies:
        if not any(applies_under(policy, sensor) for sensor in sensors):
            only = ", ".join(POLICY_SENSORS.get(policy.name, ()))
            raise TouchdownError(
                f"{where}: policy {policy.key!r} runs only under sensor {only}, and the study "
                f"runs under {', '.join(sensors)}; drop it or list its sensor in the study's "
                "sensors"
            )


def _as_dict(study: Study) -> dict[str, Any]:
    return {f.name: getattr(study, f.name) for f in fields(study)}


def _with_regime(study: Study, regime: dict[str, tuple[float, ...]]) -> Study:
    """``study`` with its k and/or σ_noise replaced by one value (explicit pairs too)."""
    if not regime:
        return study
    changed = {**_as_dict(study), **regime}
    if study.pairs is not None:
        k, s = regime.get("k"), regime.get("sigma_noise")
        pairs = [(k[0] if k else pk, s[0] if s else ps) for pk, ps in study.pairs]
        changed["pairs"] = tuple(dict.fromkeys(pairs))
    return Study(**changed)


def _unknown_key(where: str, key: str, known: set[str], table: str = "") -> TouchdownError:
    """One line refusing ``key``, with the closest known key if there is one."""
    return TouchdownError(
        f"{where}: unknown key {key!r}{table}{did_you_mean(key, sorted(known))}"
        f" (known: {', '.join(sorted(known))})"
    )


def _regime_pairs(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    """The ``regimes`` key: a non-empty list of distinct [k, sigma_noise] pairs."""
    if not isinstance(value, list) or not value:
        raise TouchdownError(f"{where}: regimes must be a non-empty list of [k, sigma_noise]")
    pairs: list[tuple[float, float]] = []
    for item in value:
        if not isinstance(item, list) or len(item) != 2:
            raise TouchdownError(f"{where}: each regime must be [k, sigma_noise], got {item!r}")
        k, sigma = _numbers(item, where, "regimes")
        if k < 0 or sigma < 0:
            raise TouchdownError(f"{where}: regime {item!r} has a negative k or sigma_noise")
        if (k, sigma) in pairs:
            raise TouchdownError(f"{where}: regime {item!r} is listed twice")
        pairs.append((k, sigma))
    return tuple(pairs)


def _numbers(value: Any, where: str, key: str) -> tuple[float, ...]:
    items = value if isinstance(value, list) else [value]
    out = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise TouchdownError(f"{where}: {key} must be numbers, got {item!r}")
        out.append(float(item))
    if not out:
        raise TouchdownError(f"{where}: {key} must not be empty")
    return tuple(out)


def _int(value: Any, where: str, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TouchdownError(f"{where}: {key} must be an integer, got {value!r}")
    if value < minimum:
        raise TouchdownError(f"{where}: {key} must be >= {minimum}, got {value}")
    return value


def _terrain(
    raw: dict[str, Any], where: str, params: Params | None = None
) -> tuple[str, tuple[tuple[str, Any], ...]]:
    """A study's ``terrain`` and ``[study.terrain_params]``, checked in one line each."""
    from touchdown.terrain import terrain_generators

    name = raw.get("terrain", "smooth")
    known = terrain_generators()
    if not isinstance(name, str) or name not in known:
        raise TouchdownError(
            f"{where}: unknown terrain {name!r} (known: {', '.join(sorted(known))})"
        )
    options = raw.get("terrain_params", {})
    if not isinstance(options, dict):
        raise TouchdownError(f"{where}: terrain_params must be a table")
    if name == "smooth":
        if options:
            raise TouchdownError(f"{where}: terrain 'smooth' takes no terrain_params")
        return name, ()
    for key in ("sigma_noise", "regimes"):
        if key in raw:
            raise TouchdownError(
                f"{where}: a study of the whole-terrain generator {name!r} runs one σ_noise per "
                f"grid (the terrain's own, else [params] sigma_noise); drop {key} from the study"
            )
    from touchdown.terrain import check_generator_options

    try:
        check_generator_options(name, options, params)
    except TouchdownError as exc:
        raise TouchdownError(f"{where}: terrain_params: {exc}") from None
    return name, tuple(sorted((key, _frozen(value)) for key, value in options.items()))


def _frozen(value: Any) -> Any:
    """A TOML value with its lists as tuples (a study's settings are hashable)."""
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    return value


def parse_experiment(data: dict[str, Any], source: str) -> Experiment:
    """Validate a parsed TOML document into an :class:`Experiment`."""
    for key in data:
        if key not in _TOP_KEYS:
            raise _unknown_key(source, key, _TOP_KEYS)
    param_fields = {f.name for f in fields(Params)}
    raw_params = data.get("params", {})
    if not isinstance(raw_params, dict):
        raise TouchdownError(f"{source}: [params] must be a table")
    for key in raw_params:
        if key not in param_fields:
            raise _unknown_key(source, key, param_fields, " in [params]")
    raw_params = dict(raw_params)
    # k and sigma_noise in [params] are the default regime lists of every study.
    default_regime = {
        key: _numbers(raw_params[key], f"{source}: [params]", key)
        for key in ("k", "sigma_noise")
        if key in raw_params
    }
    for key, values in default_regime.items():
        raw_params[key] = values[0]
    if "start" in raw_params:
        raw_params = {**raw_params, "start": tuple(raw_params["start"])}
    try:
        params = Params(**raw_params)
    except TypeError as exc:
        raise TouchdownError(f"{source}: bad [params] ({exc})") from None
    except TouchdownError as exc:
        raise TouchdownError(f"{source}: [params] {exc}") from None
    raw_studies = data.get("study", [])
    if not isinstance(raw_studies, list) or not raw_studies:
        raise TouchdownError(f"{source}: needs at least one [[study]]")
    studies: list[Study] = []
    for number, raw in enumerate(raw_studies):
        where = f"{source}: study {raw.get('name', number)!r}"
        for key in raw:
            if key not in _STUDY_KEYS:
                raise _unknown_key(where, key, _STUDY_KEYS)
        for key in ("name", "policies"):
            if key not in raw:
                raise TouchdownError(f"{where}: missing key {key!r}")
        name = str(raw["name"])
        if not name.replace("-", "").replace("_", "").isalnum():
            raise TouchdownError(f"{where}: name must be letters, digits, '-' or '_'")
        if any(s.name == name for s in studies):
            raise TouchdownError(f"{where}: duplicate study name")
        pairs = None
        if "regimes" in raw:
            both = [key for key in ("k", "sigma_noise") if key in raw]
            if both:
                raise TouchdownError(
                    f"{where}: give either regimes or k/sigma_noise, not both "
                    f"(regimes and {' and '.join(both)} are set)"
                )
            pairs = _regime_pairs(raw["regimes"], where)
            k = tuple(dict.fromkeys(p[0] for p in pairs))
            sigma = tuple(dict.fromkeys(p[1] for p in pairs))
        else:
            k = _numbers(raw.get("k", list(default_regime.get("k", [params.k]))), where, "k")
            sigma = _numbers(
                raw.get(
                    "sigma_noise", list(default_regime.get("sigma_noise", [params.sigma_noise]))
                ),
                where,
                "sigma_noise",
            )
        for value in k:
            if value < 0:
                raise TouchdownError(f"{where}: k must be >= 0, got {value:g}")
        for value in sigma:
            if value < 0:
                raise TouchdownError(f"{where}: sigma_noise must be >= 0, got {value:g}")
        if not isinstance(raw["policies"], list) or not raw["policies"]:
            raise TouchdownError(f"{where}: policies must be a non-empty list")
        try:
            policies = tuple(expand_policies(str(p) for p in raw["policies"]))
        except TouchdownError as exc:
            raise TouchdownError(f"{where}: {exc}") from None
        try:
            distinct_policies(policies, params)
        except TouchdownError as exc:
            raise TouchdownError(f"{where}: {exc}") from None
        role = raw.get("role", "eval")
        if role not in ROLES:
            raise TouchdownError(f"{where}: role must be one of {', '.join(ROLES)}, got {role!r}")
        grids = _int(raw.get("grids", 200), where, "grids", 1)
        sensors = _sensors(raw["sensors"], where) if "sensors" in raw else None
        check_sensors(policies, sensors or (params.sensor,), where)
        calibration = raw.get("calibration", False)
        if not isinstance(calibration, bool):
            raise TouchdownError(f"{where}: calibration must be true or false")
        timed = raw.get("timed", False)
        if not isinstance(timed, bool):
            raise TouchdownError(f"{where}: timed must be true or false")
        terrain, terrain_params = _terrain(raw, where, params)
        baseline = _baseline(raw["baseline"], policies, where) if "baseline" in raw else None
        studies.append(
            Study(
                name=name,
                seed=_int(raw.get("seed", 0), where, "seed", 0),
                grids=grids,
                k=k,
                sigma_noise=sigma,
                policies=policies,
                block=min(_int(raw.get("block", 50), where, "block", 1), grids),
                role=role,
                pairs=pairs,
                sensors=sensors,
                calibration=calibration,
                timed=timed,
                terrain=terrain,
                terrain_params=terrain_params,
                baseline=baseline,
            )
        )
    included = _included(data.get("include", []), source, params, {s.name for s in studies})
    return Experiment(
        name=str(data.get("name", source)),
        params=params,
        studies=(*studies, *included),
        description=str(data.get("description", "")),
        products=_products(data.get("products", []), source),
        included=tuple(s.name for s in included),
    )


def _included(value: Any, source: str, params: Params, names: set[str]) -> list[Study]:
    """The studies of the presets the top-level ``include`` key names, in order: each must
    share this experiment's ``[params]`` and add only studies of new names.
    """
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise TouchdownError(f"{source}: include must be a list of preset names, got {value!r}")
    studies: list[Study] = []
    for name in value:
        if name not in PRESETS or name == "paper-large":
            known = ", ".join(p for p in PRESETS if p != "paper-large")
            raise TouchdownError(f"{source}: include: {name!r} is not a preset (known: {known})")
        if f"preset {name}" == source:
            raise TouchdownError(f"{source}: include: a preset cannot include itself")
        other = load_experiment(name)
        if other.included:
            raise TouchdownError(f"{source}: include: preset {name} includes others itself")
        if other.params != params:
            raise TouchdownError(f"{source}: include: preset {name} has other [params]")
        for study in other.studies:
            if study.name in names:
                raise TouchdownError(
                    f"{source}: include: study {study.name!r} of preset {name} is defined twice"
                )
            names.add(study.name)
            studies.append(study)
    return studies


def _baseline(value: Any, policies: tuple[PolicySpec, ...], where: str) -> str:
    """The ``baseline`` key: one of the study's policies (any spelling of it), as its key."""
    if not isinstance(value, str) or not value:
        raise TouchdownError(f"{where}: baseline must be a policy name, got {value!r}")
    try:
        key = PolicySpec.parse(value).key
    except TouchdownError as exc:
        raise TouchdownError(f"{where}: baseline: {exc}") from None
    keys = [p.key for p in policies]
    if key not in keys:
        raise TouchdownError(
            f"{where}: baseline {value!r} is not among the study's policies"
            f"{did_you_mean(key, keys)} ({', '.join(keys)})"
        )
    return key


def _products(value: Any, source: str | Path) -> tuple[str, ...]:
    """The top-level ``products`` key: a list of report product names (checked by the
    report, which knows them).
    """
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise TouchdownError(f"{source}: products must be a list of product names, got {value!r}")
    return tuple(value)


def _sensors(value: Any, where: str) -> tuple[str, ...]:
    """The ``sensors`` key: a non-empty list of distinct registered sensor names."""
    if not isinstance(value, list) or not value:
        raise TouchdownError(f"{where}: sensors must be a non-empty list of sensor names")
    for name in value:
        check_sensor_name(name, f"{where}: ")
    if len(set(value)) != len(value):
        raise TouchdownError(f"{where}: a sensor is listed twice")
    return tuple(str(name) for name in value)


def load_experiment(source: str | Path) -> Experiment:
    """An experiment from a preset name (``quick``, ``paper``, ``paper-large``) or a TOML
    file path.
    """
    if str(source) == "paper-large":
        return paper_large(load_experiment("paper"))
    if str(source) in PRESETS:
        text = resources.files("touchdown.presets").joinpath(f"{source}.toml").read_text()
        label = f"preset {source}"
    else:
        path = Path(source)
        if not path.is_file():
            raise TouchdownError(
                f"experiment {source} is neither a preset ({', '.join(PRESETS)}) nor a file"
            )
        text = path.read_text()
        label = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TouchdownError(f"{label}: not valid TOML ({exc})") from None
    return parse_experiment(data, label)
