"""Stored reference episodes replayed exactly (a regression contract).

``data/reference_episodes.json`` was written by ``data/make_reference_episodes.py``, which
checks every episode against a plain-loop simulator of model §1–§6 before storing it. A
change here means the model, a planner or the terrain generator changed behaviour.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from touchdown.params import Params
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain

DATA = json.loads((Path(__file__).parent / "data" / "reference_episodes.json").read_text())
PARAMS = Params(**DATA["params"])


def test_reference_set_is_not_trivial():
    episodes = DATA["episodes"]
    assert len(episodes) >= 12
    assert len({e["grid"] for e in episodes}) >= 3
    assert len({e["policy"] for e in episodes}) >= 4
    assert len({tuple(e["actions"]) for e in episodes}) >= 8


@pytest.mark.parametrize(
    "episode", DATA["episodes"], ids=lambda e: f"grid{e['grid']}-{e['policy']}"
)
def test_reference_episode_replays_exactly(episode):
    terrain = make_terrain(PARAMS, DATA["seed"], episode["grid"])
    checksum = [
        float(terrain.prior.sum()),
        float(terrain.refinement.sum()),
        float(terrain.prior[0, 0]),
        float(terrain.refinement[0, 0]),
    ]
    assert checksum == pytest.approx(episode["terrain_checksum"], rel=1e-12, abs=1e-12)
    record = run_episode(episode["policy"], terrain, PARAMS)
    assert record.action_names == episode["actions"]
    assert [list(c) for c in record.path] == episode["path"]
    assert list(record.landing_cell) == episode["landing_cell"]
    assert record.lateral_moves == episode["lateral_moves"]
    assert record.landing_value == pytest.approx(episode["landing_value"], rel=0, abs=1e-12)
