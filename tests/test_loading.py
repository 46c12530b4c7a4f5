"""Import cost and kernel loading (issue 9 item 4): heavy modules load on first use, and
compiled kernels load when a policy is built, never inside a timed decision.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from touchdown import Params, build_policy, make_terrain, run_episode

HEAVY = (
    "numba",
    "scipy",
    "pandas",
    "matplotlib",
    "touchdown.mcts.frozen",
    "touchdown.mcts.blackbox",
    "touchdown.sweep",
)


def _run(code: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out)


def test_import_touchdown_loads_no_heavy_module_and_lists_every_policy():
    got = _run(
        "import json, sys, touchdown\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "print(json.dumps({'heavy': heavy, 'names': touchdown.policy_names(),"
        " 'after': [m for m in ('numba', 'scipy') if m in sys.modules]}))"
    )
    assert got["heavy"] == []
    for name in ("mean", "cvar", "oracle-exact", "mcts-mean", "mcts-oracle", "mcts-blackbox"):
        assert name in got["names"]
    assert got["after"] == []  # listing the names imports nothing heavy either


def test_building_an_mcts_policy_loads_its_kernels_before_the_first_decision():
    got = _run(
        "import json\n"
        "from touchdown import Params, make_terrain, build_policy\n"
        "from touchdown.mcts import blackbox, blackbox_local, frozen\n"
        "p = Params(rows=6, cols=6, z0=4, z_upd=3)\n"
        "before = [len(frozen.search_frozen.signatures),"
        " len(blackbox_local.search_blackbox_local.signatures)]\n"
        "build_policy('mcts-oracle', p, make_terrain(p, 0))\n"
        "mid = len(frozen.search_frozen.signatures)\n"
        "build_policy('mcts-blackbox', p, make_terrain(p, 0))\n"
        "after = [len(blackbox_local.search_blackbox_local.signatures),"
        " len(blackbox.search_blackbox.signatures)]\n"
        "print(json.dumps({'before': before, 'mid': mid, 'after': after}))"
    )
    assert got["before"] == [0, 0]
    assert got["mid"] == 1
    assert got["after"] == [1, 1]


@pytest.mark.parametrize("policy", ["mcts-oracle", "mean"])
def test_load_seconds_reported_beside_the_decisions(policy):
    params = Params(rows=8, cols=8, z0=5, z_upd=4)
    terrain = make_terrain(params, 3)
    record = run_episode(policy, terrain, params)
    assert record.load_seconds > 0.0  # building the policy was timed
    assert len(record.step_seconds) == params.z0
    assert record.to_json()["load_seconds"] == record.load_seconds
    # a policy object the caller built has no load in this episode
    ready = run_episode(build_policy(policy, params, terrain), terrain, params)
    assert ready.load_seconds == 0.0
    assert ready.actions == record.actions
