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
from functools import cache

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from touchdown.grid import footprint_radius, unravel
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.sensing import Belief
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
