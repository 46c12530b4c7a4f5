"""Physical terrain from DEMs: geometry of the hazard assessment, the size distributions,
GeoTIFF files, the lunar generator, the CLI and the experiment/report plumbing."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import rasterio
from rasterio.transform import Affine, from_origin
from scipy import stats

from touchdown.cli import main
from touchdown.dem import powerlaw
from touchdown.dem.hazard import assess
from touchdown.dem.report import autocorrelation, physical_product
from touchdown.dem.value import landing_value
from touchdown.errors import TouchdownError
from touchdown.experiments.config import parse_experiment
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.sweep import episode_rows
from touchdown.terrain import Terrain, load_terrain, make_terrain, save_terrain

SMALL = Params(rows=8, cols=8, z0=8, z_upd=6)
# The tests write rasters without a geotransform on purpose; rasterio's own deprecation of
# Affine "*" is not ours.
pytestmark = [
    pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning"),
    pytest.mark.filterwarnings("ignore::PendingDeprecationWarning"),
]


def plane(shape, pixel, slope_deg, azimuth_deg):
    y, x = (np.indices(shape) + 0.5) * pixel
    g = np.tan(np.radians(slope_deg))
    a = np.radians(azimuth_deg)
    return 3.0 + g * (np.cos(a) * x + np.sin(a) * y)


@pytest.mark.parametrize("pixel", [0.2, 0.3, 1.0])
def test_tilted_plane_gives_its_slope_and_zero_roughness(pixel):
    dem = plane((250, 260), pixel, 12.3, 37.0)
    hazard = assess(dem, pixel, 4.0)
    assert hazard.slope_deg.shape == (int(250 * pixel / 4), int(260 * pixel / 4))
    assert np.all(np.abs(hazard.slope_deg - 12.3) <= 0.01)
    assert np.all(hazard.roughness_m <= 1e-9)
    assert not hazard.nodata.any()


def test_box_rock_gives_its_height_in_the_covering_cell_only():
    pixel, cell, h = 0.2, 4.0, 0.45
    dem = np.zeros((200, 200))  # 10 x 10 cells of 20 x 20 px
    # A 3 x 3 px box at the centre of cell (4, 6): pixels 89..91 and 129..131.
    dem[89:92, 129:132] = h
    hazard = assess(dem, pixel, cell)
    pad_pixels = int(((np.indices((20, 20)) - 9.5) ** 2).sum(axis=0).__le__(100).sum())
    worth = h * 9 / pad_pixels  # the fitted plane rises by the rock's share of the pad
    assert abs(hazard.roughness_m[4, 6] - h) <= worth + 1e-9
    others = np.ones((10, 10), dtype=bool)
    others[4, 6] = False
    assert np.all(hazard.roughness_m[others] == 0.0)
    assert np.all(hazard.slope_deg[others] == 0.0)
    # The mapping then makes the rock's cell hazardous (0.45 m > 0.3 m) and the rest safe.
    y = landing_value(hazard.slope_deg, hazard.roughness_m)
    assert y[4, 6] == -10.0 and np.all(y[others] == 10.0)


def test_crater_diameters_follow_the_cumulative_power_law():
    rng = np.random.default_rng(1)
    b, lo, hi = 2.0, 2.0, 40.0
    d = powerlaw.sample(rng, 4000, b, lo, hi)

    def cdf(x):  # N(D) = a D^-b truncated to [lo, hi]
        return (lo**-b - np.clip(x, lo, hi) ** -b) / (lo**-b - hi**-b)

    assert stats.kstest(d, cdf).pvalue > 0.01
    wrong = lambda x: (lo**-1 - np.clip(x, lo, hi) ** -1) / (lo**-1 - hi**-1)  # noqa: E731
    assert stats.kstest(d, wrong).pvalue < 1e-6


def test_rock_diameters_follow_the_lunar_power_law():
    from touchdown.dem.lunar import LunarParams
    from touchdown.dem.rocks import draw_rocks

    lunar = LunarParams()
    b, lo, hi = lunar.rock_exponent, lunar.rock_d_min_m, lunar.rock_d_max_m
    rocks = draw_rocks(np.random.default_rng(2), (400.0, 400.0), lunar.rock_coefficient, b, lo,
                       hi, 0.5)  # fmt: skip

    def cdf(x):  # N(D) = K D^-b truncated to [lo, hi]
        return (lo**-b - np.clip(x, lo, hi) ** -b) / (lo**-b - hi**-b)

    assert len(rocks.diameters) > 2000
    assert stats.kstest(rocks.diameters, cdf).pvalue > 0.01
    flatter = lambda x: (lo**-1.5 - np.clip(x, lo, hi) ** -1.5) / (lo**-1.5 - hi**-1.5)  # noqa: E731
    assert stats.kstest(rocks.diameters, flatter).pvalue < 1e-6


def per_cell_reference(dem, pixel, cell, pad):
    """Plain least squares, one cell at a time, straight from the definition."""
    rows, cols = int(dem.shape[0] * pixel / cell + 1e-9), int(dem.shape[1] * pixel / cell + 1e-9)
    slope = np.full((rows, cols), np.nan)
    rough = np.full((rows, cols), np.nan)
    for i in range(rows):
        for j in range(cols):
            cy, cx = (i + 0.5) * cell, (j + 0.5) * cell
            pts = []
            for r in range(dem.shape[0]):
                for c in range(dem.shape[1]):
                    y, x = (r + 0.5) * pixel - cy, (c + 0.5) * pixel - cx
                    if x * x + y * y <= (pad / 2) ** 2 + 1e-12:
                        pts.append((x, y, dem[r, c]))
            p = np.array(pts)
            if np.isnan(p[:, 2]).any():
                continue
            a = np.column_stack([np.ones(len(p)), p[:, 0], p[:, 1]])
            coef = np.linalg.lstsq(a, p[:, 2], rcond=None)[0]
            slope[i, j] = np.degrees(np.arctan(np.hypot(coef[1], coef[2])))
            rough[i, j] = np.abs(p[:, 2] - a @ coef).max()
    return slope, rough


@pytest.mark.parametrize(
    ("shape", "pixel", "cell", "pad"),
    [((40, 50), 0.2, 1.6, 1.6), ((31, 29), 0.3, 2.0, 2.0), ((36, 36), 0.25, 1.5, 2.4)],
)
def test_vectorised_assessment_equals_per_cell_least_squares(shape, pixel, cell, pad):
    rng = np.random.default_rng(sum(shape))
    dem = rng.normal(0, 0.3, shape) + np.cumsum(rng.normal(0, 0.05, shape), axis=1)
    dem[3, 4] = np.nan
    hazard = assess(dem, pixel, cell, pad)
    slope, rough = per_cell_reference(dem, pixel, cell, pad)
    np.testing.assert_allclose(hazard.slope_deg, slope, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(hazard.roughness_m, rough, rtol=1e-9, atol=1e-9)
    assert hazard.nodata.sum() >= 1 and np.array_equal(hazard.nodata, np.isnan(slope))


def write_tif(path, dem, transform=None, nodata=None, crs=None):
    kwargs = {"transform": transform} if transform is not None else {}
    if crs is not None:
        kwargs["crs"] = crs
    with rasterio.open(
        path, "w", driver="GTiff", height=dem.shape[0], width=dem.shape[1], count=1,
        dtype="float64", nodata=nodata, **kwargs,
    ) as dst:  # fmt: skip
        dst.write(dem, 1)


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_geotiff_round_trip_uses_the_geotransforms_pixel_size(tmp_path, capsys):
    rng = np.random.default_rng(5)
    dem = np.cumsum(rng.normal(0, 0.05, (64, 72)), axis=0) + rng.normal(0, 0.02, (64, 72))
    dem[10, 10] = -9999.0
    tif = tmp_path / "dem.tif"
    write_tif(tif, dem, from_origin(500.0, 900.0, 0.5, 0.5), nodata=-9999.0)
    out = tmp_path / "t.npz"
    code, stdout, err = run(capsys, "terrain", "--dem", tif, "--out", out, "--cell-size", 4)
    assert code == 0, err
    assert "1 of 72 cells have no-data" in stdout
    land = load_terrain(out)
    expected = dem.copy()
    expected[10, 10] = np.nan
    hazard = assess(expected, 0.5, 4.0)
    np.testing.assert_array_equal(land.slope_deg, hazard.slope_deg)
    np.testing.assert_array_equal(land.roughness_m, hazard.roughness_m)
    assert land.shape == (8, 9) and land.dem_pixel_m == 0.5
    assert land.truth[1, 1] == -10.0  # the no-data pixel's cell is hazardous
    wrong = assess(expected, 1.0, 4.0)
    assert wrong.slope_deg.shape != hazard.slope_deg.shape
    # --save-dem writes what --dem reads back, pixel size included.
    tif2, out2 = tmp_path / "l.tif", tmp_path / "l.npz"
    code, _, err = run(
        capsys, "terrain", "--generator", "lunar", "--seed", 1, "--out", out2,
        "--save-dem", tif2, "--rows", 6, "--cols", 5,
    )  # fmt: skip
    assert code == 0, err
    code, _, err = run(capsys, "terrain", "--dem", tif2, "--out", tmp_path / "l2.npz")
    assert code == 0, err
    a, b = load_terrain(out2), load_terrain(tmp_path / "l2.npz")
    assert a.shape == (6, 5)
    np.testing.assert_allclose(a.slope_deg, b.slope_deg, atol=1e-3)  # float32 file


def bad_files(tmp_path):
    text = tmp_path / "text.tif"
    text.write_text("not a raster\n")
    bare = tmp_path / "bare.tif"
    write_tif(bare, np.zeros((40, 40)))
    tiny = tmp_path / "tiny.tif"
    write_tif(tiny, np.zeros((5, 5)), from_origin(0, 5, 0.5, 0.5))
    skew = tmp_path / "skew.tif"
    write_tif(skew, np.zeros((40, 40)), Affine(0.5, 0, 0, 0, -0.25, 10))
    degrees = tmp_path / "degrees.tif"
    write_tif(degrees, np.zeros((40, 40)), from_origin(10.0, 50.0, 1e-5, 1e-5), crs="EPSG:4326")
    feet = tmp_path / "feet.tif"
    write_tif(feet, np.zeros((40, 40)), from_origin(1e6, 2e5, 0.5, 0.5), crs="EPSG:2263")
    empty = tmp_path / "empty.tif"
    write_tif(empty, np.full((40, 40), -1.0), from_origin(0, 20, 0.5, 0.5), nodata=-1.0)
    return {
        "feet": (feet, "unit is the US survey foot, not the metre"),
        "not a raster": (text, "is not a raster"),
        "no pixel size": (bare, "no pixel size"),
        "smaller than a cell": (tiny, "smaller than one"),
        "non-square pixels": (skew, "non-square pixels"),
        "all no-data": (empty, "holds no data"),
        "missing": (tmp_path / "nope.tif", "does not exist"),
        "geographic": (degrees, "geographic coordinates"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "not a raster",
        "no pixel size",
        "smaller than a cell",
        "non-square pixels",
        "all no-data",
        "missing",
        "geographic",
        "feet",
    ],
)
def test_bad_dem_file_is_one_line_exit_2_nothing_written(tmp_path, capsys, case):
    path, words = bad_files(tmp_path)[case]
    out, png = tmp_path / "out.npz", tmp_path / "p.png"
    code, stdout, err = run(capsys, "terrain", "--dem", path, "--out", out, "--png", png)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("touchdown: error:") and words in err
    assert not out.exists() and not png.exists()


def test_pixel_size_option_for_a_file_without_geotransform(tmp_path, capsys):
    bare = tmp_path / "bare.tif"
    write_tif(bare, plane((40, 40), 0.25, 5.0, 0.0))
    code, _, err = run(capsys, "terrain", "--dem", bare, "--out", tmp_path / "t.npz",
                       "--pixel-size", 0.25, "--cell-size", 2)  # fmt: skip
    assert code == 0, err
    land = load_terrain(tmp_path / "t.npz")
    assert land.shape == (5, 5) and np.allclose(land.slope_deg, 5.0, atol=0.01)


def test_smooth_generator_is_bit_identical_to_the_default_draw():
    a = make_terrain(SMALL, 7, 3)
    b = make_terrain(SMALL, 7, 3, generator="smooth")
    assert np.array_equal(a.prior, b.prior) and np.array_equal(a.refinement, b.refinement)


def test_lunar_terrain_is_seeded_physical_and_round_trips(tmp_path):
    a = make_terrain(SMALL, 4, 1, generator="lunar")
    b = make_terrain(SMALL, 4, 1, generator="lunar")
    c = make_terrain(SMALL, 4, 2, generator="lunar")
    assert np.array_equal(a.truth, b.truth) and not np.array_equal(a.truth, c.truth)
    assert a.dem is not None and a.dem.shape == (160, 160)
    assert a.sigma_noise == pytest.approx(float(np.std(a.refinement)))
    np.testing.assert_allclose(a.truth, landing_value(a.slope_deg, a.roughness_m))
    assert a.generator == "lunar"
    save_terrain(a, tmp_path / "a.npz")
    back = load_terrain(tmp_path / "a.npz")
    for name in ("prior", "refinement", "slope_deg", "roughness_m", "dem"):
        assert np.array_equal(getattr(back, name), getattr(a, name)), name
    assert back.generator == "lunar" and back.dem_pixel_m == 0.2
    with pytest.raises(TouchdownError, match="unknown parameter 'craters'"):
        make_terrain(SMALL, 4, 1, generator="lunar", craters=3)


def test_a_sweep_draws_a_lunar_grid_once_for_every_regime_and_keeps_its_maps(monkeypatch):
    from touchdown import sweep

    kept = sweep._KeptTerrains(2**30)
    monkeypatch.setattr(sweep, "KEPT_TERRAINS", kept)
    drawn = []
    real = sweep.make_terrain
    monkeypatch.setattr(sweep, "make_terrain", lambda *a, **kw: drawn.append(a) or real(*a, **kw))
    first = sweep.drawn_terrain(SMALL, 4, 1, "lunar", {})
    # Other regimes and sensor: the lunar generator reads only rows and cols.
    again = sweep.drawn_terrain(SMALL.with_(k=15.0, sensor="gaussian"), 4, 1, "lunar", {})
    assert len(drawn) == 1 and np.array_equal(again.refinement, first.refinement)
    # what a sweep's terrain caches as it is used (the gaussian noise) does not grow the kept one
    again.observation_noise(SMALL.z0)
    (stored,) = kept.terrains.values()
    assert stored.__dict__.get("_noise", {}) == {} and kept.nbytes == sweep._terrain_bytes(stored)
    fresh = make_terrain(SMALL, 4, 1, generator="lunar")
    for name in ("prior", "refinement", "slope_deg", "roughness_m"):
        assert np.array_equal(getattr(first, name), getattr(fresh, name)), name
    assert first.sigma_noise == fresh.sigma_noise and first.dem is None
    # What it reads, the grid, the seed and the options each draw anew.
    for params, seed, grid, options in (
        (SMALL.with_(rows=SMALL.rows + 2), 4, 1, {}),
        (SMALL, 5, 1, {}),
        (SMALL, 4, 2, {}),
        (SMALL, 4, 1, {"rock_coefficient": 0.0}),
    ):
        other = sweep.drawn_terrain(params, seed, grid, "lunar", options)
        assert not np.array_equal(other.prior, first.prior)
    assert len(drawn) == 5


def test_a_generator_that_does_not_say_what_it_reads_is_drawn_every_time(monkeypatch):
    from touchdown import sweep, terrain

    calls = []

    def flat(rng, params):
        calls.append(params.sigma_noise)
        return Terrain(prior=np.full(params.shape, 5.0), refinement=rng.normal(size=params.shape))

    monkeypatch.setitem(terrain.TERRAIN_GENERATORS, "flat", flat)
    for _ in range(2):
        sweep.drawn_terrain(SMALL, 0, 0, "flat", {})
    assert len(calls) == 2
    with pytest.raises(TouchdownError, match="reads unknown parameter 'altitude'"):
        terrain.register_generator("flat", reads=("rows", "altitude"))


def test_a_users_generator_refuses_an_option_it_does_not_take(monkeypatch):
    from touchdown import terrain

    def pits(rng, params, n_pits=1, depth=2.0):
        return Terrain(prior=np.zeros(params.shape), refinement=rng.normal(size=params.shape))

    monkeypatch.setitem(terrain.TERRAIN_GENERATORS, "pits", pits)
    assert make_terrain(SMALL, 0, 0, generator="pits", n_pits=2).shape == SMALL.shape

    def stars(*args, roughness=1.0):  # keyword-only options after *args are options too
        return pits(*args)

    monkeypatch.setitem(terrain.TERRAIN_GENERATORS, "stars", stars)
    assert make_terrain(SMALL, 0, 0, generator="stars", roughness=2.0).shape == SMALL.shape
    with pytest.raises(TouchdownError, match="takes no option 'n_pit' \\(did you mean 'n_pits'"):
        make_terrain(SMALL, 0, 0, generator="pits", n_pit=2)
    from touchdown.env import SiteSelectionEnv

    env = SiteSelectionEnv(generator="pits", terrain_params={"n_pits": 3}, **SMALL.to_dict())
    env.reset(seed=5)
    want = make_terrain(SMALL, 5, 0, generator="pits", n_pits=3)
    np.testing.assert_array_equal(env.terrain.refinement, want.refinement)
    with pytest.raises(TouchdownError, match="takes no option 'n_pit'"):
        SiteSelectionEnv(generator="pits", terrain_params={"n_pit": 3})
    with pytest.raises(TouchdownError, match="give generator"):
        SiteSelectionEnv(terrain_params={"n_pits": 3})
    with pytest.raises(TouchdownError, match="unknown parameter 'rocks'"):
        SiteSelectionEnv(generator="lunar", terrain_params={"rocks": 1})
    study = {"name": "s", "grids": 2, "k": [4], "terrain": "pits", "policies": ["mean"],
             "terrain_params": {"n_pit": 2}}  # fmt: skip
    with pytest.raises(TouchdownError, match="study 's'.*terrain_params: terrain 'pits' takes no"):
        parse_experiment({"name": "x", "study": [study]}, "t")


def test_kept_terrains_stay_under_their_byte_limit():
    from touchdown.sweep import _KeptTerrains

    land = make_terrain(SMALL, 0, 0)
    size = land.prior.nbytes + land.refinement.nbytes
    kept = _KeptTerrains(3 * size)
    for key in range(5):
        kept.put(key, land)
    assert list(kept.terrains) == [2, 3, 4] and kept.nbytes == 3 * size
    assert kept.get(2) is land and kept.get(0) is None
    kept.put(5, land)  # 2 was used last, so 3 goes first
    assert list(kept.terrains) == [4, 2, 5]


def test_terrain_refuses_a_hazard_layer_of_another_shape():
    with pytest.raises(TouchdownError, match="slope_deg has shape"):
        Terrain(prior=np.zeros((3, 3)), refinement=np.zeros((3, 3)), slope_deg=np.zeros((2, 3)))


def test_study_terrain_and_its_parameters():
    base = {"name": "x", "study": [{"name": "p", "policies": ["mean"], "terrain": "lunar"}]}
    exp = parse_experiment(base, "t")
    assert exp.studies[0].terrain == "lunar"
    bad = {"name": "x", "study": [{**base["study"][0], "terrain_params": {"rocks": 1}}]}
    with pytest.raises(TouchdownError, match="unknown parameter 'rocks'"):
        parse_experiment(bad, "t")
    with pytest.raises(TouchdownError, match="unknown terrain 'moon'"):
        parse_experiment({"name": "x", "study": [{**base["study"][0], "terrain": "moon"}]}, "t")
    with pytest.raises(TouchdownError, match="runs one σ_noise per grid"):
        parse_experiment({"name": "x", "study": [{**base["study"][0], "sigma_noise": 2}]}, "t")


def test_rows_carry_the_terrain_and_product_h_reads_them(tmp_path):
    specs = [PolicySpec.parse(p) for p in ("mean", "entropic-max", "mcts-blackbox", "oracle-exact")]
    params = SMALL.with_(k=15.0)
    rows = pd.DataFrame(episode_rows(params, specs, 0, range(3), terrain="lunar"))
    smooth = pd.DataFrame(episode_rows(params, specs[:1], 0, range(1)))
    assert set(rows["terrain"]) == {"lunar"} and set(smooth["terrain"]) == {"smooth"}
    sigmas = rows.groupby("grid")["sigma_noise"].first()
    for grid, sigma in sigmas.items():
        assert sigma == pytest.approx(make_terrain(params, 0, grid, generator="lunar").sigma_noise)
    rows["seed"] = 0
    text = physical_product(pd.concat([rows, smooth.assign(seed=0)]), tmp_path, params)
    assert "(h) Physical terrain" in text
    assert (tmp_path / "figures" / "physical.png").is_file()
    table = pd.read_csv(tmp_path / "tables" / "physical.csv")
    assert table["grids"].eq(3).all() and len(table) == len(specs)
    mean_row = table[table["label"] == "Mean"].iloc[0]
    assert mean_row["mean"] == pytest.approx(rows[rows.policy == "mean"]["landing_value"].mean())
    stats_table = pd.read_csv(tmp_path / "tables" / "physical_refinement.csv")
    assert stats_table["terrains"].iloc[0] == 3


def test_autocorrelation_is_zero_for_white_noise_and_one_for_smooth_fields():
    rng = np.random.default_rng(0)
    white = autocorrelation(rng.standard_normal((300, 300)))
    assert np.all(np.abs(white) < 0.02)
    smooth = autocorrelation(np.add.outer(np.arange(300.0), np.arange(300.0)))
    assert np.all(smooth > 0.99)


def test_terrain_command_writes_what_the_lunar_generator_draws(tmp_path, capsys):
    out, png = tmp_path / "l.npz", tmp_path / "l.png"
    code, stdout, err = run(
        capsys, "terrain", "--generator", "lunar", "--seed", 2, "--grid", 5, "--out", out,
        "--png", png, "--rows", 6, "--cols", 7,
    )  # fmt: skip
    assert code == 0, err
    land = load_terrain(out)
    drawn = make_terrain(Params(rows=6, cols=7), 2, 5, generator="lunar")
    assert np.array_equal(land.prior, drawn.prior)
    assert np.array_equal(land.refinement, drawn.refinement)
    assert (land.seed, land.grid) == (2, 5) == (drawn.seed, drawn.grid)
    assert land.sigma_noise == pytest.approx(drawn.sigma_noise)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # show draws the hazard row for it
    shown = tmp_path / "s.png"
    code, _, err = run(
        capsys, "show", "--terrain", out, "--policy", "mean", "--out", shown, "--z0", 6,
        "--z-upd", 4,
    )  # fmt: skip
    assert code == 0, err
    assert shown.is_file()
    from touchdown.render import summary_figure
    from touchdown.simulate import run_episode

    params = land.params_for(Params(z0=6, z_upd=4))
    record = run_episode("mean", land, params)
    plain = Terrain(prior=land.prior, refinement=land.refinement)
    with_dem = summary_figure(record, land, params)
    without = summary_figure(record, plain, params)
    titles = [ax.get_title() for ax in with_dem.axes]
    assert "DEM hillshade and path" in titles and "slope (deg) under the pad" in titles
    assert len(with_dem.axes) > len(without.axes)


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--pixel-size", 0.5], "only for a file without one"),
        (["--rows", 4], "--rows comes from the DEM"),
        (["--generator", "lunar"], "either --dem or --generator"),
        (["--save-dem", "x.tif"], "--save-dem is for --generator lunar"),
        (["--seed", 3], "--seed does not apply to --dem"),
        (["--cell-size", 0.8], "too few to fit a plane"),
        (["--orbital-gsd", 0.1], "finer than the DEM's 0.5 m pixels"),
        (["--orbital-gsd", 25], "wider than the DEM (20 m across)"),
    ],
)
def test_bad_dem_options_are_one_line(tmp_path, capsys, extra, words):
    tif = tmp_path / "dem.tif"
    write_tif(tif, np.zeros((40, 40)), from_origin(0, 20, 0.5, 0.5))
    out = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--dem", tif, "--out", out, *extra)
    assert code == 2 and err.count("\n") == 1 and words in err
    assert not out.exists()


@pytest.mark.parametrize(
    "extra",
    [["--save-dem", "x.tif"], ["--cell-size", 3], ["--orbital-gsd", 2], ["--pixel-size", 0.5]],
)
def test_a_dem_option_without_a_dem_is_refused_not_ignored(tmp_path, capsys, extra):
    out = tmp_path / "t.npz"
    code, _, err = run(capsys, "terrain", "--seed", 1, "--out", out, *extra)
    assert code == 2 and err.count("\n") == 1
    assert f"{extra[0]} needs a DEM (--dem or --generator lunar)" in err
    assert not out.exists() and not (tmp_path / "x.tif").exists()


def test_box_rock_on_a_tilted_plane_shows_in_every_pad_that_covers_it():
    pixel, cell, pad, h = 0.2, 4.0, 6.0, 0.5
    dem = plane((200, 200), pixel, 6.0, 120.0)
    dem[98:101, 118:121] += h  # 3 x 3 px straddling the corner region of cells (4..5, 5..6)
    hazard = assess(dem, pixel, cell, pad)
    centres = (np.arange(10) + 0.5) * cell
    ry, rx = (np.arange(98, 101) + 0.5) * pixel, (np.arange(118, 121) + 0.5) * pixel
    covers = np.zeros((10, 10), dtype=bool)
    for i in range(10):
        for j in range(10):
            d2 = (ry[:, None] - centres[i]) ** 2 + (rx[None, :] - centres[j]) ** 2
            covers[i, j] = bool((d2 <= (pad / 2) ** 2).any())
    assert covers.sum() >= 2
    n_pad = int((((np.indices((30, 30)) - 14.5) * pixel) ** 2).sum(axis=0).__le__(9).sum())
    # The fitted plane rises under the rock by at most 5 h n/N (its share, tilt included).
    worth = 5 * h * 9 / n_pad
    assert np.all(np.abs(hazard.roughness_m[covers] - h) <= worth)
    assert np.all(hazard.roughness_m[~covers] <= 1e-9)
    assert np.all(np.abs(hazard.slope_deg[~covers] - 6.0) <= 0.01)


def test_a_lunar_study_runs_through_the_experiment_engine(tmp_path):
    from touchdown.experiments.runner import load_episodes, plan_tasks, run_experiment

    exp = parse_experiment(
        {
            "name": "phys",
            "params": {"rows": 8, "cols": 8, "z0": 8, "z_upd": 6},
            "products": ["h", "studies"],  # not the paper's setup: (h) only when asked for
            "study": [
                {
                    "name": "physical",
                    "grids": 2,
                    "k": [15],
                    "sensors": ["designed", "gaussian"],
                    "terrain": "lunar",
                    "terrain_params": {"rock_coefficient": 0.001},
                    "policies": ["mean", "oracle-exact"],
                }
            ],
        },
        "t",
    )
    names = [t.shard_name for t in plan_tasks(exp)]
    assert all("__lunar__" in n for n in names) and len(set(names)) == 2
    run_experiment(exp, tmp_path / "out", workers=1, executor="serial")
    rows = load_episodes(tmp_path / "out")
    # the rows name the generator with its parameters: not the same world as plain lunar
    assert set(rows["terrain"]) == {"lunar(rock_coefficient=0.001)"}
    assert set(rows["sensor"]) == {"designed", "gaussian"}
    drawn = make_terrain(exp.params, 0, 1, generator="lunar", rock_coefficient=0.001)
    one = rows[(rows.grid == 1) & (rows.policy == "oracle-exact")]
    assert np.allclose(one["sigma_noise"], drawn.sigma_noise)
    assert np.allclose(one["landing_value"], one["oracle_value"])


def test_a_dem_in_a_local_metre_crs_is_read_and_a_finer_orbital_map_refused(tmp_path):
    from touchdown.dem.geotiff import read_dem
    from touchdown.dem.lunar import LunarParams

    local = tmp_path / "local.tif"
    site = 'LOCAL_CS["site",UNIT["metre",1]]'
    write_tif(local, np.zeros((40, 40)), from_origin(0, 40, 1.0, 1.0), crs=site)
    assert read_dem(local)[1] == 1.0
    with pytest.raises(TouchdownError, match="orbital_gsd_m \\(0.1\\) must be at least pixel_m"):
        LunarParams.from_options({"orbital_gsd_m": 0.1})


def test_terrain_labels_read_back():
    from touchdown.sweep import episode_rows
    from touchdown.terrain import parse_terrain_label, terrain_label

    for options in ({}, {"rock_coefficient": 0.001}, {"hurst": 0.7, "cell_m": 4}):
        label = terrain_label("lunar", options.items())
        assert parse_terrain_label(label) == ("lunar", options)
    for bad in ("lunar(rock=", "lunar(a=1)(b=2)", "lunar(**{'a': 1})", "lunar(1)"):
        with pytest.raises(TouchdownError, match="not a terrain label"):
            parse_terrain_label(bad)
    # the one sweep function labels its rows, as the experiment runner stores them
    params = Params(rows=8, cols=8, z0=8, z_upd=6)
    rows = episode_rows(params, [PolicySpec.parse("mean")], 0, [0], terrain="lunar",
                        terrain_options={"rock_coefficient": 0.003})  # fmt: skip
    assert rows[0]["terrain"] == "lunar(rock_coefficient=0.003)"


def test_lunar_studies_under_other_parameters_are_other_worlds(tmp_path):
    from touchdown.experiments.report import write_report
    from touchdown.experiments.runner import run_experiment
    from touchdown.results import load_results, summarize

    study = {"grids": 2, "k": [15], "terrain": "lunar", "policies": ["mean"]}
    exp = parse_experiment(
        {
            "name": "phys",
            "params": {"rows": 8, "cols": 8, "z0": 8, "z_upd": 6},
            "products": ["h", "studies"],  # not the paper's setup: (h) only when asked for
            "study": [
                {**study, "name": "plain"},
                {**study, "name": "rocky", "terrain_params": {"rock_coefficient": 0.003}},
            ],
        },
        "t",
    )
    run_experiment(exp, tmp_path, workers=1, executor="serial", progress=False)
    rows = load_results(tmp_path)
    assert sorted(set(rows["terrain"])) == ["lunar", "lunar(rock_coefficient=0.003)"]
    table = summarize(rows)  # one group per terrain (σ_noise is each grid's), none dropped
    assert table["terrain"].tolist() == ["lunar", "lunar(rock_coefficient=0.003)"]
    assert "sigma_noise" not in table and table["n"].tolist() == [2, 2]
    rocky = make_terrain(exp.params, 0, 1, generator="lunar", rock_coefficient=0.003)
    mine = rows[(rows["study"] == "rocky") & (rows["grid"] == 1)]
    assert np.allclose(mine["sigma_noise"], rocky.sigma_noise)
    # by σ_noise too, a lunar grid's own σ_noise is not a regime
    assert summarize(rows, by=["terrain", "k", "sigma_noise", "policy"])["n"].tolist() == [2, 2]
    # a shard written before rows carried the parameters is labelled from the manifest
    shard = sorted((tmp_path / "episodes").glob("rocky*.parquet"))[0]
    old = pd.read_parquet(shard)
    old.assign(terrain="lunar").to_parquet(shard, index=False)
    pd.testing.assert_frame_equal(load_results(tmp_path), rows)
    write_report(tmp_path)  # product (h) regenerates each terrain with its own parameters
    physical = pd.read_csv(tmp_path / "tables" / "physical.csv")
    assert sorted(set(physical["terrain"])) == ["lunar", "lunar(rock_coefficient=0.003)"]
    assert physical["grids"].tolist() == [2, 2]
    stats = pd.read_csv(tmp_path / "tables" / "physical_refinement.csv")
    drawn = [make_terrain(exp.params, 0, g, generator="lunar", **options) for g in (0, 1)
             for options in ({}, {"rock_coefficient": 0.003})]  # fmt: skip
    assert stats["terrains"].iloc[0] == 4
    assert stats["std (σ_noise) mean"].iloc[0] == pytest.approx(
        np.mean([t.refinement.std() for t in drawn])
    )


def test_the_gym_environment_lands_on_lunar_terrain():
    from touchdown.env import SiteSelectionEnv

    env = SiteSelectionEnv(generator="lunar", rows=8, cols=8, z0=8, z_upd=6)
    obs, _ = env.reset(seed=3)
    drawn = make_terrain(Params(rows=8, cols=8, z0=8, z_upd=6), 3, 0, generator="lunar")
    assert np.array_equal(env.terrain.truth, drawn.truth)
    assert env.episode_params.sigma_noise == pytest.approx(drawn.sigma_noise)
    assert np.allclose(obs["sigma"], drawn.sigma_noise)
    done = False
    while not done:
        obs, reward, done, _, info = env.step(4)
    assert info["landing_value"] == pytest.approx(drawn.truth[env.params.start_cell])


def test_batched_engine_equals_run_episode_on_lunar_terrain():
    specs = [PolicySpec.parse(p) for p in ("mean", "cvar:explore:alpha=0.25", "oracle-exact")]
    for sensor in ("designed", "gaussian"):
        params = SMALL.with_(k=4.0, sensor=sensor)
        fast = episode_rows(params, specs, 0, range(3), terrain="lunar")
        slow = episode_rows(params, specs, 0, range(3), terrain="lunar", batched=False)
        for a, b in zip(fast, slow, strict=True):
            for key in ("landing_value", "landing_i", "landing_j", "lateral_moves", "sigma_noise"):
                assert a[key] == b[key], (sensor, a["policy"], key)


def test_orbital_view_is_block_means_interpolated_bilinearly():
    from scipy import ndimage

    from touchdown.dem.build import orbital_view

    rng = np.random.default_rng(0)
    for shape, pixel, gsd in [((60, 60), 0.2, 1.0), ((97, 131), 0.3, 1.1), ((50, 40), 0.25, 5.0)]:
        dem = rng.normal(size=shape)
        factor = gsd / pixel
        bins = [np.floor((np.arange(n) + 0.5) / factor).astype(int) for n in shape]
        coarse = np.zeros((bins[0][-1] + 1, bins[1][-1] + 1))
        count = np.zeros_like(coarse)
        np.add.at(coarse, (bins[0][:, None], bins[1][None, :]), dem)
        np.add.at(count, (bins[0][:, None], bins[1][None, :]), 1)
        at = [(np.arange(n) + 0.5) / factor - 0.5 for n in shape]
        cy, cx = np.meshgrid(*at, indexing="ij")
        expected = ndimage.map_coordinates(coarse / count, [cy, cx], order=1, mode="nearest")
        np.testing.assert_allclose(orbital_view(dem, pixel, gsd), expected, atol=1e-12)
    dem = rng.normal(size=(60, 60))
    dem[30, 30] = np.nan
    view = orbital_view(dem, 0.2, 1.0)
    # The no-data block (and what interpolates from it) is no-data; the rest is not.
    assert np.isnan(view[30, 30]) and np.isfinite(view[:20]).all()
    assert 25 <= np.isnan(view).sum() <= 15 * 15
    assert np.array_equal(orbital_view(dem, 0.2, 0.2), dem, equal_nan=True)


def test_large_features_stamped_one_by_one_match_the_grouped_stamp(monkeypatch):
    from touchdown.dem import stamp as stamp_module
    from touchdown.dem.craters import Craters
    from touchdown.dem.degradation import CRATER_REACH

    rng = np.random.default_rng(4)
    centres = rng.random((40, 2)) * 30.0
    diameters = rng.uniform(0.5, 12.0, 40)
    craters = Craters(centres, diameters, np.full(40, 0.2), rng.uniform(0.0, 0.03, 40))
    profile = craters.height

    def run_with(limit, combine):
        monkeypatch.setattr(stamp_module, "_LARGE_HALF", limit)
        layer = np.zeros((150, 150))
        stamp_module.stamp(layer, centres, diameters, 0.2, profile, CRATER_REACH, combine)
        return layer

    for combine in ("add", "max"):
        grouped, single = run_with(10**9, combine), run_with(0, combine)
        assert np.abs(grouped).max() > 0.1
        np.testing.assert_allclose(grouped, single, atol=1e-12)


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ({"slope_deg": np.zeros((2, 3))}, "slope_deg has shape"),
        ({"roughness_m": np.full((3, 3), np.inf)}, "roughness_m contains inf"),
        ({"dem": np.zeros((9, 9))}, "'dem' needs 'dem_pixel_m'"),
        ({"dem": np.zeros((9, 9)), "dem_pixel_m": np.array(-1.0)}, "dem_pixel_m must be > 0"),
        ({"generator": np.array([1, 2])}, "'generator' must be one string"),
    ],
)
def test_terrain_file_with_a_bad_layer_is_refused_in_one_line(tmp_path, capsys, extra, words):
    path = tmp_path / "bad.npz"
    np.savez(path, prior=np.zeros((3, 3)), refinement=np.zeros((3, 3)), **extra)
    with pytest.raises(TouchdownError, match=words):
        load_terrain(path)
    code, _, err = run(capsys, "episode", "--terrain", path, "--policy", "mean", "--z0", 2)
    assert code == 2 and err.count("\n") == 1 and words in err
