"""The viewer: one descent (or several policies on one terrain) and a results directory as
self-contained, offline HTML pages (``touchdown view``, :func:`view`, :func:`view_results`).

The page is a small hand-written canvas viewer (``assets/episode.js``) with its data
embedded as base64 float32 arrays; it reads the episode records and frames the pictures use
(:func:`touchdown.frames.episode_steps`), and its templates are package resources.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from touchdown.errors import TouchdownError
from touchdown.params import Params
from touchdown.policies import PolicySpec, distinct_policies, expand_policies
from touchdown.simulate import run_episode
from touchdown.terrain import Terrain, load_terrain, make_terrain
from touchdown.viewer.episode import PolicyRun, episode_payload
from touchdown.viewer.page import View, build_page

__all__ = ["PolicyRun", "View", "episode_view", "parse_policy_list", "view", "view_results"]


def parse_policy_list(policies: str | Sequence[str | PolicySpec]) -> list[PolicySpec]:
    """Policy specs from ``"mean,cvar:explore:alpha=0.25"`` or a sequence of specs; aliases
    (``heuristics``, …) expand in place; an empty list or a policy listed twice is refused.
    """
    items = policies.split(",") if isinstance(policies, str) else list(policies)
    specs = [s for s in items if isinstance(s, PolicySpec)]
    specs += expand_policies(s for s in items if not isinstance(s, PolicySpec))
    if not specs:
        raise TouchdownError("no policies given")
    distinct_policies(specs)
    return specs


def episode_view(
    terrain: Terrain,
    params: Params,
    specs: Sequence[PolicySpec],
    title: str | None = None,
    notes: Sequence[str] = (),
) -> tuple[View, list[PolicyRun]]:
    """Run every policy of ``specs`` on ``terrain`` (the same grid and noise, §2, §10) and
    build their page; ``params`` must fit the terrain (:meth:`Terrain.params_for`).
    """
    runs = [PolicyRun(spec, run_episode(spec, terrain, params)) for spec in specs]
    payload = episode_payload(terrain, params, runs, title=title, notes=notes)
    return View(build_page("episode", payload), title=payload["title"]), runs


def view(
    terrain: Terrain | str | os.PathLike[str] | None = None,
    policies: str | Sequence[str | PolicySpec] = "mean,cvar:explore:alpha=0.25",
    params: Params | None = None,
    seed: int | None = None,
    grid: int = 0,
    title: str | None = None,
) -> View:
    """The interactive viewer of one terrain under one or more policies, side by side.

    Args:
        terrain: A :class:`Terrain`, a terrain file (.npz, model §2), or ``None`` to draw grid
            ``grid`` of base seed ``seed`` under ``params`` (§2).
        policies: Policy specs, comma-separated or as a list (``mean,cvar:explore:alpha=0.25``).
        params: The problem (default: the model's); its grid shape is the terrain's, and a
            terrain file's ``start`` and ``sigma_noise`` apply (§9).
        seed: Base seed of the drawn terrain (only when ``terrain`` is ``None``).
        grid: Grid number within the seed.
        title: The page's heading (default: the policies' names).

    Returns:
        A :class:`View`: ``.html`` is the page, ``.save(path)`` writes it, and Jupyter shows
        it inline.

    """
    base = Params() if params is None else params
    if terrain is None:
        if seed is None:
            raise TouchdownError("give a terrain (a Terrain or a terrain file) or a seed")
        land = make_terrain(base, seed, grid)
    elif isinstance(terrain, Terrain):
        land = terrain
    else:
        land = load_terrain(terrain)
    specs = parse_policy_list(policies)
    page, _ = episode_view(land, land.params_for(base), specs, title=title)
    return page


def view_results(
    out: str | os.PathLike[str],
    index: str | os.PathLike[str] | None = None,
    pair: tuple[str, str] | None = None,
    top: int = 5,
    listed: int = 10,
) -> View:
    """The index page of a results directory (see :func:`touchdown.viewer.results.results_view`).

    With ``index`` (the path the page will be saved to) the ``top`` grids per study where the
    two policies differ most get their own episode pages, in a folder beside it.
    """
    from touchdown.viewer.results import results_view

    return results_view(Path(out), None if index is None else Path(index), pair, top, listed)
