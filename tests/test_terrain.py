"""Terrain generation, seeding and the terrain file of model §2."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from touchdown.errors import TouchdownError
from touchdown.params import Params
from touchdown.terrain import Terrain, load_terrain, make_terrain, save_terrain

PARAMS = Params(rows=12, cols=15, sigma_noise=2.0)


def test_same_seed_same_terrain():
    a = make_terrain(PARAMS, 42, grid=3)
    b = make_terrain(PARAMS, 42, grid=3)
    np.testing.assert_array_equal(a.prior, b.prior)
    np.testing.assert_array_equal(a.refinement, b.refinement)


def test_grids_and_seeds_differ():
    a = make_terrain(PARAMS, 42, grid=0)
    assert not np.array_equal(a.prior, make_terrain(PARAMS, 42, grid=1).prior)
    assert not np.array_equal(a.prior, make_terrain(PARAMS, 43, grid=0).prior)


@pytest.mark.parametrize(("seed", "grid"), [(0, 0), (7, 5), (123, 999)])
def test_terrain_follows_the_seeding_rule(seed, grid):
    # model §2 written out: SeedSequence(s, spawn_key=(g,)), prior first, then refinement.
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(grid,)))
    field = ndimage.gaussian_filter(rng.standard_normal(PARAMS.shape), sigma=4.0, mode="reflect")
    prior = -10 + 20 * (field - field.min()) / (field.max() - field.min())
    refinement = rng.normal(0.0, PARAMS.sigma_noise, PARAMS.shape)
    t = make_terrain(PARAMS, seed, grid)
    np.testing.assert_allclose(t.prior, prior, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(t.refinement, refinement)
    np.testing.assert_allclose(t.truth, prior + refinement, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_prior_range_is_exactly_minus_ten_to_ten(seed):
    t = make_terrain(Params(rows=30, cols=30), seed, grid=seed)
    assert t.prior.min() == -10.0
    assert t.prior.max() == 10.0
    assert t.prior.dtype == np.float64 and t.refinement.dtype == np.float64
    assert t.prior.shape == t.refinement.shape == (30, 30)


def test_refinement_scale_is_sigma_noise():
    t = make_terrain(Params(rows=100, cols=100, sigma_noise=3.0), 1)
    assert t.refinement.std() == pytest.approx(3.0, rel=0.03)
    assert abs(t.refinement.mean()) < 0.1


@pytest.mark.parametrize(("start", "sigma_noise"), [(None, None), ((2, 11), 0.5)])
def test_terrain_file_round_trip(tmp_path, start, sigma_noise):
    t = make_terrain(PARAMS, 9)
    t = Terrain(prior=t.prior, refinement=t.refinement, start=start, sigma_noise=sigma_noise)
    path = tmp_path / "t.npz"
    save_terrain(t, path)
    back = load_terrain(path)
    np.testing.assert_array_equal(back.prior, t.prior)
    np.testing.assert_array_equal(back.refinement, t.refinement)
    assert back.start == start
    assert back.sigma_noise == sigma_noise
    assert [p.name for p in tmp_path.iterdir()] == ["t.npz"]  # no temporary left behind


def test_terrain_file_fixes_start_and_sigma_unless_given():
    t = Terrain(prior=np.zeros((5, 6)), refinement=np.zeros((5, 6)), start=(1, 2), sigma_noise=1.5)
    p = t.params_for(Params())
    assert (p.rows, p.cols, p.start_cell, p.sigma_noise) == (5, 6, (1, 2), 1.5)
    p = t.params_for(
        Params(rows=5, cols=6, start=(0, 0), sigma_noise=4.0), frozenset({"start", "sigma_noise"})
    )
    assert (p.start_cell, p.sigma_noise) == ((0, 0), 4.0)


def _write(path, **arrays):
    np.savez(path, **arrays)
    return path


GOOD = np.zeros((4, 5))
BAD_FILES = {
    "missing prior": ({"refinement": GOOD}, "prior"),
    "missing refinement": ({"prior": GOOD}, "refinement"),
    "shapes differ": ({"prior": GOOD, "refinement": np.zeros((5, 4))}, "shape"),
    "nan": ({"prior": np.where(np.eye(4, 5) > 0, np.nan, 0.0), "refinement": GOOD}, "NaN"),
    "inf": ({"prior": GOOD, "refinement": np.where(np.eye(4, 5) > 0, np.inf, 0.0)}, "inf"),
    "-inf": ({"prior": np.full((4, 5), -np.inf), "refinement": GOOD}, "inf"),
    "start outside": ({"prior": GOOD, "refinement": GOOD, "start": np.array([4, 0])}, "start"),
    "start negative": ({"prior": GOOD, "refinement": GOOD, "start": np.array([0, -1])}, "start"),
    "start not two ints": (
        {"prior": GOOD, "refinement": GOOD, "start": np.array([1.5, 2])},
        "start",
    ),
    "one-dimensional": ({"prior": np.zeros(5), "refinement": np.zeros(5)}, "2-D"),
    "sigma nan": ({"prior": GOOD, "refinement": GOOD, "sigma_noise": np.array(np.nan)}, "sigma"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_terrain_file_is_refused_with_one_line(tmp_path, case):
    arrays, word = BAD_FILES[case]
    path = _write(tmp_path / "bad.npz", **arrays)
    with pytest.raises(TouchdownError) as info:
        load_terrain(path)
    message = str(info.value)
    assert "\n" not in message
    assert word in message


@pytest.mark.parametrize("content", [b"", b"this is not a zip file\n", b"PK\x03\x04garbage"])
def test_not_an_npz_is_refused(tmp_path, content):
    path = tmp_path / "bad.npz"
    path.write_bytes(content)
    with pytest.raises(TouchdownError) as info:
        load_terrain(path)
    assert "\n" not in str(info.value)
    assert "npz" in str(info.value)


def test_npy_file_is_not_an_npz(tmp_path):
    path = tmp_path / "array.npz"
    with open(path, "wb") as handle:
        np.save(handle, GOOD)
    with pytest.raises(TouchdownError) as info:
        load_terrain(path)
    assert "\n" not in str(info.value)
    assert "npz" in str(info.value)


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(TouchdownError, match="does not exist"):
        load_terrain(tmp_path / "absent.npz")


def test_pickled_object_array_is_refused(tmp_path):
    path = tmp_path / "obj.npz"
    np.savez(path, prior=np.array([[object()]], dtype=object), refinement=GOOD)
    with pytest.raises(TouchdownError) as info:
        load_terrain(path)
    assert "\n" not in str(info.value)
