"""The deployable bound of model §12: the compiled search against its plain twin, the exact
Bayes-optimal value by brute force, the closed forms, and the bound above real policies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

import touchdown as td
from touchdown.deployable import bound as B
from touchdown.deployable.bound_reference import reference_bound, reference_cells
from touchdown.grid import move
from touchdown.metrics import certainty_equivalent
from touchdown.sensors import measurement_variance

SMALL = td.Params(sensor="gaussian", rows=5, cols=6, z0=5, z_upd=5, k=4, sigma_noise=2)


def same_prior_worlds(params: td.Params, n: int, prior_grid: int = 0) -> list[td.Terrain]:
    """n worlds of one prior (grid ``prior_grid``'s), each with its own refinement
    N(0, σ_noise²) and its own observation noise (grid g's noise stream, §10).
    """
    prior = td.make_terrain(params, seed=7, grid=prior_grid).prior
    rng = np.random.default_rng(123)
    return [
        td.Terrain(
            prior=prior,
            refinement=rng.normal(0.0, params.sigma_noise, size=params.shape),
            seed=7,
            grid=g,
        )
        for g in range(n)
    ]


# --- the compiled search is its plain twin -----------------------------------------------------


@pytest.mark.parametrize("objective", ["entropic", "mean"])
@pytest.mark.parametrize("keep", [0, 1, 2])
def test_compiled_equals_reference(keep: int, objective: str) -> None:
    for start in [None, (0, 5), (4, 2)]:
        params = SMALL.with_(start=start)
        for g in range(2):
            terrain = td.make_terrain(params, seed=0, grid=g)
            got = B.deployable_bound(terrain, params, keep=keep, objective=objective)
            want = reference_bound(terrain, params, keep=keep, objective=objective)
            assert got == pytest.approx(want, abs=1e-9)


def test_compiled_equals_reference_with_a_several_cell_look() -> None:
    params = td.Params(sensor="gaussian", rows=4, cols=4, z0=4, z_upd=5, k=4, sigma_noise=2)
    assert B.footprint_cells(params, 3) == 5  # θ = π/8: the look at z = 3 sees 5 cells
    terrain = td.make_terrain(params, seed=0, grid=3)
    for objective in ("entropic", "mean"):
        got = B.deployable_bound(terrain, params, 3, nodes=4, objective=objective, multi_nodes=2)
        want = reference_bound(terrain, params, 3, nodes=4, objective=objective, multi_nodes=2)
        assert got == pytest.approx(want, abs=1e-9)


def test_pruning_changes_nothing_and_its_bound_holds() -> None:
    params = SMALL.with_(rows=7, cols=7, z0=6, z_upd=6, sigma_noise=4)
    terrains = [td.make_terrain(params, seed=1, grid=g) for g in range(6)]
    for keep in (1, 2, 3):  # 3: the 5-cell look at z = 3 (θ = π/8)
        pruned = B.bound_values(terrains, params, keep=keep, multi_nodes=2)
        full = B.bound_values(terrains, params, keep=keep, prune=False, multi_nodes=2)
        np.testing.assert_allclose(pruned, full, rtol=0, atol=1e-12)
    small = params.with_(rows=4, cols=4, z0=4, z_upd=4)  # the plain twin at L = 3 is slow
    for keep, objective in ((2, "entropic"), (2, "mean"), (3, "entropic")):
        if keep == 3:
            params, terrains = small, [td.make_terrain(small, seed=1, grid=0)]
        problem = B.bound_problem(params, keep, objective=objective, multi_nodes=2)
        risk, spread = B.landing_classes(problem)
        for terrain in terrains[:2]:
            mu = B.relaxed_mean(terrain, problem)
            start = params.start_cell
            for (i, j), value in reference_cells(mu, problem.var_relaxed, problem).items():
                value += params.c_move * (abs(i - start[0]) + abs(j - start[1]))  # J(s)
                cell = i * params.cols + j
                args = (cell, mu.ravel(), params.rows, params.cols, keep, params.c_move)
                assert B._upper(*args, risk, spread) >= value - 1e-9
                if objective == "entropic":
                    tight = B._upper_entropic(*args, params.beta, risk, spread, 96)
                    assert tight >= value - 1e-9


def test_landing_classes_reveal_only_the_looks_that_can_reach_a_cell() -> None:
    """At θ = π/8 with L = 3 the look at z = 3 sees the plus of cells within 1 of s, those at
    z = 2 and 1 one cell within 1 and 2 of s: a cell at distance 0 or 1 can get all three
    looks, at 2 only the one at z = 1, at 3 none (known exactly: spread 0)."""
    params = td.Params(sensor="gaussian", k=15.0, sigma_noise=5.0)
    problem = B.bound_problem(params, 3)
    risk, spread = B.landing_classes(problem)
    v = problem.variance
    var2 = 1.0 / (1.0 / problem.var_relaxed + 1.0 / v[1])
    want_var = [problem.var_final, problem.var_final, var2, problem.var_relaxed]
    np.testing.assert_allclose(risk, [problem.risk * x for x in want_var], rtol=1e-12)
    np.testing.assert_allclose(
        spread, [math.sqrt(problem.var_relaxed - x) for x in want_var], rtol=1e-12, atol=1e-12
    )
    assert spread[3] == 0.0 and problem.var_final < var2 < problem.var_relaxed
    # the mean objective: no risk, the same spreads
    mean = B.landing_classes(B.bound_problem(params, 3, objective="mean"))
    assert np.all(mean[0] == 0.0) and np.allclose(mean[1], spread)


# --- exact Bayes-optimal value by brute force ------------------------------------------------


def brute_force(
    params: td.Params, terrain: td.Terrain, nodes: int = 10, objective: str = "entropic"
) -> float:
    """The Bayes-optimal CE (or mean) of the real problem from the initial belief, in utility
    space: G(b, s, z) = E over the look [min_a e^(β·c(a))·G(b', T(s, a), z − 1)] with
    G(b, s, 0) = E[e^(−βY(s))], every action enumerated, a look at z ≥ 2 by Gauss–Hermite
    quadrature and the last look by adaptive quadrature. Footprints must be single cells.
    """
    beta, c = params.beta, params.c_move
    s2 = measurement_variance(params)
    x, w = np.polynomial.hermite_e.hermegauss(nodes)
    w = w / w.sum()
    entropic = objective == "entropic"

    def terminal(mu: np.ndarray, var: np.ndarray, cell: tuple[int, int]) -> float:
        if entropic:
            return math.exp(-beta * mu[cell] + 0.5 * beta**2 * var[cell])
        return float(mu[cell])

    def best(values: list[float]) -> float:
        return min(values) if entropic else max(values)

    def after_actions(mu: np.ndarray, var: np.ndarray, cell: tuple[int, int], z: int) -> float:
        out = []
        for a in range(5):
            nxt = move(cell, a, params.shape)
            cost = 0.0 if a == 4 else c
            g = value(mu, var, nxt, z - 1)
            out.append(math.exp(beta * cost) * g if entropic else g - cost)
        return best(out)

    def value(mu: np.ndarray, var: np.ndarray, cell: tuple[int, int], z: int) -> float:
        if z == 0:
            return terminal(mu, var, cell)
        if math.isinf(s2[z]) or var[cell] == 0:
            return after_actions(mu, var, cell, z)
        post = var[cell] * s2[z] / (var[cell] + s2[z])
        amp = math.sqrt(var[cell] - post)

        def branch(xi: float) -> float:
            mu2, var2 = mu.copy(), var.copy()
            mu2[cell] += amp * xi
            var2[cell] = post
            return after_actions(mu2, var2, cell, z)

        if z == 1:
            density = lambda xi: branch(xi) * math.exp(-0.5 * xi * xi) / math.sqrt(2 * math.pi)  # noqa: E731
            return integrate.quad(density, -12, 12, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
        return float(sum(wk * branch(float(xk)) for xk, wk in zip(x, w, strict=True)))

    mu0 = np.array(terrain.prior, dtype=np.float64)
    var0 = np.full(params.shape, params.sigma_noise**2)
    g = value(mu0, var0, params.start_cell, params.z0)
    return -math.log(g) / beta if entropic else g


TINY = [
    td.Params(sensor="gaussian", rows=1, cols=3, z0=3, z_upd=3, k=0, sigma_noise=2, theta=0.1),
    td.Params(sensor="gaussian", rows=2, cols=2, z0=3, z_upd=3, k=4, sigma_noise=3, theta=0.1),
    td.Params(
        sensor="gaussian", rows=2, cols=2, z0=3, z_upd=4, k=4, sigma_noise=3, theta=0.1, c_move=0.3
    ),
]


@pytest.mark.parametrize("objective", ["entropic", "mean"])
@pytest.mark.parametrize("params", TINY, ids=["1x3", "2x2", "2x2-three-looks"])
def test_keep_everything_is_the_exact_bayes_optimum(params: td.Params, objective: str) -> None:
    assert B.keep_default(params) == 3  # r(3) = 0.3: every footprint is one cell
    terrain = td.make_terrain(params, seed=0, grid=0)
    exact = brute_force(params, terrain, nodes=6, objective=objective)
    bound = B.deployable_bound(terrain, params, keep=3, nodes=6, objective=objective)
    assert bound == pytest.approx(exact, abs=1e-8)
    # the same for every world: keep = z0 reveals nothing
    other = td.Terrain(prior=terrain.prior, refinement=-terrain.refinement, grid=5)
    assert B.deployable_bound(other, params, 3, nodes=6, objective=objective) == bound


@pytest.mark.parametrize("params", TINY[:2], ids=["1x3", "2x2"])
def test_revealing_a_silent_look_reveals_nothing(params: td.Params) -> None:
    # z_upd = 3: the look at z = 3 carries no information, so keep = 2 is exact world by world
    terrain = td.make_terrain(params, seed=0, grid=1)
    exact = B.deployable_bound(terrain, params, keep=3)
    assert B.deployable_bound(terrain, params, keep=2) == pytest.approx(exact, abs=1e-12)


@pytest.mark.parametrize("params", TINY[1:], ids=["2x2", "2x2-three-looks"])
def test_relaxations_bound_the_exact_optimum_in_utility_space(params: td.Params) -> None:
    worlds = same_prior_worlds(params, 600)
    exact = B.deployable_bound(worlds[0], params, keep=3)
    for keep in (0, 1, 2):
        utility = np.exp(-params.beta * B.bound_values(worlds, params, keep=keep))
        tolerance = 3 * utility.std(ddof=1) / math.sqrt(len(utility))
        assert utility.mean() <= math.exp(-params.beta * exact) + tolerance
    relaxed = B.bound_values(worlds, params, keep=0)
    assert certainty_equivalent(relaxed, params.beta) > exact  # the plain relaxation is loose


# --- closed forms and edge cases -------------------------------------------------------------


def test_keep_zero_is_the_plain_relaxation() -> None:
    params = SMALL.with_(start=(1, 4))
    terrain = td.make_terrain(params, seed=2, grid=4)
    s2 = measurement_variance(params)
    looks = [z for z in range(1, params.z0 + 1) if np.isfinite(s2[z])]
    precision = 1 / params.sigma_noise**2 + sum(1 / s2[z] for z in looks)
    noise = terrain.observation_noise(params.z0)
    total = terrain.prior / params.sigma_noise**2
    for z in looks:
        total = total + (terrain.truth + math.sqrt(s2[z]) * noise[z - 1]) / s2[z]
    mu_all = total / precision
    ii, jj = np.indices(params.shape)
    d = np.abs(ii - 1) + np.abs(jj - 4)
    sigma_1 = params.sigma_noise * (1 - td.schedule(1, params.z_upd, params.k))
    assert 1 / precision == pytest.approx(sigma_1**2)  # §10's calibration: σ_new(1)
    reach = d <= params.z0
    closed = float(np.max((mu_all - 0.5 * params.beta / precision - params.c_move * d)[reach]))
    assert B.deployable_bound(terrain, params, keep=0) == pytest.approx(closed, abs=1e-12)
    mean = float(np.max((mu_all - params.c_move * d)[reach]))
    assert B.deployable_bound(terrain, params, 0, objective="mean") == pytest.approx(mean)


def test_keep_default() -> None:
    assert B.keep_default(td.Params(sensor="gaussian")) == 2  # θ = π/8: r(3) = 1.24
    assert B.keep_default(td.Params(sensor="gaussian", theta=0.6)) == 1  # r(2) = 1.37
    assert B.keep_default(td.Params(sensor="gaussian", theta=1.2)) == 0
    assert B.keep_default(td.Params(sensor="gaussian", theta=0.0)) == B.MAX_DEFAULT_KEEP
    assert B.keep_default(td.Params(sensor="gaussian", theta=0.0, z0=1)) == 1


def test_refusals() -> None:
    terrain = td.make_terrain(SMALL, seed=0)
    with pytest.raises(td.TouchdownError, match="designed.*not a posterior"):
        B.deployable_bound(terrain, SMALL.with_(sensor="designed"), keep=1)
    with pytest.raises(td.TouchdownError, match="keep must be in"):
        B.deployable_bound(terrain, SMALL, keep=SMALL.z0 + 1)
    with pytest.raises(td.TouchdownError, match="terminal evaluations"):
        B.deployable_bound(terrain, SMALL, keep=5)  # a look of 9 cells at z = 4
    with pytest.raises(td.TouchdownError, match="objective"):
        B.deployable_bound(terrain, SMALL, objective="cvar")
    with pytest.raises(td.TouchdownError, match="shape"):
        B.deployable_bound(terrain, SMALL.with_(rows=6))


def test_moves_cost_lowers_the_bound() -> None:
    params = SMALL.with_(rows=7, cols=7, z0=6, z_upd=6)
    terrain = td.make_terrain(params, seed=0, grid=2)
    values = [B.deployable_bound(terrain, params.with_(c_move=c)) for c in (0.0, 0.01, 0.3, 1.0)]
    assert values[0] > values[1] > values[2] > values[3]


def test_no_ambiguity_is_the_oracle() -> None:
    # σ_R → 0: the relaxed lander knows Y and lands where oracle-exact does
    for sigma in (0.0, 1e-3):
        params = SMALL.with_(sigma_noise=sigma, rows=6, cols=8, start=(0, 7))
        terrain = td.make_terrain(params, seed=0, grid=3)
        oracle = td.run_episode("oracle-exact", terrain, params).landing_value
        for keep in (0, 2):
            value = B.deployable_bound(terrain, params, keep=keep)
            assert value == pytest.approx(oracle, abs=5 * sigma + 1e-12)


# --- the bound is above deployable policies -------------------------------------------------


def test_bound_is_above_a_heuristic_policy() -> None:
    params = td.Params(sensor="gaussian", rows=7, cols=7, z0=8, z_upd=7, k=4, sigma_noise=3)
    worlds = same_prior_worlds(params, 300, prior_grid=1)
    landed = np.array(
        [td.run_episode("entropic-max:explore", t, params).landing_value for t in worlds]
    )
    beta = params.beta
    for keep in (0, 2):
        values = B.bound_values(worlds, params, keep=keep)
        # paired in utility space: E[e^(−β·v_π)] ≥ E[e^(−β·value)]
        diff = np.exp(-beta * landed) - np.exp(-beta * values)
        assert diff.mean() >= -3 * diff.std(ddof=1) / math.sqrt(len(diff))
        assert certainty_equivalent(values, beta) > certainty_equivalent(landed, beta)
    means = B.bound_values(worlds, params, keep=2, objective="mean")
    assert means.mean() > landed.mean()


def test_cached_bound_values_are_the_bound_and_are_read_back(tmp_path, monkeypatch) -> None:
    from touchdown.deployable import bound_cache

    params = SMALL.with_(rows=7, cols=7, z0=6, z_upd=6, sigma_noise=4)
    monkeypatch.setattr(bound_cache, "CHUNK", 3)
    grids = [0, 1, 2, 3, 4, 7, 9]
    want = B.bound_values([td.make_terrain(params, 2, g) for g in grids], params, keep=2)
    got = bound_cache.cached_bound_values(tmp_path, params, 2, grids, keep=2, workers=1)
    np.testing.assert_array_equal(got, want)
    files = sorted(tmp_path.glob("*.npy"))
    assert len(files) == 3  # chunks of 3, 3 and 1 worlds
    # an interrupted run: one chunk lost; only that one is computed again
    files[0].unlink()
    calls = []
    real = bound_cache._chunk_values
    monkeypatch.setattr(bound_cache, "_chunk_values", lambda *a: calls.append(a[2]) or real(*a))
    again = bound_cache.cached_bound_values(tmp_path, params, 2, grids, keep=2, workers=1)
    np.testing.assert_array_equal(again, want)
    assert len(calls) == 1
    # other settings are other files, never the stored ones
    other = bound_cache.cached_bound_values(tmp_path, params, 2, grids, keep=1, workers=1)
    assert len(list(tmp_path.glob("*.npy"))) == 6 and not np.array_equal(other, want)
