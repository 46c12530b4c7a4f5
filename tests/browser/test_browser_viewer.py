"""The viewer's pages in a real browser: load, slider, keys, hover, policies in step, the
results index's filters, and frames that differ on screen (issue 21)."""

from __future__ import annotations

import io
import json
import re

import numpy as np
import pytest
from PIL import Image

from touchdown import view, view_results
from touchdown.experiments.config import parse_experiment
from touchdown.experiments.runner import run_experiment
from touchdown.frames import replay_beliefs
from touchdown.grid import footprint_mask, reachable_mask
from touchdown.params import Params
from touchdown.scores import get_score
from touchdown.terrain import make_terrain
from touchdown.viewer.browser import chromium, missing, open_page, wait_for

# Selected with ``-m browser`` (``make test-browser``); they skip, with one line saying why,
# where Playwright or Chromium is missing. No conftest.py here: the suite imports its own
# ``conftest`` by name, which a second one would shadow.
pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser():
    reason = missing()
    if reason is not None:
        pytest.skip(f"no browser: {reason}")
    with chromium() as running:
        yield running


PARAMS = Params(rows=20, cols=20, z0=14, z_upd=10, k=4.0, sigma_noise=4.0)
POLICIES = "mean,cvar:explore:alpha=0.25"


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    terrain = make_terrain(PARAMS, seed=11)
    page = view(terrain, POLICIES, params=PARAMS)
    path = tmp_path_factory.mktemp("view") / "v.html"
    page.save(path)
    match = re.search(r'<script id="td-data" type="application/json">(.*?)</script>', page.html)
    assert match is not None
    return path, terrain, json.loads(match.group(1))


@pytest.fixture()
def opened(browser, episode):
    page, problems, _ = open_page(browser, episode[0])
    yield page, problems
    page.close()


def test_page_loads_with_no_console_error(opened):
    page, problems = opened
    assert page.evaluate("window.viewer.frame()") == 0
    assert page.inner_text("#altitude").startswith(f"z = {PARAMS.z0} of {PARAMS.z0}")
    assert problems == []


def test_slider_and_keys_move_the_frame_and_the_altitude(opened):
    page, problems = opened
    page.locator("#frame").fill("5")
    assert page.evaluate("window.viewer.frame()") == 5
    assert page.inner_text("#altitude").startswith(f"z = {PARAMS.z0 - 5} of {PARAMS.z0}")
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    assert page.evaluate("window.viewer.frame()") == 7
    assert page.locator("#frame").input_value() == "7"
    page.keyboard.press("ArrowLeft")
    assert page.inner_text("#altitude").startswith(f"z = {PARAMS.z0 - 6} of")
    page.keyboard.press("End")
    assert page.inner_text("#altitude") == f"z = 0 of {PARAMS.z0} (touchdown)"
    assert page.is_visible("#summary")
    page.keyboard.press("Space")  # play from the end starts over
    wait_for(page, "window.viewer.frame() >= 2", timeout=5)
    page.keyboard.press("Space")
    assert not page.evaluate("window.viewer.playing()")
    assert problems == []


def _hover(page, policy: int, kind: str, cell: tuple[int, int]) -> None:
    box = page.locator(f'canvas[data-kind="{kind}"][data-policy="{policy}"]').bounding_box()
    scale = page.evaluate("window.viewer.scale")
    page.mouse.move(box["x"] + (cell[1] + 0.5) * scale, box["y"] + (cell[0] + 0.5) * scale)


def test_hover_shows_the_cells_values_of_the_episode_record(opened, episode):
    page, problems = opened
    _, terrain, data = episode
    from touchdown import PolicySpec, run_episode

    t = 9
    page.locator("#frame").fill(str(t))
    for n, key in enumerate(POLICIES.split(",")):
        spec = PolicySpec.parse(key)
        record = run_episode(spec, terrain, PARAMS)
        belief = replay_beliefs(record, terrain, PARAMS)[t]
        cell = record.path[t]  # the lander's own cell: inside the footprint, refined
        _hover(page, n, "sigma", cell)
        row = page.locator(f'#hover tr[data-policy="{n}"]')
        assert page.inner_text("#hover-cell") == f"({cell[0]}, {cell[1]})"
        assert float(row.locator(".mu").inner_text()) == pytest.approx(belief.mu[cell], abs=5e-4)
        assert float(row.locator(".sigma").inner_text()) == pytest.approx(
            belief.sigma[cell], abs=5e-4
        )
        seen = PARAMS.with_(alpha=spec.alpha) if spec.alpha else PARAMS
        rho = get_score(spec.name)(
            belief.mu, belief.sigma, reachable_mask(cell, PARAMS.z0 - t, terrain.shape),
            beta=seen.beta, alpha=seen.alpha,
        )  # fmt: skip
        assert float(row.locator(".rho").inner_text()) == pytest.approx(rho[cell], abs=5e-4)
        assert row.locator(".look").inner_text() == "yes"  # its own cell is in its look
        look = footprint_mask(cell, PARAMS.z0 - t, PARAMS.theta, terrain.shape)
        away = tuple(int(x) for x in np.argwhere(~look)[0])
        _hover(page, n, "mu", away)
        assert row.locator(".look").inner_text() == "no"
        _hover(page, n, "sigma", cell)
        assert page.inner_text("#hover-y") == "hidden"
    page.check("#reveal")
    _hover(page, 0, "truth", (3, 4))
    assert float(page.inner_text("#hover-y")) == pytest.approx(terrain.truth[3, 4], abs=5e-4)
    assert page.inner_text("#hover-cell") == "(3, 4)"
    assert problems == []


def test_two_policies_stay_in_step(opened, episode):
    page, problems = opened
    _, _, data = episode
    for t in (0, 6, PARAMS.z0 - 1):
        page.locator("#frame").fill(str(t))
        for n, part in enumerate(data["policies"]):
            status = page.inner_text(f"#status-{n}")
            cell = part["path"][t]
            assert f"at ({cell[0]}, {cell[1]}) · decision {t + 1} of {PARAMS.z0}" in status
            assert f"action {part['actions'][t]}" in status
    page.keyboard.press("End")
    for n, part in enumerate(data["policies"]):
        status = page.inner_text(f"#status-{n}")
        assert status.startswith(f"touchdown at ({part['landing_cell'][0]}, ")
        assert f"= {part['landing_value']:.3f}" in status
    assert problems == []


def _png(page, selector: str) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator(selector).screenshot())).convert("RGB"))


def test_screenshots_at_two_altitudes_differ(opened):
    page, problems = opened
    high = _png(page, "#policies")
    page.locator("#frame").fill(str(PARAMS.z0 - 2))
    low = _png(page, "#policies")
    page.locator("#frame").fill("0")
    again = _png(page, "#policies")
    assert high.shape == low.shape
    differ = np.any(high != low, axis=2).mean()
    assert differ > 0.02  # the footprint, the belief and the path changed on screen
    np.testing.assert_array_equal(high, again)  # and the same frame draws the same pixels
    assert problems == []


@pytest.fixture(scope="module")
def index(tmp_path_factory):
    root = tmp_path_factory.mktemp("results")
    run = root / "run"
    study = {"name": "s", "seed": 2, "grids": 4, "block": 2, "k": [4], "sigma_noise": [2.0],
             "policies": ["mean", "cvar:explore:alpha=0.25"]}  # fmt: skip
    data = {"name": "tiny", "params": {"rows": 10, "cols": 10, "z0": 6, "z_upd": 5},
            "study": [study]}  # fmt: skip
    run_experiment(parse_experiment(data, "tiny"), run, executor="serial", progress=False)
    tables = run / "tables"
    tables.mkdir()
    (tables / "primary.csv").write_text("label,policy,mean\nMean,mean,1.5\nCVaR,cvar,1.2\n")
    for study_name, rows in (("alpha", 3), ("beta", 2)):
        lines = ["label,policy,mean"] + [f"Mean,mean,{r}" for r in range(rows)]
        path = tables / f"study_{study_name}__designed__smooth__k4__s2.csv"
        path.write_text("\n".join(lines) + "\n")
    out = root / "index.html"
    view_results(run, index=out, top=1).save(out)
    return out


def test_results_index_filters_and_opens_an_episode(browser, index):
    page, problems, _ = open_page(browser, index)

    def shown():
        return {t["name"]: t for t in page.evaluate("window.resultsIndex.shown()")}

    assert shown()["every study and regime"]["shown"] == 5
    assert shown()["primary"]["shown"] == 2
    page.select_option("#filter-study", "alpha")
    assert shown()["every study and regime"]["shown"] == 3
    assert not shown()["primary"]["visible"]  # it has no study column: it says nothing of it
    assert page.locator('section.table[data-table="every study and regime"] tbody tr').count() == 3
    page.select_option("#filter-study", "")
    page.select_option("#filter-policy", "cvar")
    assert shown()["primary"]["shown"] == 1
    page.select_option("#filter-policy", "")
    page.fill("#filter-text", "cvar")
    assert shown()["primary"]["shown"] == 1 and shown()["every study and regime"]["shown"] == 0
    page.fill("#filter-text", "")
    header = page.locator('section.table[data-table="every study and regime"] th', has_text="mean")
    header.click()
    header.click()  # descending
    first = page.locator('section.table[data-table="every study and regime"] tbody tr td').nth(7)
    assert first.inner_text() == "2"
    link = page.locator("#diffs a").first
    with page.expect_navigation():
        link.click()
    wait_for(page, "window.viewerReady === true")
    assert page.evaluate("window.viewer.data.policies.length") == 2
    assert problems == []
    page.close()
