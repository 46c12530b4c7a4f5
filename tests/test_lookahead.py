"""``lookahead`` (model §12): compiled == plain twin, brute force, ties, seeds, refusals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import touchdown as td
from test_cli import run
from touchdown.deployable.lookahead import LookaheadPolicy
from touchdown.deployable.lookahead_reference import ReferenceLookahead
from touchdown.deployable.predictive import gauss_hermite, look_law
from touchdown.deployable.settings import LookaheadSettings
from touchdown.errors import TouchdownError
from touchdown.grid import NONE, move
from touchdown.sensors import sensor_for


def noisy_belief(terrain, seed=0):
    rng = np.random.default_rng(seed)
    return td.Belief(
        mu=terrain.prior + rng.normal(0, 1, terrain.shape),
        sigma=rng.uniform(0.5, 3.0, terrain.shape),
    )


def decide(policy, belief, cell, z):
    """The policy's action and Q, and the common random numbers it drew for them."""
    state = policy._rng.bit_generator.state
    xi_tree, xi_kg = policy.draws(z)
    policy._rng.bit_generator.state = state
    action = policy.act(belief, cell, z)
    return action, policy.last_q, xi_tree, xi_kg


@pytest.mark.parametrize("sensor", ["gaussian", "designed"])
@pytest.mark.parametrize("objective", ["entropic", "mean"])
@pytest.mark.parametrize("theta", [0.5, 0.9])  # at 0.9 a footprint leaves the L1 ball R(s, z)
def test_compiled_equals_reference(sensor, objective, theta):
    p = td.Params(rows=5, cols=6, z0=6, z_upd=6, k=2, sigma_noise=3, theta=theta, sensor=sensor)
    t = td.make_terrain(p, seed=3, grid=1)
    b = noisy_belief(t)
    for depth in (1, 2, 3, 5):
        for cell, z in (((2, 3), 1), ((2, 3), 3), ((0, 0), 4), ((4, 5), 6)):
            settings = LookaheadSettings(
                depth=depth, z_lookahead=5, samples=3, nodes=4, objective=objective
            )
            policy = LookaheadPolicy(p, settings)
            ref = ReferenceLookahead(
                p, policy.law, (policy._gh_x, policy._gh_w), objective == "entropic"
            )
            action, q, xi_tree, xi_kg = decide(policy, b, cell, z)
            ref_action, ref_q = ref.search(
                b.mu, b.sigma**2, cell, z, policy.horizon(z), xi_tree, xi_kg
            )
            assert action == ref_action
            np.testing.assert_allclose(q, ref_q, atol=1e-9)


def test_horizon_is_depth_at_and_below_z_lookahead_else_one():
    policy = LookaheadPolicy(
        td.Params(sensor="gaussian"), LookaheadSettings(depth=3, z_lookahead=4)
    )
    assert [policy.horizon(z) for z in (1, 4, 5, 30)] == [3, 3, 1, 1]


def brute_value(mu, var, s, z, p, rng, n=200_000):
    """E-utility CE of standing at s at altitude z ≥ 1 before its look, playing the exact
    optimum after it, when every later look refines nothing (z_upd = z): Monte Carlo of the
    look's outcome o ~ N(μ, σ² + s²) on every footprint cell and the Kalman update.
    """
    law = look_law(p)
    s2 = law.variance[z]
    fp_rows, fp_cols, inside = td.grid.footprint_window(s, z, p.theta, (p.rows, p.cols))
    cells = [
        (i, j)
        for a, i in enumerate(range(fp_rows.start, fp_rows.stop))
        for b, j in enumerate(range(fp_cols.start, fp_cols.stop))
        if inside[a, b]
    ]
    best = np.full(n, -np.inf)
    post = {}
    for c in cells:
        y = mu[c] + math.sqrt(var[c]) * rng.standard_normal(n)
        o = y + math.sqrt(s2) * rng.standard_normal(n)
        gain = var[c] / (var[c] + s2)
        post[c] = (mu[c] + gain * (o - mu[c]), var[c] * (1 - gain))
    for i in range(p.rows):
        for j in range(p.cols):
            d = abs(i - s[0]) + abs(j - s[1])
            if d > z:
                continue
            m, v = post.get((i, j), (np.full(n, mu[i, j]), var[i, j]))
            best = np.maximum(best, m - 0.5 * p.beta * v - p.c_move * d)
    return -np.log(np.mean(np.exp(-p.beta * best))) / p.beta


@pytest.mark.parametrize("theta", [0.3, 0.9])  # one refined cell (quadrature), five (samples)
def test_q_equals_brute_force_monte_carlo(theta):
    """At z = 2 with every later look informative only at z = 1 (z_upd = 2), Q(a) is −c(a)
    plus the CE over the z = 1 look of the best landing: the exact Bayesian value.
    """
    p = td.Params(rows=4, cols=4, z0=2, z_upd=2, k=0, sigma_noise=3, theta=theta, sensor="gaussian")
    t = td.make_terrain(p, seed=2, grid=0)
    b = noisy_belief(t, seed=5)
    policy = LookaheadPolicy(p, LookaheadSettings(depth=2, z_lookahead=2, samples=20_000))
    action = policy.act(b, (1, 2), 2)
    rng = np.random.default_rng(0)
    for a in range(5):
        nxt = move((1, 2), a, (4, 4))
        expect = brute_value(b.mu, b.sigma**2, nxt, 1, p, rng) - (0.0 if a == NONE else p.c_move)
        assert policy.last_q[a] == pytest.approx(expect, abs=0.02)
    assert policy.last_q[action] == max(policy.last_q)


@pytest.mark.parametrize("theta", [0.3, 0.9])
def test_designed_q_is_the_designed_updates_own_law_on_a_fresh_belief(theta):
    """Under ``designed``, from the initial belief, Q(a) is the exact value over worlds drawn
    from the terrain's law: the look at z = 1 sets μ' = prior + w(1)·Δ, Δ ~ N(0, σ_noise²), on
    its footprint (the law of model §12 takes its move's sd as σ − σ' = w(1)·σ_noise; the
    preposterior √(σ² − σ'²) of a posterior would be 1.7 times wider here and fail).
    """
    p = td.Params(rows=4, cols=4, z0=2, z_upd=2, k=0, sigma_noise=3, theta=theta)
    t = td.make_terrain(p, seed=2, grid=0)
    b = td.Belief(mu=t.prior.copy(), sigma=np.full(t.shape, p.sigma_noise))
    # 40 quadrature nodes: the kink of the max costs 10 nodes 0.04 here
    settings = LookaheadSettings(depth=2, z_lookahead=2, samples=20_000, nodes=40)
    policy = LookaheadPolicy(p, settings)
    policy.act(b, (1, 2), 2)
    w1 = td.belief.schedule(1, p.z_upd, p.k)
    sigma1 = td.belief.sigma_after(1, p)
    rng = np.random.default_rng(0)
    n = 200_000
    for a in range(5):
        s = move((1, 2), a, (4, 4))
        rs, cs, inside = td.grid.footprint_window(s, 1, p.theta, (p.rows, p.cols))
        seen = {(i, j) for i in range(rs.start, rs.stop) for j in range(cs.start, cs.stop)
                if inside[i - rs.start, j - cs.start]}  # fmt: skip
        best = np.full(n, -np.inf)
        for i in range(p.rows):
            for j in range(p.cols):
                d = abs(i - s[0]) + abs(j - s[1])
                if d > 1:
                    continue
                if (i, j) in seen:
                    m = t.prior[i, j] + w1 * p.sigma_noise * rng.standard_normal(n)
                    value = m - 0.5 * p.beta * sigma1**2
                else:
                    value = np.full(n, t.prior[i, j] - 0.5 * p.beta * p.sigma_noise**2)
                best = np.maximum(best, value - p.c_move * d)
        ce = -np.log(np.mean(np.exp(-p.beta * best))) / p.beta
        assert policy.last_q[a] == pytest.approx(ce - (0.0 if a == NONE else p.c_move), abs=0.02)


def test_designed_law_moves_each_look_by_its_marginal_sd():
    """Over worlds drawn from the default terrain, a cell seen at z = 3 and then at z = 1
    moves by (w(1) − w(3))·Δ under the designed update: its sd is the law's σ − σ'.
    """
    p = td.Params(rows=3, cols=3, z0=4, z_upd=4, k=0, sigma_noise=2)
    law = look_law(p)
    sensor = sensor_for(p)
    moves = []
    for g in range(3000):
        t = td.make_terrain(p, seed=7, grid=g)
        b = td.Belief(mu=t.prior.copy(), sigma=np.full(t.shape, p.sigma_noise))
        sensor.sense(b, t, (1, 1), 3)
        before, var = b.mu[1, 1], b.sigma[1, 1] ** 2
        sensor.sense(b, t, (1, 1), 1)
        moves.append(b.mu[1, 1] - before)
    a = float(law.innovation_sd(var, law.posterior_var(var, 1)))
    assert a == pytest.approx(p.sigma_noise * 0.5, abs=1e-12)  # w(1) − w(3) = 0.75 − 0.25
    assert np.std(moves) == pytest.approx(a, rel=0.05)


def test_last_decision_lands_on_best_ce_and_none_wins_ties():
    p = td.Params(rows=3, cols=3, z0=1, z_upd=1, sensor="gaussian")
    flat = td.Belief(mu=np.zeros((3, 3)), sigma=np.ones((3, 3)))
    policy = LookaheadPolicy(p)
    assert policy.act(flat, (1, 1), 1) == NONE  # every landing alike: none, no move cost
    b = td.Belief(mu=np.zeros((3, 3)), sigma=np.full((3, 3), 2.0))
    b.mu[1, 2], b.sigma[1, 2] = 1.0, 3.0  # right: best mean, worst CE (1 − 0.25·9 < −1)
    b.mu[0, 1], b.sigma[0, 1] = 0.5, 1.0  # up: best CE (0.5 − 0.25 = 0.25)
    assert LookaheadPolicy(p).act(b, (1, 1), 1) == 0
    mean = LookaheadPolicy(p, LookaheadSettings(objective="mean"))
    assert mean.act(b, (1, 1), 1) == 3


def test_same_seed_same_actions_and_the_truth_is_never_read():
    p = td.Params(rows=12, cols=12, z0=12, z_upd=9, k=4, sigma_noise=4, sensor="gaussian")
    t = td.make_terrain(p, seed=1, grid=4)
    spec = "lookahead:depth=3:z-lookahead=4:samples=8:policy-seed=3"
    first = td.run_episode(spec, t, p)
    assert td.run_episode(spec, t, p).actions == first.actions
    # the builder gets a world whose truth differs; on the same beliefs it acts the same
    other = td.Terrain(prior=t.prior, refinement=-t.refinement, seed=t.seed, grid=t.grid)
    a = td.build_policy(spec, p, t)
    b = td.build_policy(spec, p, other)
    belief = td.Belief.initial(t, p)
    for z in range(p.z0, 0, -1):
        sensor_for(p).sense(belief, t, (6, 6), z)
        assert a.act(belief, (6, 6), z) == b.act(belief, (6, 6), z)
    seeds = {td.run_episode(f"lookahead:samples=2:policy-seed={s}", t, p).actions for s in range(6)}
    assert len(seeds) > 1  # the draws come from the policy's own stream


def test_refused_under_a_sensor_without_predictive_law(lawless_sensor):
    p = td.Params(rows=5, cols=5, z0=4, z_upd=3, sensor=lawless_sensor)
    t = td.make_terrain(p, seed=0, grid=0)
    with pytest.raises(TouchdownError, match="predictive law"):
        td.build_policy("lookahead", p, t)


def test_settings_are_validated_and_named():
    with pytest.raises(TouchdownError, match="depth must be >= 1"):
        td.PolicySpec.parse("lookahead:depth=0")
    with pytest.raises(TouchdownError, match="unknown objective"):
        td.PolicySpec.parse("lookahead:objective=median")
    with pytest.raises(TouchdownError, match="does not apply"):
        td.PolicySpec.parse("mean:depth=2")
    spec = td.PolicySpec.parse("lookahead:depth=2:z-lookahead=3:samples=8:objective=mean")
    assert td.PolicySpec.parse(spec.key) == spec
    with pytest.raises(TouchdownError, match="listed twice"):
        td.compare(["lookahead", "lookahead:depth=4"], grids=1)


def test_gauss_hermite_weights_integrate_normal_moments():
    x, w = gauss_hermite(10)
    assert w.sum() == pytest.approx(1.0)
    assert float(w @ x**2) == pytest.approx(1.0)
    assert float(w @ x**4) == pytest.approx(3.0)


def test_cli_episode_and_gym_agent(tmp_path, capsys):
    path = tmp_path / "t.npz"
    small = ("--rows", 10, "--cols", 10, "--z0", 10, "--z-upd", 8)
    assert run(capsys, "terrain", "--seed", 2, "--out", path, *small)[0] == 0
    code, out, err = run(
        capsys, "episode", "--terrain", path, "--json", "--sensor", "gaussian",
        "--policy", "lookahead:samples=8", "--z0", 10, "--z-upd", 8,
    )  # fmt: skip
    assert code == 0, err
    record = json.loads(out)
    assert record["policy"] == "lookahead:samples=8" and len(record["actions"]) == 10
    import gymnasium as gym

    from touchdown.env import PolicyAgent

    env = gym.make(
        "touchdown/SiteSelection-v0", rows=10, cols=10, z0=10, z_upd=8, sensor="gaussian"
    )
    agent = PolicyAgent("lookahead:samples=8", env)
    obs, _ = env.reset(seed=2)
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(agent.act(obs))
        done = terminated or truncated


def test_anticipate_scores_cells_by_the_exact_last_looks_and_keeps_them_current():
    from touchdown.deployable.anticipate import AnticipatePolicy, single_cell_looks
    from touchdown.deployable.lookahead import two_look_values

    assert single_cell_looks(td.Params()) == 2  # r(2) = 0.83 < 1 ≤ r(3) at θ = π/8
    p = td.Params(rows=9, cols=9, z0=9, z_upd=7, k=4, sigma_noise=4, sensor="gaussian")
    t = td.make_terrain(p, seed=4, grid=2)
    policy = AnticipatePolicy(p, LookaheadSettings(z_lookahead=3, samples=4))
    ref = ReferenceLookahead(p, policy.law, (policy._gh_x, policy._gh_w))
    belief = td.Belief.initial(t, p)
    cell = p.start_cell
    for z in range(p.z0, 3, -1):
        sensor_for(p).sense(belief, t, cell, z)
        action = policy.act(belief, cell, z)
        mu, var = belief.mu.ravel(), np.square(belief.sigma).ravel()
        # the cached J equals J computed afresh on the whole current belief ...
        fresh = two_look_values(
            mu, var, np.arange(81), 2, 9, 9, policy._off_ptr, policy._off_di, policy._off_dj,
            policy.law.code, policy.law.variance, policy.law.sigma_new, p.c_move, p.beta, True,
            policy._gh_x, policy._gh_w, policy._xi_tree, policy._xi_kg,
        )  # fmt: skip
        np.testing.assert_allclose(policy._value, fresh, atol=1e-12)
        # ... and the plain recursion's W(b, c, 2, 2)
        for c in ((0, 0), (4, 4), (8, 3)):
            w = ref.w(belief.mu, belief.sigma**2, c, 2, 2, policy._xi_tree, policy._xi_kg)
            assert fresh[c[0] * 9 + c[1]] == pytest.approx(w, abs=1e-9)
        # the step goes toward the best J net of travel among cells reachable by z = 2
        ii, jj = np.divmod(np.arange(81), 9)
        dist = np.abs(ii - cell[0]) + np.abs(jj - cell[1])
        target = int(np.argmax(np.where(dist <= z - 2, fresh - p.c_move * dist, -np.inf)))
        assert policy.last_target == target
        assert action == td.grid.step_toward(cell, divmod(target, 9), (9, 9))
        cell = move(cell, action, (9, 9))


def test_anticipate_runs_deterministically_without_the_truth():
    p = td.Params(rows=12, cols=12, z0=12, z_upd=9, k=4, sigma_noise=4, sensor="gaussian")
    t = td.make_terrain(p, seed=1, grid=4)
    first = td.run_episode("anticipate", t, p)
    assert td.run_episode("anticipate", t, p).actions == first.actions
    other = td.Terrain(prior=t.prior, refinement=-t.refinement, seed=t.seed, grid=t.grid)
    a, b = td.build_policy("anticipate", p, t), td.build_policy("anticipate", p, other)
    belief = td.Belief.initial(t, p)
    for z in range(p.z0, 0, -1):
        sensor_for(p).sense(belief, t, (6, 6), z)
        assert a.act(belief, (6, 6), z) == b.act(belief, (6, 6), z)
    with pytest.raises(TouchdownError, match="does not apply"):
        td.PolicySpec.parse("anticipate:depth=2")


def test_anticipate_cache_stays_exact_when_its_looks_see_several_cells():
    """At θ = 1 the look at z = 1 sees the 3 × 3 cells around it: J reads their belief too."""
    from touchdown.deployable.anticipate import AnticipatePolicy
    from touchdown.deployable.lookahead import two_look_values

    p = td.Params(rows=9, cols=9, z0=8, z_upd=7, k=4, sigma_noise=4, theta=1.0, sensor="gaussian")
    t = td.make_terrain(p, seed=5, grid=1)
    policy = AnticipatePolicy(p, LookaheadSettings(z_lookahead=1, samples=4))
    assert policy.z_a == 1
    ref = ReferenceLookahead(p, policy.law, (policy._gh_x, policy._gh_w))
    belief = td.Belief.initial(t, p)
    cell = p.start_cell
    for z in range(p.z0, 2, -1):
        sensor_for(p).sense(belief, t, cell, z)
        cell = move(cell, policy.act(belief, cell, z), (9, 9))
        fresh = two_look_values(
            belief.mu.ravel(), np.square(belief.sigma).ravel(), np.arange(81), 1, 9, 9,
            policy._off_ptr, policy._off_di, policy._off_dj, policy.law.code,
            policy.law.variance, policy.law.sigma_new, p.c_move, p.beta, True,
            policy._gh_x, policy._gh_w, policy._xi_tree, policy._xi_kg,
        )  # fmt: skip
        np.testing.assert_allclose(policy._value, fresh, atol=1e-12)
        for c in ((4, 4), (0, 8)):  # the plain recursion reads the draws it needs, no more
            w = ref.w(belief.mu, belief.sigma**2, c, 1, 1, policy._xi_tree, policy._xi_kg)
            assert fresh[c[0] * 9 + c[1]] == pytest.approx(w, abs=1e-9)
