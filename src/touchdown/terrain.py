"""Terrain: prior μ_init and refinement Δ, their generators and the terrain file (model §2)."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import numbers
import os
import zipfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from touchdown.errors import TouchdownError, did_you_mean
from touchdown.files import atomic_write
from touchdown.params import Params

Array = NDArray[np.float64]
#: A generator draws one (rows, cols) float64 map from ``rng`` for the given parameters.
Generator = Callable[[np.random.Generator, Params], Array]
#: A whole-terrain generator draws one :class:`Terrain` from ``rng`` for the parameters, with
#: generator options as keywords (model §2: one function, registered by name).
TerrainGenerator = Callable[..., "Terrain"]

PRIOR_GENERATORS: dict[str, Generator] = {}
REFINEMENT_GENERATORS: dict[str, Generator] = {}
TERRAIN_GENERATORS: dict[str, TerrainGenerator] = {}
#: The :class:`Params` fields a whole-terrain generator reads, for those that declared them
#: (``register_generator(name, reads=...)``): its terrains then depend on nothing else but
#: the seed, the grid and the options, so a sweep may draw each one once for every regime.
GENERATOR_READS: dict[str, tuple[str, ...]] = {}
#: The options check of a whole-terrain generator that registered one
#: (``register_generator(name, check=...)``): it raises a one-line error for bad options.
#: A check of two arguments is also given the problem parameters when they are known.
GENERATOR_CHECKS: dict[str, Callable[..., object]] = {}
#: Whole-terrain generators that take the grid number (``grid=g``) besides its stream: a
#: site (:mod:`touchdown.dem.site`) maps grid g to one of its windows and start cells.
INDEXED_GENERATORS: set[str] = set()
#: Optional hazard layers of a terrain built from a DEM (``[rows, cols]``, NaN = no data).
HAZARD_LAYERS = ("slope_deg", "roughness_m")


def register_prior(name: str) -> Callable[[Generator], Generator]:
    """Register a prior generator under ``name`` (decorator)."""

    def decorate(fn: Generator) -> Generator:
        PRIOR_GENERATORS[name] = fn
        return fn

    return decorate


def register_refinement(name: str) -> Callable[[Generator], Generator]:
    """Register a refinement generator under ``name`` (decorator)."""

    def decorate(fn: Generator) -> Generator:
        REFINEMENT_GENERATORS[name] = fn
        return fn

    return decorate


#: Built-in generators that live in their own package, imported on first use (the DEM
#: machinery pulls in more than the default terrain needs).
_LAZY_GENERATORS = {"lunar": "touchdown.dem.lunar", "dem": "touchdown.dem.site"}


def terrain_generators() -> dict[str, TerrainGenerator]:
    """The whole-terrain generator registry, with the built-in ones loaded."""
    import importlib

    for name, module in _LAZY_GENERATORS.items():
        if name not in TERRAIN_GENERATORS:
            importlib.import_module(module)
    return TERRAIN_GENERATORS


def check_generator_options(
    name: str, options: Mapping[str, Any], params: Params | None = None
) -> None:
    """Refuse, in one line, options the whole-terrain generator ``name`` does not take: by
    the check it registered, else by its signature ``fn(rng, params, ...)`` (one with
    ``**options`` and no registered check checks its own when it is called). A registered
    check of two arguments is given ``params`` too when they are known (a site checks that
    the grid fits its DEM).
    """
    fn = generator_named("terrain", name)
    check = GENERATOR_CHECKS.get(name)
    if check is not None:
        if params is not None and _arity(check) >= 2:
            check(dict(options), params)
        else:
            check(dict(options))
        return
    try:
        takes = list(inspect.signature(fn).parameters.values())
    except (TypeError, ValueError):  # no signature to read: the generator checks its own
        return
    if any(p.kind is p.VAR_KEYWORD for p in takes):
        return
    positional = [p for p in takes if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    known = [p.name for p in positional[2:] if p.kind is p.POSITIONAL_OR_KEYWORD]
    known += [p.name for p in takes if p.kind is p.KEYWORD_ONLY]
    for key in options:
        if key not in known:
            raise TouchdownError(
                f"terrain {name!r} takes no option {key!r}{did_you_mean(key, known)} "
                f"(its options: {', '.join(known) or 'none'})"
            )


def _arity(fn: Callable[..., Any]) -> int:
    """How many positional arguments ``fn`` takes (0 when it cannot be told)."""
    try:
        taken = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return 0
    return sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in taken)


def terrain_label(name: str, options: Iterable[tuple[str, Any]] = ()) -> str:
    """The ``terrain`` column of episode rows: a whole-terrain generator's name, followed by
    its options when it has some (``lunar(rock_abundance=0.05)``), so that rows of one
    generator under other options are never taken for the same world.
    :func:`parse_terrain_label` reads it back.
    """
    given = sorted(options)
    if not given:
        return name
    return f"{name}({', '.join(f'{key}={_plain(value)!r}' for key, value in given)})"


def _plain(value: Any) -> Any:
    """``value`` with its tuples as lists, as a TOML or JSON list reads back."""
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


#: One terrain of a study's list: a whole-terrain generator's name and its options.
TerrainChoice = tuple[str, dict[str, Any]]


def terrain_choices(
    terrain: str | Iterable[str | tuple[str, Mapping[str, Any]]] | None = None,
    terrain_params: Mapping[str, Any] | None = None,
    dem: str | os.PathLike[str] | None = None,
    params: Params | None = None,
) -> list[TerrainChoice]:
    """The terrains a comparison runs on, checked (one line each) before anything is drawn.

    ``terrain`` is a generator name (``smooth``, ``lunar``, ``dem``, one of yours) or a list
    of names and (name, options) pairs, ``None`` meaning ``smooth`` unless ``dem`` is given;
    ``terrain_params`` are the options of the one
    generator that is not ``smooth``; ``dem`` adds the ``dem`` site of that file
    (:mod:`touchdown.dem.site`; its other options in ``terrain_params``). With ``params`` a
    generator's check also sees the grid (a site checks that it fits the DEM).
    """
    if terrain is None:
        items: list[Any] = [] if dem is not None else ["smooth"]
    else:
        items = [terrain] if isinstance(terrain, str) else list(terrain)
    choices: list[TerrainChoice] = []
    for item in items:
        name, options = (item, {}) if isinstance(item, str) else (item[0], dict(item[1]))
        choices.append((str(name).strip(), options))
    if dem is not None:
        if any(name == "dem" for name, _ in choices):
            raise TouchdownError("give the DEM once: --dem FILE, or terrain 'dem' with a path")
        choices.append(("dem", {"path": str(dem)}))
    if terrain_params:
        others = [n for n, (name, _) in enumerate(choices) if name != "smooth"]
        if len(others) != 1:
            raise TouchdownError(
                "terrain parameters are for one generator besides smooth; "
                f"{'none is' if not others else 'several are'} given "
                f"({', '.join(name for name, _ in choices)})"
            )
        name, options = choices[others[0]]
        choices[others[0]] = (name, {**options, **dict(terrain_params)})
    if not choices:
        raise TouchdownError("no terrain given")
    seen: set[str] = set()
    for name, options in choices:
        if not name:
            raise TouchdownError("an empty terrain name in the list (a stray comma?)")
        generator_named("terrain", name)
        if name == "smooth" and options:
            raise TouchdownError(f"terrain 'smooth' takes no options, got {sorted(options)[0]!r}")
        if name != "smooth":
            check_generator_options(name, options, params)
        label = terrain_label(name, options.items())
        if label in seen:
            raise TouchdownError(f"terrain {label!r} is listed twice")
        seen.add(label)
    return choices


def parse_terrain_label(label: str) -> tuple[str, dict[str, Any]]:
    """The generator name and options of a :func:`terrain_label`."""
    name, paren, rest = label.partition("(")
    if not paren:
        return label, {}
    try:
        call = ast.parse(f"f({rest}", mode="eval").body
        if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Name) or call.args:
            raise ValueError(label)
        if any(kw.arg is None for kw in call.keywords):
            raise ValueError(label)
        return name, {str(kw.arg): ast.literal_eval(kw.value) for kw in call.keywords}
    except (SyntaxError, ValueError):
        raise TouchdownError(f"not a terrain label: {label!r}") from None


def generator_named(kind: str, name: str) -> Callable[..., Any]:
    """The registered ``kind`` generator (``prior``, ``refinement`` or whole ``terrain``)
    called ``name``; an unknown one is one :class:`TouchdownError` line with the known names.
    """
    registry: dict[str, Callable[..., Any]]
    if kind == "prior":
        registry = dict(PRIOR_GENERATORS)
    elif kind == "refinement":
        registry = dict(REFINEMENT_GENERATORS)
    else:
        registry = dict(terrain_generators())
    if name not in registry:
        known = ", ".join(sorted(registry))
        raise TouchdownError(f"unknown {kind} generator {name!r} (known: {known})")
    return registry[name]


def register_generator(
    name: str,
    reads: tuple[str, ...] | None = None,
    check: Callable[..., object] | None = None,
    indexed: bool = False,
) -> Callable[[TerrainGenerator], TerrainGenerator]:
    """Register a whole-terrain generator ``fn(rng, params, **options) -> Terrain`` (decorator).

    ``reads`` names the :class:`Params` fields ``fn`` reads (e.g. ``("rows", "cols")``); with
    it, a sweep draws grid g once for all the regimes it runs (σ_noise, k, the sensor) instead
    of once per regime. Leave it out when unsure: the terrain is then drawn every time.
    ``check(options)`` refuses bad options in one line before anything is drawn
    (:func:`check_generator_options`); without it the options are checked against ``fn``'s
    signature. With ``indexed`` the generator is also given the grid number, as
    ``fn(rng, params, grid=g, **options)``.
    """
    if reads is not None:
        unknown = sorted(set(reads) - {f.name for f in dataclasses.fields(Params)})
        if unknown:
            raise TouchdownError(f"generator {name!r} reads unknown parameter {unknown[0]!r}")

    def decorate(fn: TerrainGenerator) -> TerrainGenerator:
        TERRAIN_GENERATORS[name] = fn
        if reads is None:
            GENERATOR_READS.pop(name, None)
        else:
            GENERATOR_READS[name] = tuple(reads)
        if check is None:
            GENERATOR_CHECKS.pop(name, None)
        else:
            GENERATOR_CHECKS[name] = check
        if indexed:
            INDEXED_GENERATORS.add(name)
        else:
            INDEXED_GENERATORS.discard(name)
        return fn

    return decorate


@register_prior("smooth")
def smooth_prior(rng: np.random.Generator, params: Params) -> Array:
    """White noise, Gaussian-smoothed (σ = prior_smoothing, mode reflect), rescaled to
    [prior_min, prior_max] (§2).
    """
    from scipy import ndimage  # imported on first use: scipy is slow to import

    noise = rng.standard_normal(params.shape)
    field = ndimage.gaussian_filter(noise, sigma=params.prior_smoothing, mode="reflect")
    lo, hi = float(field.min()), float(field.max())
    if hi == lo:
        return np.full(params.shape, 0.5 * (params.prior_min + params.prior_max))
    unit = (field - lo) / (hi - lo)
    return params.prior_min + unit * (params.prior_max - params.prior_min)


@register_refinement("gaussian")
def gaussian_refinement(rng: np.random.Generator, params: Params) -> Array:
    """Independent N(0, σ_noise²) per cell (§2)."""
    return rng.normal(0.0, params.sigma_noise, size=params.shape)


@dataclass(frozen=True, eq=False)
class Terrain:
    """A fixed terrain: ``prior`` (μ_init) and ``refinement`` (Δ), both ``[rows, cols]``.

    ``start`` and ``sigma_noise`` are what a terrain file may carry (§2); ``None`` means the
    problem parameters decide. ``seed`` and ``grid`` say which draw of §2 this is; they also
    seed the world's observation noise (§10), seed 0 and grid 0 when absent. A terrain built
    from a DEM also carries its hazard layers ``slope_deg`` (degrees) and ``roughness_m``
    (metres), ``[rows, cols]`` with NaN where the pad held no-data pixels, the DEM itself
    (``dem``, metres, ``[pixel rows, pixel cols]``, NaN = no data) with its pixel size
    ``dem_pixel_m`` when it is small enough, and the name of the ``generator`` that made it.
    A window of a larger DEM (:mod:`touchdown.dem.site`) says where it lies: ``window`` is the
    (row, column) of its first cell in the DEM's grid of cells.
    """

    prior: Array
    refinement: Array
    start: tuple[int, int] | None = None
    sigma_noise: float | None = None
    seed: int | None = None
    grid: int | None = None
    slope_deg: Array | None = None
    roughness_m: Array | None = None
    dem: NDArray[np.floating] | None = None
    dem_pixel_m: float | None = None
    generator: str | None = None
    window: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        prior = _as_map(self.prior, "prior")
        refinement = _as_map(self.refinement, "refinement")
        if prior.shape != refinement.shape:
            raise TouchdownError(
                f"prior has shape {prior.shape} but refinement has shape {refinement.shape}"
            )
        object.__setattr__(self, "prior", prior)
        object.__setattr__(self, "refinement", refinement)
        if self.start is not None:
            start = tuple(self.start)
            if len(start) != 2 or not all(
                isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in start
            ):
                raise TouchdownError(f"start must be two integers, got {self.start!r}")
            i, j = (int(v) for v in start)
            if not (0 <= i < prior.shape[0] and 0 <= j < prior.shape[1]):
                raise TouchdownError(f"start ({i}, {j}) is outside the {prior.shape} grid")
            object.__setattr__(self, "start", (i, j))
        if self.sigma_noise is not None:
            s = float(self.sigma_noise)
            if not np.isfinite(s) or s < 0:
                raise TouchdownError(f"sigma_noise must be finite and >= 0, got {s}")
            object.__setattr__(self, "sigma_noise", s)
        for name in ("seed", "grid"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
                raise TouchdownError(f"{name} must be a non-negative integer, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.window is not None:
            window = tuple(self.window)
            if len(window) != 2 or not all(
                isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 0
                for v in window
            ):
                raise TouchdownError(f"window must be two integers >= 0, got {self.window!r}")
            object.__setattr__(self, "window", (int(window[0]), int(window[1])))
        object.__setattr__(self, "_noise", {})
        self._check_dem_layers(prior.shape)

    @property
    def noise_seed(self) -> tuple[int, int]:
        """(seed, grid) of the observation-noise stream (§10): the terrain's, else (0, 0)."""
        return (
            0 if self.seed is None else self.seed,
            0 if self.grid is None else self.grid,
        )

    def observation_noise(self, z0: int) -> Array:
        """ε(z, c) ~ N(0, 1) of the world, ``[z0, rows, cols]``, index z − 1 (§10).

        Drawn once per terrain and z0 from ``default_rng(SeedSequence(seed, spawn_key=(grid,
        1)))``, so every policy on this grid that looks at c from altitude z sees the same ε;
        read-only.
        """
        cache: dict[int, Array] = self._noise  # type: ignore[attr-defined]
        if z0 not in cache:
            seed, grid = self.noise_seed
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(grid, 1)))
            noise = rng.standard_normal((z0, *self.shape))
            noise.setflags(write=False)
            cache[z0] = noise
        return cache[z0]

    def _check_dem_layers(self, shape: tuple[int, ...]) -> None:
        for name in HAZARD_LAYERS:
            layer = getattr(self, name)
            if layer is None:
                continue
            arr = _as_layer(layer, name)
            if arr.shape != shape:
                raise TouchdownError(f"{name} has shape {arr.shape} but prior has shape {shape}")
            object.__setattr__(self, name, arr)
        if (self.dem is None) != (self.dem_pixel_m is None):
            raise TouchdownError("dem and dem_pixel_m come together")
        if self.dem is not None and self.dem_pixel_m is not None:
            dem = np.asarray(self.dem)
            if dem.ndim != 2 or not np.issubdtype(dem.dtype, np.floating):
                raise TouchdownError("dem must be a 2-D float array")
            if np.isinf(dem).any():
                raise TouchdownError("dem contains inf")
            pixel = float(self.dem_pixel_m)
            if not np.isfinite(pixel) or pixel <= 0:
                raise TouchdownError(f"dem_pixel_m must be > 0, got {pixel}")
            object.__setattr__(self, "dem_pixel_m", pixel)
        if self.generator is not None:
            object.__setattr__(self, "generator", str(self.generator))

    def __repr__(self) -> str:
        """A one-line summary: shape, range of Y, start, σ_noise and where it was drawn."""
        y = self.truth
        parts = [
            f"shape={self.shape}",
            f"Y in [{float(y.min()):.3g}, {float(y.max()):.3g}]",
            f"start={self.start}",
            f"sigma_noise={self.sigma_noise}",
        ]
        for name in ("seed", "grid"):  # where the terrain was drawn, if it says (§2)
            value = getattr(self, name, None)
            if value is not None:
                parts.append(f"{name}={value}")
        if self.generator is not None:
            parts.append(f"generator={self.generator!r}")
        if self.window is not None:
            parts.append(f"window={self.window}")
        return f"Terrain({', '.join(parts)})"

    @cached_property
    def truth(self) -> Array:
        """The true terrain value Y = prior + refinement (§2), computed once, read-only."""
        y = self.prior + self.refinement
        y.setflags(write=False)
        return y

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (rows, cols)."""
        return (int(self.prior.shape[0]), int(self.prior.shape[1]))

    def params_for(self, params: Params, explicit: frozenset[str] = frozenset()) -> Params:
        """``params`` fitted to this terrain: its grid shape, and the file's ``start`` and
        ``sigma_noise`` unless those fields are in ``explicit`` (given on the command line, §9).
        """
        changes: dict[str, object] = {"rows": self.shape[0], "cols": self.shape[1]}
        if self.start is not None and "start" not in explicit:
            changes["start"] = self.start
        if self.sigma_noise is not None and "sigma_noise" not in explicit:
            changes["sigma_noise"] = self.sigma_noise
        return params.with_(**changes)


def _as_map(values: object, name: str) -> Array:
    arr = np.asarray(values)
    if arr.ndim != 2:
        raise TouchdownError(f"{name} must be a 2-D array, got {arr.ndim}-D")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise TouchdownError(f"{name} must not be empty, got shape {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TouchdownError(f"{name} must be numeric, got dtype {arr.dtype}")
    out = np.array(arr, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise TouchdownError(f"{name} contains NaN or inf")
    out.setflags(write=False)
    return out


def _as_layer(values: object, name: str) -> Array:
    arr = np.asarray(values)
    if arr.ndim != 2 or not np.issubdtype(arr.dtype, np.floating):
        raise TouchdownError(f"{name} must be a 2-D float array")
    if np.isinf(arr).any():
        raise TouchdownError(f"{name} contains inf")
    out = np.array(arr, dtype=np.float64)
    out.setflags(write=False)
    return out


def grid_rng(seed: int, grid: int) -> np.random.Generator:
    """The random stream of grid number ``grid`` of a sweep with base seed ``seed`` (§2)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(grid,)))


def make_terrain(
    params: Params,
    seed: int,
    grid: int = 0,
    prior: str = "smooth",
    refinement: str = "gaussian",
    generator: str | None = None,
    **options: object,
) -> Terrain:
    """Draw grid ``grid`` of base seed ``seed`` (§2).

    With ``generator`` (a name in :data:`TERRAIN_GENERATORS`, e.g. ``"smooth"`` or
    ``"lunar"``) the whole terrain comes from that generator, given ``options``; otherwise the
    prior generator draws first, then the refinement generator.
    """
    if generator is not None:
        whole = generator_named("terrain", generator)
        check_generator_options(generator, options)
        if generator in INDEXED_GENERATORS:
            drawn = whole(grid_rng(seed, grid), params, grid=grid, **options)
        else:
            drawn = whole(grid_rng(seed, grid), params, **options)
        return dataclasses.replace(drawn, seed=seed, grid=grid)
    if options:
        raise TouchdownError(f"terrain option {sorted(options)[0]!r} needs a generator")
    prior_fn = generator_named("prior", prior)
    refinement_fn = generator_named("refinement", refinement)
    rng = grid_rng(seed, grid)
    prior_map = prior_fn(rng, params)
    refinement_map = refinement_fn(rng, params)
    return Terrain(prior=prior_map, refinement=refinement_map, seed=seed, grid=grid)


def save_terrain(terrain: Terrain, path: str | os.PathLike[str]) -> None:
    """Write a terrain file (.npz, §2) atomically: a temporary file renamed when complete."""
    path = Path(path)
    arrays: dict[str, NDArray[np.generic]] = {
        "prior": terrain.prior,
        "refinement": terrain.refinement,
    }
    if terrain.start is not None:
        arrays["start"] = np.array(terrain.start, dtype=np.int64)
    if terrain.sigma_noise is not None:
        arrays["sigma_noise"] = np.array(terrain.sigma_noise, dtype=np.float64)
    for name in ("seed", "grid"):
        value = getattr(terrain, name)
        if value is not None:
            arrays[name] = np.array(value, dtype=np.int64)
    for name in HAZARD_LAYERS:
        layer = getattr(terrain, name)
        if layer is not None:
            arrays[name] = layer
    if terrain.dem is not None and terrain.dem_pixel_m is not None:
        arrays["dem"] = terrain.dem
        arrays["dem_pixel_m"] = np.array(terrain.dem_pixel_m, dtype=np.float64)
    if terrain.generator is not None:
        arrays["generator"] = np.array(terrain.generator)
    if terrain.window is not None:
        arrays["window"] = np.array(terrain.window, dtype=np.int64)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)  # type: ignore[arg-type]

    atomic_write(path, write)


def load_terrain(path: str | os.PathLike[str]) -> Terrain:
    """Read and check a terrain file (§2); any defect raises one clear TouchdownError."""
    path = Path(path)
    if not path.is_file():
        raise TouchdownError(f"terrain file {path} does not exist")
    if not zipfile.is_zipfile(path):  # np.load would read a .npy or a pickle as something else
        raise TouchdownError(f"terrain file {path} is not a readable .npz file (not a zip archive)")
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise TouchdownError(f"terrain file {path} is not a readable .npz file ({exc})") from None
    for key in ("prior", "refinement"):
        if key not in contents:
            raise TouchdownError(f"terrain file {path} has no {key!r} array")
    start: tuple[int, int] | None = None
    if "start" in contents:
        raw = np.asarray(contents["start"])
        if raw.shape != (2,) or not np.issubdtype(raw.dtype, np.integer):
            raise TouchdownError(f"terrain file {path}: 'start' must be two integers")
        start = (int(raw[0]), int(raw[1]))
    sigma_noise: float | None = None
    if "sigma_noise" in contents:
        raw = np.asarray(contents["sigma_noise"])
        real = np.issubdtype(raw.dtype, np.floating) or np.issubdtype(raw.dtype, np.integer)
        if raw.size != 1 or not real:
            raise TouchdownError(f"terrain file {path}: 'sigma_noise' must be one number")
        sigma_noise = float(raw.reshape(()))
    ids: dict[str, int] = {}
    for name in ("seed", "grid"):
        if name in contents:
            raw = np.asarray(contents[name])
            if raw.size != 1 or not np.issubdtype(raw.dtype, np.integer) or int(raw.flat[0]) < 0:
                raise TouchdownError(
                    f"terrain file {path}: {name!r} must be one non-negative integer"
                )
            ids[name] = int(raw.flat[0])
    extra: dict[str, object] = {name: contents[name] for name in HAZARD_LAYERS if name in contents}
    if "dem" in contents or "dem_pixel_m" in contents:
        raw = np.asarray(contents.get("dem_pixel_m", np.array([])))
        if raw.size != 1 or not np.issubdtype(raw.dtype, np.floating):
            raise TouchdownError(f"terrain file {path}: 'dem' needs 'dem_pixel_m' (one number)")
        extra["dem"] = contents.get("dem")
        extra["dem_pixel_m"] = float(raw.reshape(()))
    if "generator" in contents:
        raw = np.asarray(contents["generator"])
        if raw.shape != () or raw.dtype.kind != "U":
            raise TouchdownError(f"terrain file {path}: 'generator' must be one string")
        extra["generator"] = str(raw)
    if "window" in contents:
        raw = np.asarray(contents["window"])
        if raw.shape != (2,) or not np.issubdtype(raw.dtype, np.integer):
            raise TouchdownError(f"terrain file {path}: 'window' must be two integers")
        extra["window"] = (int(raw[0]), int(raw[1]))
    try:
        return Terrain(
            prior=contents["prior"],
            refinement=contents["refinement"],
            start=start,
            sigma_noise=sigma_noise,
            **ids,  # type: ignore[arg-type]
            **extra,  # type: ignore[arg-type]
        )
    except TouchdownError as exc:
        raise TouchdownError(f"terrain file {path}: {exc}") from None


@register_generator("smooth")
def smooth_terrain(rng: np.random.Generator, params: Params) -> Terrain:
    """The default terrain of §2: the ``smooth`` prior, then the ``gaussian`` refinement."""
    prior_map = smooth_prior(rng, params)
    refinement_map = gaussian_refinement(rng, params)
    return Terrain(prior=prior_map, refinement=refinement_map, generator="smooth")
