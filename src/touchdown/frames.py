"""Fast RGB frames of one decision, drawn with numpy and PIL (the environment's ``render``).

Three panels side by side: the belief mean μ, the ambiguity σ (model §3) and the true map Y
(grey until touchdown). On μ and σ: the sensor footprint circle r(z) = z·tan θ (§3), the
reachable diamond L1 ≤ z (§5), the path so far, the start (square) and the lander (disc).
At touchdown the true map shows the landing cell (white cross) and the ``oracle-exact`` site
(red plus, §6). Colours match :mod:`touchdown.render` (viridis for values, magma for σ).

Each cell is a block of ``cell_px`` pixels, so a frame costs a few array operations and a
few PIL line draws: milliseconds, not the hundreds of a Matplotlib figure
(``benchmarks/render_time.py`` measures both). The colour tables are built once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from touchdown.grid import footprint_mask, footprint_radius, reachable_mask, unravel
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.sensing import Belief, sense, touchdown
from touchdown.simulate import EpisodeRecord
from touchdown.terrain import Terrain

Cell = tuple[int, int]
RGB = NDArray[np.uint8]

#: Pixels of the title bar above the panels and of the gap between panels.
TITLE_PX = 22
GAP_PX = 6
BACKGROUND = (24, 24, 24)
HIDDEN = (200, 200, 200)
FOOTPRINT = (0, 255, 255)
REACH = (255, 165, 0)
PATH = (255, 255, 255)
ORACLE = (255, 40, 40)


def replay_beliefs(record: EpisodeRecord, terrain: Terrain, params: Params) -> list[Belief]:
    """The belief at each decision of ``record`` and after touchdown: ``z0 + 1`` beliefs.

    Entry t (t < z0) is the belief after sensing at ``path[t]`` and altitude ``z0 − t`` (§3),
    the one the policy acted on; the last entry is the belief after touchdown.
    """
    belief = Belief.initial(terrain, params)
    out = []
    for t, cell in enumerate(record.path[:-1]):
        sense(belief, terrain, cell, params.z0 - t, params)
        out.append(belief.copy())
    touchdown(belief, terrain, record.landing_cell)
    out.append(belief.copy())
    return out


@dataclass(frozen=True)
class Step:
    """One frame of a descent: what the policy saw and did at one altitude (model §3, §5).

    Attributes:
        altitude: z of the decision, ``z0`` down to 1; 0 for the touchdown frame.
        cell: Where the lander is (the sensed cell), ``path[-1]``.
        path: Cells from the start to ``cell``.
        belief: The belief the policy acted on (after this altitude's look); after touchdown
            in the last frame (the landed cell known, §3).
        footprint: ``[rows, cols]`` mask of the look's footprint F(cell, z); empty at
            touchdown.
        reachable: ``[rows, cols]`` mask of R_t, L1 distance from ``cell`` at most z (§5).
        target: The policy's target of this decision, ``None`` where it has none (and at
            touchdown).
        action: The action index taken (into ACTIONS), ``None`` at touchdown.

    """

    altitude: int
    cell: Cell
    path: tuple[Cell, ...]
    belief: Belief
    footprint: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    target: Cell | None
    action: int | None


def episode_steps(record: EpisodeRecord, terrain: Terrain, params: Params) -> list[Step]:
    """Every decision of ``record`` and the touchdown as :class:`Step` frames, ``z0 + 1`` of
    them, from the record and the replayed beliefs (:func:`replay_beliefs`).
    """
    beliefs = replay_beliefs(record, terrain, params)
    shape = terrain.shape
    steps = []
    for t, belief in enumerate(beliefs):
        z = params.z0 - t
        cell = record.path[t]
        last = t == params.z0
        target = None if last else record.targets[t]
        steps.append(
            Step(
                altitude=z,
                cell=cell,
                path=tuple(record.path[: t + 1]),
                belief=belief,
                footprint=(
                    np.zeros(shape, dtype=bool)
                    if last
                    else footprint_mask(cell, z, params.theta, shape)
                ),
                reachable=reachable_mask(cell, z, shape),
                target=None if target is None else (int(target[0]), int(target[1])),
                action=None if last else int(record.actions[t]),
            )
        )
    return steps


@cache
def colour_table(name: str) -> RGB:
    """The 256-entry RGB table of a Matplotlib colour map (built once per name)."""
    from matplotlib import colormaps

    table = colormaps[name](np.linspace(0.0, 1.0, 256))[:, :3]
    return np.asarray(np.round(table * 255), dtype=np.uint8)


def _colour(values: NDArray[np.float64], lo: float, hi: float, cmap: str, px: int) -> RGB:
    """``values`` through colour map ``cmap`` on [lo, hi], each cell a px × px block."""
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    index = np.clip((values - lo) * scale, 0, 255).astype(np.uint8)
    rgb = colour_table(cmap)[index]
    return np.repeat(np.repeat(rgb, px, axis=0), px, axis=1)


def cell_size(shape: tuple[int, int], target_px: int = 300) -> int:
    """Pixels per cell so that a panel is about ``target_px`` wide (at least 3)."""
    return max(3, target_px // max(shape))


def _centre(cell: Cell, px: int) -> tuple[float, float]:
    return ((cell[1] + 0.5) * px, (cell[0] + 0.5) * px)


def _overlay(
    panel: Image.Image,
    px: int,
    path: Sequence[Cell],
    altitude: int,
    params: Params,
    reveal: bool,
) -> None:
    """Footprint, reachable set, path, start and lander, drawn on (and clipped to) ``panel``."""
    draw = ImageDraw.Draw(panel)
    cx, cy = _centre(path[-1], px)
    if not reveal:
        r = footprint_radius(altitude, params.theta) * px
        if r > 0:
            draw.ellipse((cx - r, cy - r, cx + r, cy + r), outline=FOOTPRINT, width=2)
        d = (altitude + 0.5) * px
        diamond = [(cx + d, cy), (cx, cy + d), (cx - d, cy), (cx, cy - d), (cx + d, cy)]
        draw.line(diamond, fill=REACH, width=1)
    points = [_centre(c, px) for c in path]
    if len(points) > 1:
        draw.line(points, fill=(0, 0, 0), width=4)
        draw.line(points, fill=PATH, width=2)
    sx, sy = points[0]
    h = max(2.0, 0.45 * px)
    draw.rectangle((sx - h, sy - h, sx + h, sy + h), outline=PATH, width=2)
    draw.ellipse((cx - h, cy - h, cx + h, cy + h), fill=PATH, outline=(0, 0, 0))


def _reveal_marks(panel: Image.Image, px: int, landed: Cell, oracle: Cell) -> None:
    """The landing cell (white cross) and the oracle-exact site (red plus) on the true map."""
    draw = ImageDraw.Draw(panel)
    k = max(3.0, 0.6 * px)
    lx, ly = _centre(landed, px)
    draw.line((lx - k, ly - k, lx + k, ly + k), fill=PATH, width=3)
    draw.line((lx - k, ly + k, lx + k, ly - k), fill=PATH, width=3)
    ox, oy = _centre(oracle, px)
    draw.line((ox - k, oy, ox + k, oy), fill=ORACLE, width=3)
    draw.line((ox, oy - k, ox, oy + k), fill=ORACLE, width=3)


def frame(
    belief: Belief,
    terrain: Terrain,
    params: Params,
    path: Sequence[Cell],
    altitude: int,
    title: str | None = None,
    cell_px: int | None = None,
) -> RGB:
    """One decision as an RGB array ``[H, W, 3]`` (uint8); ``altitude == 0`` reveals Y."""
    rows, cols = terrain.shape
    px = cell_px or cell_size(terrain.shape)
    w, h = cols * px, rows * px
    truth = terrain.truth
    lo = float(min(terrain.prior.min(), truth.min()))
    hi = float(max(terrain.prior.max(), truth.max()))
    reveal = altitude == 0
    mu = Image.fromarray(_colour(belief.mu, lo, hi, "viridis", px))
    sigma = Image.fromarray(_colour(belief.sigma, 0.0, max(params.sigma_noise, 1e-9), "magma", px))
    for panel in (mu, sigma):
        _overlay(panel, px, path, altitude, params, reveal)
    if reveal:
        true_map = Image.fromarray(_colour(truth, lo, hi, "viridis", px))
        oracle = unravel(oracle_exact_target(terrain, params)[0], terrain.shape)
        _reveal_marks(true_map, px, path[-1], oracle)
    else:
        true_map = Image.new("RGB", (w, h), HIDDEN)
    canvas = Image.new("RGB", (3 * w + 2 * GAP_PX, TITLE_PX + h), BACKGROUND)
    for n, panel in enumerate((mu, sigma, true_map)):
        canvas.paste(panel, (n * (w + GAP_PX), TITLE_PX))
    head = f"z = {altitude} of {params.z0}" + (" (touchdown)" if reveal else "")
    head = f"{title}  {head}" if title else head
    ImageDraw.Draw(canvas).text((4, 5), f"{head}    mu | sigma | true Y", fill=(235, 235, 235))
    return np.asarray(canvas, dtype=np.uint8)
