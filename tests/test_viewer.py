"""The viewer's pages (issue 21): the data they embed is the episode record, exactly.

Browser tests (tests/browser) check what a browser shows; these check, without a browser,
that the arrays an episode page embeds are the frames of the episode record (the replayed
beliefs, the footprints, the scores), that a page fetches nothing, and that the command and
the results index refuse bad input in one line.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import touchdown as td
from touchdown.cli import main
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import run_experiment
from touchdown.frames import replay_beliefs
from touchdown.grid import footprint_mask, reachable_mask
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.results import load_results
from touchdown.scores import get_score
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain, save_terrain
from touchdown.viewer.encode import decode_frames, decode_masks, encode_frames, encode_masks, unb64
from touchdown.viewer.episode import PolicyRun, episode_payload, policy_frames
from touchdown.viewer.results import study_file_fields

PARAMS = Params(rows=14, cols=12, z0=9, z_upd=6, k=4.0, sigma_noise=3.0)
SPECS = ("mean", "cvar:explore:alpha=0.25", "entropic-max")


@pytest.fixture(scope="module")
def world():
    terrain = make_terrain(PARAMS, seed=5)
    runs = [PolicyRun(PolicySpec.parse(s), run_episode(s, terrain, PARAMS)) for s in SPECS]
    return terrain, runs, episode_payload(terrain, PARAMS, runs)


def page_data(html: str) -> dict:
    match = re.search(r'<script id="td-data" type="application/json">(.*?)</script>', html, re.S)
    assert match is not None
    return json.loads(match.group(1))


def test_encoded_frames_round_trip_and_store_only_changes():
    rng = np.random.default_rng(0)
    frames = [rng.normal(size=(4, 5))]
    for _ in range(5):
        nxt = frames[-1].copy()
        nxt[rng.integers(0, 4), rng.integers(0, 5)] = rng.normal()
        frames.append(nxt)
    frames[3][0, 0] = np.nan
    frames[4][0, 0] = np.nan  # NaN to NaN is no change
    encoded = encode_frames(frames)
    np.testing.assert_array_equal(
        decode_frames(encoded, 20), np.stack(frames).reshape(6, 20).astype(np.float32)
    )
    stack = np.stack(frames).astype(np.float32)
    same = (stack[1:] == stack[:-1]) | (np.isnan(stack[1:]) & np.isnan(stack[:-1]))
    changes = (~same).reshape(5, 20).sum(axis=1)  # what frame t changed: nothing else is stored
    assert np.diff(encoded["ptr"]).tolist() == changes.tolist()
    assert len(unb64(encoded["idx"], "<u4")) == changes.sum() < 2 * 5


def test_embedded_frames_are_the_episode_record(world):
    terrain, runs, payload = world
    cells = PARAMS.rows * PARAMS.cols
    assert payload["altitudes"] == list(range(PARAMS.z0, -1, -1))
    np.testing.assert_array_equal(
        unb64(payload["truth"], "<f4"), terrain.truth.ravel().astype(np.float32)
    )
    for n, (run, part) in enumerate(zip(runs, payload["policies"], strict=True)):
        record = run.record
        beliefs = replay_beliefs(record, terrain, PARAMS)
        mu = policy_frames(payload, n, "mu")
        sigma = policy_frames(payload, n, "sigma")
        rho = policy_frames(payload, n, "rho")
        masks = decode_masks(part["footprint"], terrain.shape)
        assert mu.shape == (PARAMS.z0 + 1, cells)
        seen = PARAMS.with_(alpha=run.spec.alpha) if run.spec.alpha else PARAMS
        for t, belief in enumerate(beliefs):
            z = PARAMS.z0 - t
            np.testing.assert_array_equal(mu[t], belief.mu.ravel().astype(np.float32))
            np.testing.assert_array_equal(sigma[t], belief.sigma.ravel().astype(np.float32))
            reach = reachable_mask(record.path[t], z, terrain.shape)
            score = get_score(run.spec.name)(
                belief.mu, belief.sigma, reach, beta=seen.beta, alpha=seen.alpha
            )
            np.testing.assert_array_equal(rho[t], np.ravel(score).astype(np.float32))
            if t < PARAMS.z0:
                expected = footprint_mask(record.path[t], z, PARAMS.theta, terrain.shape)
                np.testing.assert_array_equal(masks[t], expected)
        assert not masks[-1].any()  # no look at touchdown
        assert part["path"] == [list(c) for c in record.path]
        assert part["targets"][:-1] == [list(c) for c in record.targets]
        assert part["targets"][-1] is None
        assert part["landing_value"] == record.landing_value
        assert part["lateral_moves"] == record.lateral_moves
        assert part["landing_truth"] == float(terrain.truth[record.landing_cell])
        assert sigma[-1][record.landing_cell[0] * PARAMS.cols + record.landing_cell[1]] == 0.0
    # shared, not repeated: the prior and σ_noise every policy starts from; μ as mean's score
    assert len(payload["shared"]) == 4  # prior, σ_noise, cvar's and entropic-max's first ρ
    assert payload["policies"][0]["rho"] == "mu"
    flat, value = td.oracle_exact_target(terrain, PARAMS)
    assert payload["oracle"] == {"cell": [flat // PARAMS.cols, flat % PARAMS.cols], "value": value}


def test_a_scoreless_policy_embeds_no_score():
    terrain = make_terrain(PARAMS, seed=1)
    spec = PolicySpec.parse("oracle-exact")
    payload = episode_payload(
        terrain, PARAMS, [PolicyRun(spec, run_episode(spec, terrain, PARAMS))]
    )
    assert payload["policies"][0]["rho"] is None
    assert payload["policies"][0]["score"] is None


def test_the_page_is_self_contained_and_displays_in_jupyter(tmp_path, world):
    terrain, _, _ = world
    page = td.view(terrain, "mean,cvar:explore:alpha=0.25", params=PARAMS)
    assert "http://" not in page.html and "https://" not in page.html
    assert "<script src" not in page.html and "<link" not in page.html
    data = page_data(page.html)
    assert [p["key"] for p in data["policies"]] == ["mean", "cvar:explore:alpha=0.25"]
    shown = page._repr_html_()
    assert shown.startswith("<iframe srcdoc=") and "&lt;script" in shown
    out = page.save(tmp_path / "v.html")
    assert out.read_text(encoding="utf-8") == page.html
    assert page.nbytes == out.stat().st_size


def test_a_dem_terrain_carries_its_layers():
    params = Params(k=4.0)
    land = make_terrain(params, seed=2, generator="lunar")
    run_params = land.params_for(params)
    spec = PolicySpec.parse("mean")
    payload = episode_payload(
        land, run_params, [PolicyRun(spec, run_episode(spec, land, run_params))]
    )
    layers = payload["layers"]
    assert set(layers) == {"hillshade", "slope_deg", "roughness_m"}
    assert unb64(layers["hillshade"], "u1")[:8].tobytes() == b"\x89PNG\r\n\x1a\n"
    slope = unb64(layers["slope_deg"]["values"], "<f4")
    np.testing.assert_array_equal(slope, land.slope_deg.ravel().astype(np.float32))


def test_cli_view_writes_the_page(tmp_path, capsys):
    terrain_file = tmp_path / "t.npz"
    save_terrain(make_terrain(PARAMS, seed=3), terrain_file)
    out = tmp_path / "v.html"
    code = main(
        ["view", "--terrain", str(terrain_file), "--policies", "mean,entropic-max",
         "--z0", "9", "--z-upd", "6", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    data = page_data(out.read_text(encoding="utf-8"))
    assert data["z0"] == 9 and data["rows"] == 14
    assert "wrote" in capsys.readouterr().out


def test_cli_view_of_a_lunar_dem_shows_its_layers(tmp_path):
    out = tmp_path / "l.html"
    args = ["view", "--generator", "lunar", "--seed", "2", "--k", "4", "--z0", "8"]
    assert main([*args, "--policies", "mean", "--out", str(out)]) == 0
    data = page_data(out.read_text(encoding="utf-8"))
    assert set(data["layers"]) == {"hillshade", "slope_deg", "roughness_m"}
    assert data["terrain"]["generator"] == "lunar" and data["z0"] == 8


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--seed", "1", "--cell-size", "2"], "--cell-size needs a DEM"),
        (["--terrain", "MISSING.npz"], "does not exist"),
        (["--seed", "1", "--policies", "meen"], "unknown policy 'meen'"),
        (["--seed", "1", "--policies", "mean,mean"], "listed twice"),
        ([], "give the terrain"),
        (["--seed", "1", "--terrain", "t.npz"], "one terrain source"),
        (["--seed", "1", "--pair", "mean,cvar"], "--pair is for a results index"),
    ],
)
def test_cli_view_refuses_bad_input_in_one_line(tmp_path, capsys, args, words):
    code = main(["view", *args, "--out", str(tmp_path / "v.html")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and words in err
    assert not (tmp_path / "v.html").exists()


def test_study_file_names():
    assert study_file_fields("study_heuristics__designed__smooth__k15__s0.5") == {
        "study": "heuristics", "sensor": "designed", "terrain": "smooth", "k": 15.0,
        "sigma_noise": 0.5,
    }  # fmt: skip
    lunar = study_file_fields("study_physical-search__gaussian__lunar__k4__lunar")
    assert lunar is not None and lunar["sigma_noise"] is None and lunar["k"] == 4.0
    assert study_file_fields("primary") is None


def _tiny_run(out: Path) -> Path:
    study = {"name": "s", "seed": 4, "grids": 6, "block": 3, "k": [4], "sigma_noise": [2.0],
             "policies": ["mean", "cvar:explore:alpha=0.25", "oracle-exact"]}  # fmt: skip
    data = {"name": "tiny", "params": {"rows": 12, "cols": 12, "z0": 8, "z_upd": 6},
            "study": [study]}  # fmt: skip
    run_experiment(parse_experiment(data, "tiny"), out, executor="serial", progress=False)
    return out


def test_results_index_lists_the_largest_differences_and_writes_their_pages(tmp_path):
    results = _tiny_run(tmp_path / "run")
    (results / "tables").mkdir()
    (results / "tables" / "primary.csv").write_text("label,policy,mean\nMean,mean,1.5\n")
    index = tmp_path / "index.html"
    page = td.view_results(results, index=index, pair=("cvar:explore:alpha=0.25", "mean"), top=2)
    page.save(index)
    data = page_data(page.html)
    rows = load_results(results)
    a = rows[rows.policy == "cvar:explore:alpha=0.25"].set_index("grid")["landing_value"]
    b = rows[rows.policy == "mean"].set_index("grid")["landing_value"]
    sizes = (a - b).abs().sort_values(ascending=False, kind="stable")
    (entry,) = data["diffs"]
    assert entry["pair"] == ["cvar:explore:alpha=0.25", "mean"]
    assert [r["grid"] for r in entry["rows"]] == list(sizes.index[:6])
    for r in entry["rows"]:
        assert r["diff"] == pytest.approx(a[r["grid"]] - b[r["grid"]], abs=0)
    written = [r for r in entry["rows"] if r["href"]]
    assert len(written) == 2
    for r in written:
        assert r["check"] == "re-run lands as the stored rows"
        episode = page_data((tmp_path / r["href"]).read_text(encoding="utf-8"))
        values = [p["landing_value"] for p in episode["policies"]]
        assert values == pytest.approx([r["v_a"], r["v_b"]], abs=1e-12)
    assert data["tables"][0]["name"] == "primary"
    assert data["tables"][0]["rows"] == [["Mean", "mean", 1.5]]


def test_results_index_without_episode_rows_says_so(tmp_path):
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "gap.csv").write_text("k,sigma_noise,x\n15,5,0.1\n")
    page = td.view_results(tmp_path, index=tmp_path / "i.html")
    data = page_data(page.html)
    assert data["diffs"] == []
    assert "holds no episode rows" in data["notes"][0]


def test_cli_results_index_refuses_bad_input(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nowhere"), "--out", str(tmp_path / "i.html")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["view", str(tmp_path), "--out", str(tmp_path / "i.html")]) == 2
    assert "holds no tables" in capsys.readouterr().err
    assert main(["view", str(tmp_path), "--seed", "1", "--out", str(tmp_path / "i.html")]) == 2
    assert "not a results index" in capsys.readouterr().err


def test_masks_round_trip_as_runs_along_rows():
    rng = np.random.default_rng(3)
    masks = [rng.random((5, 7)) < 0.4 for _ in range(4)] + [np.zeros((5, 7), dtype=bool)]
    encoded = encode_masks(masks)
    np.testing.assert_array_equal(decode_masks(encoded, (5, 7)), np.stack(masks))
    runs = sum(
        int(np.sum(np.diff(np.pad(m, ((0, 0), (1, 0))).astype(int), axis=1) == 1)) for m in masks
    )
    assert encoded["ptr"][-1] == runs  # one triple per run of true cells, nothing else
    disc = footprint_mask((2, 3), 5, PARAMS.theta, (5, 7))
    assert encode_masks([disc])["ptr"] == [0, int(disc.any(axis=1).sum())]  # a disc: one run a row


def test_without_a_browser_the_reason_is_one_line(monkeypatch):
    import sys

    from touchdown.viewer import browser

    monkeypatch.setattr(browser, "find_chromium", lambda: None)
    monkeypatch.setitem(sys.modules, "playwright.sync_api", None)  # import fails
    assert browser.missing() == "playwright is not installed (pip install 'touchdown[browser]')"
    monkeypatch.delitem(sys.modules, "playwright.sync_api")
    pytest.importorskip("playwright.sync_api")
    assert "no chromium" in browser.missing()
    with pytest.raises(td.TouchdownError, match="no chromium"):
        with browser.chromium():
            pass
