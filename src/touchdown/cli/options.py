"""Shared command-line options (model §9): problem options and policy options."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import click

from touchdown.cli.dem import dem_input_options, with_options
from touchdown.errors import TouchdownError
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.terrain import PRIOR_GENERATORS, REFINEMENT_GENERATORS, Terrain, load_terrain

F = TypeVar("F", bound=Callable[..., Any])

#: CLI option name → Params field, for every problem option of §9.
PROBLEM_FIELDS: dict[str, str] = {
    "rows": "rows",
    "cols": "cols",
    "z0": "z0",
    "z_upd": "z_upd",
    "k": "k",
    "sigma_noise": "sigma_noise",
    "theta": "theta",
    "c_move": "c_move",
    "beta": "beta",
    "lambda_travel": "lambda_travel",
    "lambda_explore": "lambda_explore",
    "start": "start",
    "sensor": "sensor",
}


def problem_options(fn: F) -> F:
    """Add the problem options of §9; unset ones keep the model defaults (docs/model.md)."""
    defaults = Params()
    opts = [
        click.option("--rows", type=click.IntRange(min=1), help=f"Grid rows [{defaults.rows}]."),
        click.option("--cols", type=click.IntRange(min=1), help=f"Grid columns [{defaults.cols}]."),
        click.option(
            "--z0", type=click.IntRange(min=1), help=f"Start altitude = decisions [{defaults.z0}]."
        ),
        click.option(
            "--z-upd",
            type=click.IntRange(min=1),
            help=f"Altitude where sensing turns informative [{defaults.z_upd}].",
        ),
        click.option(
            "--k",
            type=click.FloatRange(min=0),
            help=f"Schedule sharpness, 0 = linear [{defaults.k:g}].",
        ),
        click.option(
            "--sigma-noise",
            type=click.FloatRange(min=0),
            help=f"Initial ambiguity sigma_0 [{defaults.sigma_noise:g}].",
        ),
        click.option(
            "--theta",
            type=click.FloatRange(min=0, max=math.pi / 2, max_open=True),
            help="Sensor cone half-angle in radians [pi/8].",
        ),
        click.option(
            "--c-move",
            type=click.FloatRange(min=0),
            help=f"Cost of each lateral action [{defaults.c_move:g}].",
        ),
        click.option(
            "--beta",
            type=click.FloatRange(min=0, min_open=True),
            help=f"Risk aversion beta [{defaults.beta:g}].",
        ),
        click.option(
            "--lambda-travel",
            type=click.FloatRange(min=0),
            help="Travel weight per cell of L1 distance [c_move].",
        ),
        click.option(
            "--lambda-explore",
            type=click.FloatRange(min=0),
            help=f"Exploration-bonus weight [{defaults.lambda_explore:g}, tuned].",
        ),
        click.option(
            "--start",
            type=(int, int),
            default=None,
            metavar="I J",
            help="Starting cell, 0-based [grid centre].",
        ),
        click.option(
            "--sensor",
            help=f"Sensor model of a look: designed or gaussian (model §10) [{defaults.sensor}].",
        ),
    ]
    return with_options(fn, opts)


def policy_options(fn: F) -> F:
    """Add the policy options of §9."""
    opts = [
        click.option(
            "--policy",
            "policy",
            required=True,
            help="Policy name or spec NAME[:key=value]... (see `touchdown policies`); "
            "lookahead, anticipate and pomcpow read depth, z-lookahead, samples, objective, "
            "k-obs, alpha-obs (model §12).",
        ),
        click.option(
            "--alpha",
            type=click.FloatRange(min=0, max=1, min_open=True, max_open=True),
            help="CVaR/EVaR level alpha in (0, 1) [0.8].",
        ),
        click.option("--explore", is_flag=True, help="Use the exploratory one-step planner."),
        click.option("--iterations", type=click.IntRange(min=1), help="MCTS iterations [700]."),
        click.option(
            "--exploration-constant",
            type=click.FloatRange(min=0),
            help="MCTS UCT exploration constant [3.0].",
        ),
        click.option("--score", help="Rollout score of mcts-blackbox and mcts-belief [mean]."),
        click.option(
            "--policy-seed",
            type=int,
            help="Seed of the policy's own random stream (mcts-belief, mcts-blackbox) [0].",
        ),
    ]
    return with_options(fn, opts)


def pop_problem(kwargs: dict[str, Any]) -> tuple[dict[str, Any], frozenset[str]]:
    """Take the problem options out of ``kwargs``: (Params changes, names given explicitly)."""
    changes = {}
    for option, field in PROBLEM_FIELDS.items():
        value = kwargs.pop(option, None)
        if value is not None:
            changes[field] = value
    return changes, frozenset(changes)


def pop_policy(kwargs: dict[str, Any]) -> PolicySpec:
    """Take the policy options out of ``kwargs`` and build the spec (validated).

    An option that repeats a setting of the ``--policy`` spec must agree with it
    (``--policy cvar:alpha=0.25 --alpha 0.5`` is refused); an option that does not apply to
    the policy is refused by :class:`PolicySpec` with the same line for every option.
    """
    name = kwargs.pop("policy")
    explore = kwargs.pop("explore", False)
    settings = {key: kwargs.pop(key, None) for key in POLICY_OPTION_FIELDS}
    spec = PolicySpec.parse(name)
    given = {key: value for key, value in settings.items() if value is not None}
    for key, value in given.items():
        inner = getattr(spec, key)
        if inner is not None and inner != value:
            option = "--" + key.replace("_", "-")
            raise TouchdownError(
                f"{option} {value} contradicts {key.replace('_', '-')}={inner} in the policy "
                f"spec {name!r}; give it once"
            )
    if explore:
        given["explore"] = True
    return spec.with_(**given) if given else spec


#: Policy options of §9 that are settings of a :class:`PolicySpec` (besides ``--explore``).
POLICY_OPTION_FIELDS = ("alpha", "iterations", "exploration_constant", "score", "policy_seed")


def terrain_option(fn: F) -> F:
    """Add the required ``--terrain FILE.npz`` option (passed as ``terrain_file``)."""
    return click.option(
        "--terrain",
        "terrain_file",
        type=click.Path(dir_okay=False),
        required=True,
        help="Terrain file (.npz) to land on.",
    )(fn)


def draw_options(fn: F) -> F:
    """Add ``--seed --grid --prior --refinement``: a terrain drawn as model §2 draws grid g of
    base seed S (``touchdown terrain``, ``touchdown view``).
    """
    options = [
        click.option(
            "--seed",
            type=click.IntRange(min=0),
            default=None,
            help="Base seed S of the drawn terrain (§2; not needed with --dem).",
        ),
        click.option(
            "--grid",
            type=click.IntRange(min=0),
            default=0,
            show_default=True,
            help="Grid number g of the seed.",
        ),
        click.option(
            "--prior",
            default="smooth",
            show_default=True,
            help=f"Prior generator ({', '.join(sorted(PRIOR_GENERATORS))}, or yours: --import).",
        ),
        click.option(
            "--refinement",
            default="gaussian",
            show_default=True,
            help=f"Refinement generator ({', '.join(sorted(REFINEMENT_GENERATORS))}, or yours).",
        ),
    ]
    return with_options(fn, options)


def load_problem(terrain_file: str, kwargs: dict[str, Any]) -> tuple[Terrain, Params]:
    """Load the terrain file and fit the problem options to it (§9).

    The grid shape is the file's (a different ``--rows``/``--cols`` is refused); options given
    on the command line override the file's ``start`` and ``sigma_noise``.
    """
    changes, explicit = pop_problem(kwargs)
    return fit_terrain_file(terrain_file, changes, explicit)


def fit_terrain_file(
    terrain_file: str, changes: dict[str, Any], explicit: frozenset[str]
) -> tuple[Terrain, Params]:
    """:func:`load_problem` once the problem options are popped (``changes``, ``explicit``)."""
    land = load_terrain(terrain_file)
    for name, size in (("rows", land.shape[0]), ("cols", land.shape[1])):
        if name in changes and changes[name] != size:
            raise TouchdownError(
                f"--{name} {changes[name]} does not match the terrain file's {size} {name}"
            )
    fitted = {**changes, "rows": land.shape[0], "cols": land.shape[1]}
    return land, land.params_for(Params(**fitted), explicit)


def terrain_choice_options(fn: F) -> F:
    """Add the terrain options of a command that runs many grids (``compare``):
    ``--generator NAME[,NAME…] --terrain-params K=V[,K=V…] --dem FILE --band --z-scale
    --allow-degenerate``.
    """
    opts = [
        click.option(
            "--generator",
            "generators",
            default=None,
            metavar="NAME[,NAME...]",
            help="Whole-terrain generator(s) of the grids: smooth (model §2), lunar, dem, or "
            "yours (--import); several, comma-separated, run on the same grid numbers "
            "[smooth].",
        ),
        click.option(
            "--terrain-params",
            default=None,
            metavar="KEY=VALUE[,...]",
            help="Options of the generator besides smooth, values as in TOML, e.g. "
            "'rock_abundance=0.05' or 'starts=[[2,2],[5,5]],stride=4' (docs/terrain.md).",
        ),
        click.option(
            "--dem",
            "dem_file",
            type=click.Path(dir_okay=False),
            default=None,
            help="A GeoTIFF DEM as the site of every grid: grid g is one window of "
            "rows x cols cells of it (tiled), from one start cell, under its own "
            "observation noise (docs/terrain.md).",
        ),
        *dem_input_options(),
    ]
    return with_options(fn, opts)


def parse_terrain_params(text: str | None) -> dict[str, Any]:
    """``KEY=VALUE[,KEY=VALUE…]``: each value read as a TOML value (numbers, true/false,
    lists, quoted strings), else as plain text; commas inside brackets stay in the value.
    """
    import tomllib

    if text is None:
        return {}
    items: list[str] = []
    depth, start = 0, 0
    for n, char in enumerate(text):
        depth += {"[": 1, "]": -1}.get(char, 0)
        if char == "," and depth == 0:
            items.append(text[start:n])
            start = n + 1
    items.append(text[start:])
    options: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.strip().partition("=")
        key = key.strip()
        if not sep or not key or not value.strip():
            raise TouchdownError(
                f"--terrain-params: {item.strip()!r} is not KEY=VALUE (e.g. rock_abundance=0.05)"
            )
        if key in options:
            raise TouchdownError(f"--terrain-params: {key!r} is given twice")
        try:
            options[key] = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            options[key] = value.strip()
    return options


def pop_terrains(kwargs: dict[str, Any], params: Params) -> list[tuple[str, dict[str, Any]]]:
    """Take the terrain options out of ``kwargs``: the checked terrain list
    (:func:`touchdown.terrain.terrain_choices`).
    """
    from touchdown.terrain import terrain_choices

    generators = kwargs.pop("generators", None)
    options = parse_terrain_params(kwargs.pop("terrain_params", None))
    dem = kwargs.pop("dem_file", None)
    for flag, key in (("band", "band"), ("z_scale", "z_scale")):
        value = kwargs.pop(flag, None)
        if value is not None:
            if dem is None:
                raise TouchdownError(f"--{flag.replace('_', '-')} is for a DEM file (--dem)")
            options[key] = value
    if kwargs.pop("allow_degenerate", False):
        if dem is None:
            raise TouchdownError("--allow-degenerate is for a DEM file (--dem)")
        options["allow_degenerate"] = True
    names = None if generators is None else [n.strip() for n in generators.split(",")]
    return terrain_choices(names, options, dem, params)
