"""Pictures of DEM terrains: the ``terrain --png`` preview and the hazard row of ``show``.

Drawing sits on top of the model (like :mod:`touchdown.render`); nothing in the model
imports this module.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from numpy.typing import NDArray

from touchdown.files import atomic_write
from touchdown.terrain import Terrain

Array = NDArray[np.float64]
Cell = tuple[int, int]


def hillshade(dem: Array, pixel: float, azimuth: float = 315.0, altitude: float = 45.0) -> Array:
    """Lambertian shading in [0, 1] of ``dem`` lit from ``azimuth`` (degrees clockwise from
    north) at ``altitude`` degrees above the horizon; NaN where the DEM is no-data.
    """
    dz_dy, dz_dx = np.gradient(np.asarray(dem, dtype=np.float64), pixel)
    az, alt = np.radians(azimuth), np.radians(altitude)
    # Row index grows southward: the north component of the gradient is −dz_dy.
    nx, ny, nz = -dz_dx, dz_dy, np.ones_like(dz_dx)
    norm = np.sqrt(nx**2 + ny**2 + nz**2)
    lx, ly, lz = np.sin(az) * np.cos(alt), np.cos(az) * np.cos(alt), np.sin(alt)
    return np.clip((nx * lx + ny * ly + nz * lz) / norm, 0.0, 1.0)


def _extent(terrain: Terrain) -> tuple[float, float, float, float]:
    rows, cols = terrain.shape
    return (-0.5, cols - 0.5, rows - 0.5, -0.5)


def draw_dem(ax: Axes, terrain: Terrain, with_heights: bool = True):  # type: ignore[no-untyped-def]
    """Hillshade of the terrain's DEM in grid-cell coordinates, heights tinted on top."""
    assert terrain.dem is not None and terrain.dem_pixel_m is not None
    dem = np.asarray(terrain.dem, dtype=np.float64)
    shade = hillshade(dem, terrain.dem_pixel_m)
    ax.set_facecolor("magenta")  # no-data pixels
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, extent=_extent(terrain), interpolation="bilinear")
    image = None
    if with_heights:
        lo, hi = np.nanpercentile(dem, [1, 99])
        image = ax.imshow(
            dem,
            cmap="terrain",
            norm=Normalize(lo, hi),
            alpha=0.35,
            extent=_extent(terrain),
            interpolation="bilinear",
        )
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def _map(ax: Axes, values: Array, cmap: str, vmin: float, vmax: float):  # type: ignore[no-untyped-def]
    masked = np.ma.masked_invalid(values)
    image = ax.imshow(masked, cmap=cmap, vmin=vmin, vmax=vmax, interpolation="none")
    ax.set_facecolor("magenta")  # no-data cells
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def preview_figure(terrain: Terrain, title: str = "") -> Figure:
    """DEM (hillshade), slope, roughness, prior and truth side by side (the panels a terrain
    has: a terrain without a DEM or hazard layers shows prior and truth only).
    """
    layers = [
        (terrain.slope_deg, "slope under the pad (deg)", "degrees", 10.0),
        (terrain.roughness_m, "roughness under the pad (m)", "metres", 0.3),
    ]
    hazards = [(v, name, unit, limit) for v, name, unit, limit in layers if v is not None]
    has_dem = terrain.dem is not None and terrain.dem_pixel_m is not None
    panels = int(has_dem) + len(hazards) + 2
    fig = Figure(figsize=(4.2 * panels, 4.9), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = list(fig.subplots(1, panels))
    if has_dem:
        assert terrain.dem is not None and terrain.dem_pixel_m is not None
        ax = axes.pop(0)
        image = draw_dem(ax, terrain)
        rows, cols = terrain.dem.shape
        ax.set_title(f"DEM: {rows}x{cols} px of {terrain.dem_pixel_m:g} m (hillshade)", fontsize=10)
        if image is not None:
            fig.colorbar(image, ax=ax, fraction=0.046, pad=0.03, label="height (m)")
    for values, name, unit, limit in hazards:
        ax = axes.pop(0)
        finite = values[np.isfinite(values)]
        top = max(limit, float(np.percentile(finite, 99))) if finite.size else limit
        image = _map(ax, values, "magma", 0.0, top)
        ax.set_title(name, fontsize=10)
        fig.colorbar(image, ax=ax, fraction=0.046, pad=0.03, label=unit)
    for ax, values, name in (
        (axes[0], terrain.prior, "prior (orbital view)" if hazards else "prior"),
        (axes[1], terrain.truth, "truth Y (lander view)" if hazards else "truth Y"),
    ):
        image = _map(ax, values, "RdYlGn", -10.0, 10.0)
        ax.set_title(name, fontsize=10)
    fig.colorbar(image, ax=axes, fraction=0.046, pad=0.03, label="landing value")
    sigma = terrain.sigma_noise if terrain.sigma_noise is not None else float("nan")
    note = "; magenta = no data under the pad" if hazards else ""
    fig.suptitle(
        f"{title}{terrain.shape[0]}x{terrain.shape[1]} cells; refinement std "
        f"σ_noise = {sigma:.2f}{note}",
        fontsize=11,
    )
    return fig


def save_preview(terrain: Terrain, path: str | os.PathLike[str], title: str = "") -> Path:
    """Write the preview figure as a PNG, atomically."""
    fig = preview_figure(terrain, title)
    return atomic_write(Path(path), lambda tmp: fig.savefig(tmp, format="png"))


def draw_hazard_row(axes: Sequence[Axes], terrain: Terrain, path: Sequence[Cell]) -> None:
    """The ``show`` summary's extra row for a DEM terrain: the DEM's hillshade under the
    path, then slope and roughness maps with the path; unused axes are switched off.
    """
    xs = [c[1] for c in path]
    ys = [c[0] for c in path]
    used = 0
    if terrain.dem is not None:
        ax = axes[used]
        draw_dem(ax, terrain, with_heights=False)
        ax.plot(xs, ys, color="cyan", lw=1.6)
        ax.plot(xs[-1], ys[-1], marker="*", color="yellow", ms=14, mec="black")
        ax.set_xlim(-0.5, terrain.shape[1] - 0.5)
        ax.set_ylim(terrain.shape[0] - 0.5, -0.5)
        ax.set_title("DEM hillshade and path", fontsize=10)
        used += 1
    layers = (
        (terrain.slope_deg, "slope (deg)", 10.0),
        (terrain.roughness_m, "roughness (m)", 0.3),
    )
    for values, name, limit in layers:
        if values is None or used >= len(axes):
            continue
        ax = axes[used]
        finite = values[np.isfinite(values)]
        top = max(limit, float(np.percentile(finite, 99))) if finite.size else limit
        image = _map(ax, values, "magma", 0.0, top)
        ax.plot(xs, ys, color="cyan", lw=1.6)
        ax.set_title(f"{name} under the pad", fontsize=10)
        ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.03)
        used += 1
    for ax in axes[used:]:
        ax.axis("off")
