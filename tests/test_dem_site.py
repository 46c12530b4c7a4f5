"""DEM input that cannot degrade silently, and one DEM as a study's terrains (issue 20,
findings 4 and 7): bands, vertical scales, degenerate terrains; windows (the tiling), start
cells and noise seeds of the ``dem`` site, from ``compare``, ``td.compare`` and a TOML study.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import rasterio
from rasterio.transform import from_origin

import touchdown as td
from touchdown.cli import main
from touchdown.dem.geotiff import read_dem, write_dem
from touchdown.dem.lunar import LunarParams, lunar_dem
from touchdown.dem.site import SiteOptions, load_site
from touchdown.errors import TouchdownError
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import run_experiment
from touchdown.terrain import grid_rng, load_terrain

SMALL = td.Params(rows=8, cols=8, z0=8, z_upd=6)
PIXEL = 0.2
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # rasterio's own


def heights(cells: int = 10, seed: int = 0) -> np.ndarray:
    """A lunar DEM (metres) of ``cells`` × ``cells`` cells of 4 m."""
    shape = td.Params(rows=cells, cols=cells)
    return lunar_dem(grid_rng(seed, 0), shape, LunarParams.from_options({}))


def write(path, bands, dtype, scale=None, offset=None):
    """A GeoTIFF of square 0.2 m pixels holding ``bands`` as ``dtype``."""
    rows, cols = bands[0].shape
    with rasterio.open(
        path, "w", driver="GTiff", height=rows, width=cols, count=len(bands), dtype=dtype,
        transform=from_origin(0, rows * PIXEL, PIXEL, PIXEL),
    ) as dst:  # fmt: skip
        for n, band in enumerate(bands, start=1):
            dst.write(band.astype(dtype), n)
        if scale is not None:
            dst.scales = (scale,) * len(bands)
            dst.offsets = (offset or 0.0,) * len(bands)
    return str(path)


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def dem():
    return heights()


def test_several_bands_need_band(tmp_path, capsys, dem):
    path = write(tmp_path / "three.tif", [dem, dem * 0, dem * 0], "float32")
    out = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--dem", path, "--out", out)
    assert code == 2 and err.count("\n") == 1 and not out.exists()
    assert "has 3 bands" in err and "--band N" in err
    code, _, err = run(capsys, "terrain", "--dem", path, "--band", 4, "--out", out)
    assert code == 2 and "--band 4" in err and not out.exists()
    assert run(capsys, "terrain", "--dem", path, "--band", 1, "--out", out)[0] == 0
    single = write(tmp_path / "one.tif", [dem], "float32")
    assert np.array_equal(read_dem(path, band=1)[0], read_dem(single)[0])


def test_integer_heights_need_a_vertical_scale(tmp_path, capsys, dem):
    metres = write(tmp_path / "m.tif", [dem], "float32")
    centimetres = write(tmp_path / "cm.tif", [np.round(dem * 100)], "int16")
    out = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--dem", centimetres, "--out", out)
    assert code == 2 and err.count("\n") == 1 and not out.exists()
    assert "integer heights (int16)" in err and "--z-scale" in err
    assert run(capsys, "terrain", "--dem", centimetres, "--z-scale", 0.01, "--out", out)[0] == 0
    assert abs(load_terrain(out).sigma_noise - 1.0) < 1  # a real terrain, not all −10
    # the file's own scale and offset tags are read
    tagged = write(tmp_path / "tag.tif", [np.round((dem - 1) * 100)], "int16", 0.01, 1.0)
    read, _ = read_dem(tagged)
    assert np.allclose(read, read_dem(metres)[0], atol=0.006)


def test_an_rgb_image_is_refused_and_so_is_a_degenerate_terrain(tmp_path, capsys, dem):
    grey = np.clip(dem * 40 + 128, 0, 255)
    rgb = write(tmp_path / "rgb.tif", [grey, grey, grey], "uint8")
    out = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--dem", rgb, "--out", out)
    assert code == 2 and "3 bands" in err
    code, _, err = run(capsys, "terrain", "--dem", rgb, "--band", 1, "--out", out)
    assert code == 2 and "integer heights (uint8)" in err
    # read as metres, the image is a field of boulders: every cell hazardous
    code, _, err = run(capsys, "terrain", "--dem", rgb, "--band", 1, "--z-scale", 1, "--out", out)
    assert code == 2 and err.count("\n") == 1 and not out.exists()
    assert "every one of its 100 cells is hazardous" in err and "--allow-degenerate" in err
    code, out_text, _ = run(
        capsys, "terrain", "--dem", rgb, "--band", 1, "--z-scale", 1, "--out", out,
        "--allow-degenerate",
    )  # fmt: skip
    assert code == 0 and out.exists()


def test_a_terrain_with_sigma_noise_zero_is_refused(tmp_path, capsys):
    flat = write(tmp_path / "flat.tif", [np.zeros((200, 200))], "float32")
    code, _, err = run(capsys, "terrain", "--dem", flat, "--out", tmp_path / "t.npz")
    assert code == 2 and "sigma_noise is 0" in err and "--allow-degenerate" in err


def test_dem_options_without_a_dem_are_refused(tmp_path, capsys):
    code, _, err = run(capsys, "terrain", "--seed", 0, "--z-scale", 2, "--out", tmp_path / "t.npz")
    assert code == 2 and "--z-scale is for a DEM file" in err


# ---- one DEM as many terrains: the ``dem`` site --------------------------------------------


@pytest.fixture
def site(tmp_path):
    """A 24 × 24-cell DEM: nine 8 × 8 tiles."""
    path = tmp_path / "site.tif"
    write_dem(path, heights(24, seed=1), PIXEL)
    return str(path)


def test_windows_tile_the_dem_and_match_its_whole_terrain(site):
    whole = load_site(SiteOptions.from_options({"path": site}))
    assert whole.whole.shape == (24, 24)
    firsts = whole.windows(SMALL)
    assert firsts == [(i, j) for i in (0, 8, 16) for j in (0, 8, 16)]  # row-major tiles
    overlapping = load_site(SiteOptions.from_options({"path": site, "stride": 4}))
    assert len(overlapping.windows(SMALL)) == 25
    for g, (i, j) in enumerate(firsts):
        land = td.make_terrain(SMALL, 3, g, generator="dem", path=site)
        assert land.window == (i, j) and land.shape == (8, 8)
        assert np.array_equal(land.truth, whole.whole.truth[i : i + 8, j : j + 8])
        assert land.sigma_noise == pytest.approx(np.std(land.refinement))
    # grid 9 is the first tile again, under other observation noise
    again = td.make_terrain(SMALL, 3, 9, generator="dem", path=site)
    first = td.make_terrain(SMALL, 3, 0, generator="dem", path=site)
    assert again.window == (0, 0) and np.array_equal(again.truth, first.truth)
    assert not np.array_equal(again.observation_noise(8), first.observation_noise(8))


def test_start_cells_cycle_after_the_windows(site):
    starts = {"path": site, "starts": [[1, 1], [6, 6]]}
    cells = [td.make_terrain(SMALL, 0, g, generator="dem", **starts).start for g in range(18)]
    assert cells == [(1, 1)] * 9 + [(6, 6)] * 9
    rand = [td.make_terrain(SMALL, 0, g, generator="dem", path=site, starts="random").start
            for g in range(9)]  # fmt: skip
    assert len(set(rand)) > 1 and all(0 <= i < 8 and 0 <= j < 8 for i, j in rand)
    assert rand == [td.make_terrain(SMALL, 0, g, generator="dem", path=site,
                                    starts="random").start for g in range(9)]  # fmt: skip


@pytest.mark.parametrize(
    ("options", "params", "needle"),
    [
        ({"path": "nope.tif"}, SMALL, "does not exist"),
        ({}, SMALL, "needs path"),
        ({"path": "SITE", "strid": 4}, SMALL, "(did you mean 'stride'?)"),
        ({"path": "SITE"}, SMALL.with_(rows=30, cols=30), "a 30x30 grid does not fit"),
        ({"path": "SITE", "starts": [[8, 0]]}, SMALL, "start [8, 0] is outside the 8x8 window"),
        ({"path": "SITE", "starts": "centre"}, SMALL, "starts must be a list of [i, j] cells"),
        ({"path": "SITE", "stride": 0}, SMALL, "stride must be a whole number"),
    ],
)
def test_bad_site_options_are_one_line(site, options, params, needle):
    options = {k: (site if v == "SITE" else v) for k, v in options.items()}
    with pytest.raises(TouchdownError) as info:
        td.compare(["mean"], grids=2, params=params, terrain="dem", terrain_params=options)
    assert needle in str(info.value)


def test_td_compare_runs_a_site_and_each_row_says_which(site):
    params = SMALL.with_(sensor="gaussian")
    result = td.compare(
        ["mean", "cvar:alpha=0.25"], grids=18, params=params, dem=site,
        terrain_params={"starts": [[1, 1], [6, 6]]}, baseline="mean",
    )  # fmt: skip
    rows = result.rows
    assert len(rows) == 36 and set(rows["terrain"]) == {
        f"dem(path={site!r}, starts=[[1, 1], [6, 6]])"
    }
    mine = rows[rows["policy"] == "mean"].set_index("grid")
    assert mine.loc[4, ["window_i", "window_j", "start_i", "start_j"]].tolist() == [8, 8, 1, 1]
    assert mine.loc[13, ["window_i", "window_j", "start_i", "start_j"]].tolist() == [8, 8, 6, 6]
    # each grid's episode is run_episode's on that window from that start
    land = td.make_terrain(params, 0, 13, generator="dem", path=site, starts=[[1, 1], [6, 6]])
    record = td.run_episode("mean", land, land.params_for(params))
    assert mine.loc[13, "landing_value"] == pytest.approx(record.landing_value, abs=1e-12)
    assert result.paired is not None and len(result.paired) == 1


def test_td_compare_takes_a_terrain_list():
    result = td.compare(["mean"], grids=2, params=SMALL, terrain=["smooth", "lunar"])
    assert result.summary["terrain"].tolist() == ["smooth", "lunar"]
    smooth = td.compare(["mean"], grids=2, params=SMALL)
    got = result.rows[result.rows["terrain"] == "smooth"]["landing_value"].to_numpy()
    assert np.array_equal(got, smooth.rows["landing_value"].to_numpy())  # the default, unchanged
    with pytest.raises(TouchdownError, match="listed twice"):
        td.compare(["mean"], grids=2, params=SMALL, terrain=["lunar", "lunar"])


def test_compare_command_takes_generator_terrain_params_and_dem(site, capsys, tmp_path):
    common = ["compare", "--policies", "mean", "--grids", 9, "--rows", 8, "--cols", 8, "--z0", 8,
              "--z-upd", 6]  # fmt: skip
    code, out, err = run(capsys, *common, "--dem", site, "--terrain-params", "starts=[[2,2]]")
    assert code == 0, err
    assert "sigma_noise = each terrain's own" in out and "terrain dem(path=" in out
    code, out, _ = run(capsys, *common, "--generator", "smooth,lunar",
                       "--terrain-params", "rock_coefficient=0.003")  # fmt: skip
    assert (
        code == 0 and "terrain smooth:" in out and "terrain lunar(rock_coefficient=0.003):" in out
    )
    for extra, needle in [
        (["--generator", "lunar", "--terrain-params", "rock_coefficent=1"], "rock_coefficient"),
        (["--terrain-params", "x=1"], "none is given"),
        (["--generator", "smooth,"], "empty terrain name"),
        (["--dem", site, "--terrain-params", "starts"], "not KEY=VALUE"),
        (["--band", 2], "--band is for a DEM file"),
        (["--dem", tmp_path / "none.tif"], "does not exist"),
    ]:
        code, out, err = run(capsys, *common, *extra)
        assert code == 2 and err.count("\n") == 1 and needle in err, (extra, err)


def test_a_toml_study_over_one_site(site, tmp_path):
    data = {
        "params": {"rows": 8, "cols": 8, "z0": 8, "z_upd": 6, "sensor": "gaussian"},
        "study": [{"name": "site", "grids": 18, "block": 9, "k": [15], "terrain": "dem",
                   "policies": ["mean", "cvar:alpha=0.25"],
                   "terrain_params": {"path": site, "starts": [[1, 1], [6, 6]]}}],
    }  # fmt: skip
    run_experiment(parse_experiment(data, "t"), tmp_path / "out", executor="serial", progress=False)
    rows = td.load_results(tmp_path / "out")
    assert len(rows) == 36
    assert {"window_i", "window_j", "start_i", "start_j"} <= set(rows)
    compared = td.compare(
        ["mean", "cvar:alpha=0.25"], grids=18, params=SMALL.with_(sensor="gaussian"), dem=site,
        terrain_params={"starts": [[1, 1], [6, 6]]},
    ).rows  # fmt: skip
    key = ["grid", "policy"]
    a = rows.sort_values(key)[[*key, "landing_value", "window_i", "start_i"]].reset_index(drop=True)
    b = compared.sort_values(key)[[*key, "landing_value", "window_i", "start_i"]]
    pd.testing.assert_frame_equal(a, b.reset_index(drop=True), check_dtype=False)
    outside = {"path": site, "starts": [[9, 9]]}
    bad = {**data, "study": [{**data["study"][0], "terrain_params": outside}]}
    with pytest.raises(TouchdownError, match=r"terrain_params: .*start \[9, 9\] is outside"):
        parse_experiment(bad, "t")
