"""The UCT baselines of model §6: compiled search against the plain reference, and invariants."""

from __future__ import annotations

import numpy as np
import pytest

from touchdown import (
    Belief,
    Params,
    Terrain,
    TouchdownError,
    kernels,
    make_terrain,
    run_episode,
    sense,
)
from touchdown.grid import ACTIONS
from touchdown.mcts import MCTSPolicy, MCTSSettings
from touchdown.mcts.reference import reference_search
from touchdown.planners import oracle_exact_target
from touchdown.policies import PolicySpec, build_policy

SMALL = Params(rows=7, cols=7, z0=6, z_upd=5, k=2.0, sigma_noise=3.0)
VARIANTS = ("mean", "cvar", "entropic-max", "oracle", "blackbox")
ROLLOUT_SCORES = (
    "mean",
    "cvar",
    "evar",
    "entropic-cell",
    "entropic-max",
    "entropic-mean",
    "entropic-min",
)
CASES = [(v, "mean") for v in VARIANTS[:-1]] + [("blackbox", s) for s in ROLLOUT_SCORES]


def _decision_belief(terrain, params, cell, z):
    belief = Belief.initial(terrain, params)
    sense(belief, terrain, cell, z, params)
    return belief


def _assert_search_is_reference(policy, belief, cell, z, params, terrain, settings):
    """The compiled search's root action, visits and Q equal the plain reference's."""
    compiled = policy.search(belief, cell, z)
    action, q, visits = reference_search(policy.variant, belief, cell, z, params, terrain, settings)
    assert compiled.action == action
    assert list(compiled.visits) == visits
    np.testing.assert_allclose(compiled.q, q, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("variant", "rollout_score"), CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_search_matches_reference(variant, rollout_score, seed):
    terrain = make_terrain(SMALL, 11, seed)
    settings = MCTSSettings(iterations=250, rollout_score=rollout_score)
    policy = MCTSPolicy(variant, SMALL, terrain, settings)
    # a corner (saturated holds), an edge and the centre, at informative and blind altitudes
    for cell, z in (((0, 0), 6), ((3, 3), 6), ((6, 2), 4), ((1, 5), 2), ((3, 0), 1)):
        belief = _decision_belief(terrain, SMALL, cell, z)
        _assert_search_is_reference(policy, belief, cell, z, SMALL, terrain, settings)


@pytest.mark.parametrize("variant", VARIANTS)
def test_actions_are_legal_and_deterministic(variant):
    params = Params(rows=12, cols=12, z0=10, z_upd=8)
    terrain = make_terrain(params, 3, 0)
    belief = _decision_belief(terrain, params, (5, 6), 7)
    first = MCTSPolicy(variant, params, terrain, MCTSSettings(iterations=300))
    second = MCTSPolicy(variant, params, terrain, MCTSSettings(iterations=300))
    a1 = first.act(belief, (5, 6), 7)
    q1 = first.last_result.q.copy()
    assert 0 <= a1 < len(ACTIONS)
    assert first.last_target is None
    assert first.act(belief, (5, 6), 7) == a1 == second.act(belief, (5, 6), 7)
    np.testing.assert_array_equal(second.last_result.q, q1)
    assert int(first.last_result.visits.sum()) == 300


def test_search_leaves_the_belief_untouched():
    terrain = make_terrain(SMALL, 2, 0)
    belief = _decision_belief(terrain, SMALL, (3, 3), 4)
    before = belief.copy()
    MCTSPolicy("blackbox", SMALL, terrain).act(belief, (3, 3), 4)
    np.testing.assert_array_equal(belief.mu, before.mu)
    np.testing.assert_array_equal(belief.sigma, before.sigma)


def _oracle_gaps(params, iterations, seeds, base_seed):
    gaps = []
    for g in seeds:
        terrain = make_terrain(params, base_seed, g)
        record = run_episode(f"mcts-oracle:iterations={iterations}", terrain, params)
        gaps.append(oracle_exact_target(terrain, params)[1] - record.landing_value)
    return np.array(gaps)


def test_mcts_oracle_never_beats_oracle_exact():
    params = Params(rows=9, cols=9, z0=8, z_upd=6)
    for iterations in (10, 700):
        assert np.all(_oracle_gaps(params, iterations, range(20), 100) >= -1e-12)


def test_mcts_oracle_reaches_oracle_exact_on_a_small_grid():
    params = Params(rows=3, cols=3, z0=2, prior_smoothing=1.0)
    gaps = _oracle_gaps(params, 100_000, range(30), 7)
    np.testing.assert_allclose(gaps, 0.0, atol=1e-12)


def test_more_iterations_do_not_widen_the_oracle_gap():
    # Measured, not monotone in general: UCT picks the highest *mean* Q with c = 3 on values
    # of range ~20, so between ~100 and ~700 iterations the mean gap can rise (see the report).
    # From 10 to the paper's 700 and on to 20,000 it does not.
    params = Params(rows=7, cols=7, z0=6, z_upd=6)
    few = _oracle_gaps(params, 10, range(20), 100)
    paper = _oracle_gaps(params, 700, range(20), 100)
    many = _oracle_gaps(params, 20_000, range(20), 100)
    assert np.all(many >= -1e-12)
    assert paper.mean() <= few.mean()
    assert many.mean() <= paper.mean() + 1e-12
    assert many.mean() < few.mean()  # the search does converge toward the oracle


def test_blackbox_with_zero_refinement_is_oracle_on_the_prior():
    params = Params(rows=9, cols=9, z0=8, z_upd=6, k=4.0)
    base = make_terrain(params, 5, 0)
    terrain = Terrain(prior=base.prior, refinement=np.zeros_like(base.prior))
    settings = MCTSSettings(iterations=400)
    oracle = MCTSPolicy("oracle", params, terrain, settings)
    blackbox = MCTSPolicy("blackbox", params, terrain, settings)
    for cell, z in (((4, 4), 8), ((0, 3), 5), ((8, 8), 2)):
        belief = _decision_belief(terrain, params, cell, z)
        a, b = oracle.search(belief, cell, z), blackbox.search(belief, cell, z)
        assert a.action == b.action
        np.testing.assert_array_equal(a.visits, b.visits)
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    assert run_episode("mcts-blackbox", terrain, params).actions == (
        run_episode("mcts-oracle", terrain, params).actions
    )


def test_specs_configure_the_search():
    terrain = make_terrain(SMALL, 1, 0)
    policy = build_policy("mcts-cvar:alpha=0.25:iterations=50:exploration-constant=1.5",
                          SMALL, terrain)  # fmt: skip
    assert isinstance(policy, MCTSPolicy)
    assert policy.params.alpha == 0.25
    assert policy.settings == MCTSSettings(iterations=50, exploration_constant=1.5)
    assert build_policy("mcts-blackbox:score=cvar", SMALL, terrain).settings.rollout_score == (
        "cvar"
    )
    assert MCTSSettings() == MCTSSettings(iterations=700, exploration_constant=3.0)


def test_blackbox_refuses_an_uncompiled_score(monkeypatch):
    from touchdown import scores

    monkeypatch.setitem(scores.SCORES, "custom", scores.SCORES["mean"])
    terrain = make_terrain(SMALL, 1, 0)
    with pytest.raises(TouchdownError, match="cannot roll out on score 'custom'"):
        build_policy(PolicySpec("mcts-blackbox", score="custom"), SMALL, terrain)
    with pytest.raises(TouchdownError):
        MCTSSettings(iterations=0)


@pytest.mark.parametrize("rollout_score", ["mean", "cvar", "entropic-cell"])
def test_blackbox_matches_reference_on_a_belief_sensed_below_the_decision(rollout_score):
    # σ0 below σ_new of the simulated altitudes: the lazy belief of the cell-local kernel does
    # not apply to σ (cvar, entropic-cell fall back to the eager kernel; mean ignores σ)
    terrain = make_terrain(SMALL, 11, 4)
    settings = MCTSSettings(iterations=250, rollout_score=rollout_score)
    policy = MCTSPolicy("blackbox", SMALL, terrain, settings)
    belief = _decision_belief(terrain, SMALL, (3, 3), 1)
    sense(belief, terrain, (2, 4), 2, SMALL)
    for cell, z in (((3, 3), 6), ((2, 4), 5), ((5, 5), 3)):
        lazy = policy._lazy_belief(belief.sigma.ravel(), z, *SMALL.shape)
        assert lazy == (rollout_score == "mean")
        _assert_search_is_reference(policy, belief, cell, z, SMALL, terrain, settings)


@pytest.mark.parametrize("rollout_score", ["mean", "cvar", "evar", "entropic-cell"])
def test_lazy_blackbox_kernel_equals_the_eager_one_on_the_default_grid(rollout_score, monkeypatch):
    # the paper-size descent, where the lazy kernel's shortcuts (rollout memo above z_upd,
    # cached footprint bests, bounded target search) all fire; the eager kernel senses and
    # restores the belief cell by cell
    from touchdown.mcts import blackbox, blackbox_local
    from touchdown.mcts import policies as mcts_policies

    params = Params()
    terrain = make_terrain(params, 0, 3)
    policy = MCTSPolicy("blackbox", params, terrain, MCTSSettings(rollout_score=rollout_score))
    lazy, eager = blackbox_local.search_blackbox_local, blackbox.search_blackbox
    belief = Belief.initial(terrain, params)
    cell = params.start_cell
    for z in range(params.z0, 0, -1):
        sense(belief, terrain, cell, z, params)
        if z in (30, 24, 21, 17, 12, 6, 3):
            assert policy._lazy_belief(belief.sigma.ravel(), z, *params.shape)
            result = policy.search(belief, cell, z)
            # the same call forced onto the eager kernel (it takes spans but no offsets or cache)
            monkeypatch.setattr(
                mcts_policies, "search_blackbox_local", lambda *a: eager(*a[:16], *a[19:26], a[-1])
            )
            forced = policy.search(belief, cell, z)
            monkeypatch.setattr(mcts_policies, "search_blackbox_local", lazy)
            assert forced.action == result.action
            np.testing.assert_array_equal(forced.visits, result.visits)
            np.testing.assert_array_equal(forced.q, result.q)
        cell = (min(cell[0] + 1, params.rows - 1), cell[1])  # any descent path


@pytest.mark.parametrize("variant", ["mean", "oracle", "blackbox"])
def test_hashed_memos_match_reference_on_a_grid_larger_than_the_search(variant):
    # few iterations on a 16 x 13 grid: the memos are open-addressing tables sized to the
    # search (not dense (z + 1)·rows·cols arrays), and the results are the reference's
    from touchdown.mcts import memo

    params = Params(rows=16, cols=13, z0=9, z_upd=7, k=4.0)
    assert memo.table_size(31 * 10, 10 * 16 * 13) < 10 * 16 * 13  # hashed, not dense
    terrain = make_terrain(params, 5, 0)
    settings = MCTSSettings(iterations=30)
    policy = MCTSPolicy(variant, params, terrain, settings)
    for cell, z in (((8, 6), 9), ((0, 12), 7), ((15, 0), 3)):
        belief = _decision_belief(terrain, params, cell, z)
        _assert_search_is_reference(policy, belief, cell, z, params, terrain, settings)


def test_lazy_root_order_is_the_stable_sort():
    # the heap of _root_scores popped by _nth_best gives argsort(−score, stable) exactly:
    # integer scores (many ties, ties by index), −inf and NaN cells, reads in any order
    from touchdown.mcts import world

    rng = np.random.default_rng(11)
    for trial in range(200):
        n = int(rng.integers(1, 400))
        mu = rng.integers(-4, 5, n).astype(float) if trial % 2 else rng.normal(0, 3, n)
        mu[rng.random(n) < 0.05] = -np.inf
        if trial % 5 == 0:
            mu[rng.random(n) < 0.1] = np.nan  # NaN scores last, by index, as numpy sorts
        sigma = np.full(n, 2.0)
        score, heap, order, state = world.root_scores(kernels.KIND_MEAN, mu, sigma, 0.0, 0.25)
        expected = np.argsort(-score, kind="mergesort")
        reads = rng.permutation(n)[: int(rng.integers(1, n + 1))]
        for k in reads:
            assert world.nth_best(score, heap, order, state, int(k)) == expected[k], trial
        assert state[0] == max(reads) + 1  # the heap was popped only as far as was read


@pytest.mark.parametrize("kind", ["mean", "cvar", "entropic-cell"])
def test_rise_bound_covers_every_cells_rise(kind):
    # _rise_bounds against the per-cell maximum of score − root score over the altitudes at
    # and above alt, on sensed (non-pristine) beliefs, true and drawn worlds
    from touchdown import kernels
    from touchdown.mcts import blackbox_local

    rng = np.random.default_rng(12)
    code = kernels.SCORE_KINDS[kind]
    coef = kernels.linear_coefficient(kind, 0.8)
    for trial in range(40):
        n, z = int(rng.integers(1, 60)), int(rng.integers(2, 25))
        prior, refinement = rng.normal(0, 3, n), rng.normal(0, 5, n)
        weight = np.sort(rng.random(z + 1))[::-1].copy()
        weight[rng.random(z + 1) < 0.2] = 0.0
        sigma_new = 5.0 * (1.0 - weight)
        skip = weight == 0.0
        seen = rng.random(n) < (0.5 if trial % 2 else 0.0)  # even trials: the pristine prior
        mu0 = np.where(seen, prior + 0.3 * refinement, prior)
        sigma0 = np.where(seen, rng.uniform(1, 5, n), 5.0)
        root = np.array(
            [
                kernels.cell_score(code, m, s, coef, 0.25, 0.0)
                for m, s in zip(mu0, sigma0, strict=True)
            ]
        )
        for sampled in (False, True):
            rise = blackbox_local._rise_bounds(
                code, mu0, sigma0, prior, refinement, root, weight, sigma_new, skip, z, sampled,
                coef, 0.25,
            )  # fmt: skip
            delta = mu0 + sigma0 * blackbox_local.NORMAL_MAX - prior if sampled else refinement
            exact = 0.0
            for a in range(z - 1, 0, -1):
                if not skip[a]:
                    m = prior + weight[a] * delta
                    score = np.array(
                        [kernels.cell_score(code, v, sigma_new[a], coef, 0.25, 0.0) for v in m]
                    )
                    exact = max(exact, float(np.max(score - root)))
                assert rise[a] >= exact, (trial, sampled, a)
                if not seen.any():  # on the prior the two maxima are the per-cell one
                    assert rise[a] <= exact + 1e-6 * (1.0 + np.abs(delta).max() + 10.0), trial


def test_bounded_rollout_target_is_the_plain_scan():
    # the row-bounded target search of search_frozen against the plain diamond scan, with
    # integer scores (many ties), −inf and NaN cells, λ = 0 and λ > 0

    rng = np.random.default_rng(8)
    for trial in range(300):
        rows, cols = int(rng.integers(1, 25)), int(rng.integers(1, 25))
        score = rng.integers(-3, 4, rows * cols).astype(float)
        if trial % 3 == 0:
            score = rng.normal(0, 2, rows * cols)
        score[rng.random(rows * cols) < 0.05] = -np.inf
        if trial % 7 == 0:
            score[rng.random(rows * cols) < 0.05] = np.nan
        root = int(rng.integers(0, rows * cols))
        z = int(rng.integers(1, 30))
        lam = float(rng.choice([0.0, 0.01, 0.5]))
        row_max = kernels.row_bounds(score, root, z, rows, cols)
        for _ in range(5):
            # a state reachable from the root: within L1 z − alt of it
            alt = int(rng.integers(1, z + 1))
            ri, rj = divmod(root, cols)
            budget = z - alt
            di = int(rng.integers(-budget, budget + 1))
            dj = int(rng.integers(-(budget - abs(di)), budget - abs(di) + 1))
            cell = min(max(ri + di, 0), rows - 1) * cols + min(max(rj + dj, 0), cols - 1)
            expected = kernels.frozen_target(score, cell, alt, rows, cols, lam)
            got = kernels.bounded_target(score, row_max, cell, alt, rows, cols, lam)
            assert got == expected, (trial, rows, cols, root, z, cell, alt, lam)


@pytest.mark.parametrize("variant", ["mean", "entropic-max", "oracle"])
def test_frozen_search_with_row_bounds_matches_reference(variant):
    params = Params(rows=21, cols=18, z0=14, z_upd=10, k=4.0)
    terrain = make_terrain(params, 9, 1)
    settings = MCTSSettings(iterations=60)
    policy = MCTSPolicy(variant, params, terrain, settings)
    for cell, z in (((10, 9), 14), ((0, 17), 12), ((20, 3), 9)):
        belief = _decision_belief(terrain, params, cell, z)
        _assert_search_is_reference(policy, belief, cell, z, params, terrain, settings)
