"""mcts-belief (model §11), mcts-blackbox under the gaussian sensor, and decode."""

from __future__ import annotations

import numpy as np
import pytest

import touchdown as td
from touchdown.decode import decoded_map
from touchdown.errors import TouchdownError
from touchdown.mcts.policies import MCTSPolicy
from touchdown.mcts.reference import reference_search
from touchdown.mcts.rng import NORMAL_TABLE, normal_at, normal_at_plain
from touchdown.mcts.settings import MCTSSettings
from touchdown.sensors import sensor_for
from touchdown.terrain import Terrain


def sensed_belief(terrain, params, cell, down_to):
    b = td.Belief.initial(terrain, params)
    for z in range(params.z0, down_to - 1, -1):
        sensor_for(params).sense(b, terrain, cell, z)
    return b


def test_counter_normals_compiled_equal_plain_and_are_normal():
    counters = [(it, idx, tag) for it in range(30) for idx in range(30) for tag in (0, 3)]
    draws = [normal_at(99, *c) for c in counters]
    plain = [normal_at_plain(99, *c) for c in counters]
    assert draws == plain
    assert abs(np.mean(draws)) < 0.1 and abs(np.std(draws) - 1) < 0.05
    assert NORMAL_TABLE.var() == pytest.approx(1.0, abs=1e-4)
    assert len(set(draws)) > 1700  # the hash spreads the counters over the table


CASES = [
    (sensor, variant, score)
    for sensor in ("designed", "gaussian")
    for variant in ("belief", "blackbox")
    for score in ("mean", "cvar", "entropic-cell", "entropic-max")
    if not (sensor == "designed" and variant == "blackbox")  # covered by test_mcts.py
]


@pytest.mark.parametrize(("sensor", "variant", "score"), CASES)
def test_compiled_equals_reference(sensor, variant, score):
    p = td.Params(rows=7, cols=6, z0=8, z_upd=6, k=4, sigma_noise=3, sensor=sensor, theta=0.5)
    t = td.make_terrain(p, 3, 1)
    settings = MCTSSettings(iterations=60, rollout_score=score, seed=4)
    for cell, z in (((3, 3), 5), ((0, 5), 3), ((6, 0), 7)):
        b = sensed_belief(t, p, cell, z)
        policy = MCTSPolicy(variant, p, t, settings)
        result = policy.search(b, cell, z)
        action, q, n = reference_search(variant, b, cell, z, p, t, settings, key=policy.last_key)
        assert result.action == action
        assert list(result.visits) == n
        np.testing.assert_allclose(result.q, q, atol=1e-9)


@pytest.mark.parametrize("variant", ["belief", "blackbox"])
@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_compiled_equals_reference_with_a_cone_wider_than_the_reachable_set(sensor, variant):
    """θ = 1.2 (tan θ > 1/√2): a footprint holds cells farther than alt in L1, which a look
    writes but no target search may pick; from the corners the spans are clipped too."""
    p = td.Params(rows=7, cols=6, z0=8, z_upd=6, k=4, sigma_noise=3, sensor=sensor, theta=1.2)
    t = td.make_terrain(p, 2, 4)
    for score in ("mean", "cvar"):
        settings = MCTSSettings(iterations=60, rollout_score=score, seed=9)
        for cell, z in (((0, 0), 5), ((6, 5), 3), ((3, 2), 7)):
            b = sensed_belief(t, p, cell, z)
            policy = MCTSPolicy(variant, p, t, settings)
            result = policy.search(b, cell, z)
            key = policy.last_key
            action, q, n = reference_search(variant, b, cell, z, p, t, settings, key=key)
            assert result.action == action
            assert list(result.visits) == n
            np.testing.assert_allclose(result.q, q, atol=1e-9)


def test_belief_is_deterministic_per_seed_and_seeds_differ():
    p = td.Params(rows=12, cols=12, z0=12, z_upd=10, sigma_noise=5)
    t = td.make_terrain(p, 0, 5)
    b = sensed_belief(t, p, (6, 6), 6)
    runs = [
        MCTSPolicy("belief", p, t, MCTSSettings(iterations=200, seed=s)).search(b, (6, 6), 6)
        for s in (1, 1, 2)
    ]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].visits, runs[1].visits)
    assert not np.array_equal(runs[0].q, runs[2].q)
    one = td.run_episode("mcts-belief:iterations=50:policy-seed=3", t, p)
    two = td.run_episode("mcts-belief:iterations=50:policy-seed=3", t, p)
    assert one.actions == two.actions


def test_belief_never_reads_the_truth():
    """Two terrains with the same prior and different refinements: from the same belief the
    search is identical, so it reads nothing but the belief and the public prior."""
    p = td.Params(rows=10, cols=10, z0=10, z_upd=8)
    t = td.make_terrain(p, 1, 1)
    other = Terrain(prior=t.prior, refinement=-3.0 * t.refinement + 1.0)
    b = sensed_belief(t, p, (5, 5), 5)
    settings = MCTSSettings(iterations=150, seed=7)
    r1 = MCTSPolicy("belief", p, t, settings).search(b, (5, 5), 5)
    r2 = MCTSPolicy("belief", p, other, settings).search(b, (5, 5), 5)
    np.testing.assert_array_equal(r1.q, r2.q)
    np.testing.assert_array_equal(r1.visits, r2.visits)


@pytest.mark.parametrize("score", ["mean", "cvar", "entropic-max"])
def test_certain_belief_equals_blackbox_designed(score):
    """σ = 0 and μ = Y: every drawn world is the truth. With prior = 0 the designed look on
    the drawn world, prior + w·(Ỹ − prior), is bit for bit the blackbox's prior + w·Δ, so the
    two searches coincide exactly: same actions, visits and Q."""
    rng = np.random.default_rng(3)
    refinement = rng.normal(0, 5, size=(9, 9))
    t = Terrain(prior=np.zeros((9, 9)), refinement=refinement)
    p = td.Params(rows=9, cols=9, z0=9, z_upd=8, k=2.0)
    b = td.Belief(mu=t.truth.copy(), sigma=np.zeros((9, 9)))
    settings = MCTSSettings(iterations=300, rollout_score=score, seed=11)
    for cell, z in (((4, 4), 7), ((0, 8), 4)):
        belief = MCTSPolicy("belief", p, t, settings).search(b, cell, z)
        blackbox = MCTSPolicy("blackbox", p, t, settings).search(b, cell, z)
        assert belief.action == blackbox.action
        np.testing.assert_array_equal(belief.visits, blackbox.visits)
        np.testing.assert_array_equal(belief.q, blackbox.q)


def test_certain_belief_equals_blackbox_gaussian():
    """Under the gaussian sensor a certain belief (σ = 0) never moves (K = 0), whatever the
    prior, so mcts-belief on μ = Y is mcts-blackbox."""
    p = td.Params(rows=9, cols=9, z0=9, z_upd=8, k=2.0, sensor="gaussian")
    t = td.make_terrain(p, 4, 4)
    b = td.Belief(mu=t.truth.copy(), sigma=np.zeros((9, 9)))
    settings = MCTSSettings(iterations=300, seed=2)
    belief = MCTSPolicy("belief", p, t, settings).search(b, (4, 4), 6)
    blackbox = MCTSPolicy("blackbox", p, t, settings).search(b, (4, 4), 6)
    assert belief.action == blackbox.action
    np.testing.assert_array_equal(belief.visits, blackbox.visits)
    np.testing.assert_array_equal(belief.q, blackbox.q)


def test_blackbox_gaussian_sees_the_truth_better_than_belief():
    """On average over grids the truth-reading search lands at least as well as the
    deployable one (a loose sanity check of the two worlds)."""
    p = td.Params(rows=12, cols=12, z0=12, z_upd=10, sensor="gaussian", sigma_noise=5)
    gaps = []
    for g in range(12):
        t = td.make_terrain(p, 6, g)
        bb = td.run_episode("mcts-blackbox:iterations=150", t, p).landing_value
        be = td.run_episode("mcts-belief:iterations=150", t, p).landing_value
        gaps.append(bb - be)
    assert np.mean(gaps) > 0


@pytest.mark.parametrize("k", [0.0, 4.0, 15.0])
def test_decode_recovers_y_on_every_seen_cell(k):
    p = td.Params(k=k)
    t = td.make_terrain(p, 0, 2)
    b = td.Belief.initial(t, p)
    for z in range(p.z0, 0, -1):
        sensor_for(p).sense(b, t, (15, 10 + z // 3), z)
    seen = b.sigma < p.sigma_noise
    assert seen.sum() > 100
    decoded = decoded_map(b, t.prior, p.sigma_noise)
    np.testing.assert_allclose(decoded[seen], t.truth[seen], atol=1e-6)
    np.testing.assert_array_equal(decoded[~seen], t.prior[~seen])


def test_decode_beats_mean_and_is_refused_under_gaussian():
    p = td.Params(rows=20, cols=20)
    values = {"decode": [], "mean": []}
    for g in range(20):
        t = td.make_terrain(p, 0, g)
        for name in values:
            values[name].append(td.run_episode(name, t, p).landing_value)
    assert np.mean(values["decode"]) > np.mean(values["mean"])
    with pytest.raises(TouchdownError, match="decode .* only under sensor 'designed'"):
        td.run_episode("decode", t, p.with_(sensor="gaussian"))


def test_policy_seed_is_refused_where_it_does_not_apply_or_is_negative():
    with pytest.raises(TouchdownError, match="policy.seed"):
        td.PolicySpec.parse("mean:policy-seed=3")
    with pytest.raises(TouchdownError, match="policy seed must be >= 0"):
        td.PolicySpec.parse("mcts-belief:policy-seed=-1")


@pytest.mark.parametrize("rollout_score", ["mean", "cvar", "entropic-cell"])
def test_lazy_belief_kernel_equals_the_eager_one_on_the_default_grid(rollout_score, monkeypatch):
    """On the paper-size descent the lazy-tagged sampling search (footprint bounds, bounded
    target search) gives exactly the general kernel's actions, visits and Q."""
    from touchdown.mcts import blackbox, blackbox_local
    from touchdown.mcts import policies as mcts_policies

    params = td.Params()
    terrain = td.make_terrain(params, 0, 3)
    settings = MCTSSettings(rollout_score=rollout_score, seed=5)
    lazy, eager = blackbox_local.search_blackbox_local, blackbox.search_blackbox
    belief = td.Belief.initial(terrain, params)
    cell = params.start_cell
    for z in range(params.z0, 0, -1):
        sensor_for(params).sense(belief, terrain, cell, z)
        if z in (24, 19, 12, 6, 2):
            policy = MCTSPolicy("belief", params, terrain, settings)
            assert policy._lazy_belief(belief.sigma.ravel(), z, *params.shape)
            result = policy.search(belief, cell, z)
            monkeypatch.setattr(
                mcts_policies, "search_blackbox_local", lambda *a: eager(*a[:16], *a[19:26], a[-1])
            )
            forced = MCTSPolicy("belief", params, terrain, settings).search(belief, cell, z)
            monkeypatch.setattr(mcts_policies, "search_blackbox_local", lazy)
            assert forced.action == result.action
            np.testing.assert_array_equal(forced.visits, result.visits)
            np.testing.assert_array_equal(forced.q, result.q)
        cell = (min(cell[0] + 1, params.rows - 1), cell[1])
