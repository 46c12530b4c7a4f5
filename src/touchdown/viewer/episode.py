"""The data of an episode page: one terrain, one or more policies' descents, frame by frame.

Everything comes from the episode records of :func:`touchdown.simulate.run_episode` and
their frames (:func:`touchdown.frames.episode_steps`: the replayed belief, the look's
footprint, the reachable set and the target of every decision), the same frames the
pictures of :mod:`touchdown.render` and :mod:`touchdown.frames` draw. Nothing is re-derived
here but the policy's cell score ρ (model §4), read from the score registry.
"""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from touchdown.frames import Step, colour_table, episode_steps
from touchdown.grid import ACTIONS, footprint_radius, unravel
from touchdown.params import Params
from touchdown.planners import oracle_exact_target
from touchdown.policies import PolicySpec, policy_score, spec_params
from touchdown.scores import SCORES, get_score
from touchdown.simulate import EpisodeRecord
from touchdown.terrain import Terrain
from touchdown.viewer.encode import b64, decode_frames, encode_frames, encode_masks

#: Colour maps of the page: values (μ, Y, ρ), ambiguity σ, hazard layers (as the pictures).
COLOUR_MAPS = {"value": "viridis", "sigma": "magma", "hazard": "cividis"}
#: Largest side, in pixels, of the embedded hillshade of a DEM (larger DEMs are subsampled).
HILLSHADE_MAX_PX = 900


@dataclass(frozen=True)
class PolicyRun:
    """One policy's descent on the page's terrain: its spec and its episode record."""

    spec: PolicySpec
    record: EpisodeRecord


def step_scores(spec: PolicySpec, steps: Sequence[Step], params: Params) -> list[NDArray[Any]]:
    """ρ(μ, σ) of the policy's score (§4) at every frame, ``[rows, cols]`` each; an empty list
    for a policy that ranks cells by no score (``oracle-exact``, ``mcts-oracle``, ``decode``).

    The score sees the frame's belief and reachable set, and the policy's own α and β
    (:func:`touchdown.policies.spec_params`), as the planner did.
    """
    name = policy_score(spec)
    if name is None or name not in SCORES:
        return []
    seen = spec_params(spec, params)
    score = get_score(name)
    out = []
    for step in steps:
        values = score(
            step.belief.mu, step.belief.sigma, step.reachable, beta=seen.beta, alpha=seen.alpha
        )
        out.append(np.broadcast_to(np.asarray(values, dtype=np.float64), step.reachable.shape))
    return out


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _cell(cell: tuple[int, int] | None) -> list[int] | None:
    return None if cell is None else [int(cell[0]), int(cell[1])]


def policy_payload(run: PolicyRun, terrain: Terrain, params: Params) -> dict[str, Any]:
    """One policy's part of the page: its record and its frames, encoded (``encode.py``)."""
    record = run.record
    steps = episode_steps(record, terrain, params)
    scores = step_scores(run.spec, steps, params)
    score_name = policy_score(run.spec)
    return {
        "key": run.spec.key,
        "label": run.spec.label,
        "score": score_name if scores else None,
        "path": [_cell(c) for c in record.path],
        "actions": [ACTIONS[a] for a in record.actions],
        "targets": [_cell(step.target) for step in steps],
        "landing_cell": _cell(record.landing_cell),
        "landing_truth": float(terrain.truth[record.landing_cell]),
        "landing_value": record.landing_value,
        "lateral_moves": record.lateral_moves,
        "sensor": record.sensor,
        "noise_seed": list(record.noise_seed),
        "mu": (mu := encode_frames([s.belief.mu for s in steps])),
        "sigma": encode_frames([s.belief.sigma for s in steps]),
        # a score that is μ itself (``mean``) is sent once, as μ
        "rho": None if not scores else ("mu" if (rho := encode_frames(scores)) == mu else rho),
        "footprint": encode_masks([s.footprint for s in steps]),
    }


def _hillshade_png(terrain: Terrain) -> str | None:
    """The DEM's hillshade as a base64 greyscale PNG (no-data pixels black), or None."""
    if terrain.dem is None or terrain.dem_pixel_m is None:
        return None
    from PIL import Image

    from touchdown.dem.pictures import hillshade

    dem = np.asarray(terrain.dem, dtype=np.float64)
    step = max(1, math.ceil(max(dem.shape) / HILLSHADE_MAX_PX))
    shade = hillshade(dem, terrain.dem_pixel_m)[::step, ::step]
    grey = np.nan_to_num(np.round(shade * 255.0), nan=0.0).astype(np.uint8)
    buffer = io.BytesIO()
    Image.fromarray(grey, mode="L").save(buffer, format="PNG", optimize=True)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def terrain_layers(terrain: Terrain) -> dict[str, Any]:
    """The DEM layers a physical terrain carries: hillshade (PNG), slope (degrees) and
    roughness (metres) per cell as float32 (NaN = no data); empty for a terrain without them.
    """
    layers: dict[str, Any] = {}
    png = _hillshade_png(terrain)
    if png is not None:
        layers["hillshade"] = png
    for name in ("slope_deg", "roughness_m"):
        layer = getattr(terrain, name)
        if layer is not None:
            values = np.asarray(layer, dtype=np.float64)
            finite = values[np.isfinite(values)]
            layers[name] = {
                "values": b64(values, "<f4"),
                "range": [float(finite.min()), float(finite.max())] if finite.size else [0, 1],
            }
    return layers


def episode_payload(
    terrain: Terrain,
    params: Params,
    runs: Sequence[PolicyRun],
    title: str | None = None,
    notes: Sequence[str] = (),
) -> dict[str, Any]:
    """Everything an episode page shows, as JSON-ready data: the problem, the truth, the
    oracle-exact site (§6), the terrain layers and every policy's frames (in step: frame t
    is altitude z0 − t for every policy, the last frame the touchdown).
    """
    if not runs:
        raise ValueError("an episode page needs at least one policy")
    rows, cols = terrain.shape
    truth = terrain.truth
    lo = float(min(terrain.prior.min(), truth.min()))
    hi = float(max(terrain.prior.max(), truth.max()))
    flat, best = oracle_exact_target(terrain, params)
    altitudes = list(range(params.z0, -1, -1))
    parts = [policy_payload(run, terrain, params) for run in runs]
    return {
        "kind": "episode",
        "title": title or "touchdown: " + ", ".join(run.spec.label for run in runs),
        "notes": list(notes),
        "rows": rows,
        "cols": cols,
        "z0": params.z0,
        "z_upd": params.z_upd,
        "k": params.k,
        "sigma_noise": params.sigma_noise,
        "theta": params.theta,
        "c_move": params.c_move,
        "sensor": params.sensor,
        "start": _cell(params.start_cell),
        "terrain": {
            "generator": terrain.generator,
            "seed": terrain.seed,
            "grid": terrain.grid,
        },
        "altitudes": altitudes,
        "radius": [footprint_radius(z, params.theta) if z > 0 else 0.0 for z in altitudes],
        "value_range": [lo, hi if hi > lo else lo + 1.0],
        "sigma_max": max(params.sigma_noise, 1e-9),
        "truth": b64(truth, "<f4"),
        "oracle": {"cell": _cell(unravel(flat, terrain.shape)), "value": _finite(best)},
        "layers": terrain_layers(terrain),
        "colours": {key: b64(colour_table(name), "u1") for key, name in COLOUR_MAPS.items()},
        "policies": parts,
        "shared": share_first_frames(parts),
    }


def share_first_frames(parts: list[dict[str, Any]]) -> list[str]:
    """Replace every stack's first frame in ``parts`` by its number in the returned list of
    distinct first frames: every policy starts from the prior and σ_noise (§3), so those are
    sent once.
    """
    pool: dict[str, int] = {}
    for part in parts:
        for name in ("mu", "sigma", "rho"):
            stack = part[name]
            if isinstance(stack, dict):
                stack["first"] = pool.setdefault(stack["first"], len(pool))
    return list(pool)


def policy_frames(payload: dict[str, Any], n: int, name: str) -> NDArray[np.float32]:
    """Policy ``n``'s ``[T, rows·cols]`` frames of ``mu``, ``sigma`` or ``rho`` as the page
    decodes them (references to μ and to the shared first frames resolved).
    """
    stack = payload["policies"][n][name]
    if stack == "mu":
        stack = payload["policies"][n]["mu"]
    resolved = {**stack, "first": payload["shared"][stack["first"]]}
    return decode_frames(resolved, payload["rows"] * payload["cols"])
