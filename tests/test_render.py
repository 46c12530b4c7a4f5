"""Episode pictures (touchdown.render) and the ``touchdown show`` command."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from touchdown import Params, make_terrain, run_episode, save_terrain
from touchdown import render as render_module
from touchdown.cli import main
from touchdown.errors import TouchdownError
from touchdown.render import (
    episode_frames,
    key_altitudes,
    replay_beliefs,
    save_episode_picture,
)

PARAMS = Params(rows=12, cols=12, z0=6, z_upd=5, k=2.0, sigma_noise=3.0)


@pytest.fixture(scope="module")
def episode():
    terrain = make_terrain(PARAMS, seed=3)
    return run_episode("cvar:explore", terrain, PARAMS), terrain


def test_replayed_beliefs_are_what_the_policy_saw(episode):
    _, terrain = episode
    seen = []

    class Recorder:
        last_target = None

        def act(self, belief, cell, z):
            seen.append((belief.mu.copy(), belief.sigma.copy()))
            return z % 5

    record = run_episode(Recorder(), terrain, PARAMS)
    beliefs = replay_beliefs(record, terrain, PARAMS)
    assert len(beliefs) == PARAMS.z0 + 1
    for (mu, sigma), belief in zip(seen, beliefs, strict=False):
        np.testing.assert_array_equal(belief.mu, mu)
        np.testing.assert_array_equal(belief.sigma, sigma)
    assert beliefs[-1].sigma[record.landing_cell] == 0.0


def test_key_altitudes():
    assert key_altitudes(Params()) == [30, 20, 10, 1]
    assert key_altitudes(PARAMS) == [6, 5, 3, 1]
    assert key_altitudes(Params(z0=1, z_upd=5)) == [1]


def test_png_and_gif(tmp_path, episode):
    record, terrain = episode
    png = save_episode_picture(record, terrain, PARAMS, tmp_path / "ep.png")
    with Image.open(png) as image:
        assert image.format == "PNG" and image.size[0] > 800
    gif = save_episode_picture(record, terrain, PARAMS, tmp_path / "ep.gif")
    with Image.open(gif) as image:
        assert image.format == "GIF"
        assert image.n_frames == PARAMS.z0 + 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.gif", "ep.png"]


def test_frames_change_and_reveal(episode):
    record, terrain = episode
    frames = episode_frames(record, terrain, PARAMS)
    assert len(frames) == PARAMS.z0 + 1
    assert len({f.shape for f in frames}) == 1
    assert not np.array_equal(frames[0], frames[1])
    # the right third is the hidden-truth panel until touchdown, then the true map
    third, top = frames[0].shape[1] * 2 // 3, frames[0].shape[0] // 6  # below the titles
    assert np.array_equal(frames[0][top:, third:], frames[1][top:, third:])
    assert frames[-1][top:, third:].std() > frames[-2][top:, third:].std()


def test_bad_names_and_failures_leave_no_file(tmp_path, episode, monkeypatch):
    record, terrain = episode
    with pytest.raises(TouchdownError, match="unknown picture type"):
        save_episode_picture(record, terrain, PARAMS, tmp_path / "ep.jpg")
    with pytest.raises(TouchdownError, match="does not exist"):
        save_episode_picture(record, terrain, PARAMS, tmp_path / "missing" / "ep.png")

    def broken(*args, **kwargs):
        raise RuntimeError("drawing failed")

    monkeypatch.setattr(render_module, "summary_figure", broken)
    with pytest.raises(RuntimeError):
        save_episode_picture(record, terrain, PARAMS, tmp_path / "ep.png")
    assert list(tmp_path.iterdir()) == []


def test_cli_show(tmp_path, capsys, episode):
    _, terrain = episode
    land = tmp_path / "t.npz"
    save_terrain(terrain, land)
    out = tmp_path / "ep.png"
    args = ["show", "--terrain", str(land), "--policy", "mean", "--z0", "6", "--z-upd", "5"]
    assert main([*args, "--out", str(out)]) == 0
    assert out.is_file()
    assert "wrote" in capsys.readouterr().out
    out.unlink()
    for bad in ("ep.bmp", "ep"):
        assert main([*args, "--out", str(tmp_path / bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "unknown picture type" in err[0]
    assert main([*args, "--policy", "nope", "--out", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.npz"]
