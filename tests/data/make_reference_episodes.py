"""Write ``reference_episodes.json``: a few episodes that ``test_reference_episodes`` replays.

Every episode is first re-derived by a plain-loop simulator written from model §1–§5 alone
(sensing, scores, greedy/exploratory targets, step-toward, landing value, one cell at a time);
the file is written only if that simulator and ``touchdown.simulate.run_episode`` agree on
every action and on the landing value. Run from the repository root:

    .venv/bin/python tests/data/make_reference_episodes.py
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

from scipy.stats import norm

from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain

OUT = Path(__file__).with_name("reference_episodes.json")
PARAMS = dict(
    rows=15,
    cols=15,
    z0=10,
    z_upd=10,
    k=2.0,
    sigma_noise=5.0,
    theta=math.pi / 5,
    lambda_explore=0.05,
    prior_smoothing=2.0,
)
SEED = 2024
# grids 3 and 6 land on the edge and hold there (the `none` tie rule of model §5)
GRIDS = (0, 1, 2, 3, 6)
POLICIES = (
    "mean",
    "entropic-cell:explore",
    "entropic-max:explore",
    "cvar:alpha=0.25",
    "oracle-exact",
)
DELTAS = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))


def move(c, a, n_r, n_c):
    return (min(max(c[0] + DELTAS[a][0], 0), n_r - 1), min(max(c[1] + DELTAS[a][1], 0), n_c - 1))


def step_toward(c, t, n_r, n_c):
    d2 = [
        (move(c, a, n_r, n_c)[0] - t[0]) ** 2 + (move(c, a, n_r, n_c)[1] - t[1]) ** 2
        for a in range(5)
    ]
    if d2[4] == min(d2):
        return 4  # `none` wins every tie it is part of (model §5)
    return d2.index(min(d2))  # other ties: first minimum = first action in the action order of §1


def w(z, p):
    if z > p.z_upd:
        return 0.0
    if p.k == 0:
        return 1 - z / p.z_upd
    return (math.exp(-p.k * z / p.z_upd) - math.exp(-p.k)) / (1 - math.exp(-p.k))


def footprint(c, z, p, cells):
    r = z * math.tan(p.theta)
    return [x for x in cells if math.hypot(x[0] - c[0], x[1] - c[1]) <= r + 1e-9]


def plain_episode(spec, terrain, p):
    """model §1–§6 one cell at a time: (actions, landing value)."""
    n_r, n_c = p.rows, p.cols
    cells = list(itertools.product(range(n_r), range(n_c)))
    prior, ref = terrain.prior, terrain.refinement
    y = {c: prior[c] + ref[c] for c in cells}
    l1 = lambda a, b: abs(a[0] - b[0]) + abs(a[1] - b[1])  # noqa: E731
    mu = {c: prior[c] for c in cells}
    sigma = {c: p.sigma_noise for c in cells}
    cell = p.start_cell
    actions = []
    if spec.name == "oracle-exact":
        best = max(
            (c for c in cells if l1(c, cell) <= p.z0),
            key=lambda c: (y[c] - p.c_move * l1(c, cell), -cells.index(c)),
        )
    alpha = spec.alpha if spec.alpha is not None else p.alpha
    for z in range(p.z0, 0, -1):
        wz = w(z, p)
        for c in footprint(cell, z, p, cells):
            sigma[c] = min(sigma[c], p.sigma_noise * (1 - wz))
            mu[c] = prior[c] + wz * ref[c]
        if spec.name == "oracle-exact":
            a = 4 if cell == best else step_toward(cell, best, n_r, n_c)
        else:
            reach = [c for c in cells if l1(c, cell) <= z]
            s_ref = max(sigma[c] for c in reach)

            def rho(c, s_ref=s_ref):
                if spec.name == "mean":
                    return mu[c]
                if spec.name == "entropic-max":
                    return mu[c] - p.beta / 2 * s_ref * sigma[c]
                if spec.name == "entropic-cell":
                    return mu[c] - p.beta / 2 * sigma[c] * sigma[c]
                if spec.name == "cvar":
                    return mu[c] - sigma[c] * norm.pdf(norm.ppf(alpha)) / alpha
                raise ValueError(spec.name)

            gain = [0.0] * 5
            if spec.explore:
                s_new = p.sigma_noise * (1 - w(z - 1, p))
                for a in range(5):
                    nxt = move(cell, a, n_r, n_c)
                    gain[a] = sum(
                        max(0.0, sigma[c] - s_new) * mu[c] for c in footprint(nxt, z - 1, p, cells)
                    )
            best_c, best_v = None, -math.inf
            for c in cells:  # row-major; strict > keeps the first maximiser
                if l1(c, cell) > z:
                    continue
                v = rho(c) - p.travel_weight * l1(c, cell)
                if spec.explore:
                    v += p.lambda_explore * gain[step_toward(cell, c, n_r, n_c)]
                if v > best_v:
                    best_c, best_v = c, v
            a = step_toward(cell, best_c, n_r, n_c)
        actions.append(a)
        cell = move(cell, a, n_r, n_c)
    return actions, y[cell] - p.c_move * sum(a != 4 for a in actions)


def main():
    params = Params(**PARAMS)
    episodes = []
    for grid in GRIDS:
        terrain = make_terrain(params, SEED, grid)
        for text in POLICIES:
            spec = PolicySpec.parse(text)
            record = run_episode(spec, terrain, params)
            actions, value = plain_episode(spec, terrain, params)
            assert list(record.actions) == actions, (grid, text, record.actions, actions)
            assert abs(record.landing_value - value) < 1e-12, (grid, text)
            episodes.append(
                {
                    "grid": grid,
                    "policy": text,
                    "terrain_checksum": [
                        float(terrain.prior.sum()),
                        float(terrain.refinement.sum()),
                        float(terrain.prior[0, 0]),
                        float(terrain.refinement[0, 0]),
                    ],
                    "actions": record.action_names,
                    "path": [list(c) for c in record.path],
                    "landing_cell": list(record.landing_cell),
                    "landing_value": record.landing_value,
                    "lateral_moves": record.lateral_moves,
                }
            )
    OUT.write_text(
        json.dumps({"params": PARAMS, "seed": SEED, "episodes": episodes}, indent=1) + "\n"
    )
    print(f"wrote {OUT} ({len(episodes)} episodes, each checked against the plain-loop model)")


if __name__ == "__main__":
    main()
