"""Pictures of one descent: belief maps, footprint, reachable set, path and the final reveal.

Everything is drawn from an episode record of :func:`touchdown.simulate.run_episode` and the
beliefs replayed from its path (:func:`replay_beliefs`, model §3: sensing depends only on the
path, so the replay is exactly what the policy saw). Matplotlib figures drawn on the Agg
canvas directly (no pyplot, so the user's backend is left alone); files are written to a
temporary name and renamed when complete.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon
from numpy.typing import NDArray
from PIL import Image

from touchdown.errors import TouchdownError
from touchdown.files import atomic_write, check_writable
from touchdown.frames import replay_beliefs
from touchdown.grid import NONE, footprint_radius, unravel
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.sensing import Belief
from touchdown.simulate import EpisodeRecord
from touchdown.terrain import Terrain

#: Output formats of :func:`save_episode_picture`.
PICTURE_SUFFIXES = (".png", ".gif")

VALUE_CMAP = "viridis"
SIGMA_CMAP = "magma"
PATH_COLOUR = "white"
TARGET_COLOUR = "gold"
FOOTPRINT_COLOUR = "cyan"
REACH_COLOUR = "orange"
ORACLE_COLOUR = "red"

Cell = tuple[int, int]

#: A dark outline so the white path reads on bright and dark cells (and in the legend).
OUTLINE = [patheffects.Stroke(linewidth=3.2, foreground="black"), patheffects.Normal()]


def _value_limits(terrain: Terrain) -> tuple[float, float]:
    """One colour scale for μ and Y: the range of the prior and the truth."""
    lo = float(min(terrain.prior.min(), terrain.truth.min()))
    hi = float(max(terrain.prior.max(), terrain.truth.max()))
    return (lo, hi if hi > lo else lo + 1.0)


def _show_map(ax: Axes, values: NDArray[np.float64], cmap: str, vmin: float, vmax: float):  # type: ignore[no-untyped-def]
    """A map with row i downward and column j rightward (``up`` is up on screen)."""
    image = ax.imshow(values, cmap=cmap, vmin=vmin, vmax=vmax, origin="upper", interpolation="none")
    ax.set_xlim(-0.5, values.shape[1] - 0.5)
    ax.set_ylim(values.shape[0] - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def _draw_path(ax: Axes, path: Sequence[Cell]) -> None:
    """The path so far (white line), its start (square) and the current cell (circle)."""
    ii = [c[0] for c in path]
    jj = [c[1] for c in path]
    ax.plot(jj, ii, color=PATH_COLOUR, lw=1.6, path_effects=OUTLINE)
    ax.plot(jj[0], ii[0], "s", ms=8, mfc="none", mec=PATH_COLOUR, mew=1.5, path_effects=OUTLINE)
    # above the target's star (zorder 3): a lander on its target shows in the star's middle
    ax.plot(jj[-1], ii[-1], "o", ms=7, mfc=PATH_COLOUR, mec="black", mew=1.0, zorder=4)


def _draw_sensing(ax: Axes, cell: Cell, altitude: int, params: Params) -> None:
    """The footprint circle r(z) = z·tan θ (§3) and the reachable diamond L1 ≤ z (§5)."""
    i, j = cell
    r = footprint_radius(altitude, params.theta)
    ax.add_patch(Circle((j, i), r, fill=False, ec=FOOTPRINT_COLOUR, lw=1.6))
    d = altitude + 0.5
    diamond = [(j + d, i), (j, i + d), (j - d, i), (j, i - d)]
    ax.add_patch(Polygon(diamond, closed=True, fill=False, ec=REACH_COLOUR, lw=1.3, ls="--"))


def _draw_target(ax: Axes, target: Cell | None) -> None:
    if target is not None:
        ax.plot(target[1], target[0], "*", ms=14, mfc=TARGET_COLOUR, mec="black", mew=0.8, zorder=3)


def _legend_handles(reveal: bool) -> list[Line2D | Patch]:
    handles: list[Line2D | Patch] = [
        Line2D(
            [],
            [],
            color=PATH_COLOUR,
            lw=1.6,
            marker="o",
            mfc=PATH_COLOUR,
            mec="black",
            path_effects=OUTLINE,
        ),
        Line2D([], [], ls="none", marker="s", mfc="none", mec=PATH_COLOUR, path_effects=OUTLINE),
        Line2D([], [], ls="none", marker="*", ms=12, mfc=TARGET_COLOUR, mec="black"),
        Patch(fill=False, ec=FOOTPRINT_COLOUR, lw=1.6),
        Patch(fill=False, ec=REACH_COLOUR, lw=1.3, ls="--"),
    ]
    if reveal:
        handles += [
            Line2D([], [], ls="none", marker="X", ms=10, mfc="white", mec="black"),
            Line2D([], [], ls="none", marker="P", ms=10, mfc=ORACLE_COLOUR, mec="black"),
        ]
    return handles


def _legend_labels(reveal: bool) -> list[str]:
    labels = [
        "path so far / lander now",
        "start",
        "chosen target",
        "sensor footprint (radius z·tanθ)",
        "reachable cells (L1 distance ≤ z)",
    ]
    if reveal:
        labels += ["landing cell", "oracle-exact site (best with perfect information)"]
    return labels


def _stage_note(altitude: int, params: Params) -> str:
    if altitude == 0:
        return "touchdown"
    if altitude >= params.z_upd:
        return f"sensing not informative yet (z ≥ z_upd = {params.z_upd})"
    return "sensing refines the footprint"


def _draw_truth(
    ax: Axes,
    terrain: Terrain,
    params: Params,
    path: Sequence[Cell],
    limits: tuple[float, float],
) -> None:
    """The revealed true map Y with the path, the landing cell and the oracle-exact site."""
    _show_map(ax, terrain.truth, VALUE_CMAP, *limits)
    _draw_path(ax, path)
    landed = path[-1]
    ax.plot(landed[1], landed[0], "X", ms=12, mfc="white", mec="black", mew=1.0)
    flat, _ = oracle_exact_target(terrain, params)
    oi, oj = unravel(flat, terrain.shape)
    ax.plot(oj, oi, "P", ms=12, mfc=ORACLE_COLOUR, mec="black", mew=1.0)


def _summary_text(terrain: Terrain, params: Params, path: Sequence[Cell], lateral: int) -> str:
    landed = path[-1]
    y = float(terrain.truth[landed])
    v = y - params.c_move * lateral
    _, best = oracle_exact_target(terrain, params)
    return (
        f"landed at {landed}: true value Y = {y:.2f}, "
        f"landing value v = Y − {params.c_move:g}×{lateral} moves = {v:.2f}; "
        f"oracle-exact optimum {best:.2f}"
    )


def draw_state(
    fig: Figure,
    belief: Belief,
    terrain: Terrain,
    params: Params,
    path: Sequence[Cell],
    altitude: int,
    target: Cell | None = None,
    title: str | None = None,
    lateral_moves: int | None = None,
) -> None:
    """Draw one decision on ``fig``: μ map, σ map and the true map (hidden until touchdown).

    ``path`` is the cells visited so far (the current cell last); ``altitude`` the current z,
    0 meaning touchdown, when the true map and the ``oracle-exact`` site are revealed (§6).
    """
    fig.clear()
    axes = fig.subplots(1, 3)
    limits = _value_limits(terrain)
    reveal = altitude == 0
    cell = path[-1]
    im_mu = _show_map(axes[0], belief.mu, VALUE_CMAP, *limits)
    im_sigma = _show_map(axes[1], belief.sigma, SIGMA_CMAP, 0.0, max(params.sigma_noise, 1e-9))
    for ax in axes[:2]:
        if not reveal:
            _draw_sensing(ax, cell, altitude, params)
        _draw_path(ax, path)
        _draw_target(ax, target)
    axes[0].set_title("belief mean μ (expected terrain value)", fontsize=10)
    axes[1].set_title("ambiguity σ (how unsure the lander is)", fontsize=10)
    fig.colorbar(im_mu, ax=axes[0], fraction=0.046, pad=0.03, label="value (higher is better)")
    fig.colorbar(im_sigma, ax=axes[1], fraction=0.046, pad=0.03, label="σ")
    if reveal:
        _draw_truth(axes[2], terrain, params, path, limits)
        axes[2].set_title("true terrain Y (revealed at touchdown)", fontsize=10)
        fig.colorbar(
            axes[2].images[0],
            ax=axes[2],
            fraction=0.046,
            pad=0.03,
            label="value (higher is better)",
        )
    else:
        axes[2].set_facecolor("0.85")
        axes[2].set_xticks([])
        axes[2].set_yticks([])
        axes[2].set_aspect("equal")
        axes[2].text(
            0.5, 0.5, "hidden until touchdown", ha="center", va="center", fontsize=11, color="0.3"
        )
        axes[2].set_title("true terrain Y", fontsize=10)
    step = params.z0 - altitude
    head = f"altitude z = {altitude} of {params.z0}"
    if not reveal:
        head += f"  (decision {step + 1} of {params.z0})"
    head += f" — {_stage_note(altitude, params)}"
    if title:
        head = f"{title}\n{head}"
    fig.suptitle(head, fontsize=12)
    foot = ""
    if reveal:
        moves = lateral_moves if lateral_moves is not None else max(len(path) - 1, 0)
        foot = _summary_text(terrain, params, path, moves)
    fig.legend(
        _legend_handles(reveal),
        _legend_labels(reveal),
        loc="outside lower center",
        ncol=4,
        fontsize=8,
        frameon=False,
        title=foot or None,
        title_fontsize=9,
    )
    for ax in axes[:2]:
        ax.set_facecolor("0.5")


def _figure_rgb(fig: Figure) -> NDArray[np.uint8]:
    canvas = FigureCanvasAgg(fig) if not isinstance(fig.canvas, FigureCanvasAgg) else fig.canvas
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.array(rgba[..., :3], dtype=np.uint8)


def _new_frame_figure() -> Figure:
    fig = Figure(figsize=(13.5, 5.2), dpi=80, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def frame_rgb(
    belief: Belief,
    terrain: Terrain,
    params: Params,
    path: Sequence[Cell],
    altitude: int,
    target: Cell | None = None,
    title: str | None = None,
    lateral_moves: int | None = None,
) -> NDArray[np.uint8]:
    """One decision drawn by :func:`draw_state`, as an RGB array ``[H, W, 3]`` (uint8)."""
    fig = _new_frame_figure()
    draw_state(fig, belief, terrain, params, path, altitude, target, title, lateral_moves)
    return _figure_rgb(fig)


def _targets(record: EpisodeRecord) -> list[Cell | None]:
    return [None if t is None else (int(t[0]), int(t[1])) for t in record.targets]


def _title(record: EpisodeRecord, title: str | None) -> str:
    return title if title is not None else f"policy {record.policy}"


def episode_frames(
    record: EpisodeRecord, terrain: Terrain, params: Params, title: str | None = None
) -> list[NDArray[np.uint8]]:
    """RGB frames of every decision of ``record`` and a last frame with the reveal."""
    beliefs = replay_beliefs(record, terrain, params)
    targets = _targets(record) + [None]
    fig = _new_frame_figure()
    frames = []
    for t, belief in enumerate(beliefs):
        lateral = sum(1 for a in record.actions[:t] if a != NONE)
        draw_state(
            fig,
            belief,
            terrain,
            params,
            record.path[: t + 1],
            params.z0 - t,
            targets[t],
            _title(record, title),
            lateral,
        )
        frames.append(_figure_rgb(fig))
    return frames


def key_altitudes(params: Params, count: int = 4) -> list[int]:
    """A few telling altitudes: z0, where sensing turns informative, halfway below, z = 1."""
    z_on = min(params.z_upd, params.z0)
    candidates = [params.z0, z_on, max(1, math.ceil(z_on / 2)), 1]
    out: list[int] = []
    for z in candidates:
        if 1 <= z <= params.z0 and z not in out:
            out.append(z)
    return sorted(out, reverse=True)[:count]


def summary_figure(
    record: EpisodeRecord, terrain: Terrain, params: Params, title: str | None = None
) -> Figure:
    """A one-page summary: μ and σ at a few key altitudes and the final reveal."""
    beliefs = replay_beliefs(record, terrain, params)
    targets = _targets(record)
    altitudes = key_altitudes(params)
    ncols = len(altitudes) + 1
    # A terrain built from a DEM gets a third row: hillshade under the path, hazard layers.
    physical = terrain.dem is not None or terrain.slope_deg is not None
    nrows = 3 if physical else 2
    fig = Figure(figsize=(3.3 * ncols + 1.5, 3.8 * nrows), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if physical:
        from touchdown.dem.pictures import draw_hazard_row

        draw_hazard_row(list(axes[2, :]), terrain, record.path)
    limits = _value_limits(terrain)
    sigma_max = max(params.sigma_noise, 1e-9)
    im_mu = im_sigma = None
    for col, z in enumerate(altitudes):
        t = params.z0 - z
        belief = beliefs[t]
        path = record.path[: t + 1]
        im_mu = _show_map(axes[0, col], belief.mu, VALUE_CMAP, *limits)
        im_sigma = _show_map(axes[1, col], belief.sigma, SIGMA_CMAP, 0.0, sigma_max)
        for row in range(2):
            ax = axes[row, col]
            _draw_sensing(ax, path[-1], z, params)
            _draw_path(ax, path)
            _draw_target(ax, targets[t])
            ax.set_facecolor("0.5")
        note = " (no information yet)" if z >= params.z_upd else ""
        axes[0, col].set_title(f"z = {z}: belief mean μ{note}", fontsize=10)
        axes[1, col].set_title(f"z = {z}: ambiguity σ{note}", fontsize=10)
    lateral = record.lateral_moves
    _draw_truth(axes[0, -1], terrain, params, record.path, limits)
    axes[0, -1].set_title("touchdown: true terrain Y", fontsize=10)
    axes[1, -1].axis("off")
    axes[1, -1].legend(
        _legend_handles(True), _legend_labels(True), loc="center", fontsize=8, frameon=False
    )
    assert im_mu is not None and im_sigma is not None
    fig.colorbar(im_mu, ax=axes[0, :].tolist(), fraction=0.02, pad=0.01, label="value (μ, Y)")
    fig.colorbar(im_sigma, ax=axes[1, :].tolist(), fraction=0.02, pad=0.01, label="σ")
    head = _title(record, title)
    fig.suptitle(
        f"{head} — descent from z = {params.z0} "
        f"(sensing informative below z_upd = {params.z_upd}, k = {params.k:g}, "
        f"σ_noise = {params.sigma_noise:.3g}, sensor {params.sensor})\n"
        + _summary_text(terrain, params, record.path, lateral),
        fontsize=11,
    )
    return fig


def _quantized(frames: list[NDArray[np.uint8]]) -> list[Image.Image]:
    """Palette images sharing one palette, taken from the reveal frame (it has every colour)."""
    reference = Image.fromarray(frames[-1]).quantize(
        colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    return [
        Image.fromarray(f).quantize(palette=reference, dither=Image.Dither.NONE) for f in frames
    ]


def check_picture_path(path: str | os.PathLike[str]) -> Path:
    """Refuse an output name that is not .png or .gif, or whose directory is missing."""
    out = Path(path)
    if out.suffix.lower() not in PICTURE_SUFFIXES:
        raise TouchdownError(
            f"cannot write {out}: unknown picture type {out.suffix or '(none)'!r} "
            f"(use {' or '.join(PICTURE_SUFFIXES)})"
        )
    return check_writable(out)


def save_episode_picture(
    record: EpisodeRecord,
    terrain: Terrain,
    params: Params,
    path: str | os.PathLike[str],
    title: str | None = None,
    fps: float = 3.0,
) -> Path:
    """Write ``path``: a .png summary (:func:`summary_figure`) or a .gif animation of every
    decision (:func:`episode_frames`, the reveal frame held longer). Atomic: a temporary file
    renamed when complete, so a failure leaves no half-written picture.
    """
    out = check_picture_path(path)

    def write(tmp: Path) -> None:
        if out.suffix.lower() == ".png":
            summary_figure(record, terrain, params, title).savefig(tmp, format="png")
        else:
            frames = _quantized(episode_frames(record, terrain, params, title))
            step_ms = int(round(1000.0 / fps))
            durations = [step_ms] * (len(frames) - 1) + [max(4000, step_ms)]
            frames[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=frames[1:],
                duration=durations,
                loop=0,
            )

    atomic_write(out, write)
    return out
