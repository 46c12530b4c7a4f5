"""One-step planners of model §5 and oracle-exact of model §6 against plain-loop references,
and the harness every registered policy passes.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from conftest import SPEC_SCORES
from touchdown.params import Params
from touchdown.planners import OneStepPlanner, OracleExact, exploration_gain, oracle_exact_target
from touchdown.policies import PolicySpec, build_policy, policy_names
from touchdown.scores import SCORES
from touchdown.sensing import Belief, schedule, sense
from touchdown.simulate import run_episode
from touchdown.terrain import Terrain, make_terrain

SCORE_NAMES = list(SPEC_SCORES)


def random_belief(rng, shape, sigma_noise, ties=False):
    """A belief the lander could hold: σ in [0, σ_noise]; with ``ties``, μ on a coarse lattice
    and σ equal everywhere, so that many targets tie.
    """
    if ties:
        mu = rng.integers(-2, 3, shape).astype(float)
        sigma = np.full(shape, sigma_noise)
    else:
        mu = rng.normal(0, 3, shape)
        sigma = rng.uniform(0, sigma_noise, shape)
        sigma[rng.random(shape) < 0.3] = sigma_noise
    return Belief(mu=mu, sigma=sigma)


def brute_score(name, belief, cell, z, params, brute):
    """ρ(c) for every c, by the model §4 formulas, one cell at a time."""
    shape = belief.mu.shape
    cells = list(itertools.product(range(shape[0]), range(shape[1])))
    reach = [c for c in cells if brute.l1(cell, c) <= z]
    sig = [belief.sigma[c] for c in reach]
    beta, alpha = params.beta, params.alpha
    from scipy.stats import norm

    out = np.empty(shape)
    for c in cells:
        mu, s = belief.mu[c], belief.sigma[c]
        ref = {
            "entropic-cell": s,
            "entropic-max": max(sig),
            "entropic-mean": sum(sig) / len(sig),
            "entropic-min": min(sig),
        }
        if name == "mean":
            out[c] = mu
        elif name in ref:
            out[c] = mu - beta / 2 * ref[name] * s
        elif name == "cvar":
            out[c] = mu - s * norm.pdf(norm.ppf(alpha)) / alpha
        elif name == "evar":
            out[c] = mu - s * math.sqrt(-2 * math.log(alpha))
    return out


def brute_gain(belief, cell, z, params, brute):
    """G_t(a) of model §5, one action and one cell at a time."""
    shape = belief.mu.shape
    s_new = params.sigma_noise * (1 - brute.schedule(z - 1, params.z_upd, params.k))
    gains = []
    for a in range(5):
        nxt = brute.move(cell, a, shape)
        inside = brute.footprint(nxt, z - 1, params.theta, shape)
        total = 0.0
        for c in itertools.product(range(shape[0]), range(shape[1])):
            if inside[c]:
                total += max(0.0, belief.sigma[c] - s_new) * belief.mu[c]
        gains.append(total)
    return np.array(gains)


def brute_plan(name, belief, cell, z, params, brute, lam_explore=0.0):
    """First row-major argmax of ρ − λ_travel·d (+ λ_explore·G(a(c))), and its step."""
    shape = belief.mu.shape
    rho = brute_score(name, belief, cell, z, params, brute)
    gains = brute_gain(belief, cell, z, params, brute) if lam_explore else np.zeros(5)
    best, best_val = None, -math.inf
    for c in itertools.product(range(shape[0]), range(shape[1])):
        d = brute.l1(cell, c)
        if d > z:
            continue
        a = brute.step_toward(cell, c, shape)
        val = rho[c] - params.travel_weight * d + lam_explore * gains[a]
        if val > best_val:
            best, best_val = c, val
    return best, brute.step_toward(cell, best, shape)


def cases(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        shape = (int(rng.integers(1, 8)), int(rng.integers(1, 8)))
        cell = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        z = int(rng.integers(1, 7))
        yield rng, shape, cell, z


@pytest.mark.parametrize("name", SCORE_NAMES)
def test_greedy_is_the_brute_force_argmax(name, brute):
    for n, (rng, shape, cell, z) in enumerate(cases(25, seed=SCORE_NAMES.index(name))):
        params = Params(
            rows=shape[0],
            cols=shape[1],
            z0=10,
            c_move=0.05 if n % 2 else 0.0,
            alpha=0.3,
            beta=0.7,
            lambda_travel=None if n % 3 else 0.2,
        )
        belief = random_belief(rng, shape, params.sigma_noise, ties=n % 4 == 0)
        target, action = brute_plan(name, belief, cell, z, params, brute)
        planner = OneStepPlanner(params, name)
        assert planner.act(belief, cell, z) == action
        assert planner.last_target == target[0] * shape[1] + target[1]


def test_greedy_ties_go_to_first_cell_in_row_major_order():
    params = Params(rows=5, cols=5, c_move=0.0)
    belief = Belief(mu=np.zeros((5, 5)), sigma=np.ones((5, 5)))
    planner = OneStepPlanner(params, "mean")
    planner.act(belief, (2, 2), 2)
    assert planner.last_target == 0 * 5 + 2  # (0, 2): first reachable cell in row-major order


def test_exploration_gain_against_brute_force(brute):
    rng = np.random.default_rng(11)
    for _ in range(30):
        shape = (int(rng.integers(1, 10)), int(rng.integers(1, 10)))
        params = Params(
            rows=shape[0],
            cols=shape[1],
            z_upd=8,
            k=float(rng.choice([0, 2, 15])),
            theta=float(rng.choice([math.pi / 8, math.pi / 5, math.atan(1.0)])),
        )
        cell = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        z = int(rng.integers(1, 11))
        belief = random_belief(rng, shape, params.sigma_noise)
        np.testing.assert_allclose(
            exploration_gain(belief, cell, z, params),
            brute_gain(belief, cell, z, params, brute),
            rtol=1e-12,
            atol=1e-12,
        )


@pytest.mark.parametrize("name", ["mean", "entropic-max", "cvar"])
def test_exploratory_is_the_brute_force_argmax(name, brute):
    for rng, shape, cell, z in cases(25, seed=7):
        params = Params(
            rows=shape[0],
            cols=shape[1],
            z0=10,
            z_upd=6,
            k=2.0,
            theta=math.pi / 5,
            lambda_explore=float(rng.choice([0.01, 0.1, 1.0])),
            alpha=0.4,
        )
        belief = random_belief(rng, shape, params.sigma_noise)
        target, action = brute_plan(
            name, belief, cell, z, params, brute, lam_explore=params.lambda_explore
        )
        planner = OneStepPlanner(params, name, explore=True)
        assert planner.act(belief, cell, z) == action
        assert planner.last_target == target[0] * shape[1] + target[1]


@pytest.mark.parametrize("name", SCORE_NAMES)
def test_exploratory_with_zero_weight_is_greedy(name, brute):
    # Only beliefs where a nonzero λ_explore moves the target (so the gain matters): there
    # λ_explore = 0 must give the independent brute-force greedy target, and λ_explore = 1
    # the brute-force exploratory one.
    found = 0
    for rng, shape, cell, z in cases(300, seed=13):
        params = Params(
            rows=shape[0], cols=shape[1], z0=10, z_upd=6, k=2.0, theta=math.pi / 5,
            lambda_explore=0.0, alpha=0.4,
        )  # fmt: skip
        belief = random_belief(rng, shape, params.sigma_noise)
        greedy, greedy_action = brute_plan(name, belief, cell, z, params, brute)
        exploring, _ = brute_plan(name, belief, cell, z, params, brute, lam_explore=1.0)
        if exploring == greedy:
            continue
        found += 1
        zero = OneStepPlanner(params, name, explore=True)
        assert zero.act(belief, cell, z) == greedy_action
        assert zero.last_target == greedy[0] * shape[1] + greedy[1]
        one = OneStepPlanner(params.with_(lambda_explore=1.0), name, explore=True)
        one.act(belief, cell, z)
        assert one.last_target == exploring[0] * shape[1] + exploring[1]
    assert found >= 10  # the cases do discriminate


def brute_oracle(terrain, params, brute):
    best = -math.inf
    for c in itertools.product(range(terrain.shape[0]), range(terrain.shape[1])):
        d = brute.l1(params.start_cell, c)
        if d <= params.z0:
            best = max(best, terrain.prior[c] + terrain.refinement[c] - params.c_move * d)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_oracle_exact_is_the_brute_force_optimum(seed, brute):
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(3, 12)), int(rng.integers(3, 12))
    start = (int(rng.integers(0, rows)), int(rng.integers(0, cols)))
    params = Params(
        rows=rows,
        cols=cols,
        z0=int(rng.integers(1, 9)),
        start=start,
        c_move=float(rng.choice([0.0, 0.01, 0.5])),
    )
    terrain = make_terrain(params, seed)
    expected = brute_oracle(terrain, params, brute)
    _, value = oracle_exact_target(terrain, params)
    assert value == pytest.approx(expected, abs=1e-12)
    record = run_episode("oracle-exact", terrain, params)
    assert record.landing_value == pytest.approx(expected, abs=1e-12)


#: Policies built from a file of their own (a trained agent, a searched score): their episodes
#: are tested in test_learn.py, on files it makes.
NEEDS_A_FILE = ("learned", "searched")


def harness_specs():
    specs = []
    for name in policy_names():
        if name in NEEDS_A_FILE:
            continue
        if name.startswith("mcts"):
            specs.append(PolicySpec(name, iterations=20))
        else:
            specs.append(PolicySpec(name))
        if name in SCORES:
            specs.append(PolicySpec(name, explore=True))
    return specs


def test_every_spec_policy_name_is_registered():
    names = set(policy_names())
    assert set(SCORE_NAMES) | {"oracle-exact"} <= names


@pytest.mark.parametrize("spec", harness_specs(), ids=lambda s: s.key)
def test_every_policy_lands_at_most_oracle_exact(spec):
    for seed in range(4):
        params = Params(
            rows=9, cols=9, z0=8, z_upd=6, sigma_noise=3.0, start=(seed % 9, (3 * seed) % 9)
        )
        terrain = make_terrain(params, 100 + seed)
        _, oracle = oracle_exact_target(terrain, params)
        record = run_episode(spec, terrain, params)
        assert record.landing_value <= oracle + 1e-9
        assert all(0 <= a < 5 for a in record.actions)
        # Deterministic for a seed: the same episode again.
        again = run_episode(spec, terrain, params)
        assert again.actions == record.actions
        assert again.landing_value == record.landing_value


def test_oracle_exact_walks_straight_to_its_target():
    params = Params(rows=9, cols=9, z0=8)
    terrain = make_terrain(params, 5)
    policy = build_policy("oracle-exact", params, terrain)
    assert isinstance(policy, OracleExact)
    record = run_episode("oracle-exact", terrain, params)
    target = divmod(policy.target, 9)
    assert record.landing_cell == target
    d = abs(target[0] - 4) + abs(target[1] - 4)
    assert record.lateral_moves == d


def test_greedy_on_a_hand_made_terrain():
    # One bright interior cell one step right of the start: greedy goes right, then stays.
    prior = np.zeros((5, 5))
    prior[2, 3] = 5.0
    terrain = Terrain(prior=prior, refinement=np.zeros((5, 5)))
    params = Params(rows=5, cols=5, z0=4)
    record = run_episode("mean", terrain, params)
    assert record.action_names == ["right", "none", "none", "none"]
    assert record.landing_value == pytest.approx(5.0 - 0.01)


def test_greedy_on_an_edge_target_holds():
    # model §5: on a target at the right edge the saturated 'right' ties 'none' at distance 0
    # and 'none' wins the tie, so greedy walks there once and then holds for free.
    prior = np.zeros((5, 5))
    prior[2, 4] = 5.0
    terrain = Terrain(prior=prior, refinement=np.zeros((5, 5)))
    params = Params(rows=5, cols=5, z0=4)
    record = run_episode("mean", terrain, params)
    assert record.action_names == ["right", "right", "none", "none"]
    assert record.landing_cell == (2, 4)
    assert record.lateral_moves == 2
    assert record.landing_value == pytest.approx(5.0 - 2 * 0.01)
    # oracle-exact reaches the same optimum the same way.
    assert run_episode("oracle-exact", terrain, params).landing_value == pytest.approx(4.98)


def test_sensing_feeds_the_planner():
    # A bright refinement the prior hides: the planner ignores it before the look and targets
    # it after, because the look wrote μ = prior + w·refinement there.
    params = Params(rows=7, cols=7, z0=5, z_upd=5, k=0.0, theta=math.pi / 4, c_move=0.0)
    prior = np.zeros((7, 7))
    prior[1, 2] = 1.0  # the best cell on the prior, reachable from (3, 3) at z = 3
    refinement = np.zeros((7, 7))
    refinement[4, 4] = 10.0  # inside F((3, 3), 3): distance √2 ≤ 3·tan(π/4)
    terrain = Terrain(prior=prior, refinement=refinement)
    belief = Belief.initial(terrain, params)
    planner = OneStepPlanner(params, "mean")
    assert planner.act(belief, (3, 3), 3) == 0  # up, toward (1, 2)
    assert planner.last_target == 1 * 7 + 2
    sense(belief, terrain, (3, 3), 3, params)
    w = schedule(3, 5, 0.0)
    assert belief.mu[4, 4] == pytest.approx(w * 10.0)
    assert planner.act(belief, (3, 3), 3) == 1  # down, toward (4, 4): rows first on a tie
    assert planner.last_target == 4 * 7 + 4


@pytest.mark.parametrize("explore", [False, True])
@pytest.mark.parametrize("sensor", ["designed", "gaussian"])
def test_window_planner_is_the_whole_grid_planner(explore, sensor):
    # A built-in score is evaluated on R_t's bounding window only; the same function wrapped
    # (so not recognised as built-in) runs on the whole grid: same target, bit for bit.
    rng = np.random.default_rng(5)
    for trial in range(60):
        shape = (int(rng.integers(1, 14)), int(rng.integers(1, 14)))
        name = SCORE_NAMES[trial % len(SCORE_NAMES)]
        params = Params(
            rows=shape[0],
            cols=shape[1],
            z0=12,
            z_upd=8,
            k=float(rng.choice([0, 4, 15])),
            lambda_explore=0.3,
            sensor=sensor,
            c_move=float(rng.choice([0.0, 0.01])),
        )
        cell = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        z = int(rng.integers(1, 13))
        belief = random_belief(rng, shape, params.sigma_noise, ties=trial % 3 == 0)
        fn = SCORES[name]

        def wrapped(mu, sigma, reachable, *, beta, alpha, fn=fn):
            return fn(mu, sigma, reachable, beta=beta, alpha=alpha)

        window = OneStepPlanner(params, name, explore=explore)
        whole = OneStepPlanner(params, wrapped, explore=explore)
        assert window.windowed and not whole.windowed
        assert window.act(belief, cell, z) == whole.act(belief, cell, z)
        assert window.last_target == whole.last_target, (name, shape, cell, z)


def test_policies_that_differ_in_a_setting_have_different_labels():
    specs = [
        "cvar:alpha=0.1", "cvar:alpha=0.9", "evar:alpha=0.1", "mcts-cvar:alpha=0.3",
        "mcts-blackbox:score=cvar:alpha=0.1", "mcts-blackbox:score=cvar:alpha=0.9",
        "mcts-belief:score=evar:alpha=0.2", "mcts-belief:score=evar", "mcts-belief",
        "mcts-belief:policy-seed=3", "mcts-blackbox:iterations=100", "entropic-max:beta=2",
        "entropic-max:explore:beta=2", "mean:explore:lambda-explore=0.1", "mean:explore",
    ]  # fmt: skip
    labels = [PolicySpec.parse(s).label for s in specs]
    assert len(set(labels)) == len(labels), labels
    assert PolicySpec.parse("mcts-blackbox:score=cvar:alpha=0.1").label == (
        "MCTS Blackbox (cvar) α=0.1"
    )
