"""A DEM as a terrain: generate a synthetic lunar DEM, save it as a GeoTIFF, read it back,
assess its hazards, run two policies on it and plot the result.

Run: ``.venv/bin/python examples/lunar_dem.py`` (writes lunar_dem.tif and lunar_dem.png).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from touchdown import Params, PolicySpec, run_episode
from touchdown.dem.build import HazardSettings, terrain_from_dem
from touchdown.dem.geotiff import read_dem, write_dem
from touchdown.dem.hazard import assess
from touchdown.dem.lunar import LunarParams, lunar_dem
from touchdown.dem.pictures import draw_dem
from touchdown.terrain import grid_rng

params = Params(rows=20, cols=20, z0=20, z_upd=14, k=2.0)
lunar = LunarParams()

# 1. A synthetic DEM (grid 0 of seed 2), written as a GeoTIFF like any real one.
dem = lunar_dem(grid_rng(2, 0), params, lunar)
write_dem("lunar_dem.tif", dem, lunar.pixel_m)

# 2. Read it back: the pixel size comes from the file's geotransform.
heights, pixel = read_dem("lunar_dem.tif")
assert pixel == lunar.pixel_m and heights.shape == (400, 400)

# 3. Assess it: slope and roughness under a 4 m pad in every 4 m cell.
hazard = assess(heights, pixel, cell=4.0)
safe = (hazard.slope_deg < 10) & (hazard.roughness_m < 0.3)
print(f"{safe.mean():.0%} of cells have slope < 10 deg and roughness < 0.3 m")

# 4. The terrain: truth from the DEM, prior from its 1 m orbital view.
terrain, _ = terrain_from_dem(heights, pixel, HazardSettings(), generator="dem")
run_params = terrain.params_for(params)  # sigma_noise = the refinement's std
print(f"refinement std (sigma_noise) {run_params.sigma_noise:.2f}")

# 5. Two policies on it.
records = {}
for text in ("mean", "cvar:alpha=0.25"):
    spec = PolicySpec.parse(text)
    record = run_episode(spec, terrain, run_params)
    records[spec.label] = record
    print(f"{spec.label:>12}: landed at {record.landing_cell}, value {record.landing_value:.2f}")
    assert record.landing_value <= float(terrain.truth[record.landing_cell])  # v = Y − c·moves
# Which of the two lands better on one DEM is luck; over many DEMs it is product (h)'s question.
best = max(records, key=lambda label: records[label].landing_value)
print(f"better on this DEM: {best}")

# 6. Plot: the DEM's hillshade with both paths, and the landing-value map.
fig = Figure(figsize=(10, 4.8), layout="constrained")
FigureCanvasAgg(fig)
left, right = fig.subplots(1, 2)
draw_dem(left, terrain, with_heights=False)
image = right.imshow(terrain.truth, cmap="RdYlGn", vmin=-10, vmax=10)
fig.colorbar(image, ax=right, label="landing value Y")
for (label, record), colour in zip(records.items(), ("cyan", "magenta"), strict=True):
    path = np.array(record.path)
    for ax in (left, right):
        ax.plot(path[:, 1], path[:, 0], color=colour, lw=2, label=label)
left.legend(loc="lower left", fontsize=8)
left.set_title("DEM hillshade and the two descents")
right.set_title("landing value from slope and roughness")
fig.savefig("lunar_dem.png", dpi=100)
print("wrote lunar_dem.tif and lunar_dem.png")
