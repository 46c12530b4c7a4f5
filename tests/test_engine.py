"""The batched engine (compiled) against run_episode (the readable reference), bit for bit."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from touchdown import kernels
from touchdown.calibration import CoverageTally
from touchdown.engine import batch_spec, oracle_values, run_batch
from touchdown.grid import step_toward_table
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.policies import HEURISTIC_POLICIES, PolicySpec
from touchdown.scores import register_score
from touchdown.simulate import run_episode
from touchdown.sweep import episode_rows
from touchdown.terrain import Terrain, make_terrain

POLICIES = (
    *HEURISTIC_POLICIES,
    "entropic-mean",
    "entropic-mean:explore",
    "entropic-min",
    "entropic-min:explore",
    "evar:explore:alpha=0.3",
    "mean:explore:lambda-explore=0.5",
    "decode",
    "oracle-exact",
)


def assert_engine_is_run_episode(spec_text, params, terrains):
    spec = PolicySpec.parse(spec_text)
    plan = batch_spec(spec, params)
    if spec.name == "decode" and params.sensor != "designed":
        assert plan is None  # refused by the policy: run_episode says why
        return
    assert plan is not None, spec_text
    result = run_batch(plan, terrains)
    tallied = run_batch(plan, terrains, calibration=True)
    assert result.tally is None
    for g, terrain in enumerate(terrains):
        tally = CoverageTally(terrain, params)
        record = run_episode(spec, terrain, params, observe=tally)
        where = (spec_text, params.sensor, params.k, params.sigma_noise, params.shape, g)
        for run in (result, tallied):
            assert tuple(int(v) for v in run.landing_cell[g]) == record.landing_cell, where
            assert run.landing_value[g] == record.landing_value, where  # bit-identical
            assert run.lateral_moves[g] == record.lateral_moves, where
        # the calibration tallies of every look, oracle-exact's (which ignores them) too
        assert tallied.tally is not None
        assert list(tallied.tally[g]) == [*tally.looked, *tally.covered], where


@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
@pytest.mark.parametrize("k, sigma_noise", [(0.0, 0.5), (4.0, 5.0), (15.0, 5.0), (15.0, 0.5)])
def test_engine_equals_run_episode_on_smooth_grids(sensor, k, sigma_noise):
    params = Params(rows=14, cols=11, z0=12, z_upd=9, k=k, sigma_noise=sigma_noise, sensor=sensor)
    terrains = [make_terrain(params, 7, g) for g in range(6)]
    for text in POLICIES:
        assert_engine_is_run_episode(text, params, terrains)


@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_engine_equals_run_episode_with_ties_edges_and_free_moves(sensor):
    # integer-valued terrains (many exact ties), starts on edges and corners, c_move = 0,
    # grids smaller than the reach, a single row and a single cell
    rng = np.random.default_rng(4)
    cases = [((9, 9), (0, 0)), ((7, 12), (6, 11)), ((10, 5), (0, 3)), ((1, 8), (0, 4)),
             ((1, 1), (0, 0)), ((5, 13), (2, 0))]  # fmt: skip
    for (shape, start), c_move in itertools.product(cases, (0.0, 0.01)):
        params = Params(
            rows=shape[0], cols=shape[1], z0=10, z_upd=7, k=4.0, sigma_noise=2.0,
            start=start, c_move=c_move, sensor=sensor,
        )  # fmt: skip
        terrains = [
            Terrain(
                prior=rng.integers(-2, 3, shape).astype(float),
                refinement=rng.integers(-1, 2, shape).astype(float),
                seed=3,
                grid=g,
            )
            for g in range(4)
        ]
        for text in POLICIES:
            assert_engine_is_run_episode(text, params, terrains)


def test_engine_equals_run_episode_on_the_default_regime():
    params = Params()  # 30 x 30, z0 = 30, k = 15, sigma_noise = 5
    terrains = [make_terrain(params, 0, g) for g in range(8)]
    for text in HEURISTIC_POLICIES:
        assert_engine_is_run_episode(text, params, terrains)


def test_oracle_values_are_oracle_exact():
    params = Params(rows=12, cols=9, z0=7, start=(11, 0))
    terrains = [make_terrain(params, 1, g) for g in range(10)]
    expected = [oracle_exact_target(t, params)[1] for t in terrains]
    assert list(oracle_values(terrains, params)) == expected


@pytest.mark.parametrize("calibration", [False, True])
@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_batched_sweep_rows_equal_the_run_episode_rows(sensor, calibration):
    params = Params(rows=10, cols=10, z0=8, z_upd=6, sensor=sensor)
    names = ("mean:explore", "mcts-mean:iterations=20", "cvar", "oracle-exact")
    specs = [PolicySpec.parse(p) for p in names]
    fast = episode_rows(params, specs, 5, range(3, 7), calibration=calibration)
    slow = episode_rows(params, specs, 5, range(3, 7), calibration=calibration, batched=False)
    # the calibration tallies count something, and are the same counts either way
    assert not calibration or sum(r[f"cover_n_{b}"] for r in fast for b in range(4)) > 0
    timing = ("step_ms_mean", "step_ms_median", "step_ms")  # wall times
    assert [r["policy"] for r in fast] == [r["policy"] for r in slow]
    for a, b in zip(fast, slow, strict=True):
        assert {k: v for k, v in a.items() if k not in timing} == {
            k: v for k, v in b.items() if k not in timing
        }
        assert set(a) == set(b)


def test_custom_and_search_policies_are_left_to_run_episode():
    params = Params(rows=6, cols=6, z0=4)
    assert batch_spec(PolicySpec.parse("mcts-mean"), params) is None

    @register_score("engine-test-score")
    def shifted(mu, sigma, reachable, *, beta, alpha):
        return mu + 1.0

    try:
        assert batch_spec(PolicySpec.parse("engine-test-score"), params) is None
    finally:
        from touchdown.scores import SCORES

        del SCORES["engine-test-score"]


def test_pairwise_sum_is_numpy_sum():
    rng = np.random.default_rng(0)
    for n in [*range(0, 300), 1000, 1023, 4097, 8193, 20000]:
        x = rng.standard_normal(n + 3) * 10.0
        assert kernels.pairwise_sum(x, 3, n) == x[3:].sum(), n


def test_compiled_step_toward_is_the_table():
    for shape in [(1, 1), (1, 5), (4, 6), (5, 5)]:
        rows, cols = shape
        for cell in itertools.product(range(rows), range(cols)):
            table = step_toward_table(cell, shape)
            for target in itertools.product(range(rows), range(cols)):
                got = kernels.step_toward(cell[0] * cols + cell[1], target[0] * cols + target[1],
                                          rows, cols)  # fmt: skip
                assert got == table[target]
