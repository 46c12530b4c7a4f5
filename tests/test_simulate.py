"""The episode runner of model §1 and §3: decisions, altitude, costs, landing value."""

from __future__ import annotations

import numpy as np
import pytest

from touchdown.errors import TouchdownError
from touchdown.grid import ACTIONS, NONE, UP, move
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.sensing import Belief, sigma_after
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain

PARAMS = Params(rows=11, cols=13, z0=12, z_upd=8, sigma_noise=2.0)


class Recorder:
    """A policy that plays a fixed or random action sequence and records what it was shown."""

    def __init__(self, params, actions=None, seed=0):
        self.params = params
        self.actions = actions
        self.rng = np.random.default_rng(seed)
        self.seen: list[tuple[tuple[int, int], int, float]] = []
        self.last_target = None

    def act(self, belief, cell, z):
        self.seen.append((cell, z, float(belief.sigma[cell])))
        if self.actions is None:
            return int(self.rng.integers(0, 5))
        return self.actions[len(self.seen) - 1]


@pytest.mark.parametrize("seed", range(4))
def test_path_altitude_and_landing_value(seed):
    terrain = make_terrain(PARAMS, seed)
    agent = Recorder(PARAMS, seed=seed)
    record = run_episode(agent, terrain, PARAMS)
    z0 = PARAMS.z0
    assert len(record.path) == z0 + 1
    assert len(record.actions) == len(record.step_seconds) == len(record.targets) == z0
    assert record.path[0] == PARAMS.start_cell
    assert record.path[-1] == record.landing_cell
    for prev, a, nxt in zip(record.path[:-1], record.actions, record.path[1:], strict=True):
        assert nxt == move(prev, a, PARAMS.shape)
    # One decision per altitude z0, z0−1, …, 1, each after sensing at that altitude.
    assert [z for _, z, _ in agent.seen] == list(range(z0, 0, -1))
    assert [c for c, _, _ in agent.seen] == list(record.path[:-1])
    for _, z, sigma_here in agent.seen:
        assert sigma_here <= sigma_after(z, PARAMS) + 1e-12
    lateral = sum(a != NONE for a in record.actions)
    assert record.lateral_moves == lateral
    y = terrain.prior + terrain.refinement
    assert record.landing_value == pytest.approx(
        y[record.landing_cell] - PARAMS.c_move * lateral, abs=1e-12
    )
    assert all(s >= 0 for s in record.step_seconds)


def test_saturated_moves_still_cost_c_move():
    params = PARAMS.with_(start=(1, 6), c_move=0.25)
    terrain = make_terrain(params, 0)
    record = run_episode(Recorder(params, actions=[UP] * params.z0), terrain, params)
    assert record.landing_cell == (0, 6)
    assert record.lateral_moves == params.z0
    assert record.landing_value == pytest.approx(terrain.truth[0, 6] - 0.25 * params.z0)


def test_holding_costs_nothing():
    terrain = make_terrain(PARAMS, 1)
    record = run_episode(Recorder(PARAMS, actions=[NONE] * PARAMS.z0), terrain, PARAMS)
    assert record.landing_cell == PARAMS.start_cell
    assert record.lateral_moves == 0
    assert record.landing_value == terrain.truth[PARAMS.start_cell]


def test_touchdown_reveals_the_landed_cell():
    terrain = make_terrain(PARAMS, 2)
    belief = Belief.initial(terrain, PARAMS)
    record = run_episode("mean", terrain, PARAMS, belief=belief)
    assert belief.sigma[record.landing_cell] == 0.0
    assert belief.mu[record.landing_cell] == pytest.approx(terrain.truth[record.landing_cell])


@pytest.mark.parametrize("spec", ["mean", "entropic-max:explore", "cvar:alpha=0.25"])
def test_same_seed_same_episode(spec):
    a = run_episode(spec, make_terrain(PARAMS, 5, grid=2), PARAMS)
    b = run_episode(PolicySpec.parse(spec), make_terrain(PARAMS, 5, grid=2), PARAMS)
    assert a.actions == b.actions and a.path == b.path
    assert a.landing_value == b.landing_value
    assert a.policy == PolicySpec.parse(spec).key


def test_json_record_fields():
    record = run_episode("mean", make_terrain(PARAMS, 0), PARAMS)
    out = record.to_json()
    assert out["actions"] == [ACTIONS[a] for a in record.actions]
    assert len(out["path"]) == PARAMS.z0 + 1
    assert out["landing_cell"] == list(record.landing_cell)


def test_illegal_action_is_refused():
    terrain = make_terrain(PARAMS, 0)
    for bad in (7, -1, 2.5, "up"):
        with pytest.raises(TouchdownError, match="illegal action"):
            run_episode(Recorder(PARAMS, actions=[bad] * PARAMS.z0), terrain, PARAMS)


class _Aims:
    """Holds still and names ``target`` as its target."""

    def __init__(self, target):
        self.last_target = target

    def act(self, belief, cell, z):
        return 4


def test_a_policy_target_is_a_flat_index_or_a_cell():
    terrain = make_terrain(PARAMS, 0)
    cols = PARAMS.cols
    flat = run_episode(_Aims(2 * cols + 3), terrain, PARAMS)
    pair = run_episode(_Aims((2, 3)), terrain, PARAMS)
    assert flat.targets == pair.targets == ((2, 3),) * PARAMS.z0
    assert run_episode(_Aims(np.array(2 * cols + 3)), terrain, PARAMS).targets == flat.targets
    assert run_episode(_Aims(np.array([2, 3])), terrain, PARAMS).targets == flat.targets
    for bad in ((2, 3, 4), (PARAMS.rows, 0), PARAMS.rows * cols, "corner", 2.0, True, (True, 1)):
        with pytest.raises(TouchdownError, match="set last_target to"):
            run_episode(_Aims(bad), terrain, PARAMS)


def test_shape_mismatch_is_refused():
    terrain = make_terrain(PARAMS, 0)
    with pytest.raises(TouchdownError, match=r"terrain shape \(\d+, \d+\) does not match params"):
        run_episode("mean", terrain, PARAMS.with_(rows=12))


def test_params_read_back_from_their_json_record():
    import json

    params = Params(rows=7, cols=9, start=(2, 3), sensor="gaussian", k=4.0)
    record = json.loads(json.dumps(params.to_dict()))  # start becomes a list
    assert Params.from_dict(record) == params
    assert Params.from_dict({"rows": 7}) == Params(rows=7)  # the rest at their defaults
    with pytest.raises(TypeError, match="unexpected keyword argument 'nope'"):
        Params.from_dict({"nope": 1})
