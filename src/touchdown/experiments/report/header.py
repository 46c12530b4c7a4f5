"""The report's title and header: what ran, read from ``OUT/experiment.json`` (model §8).

Nothing here is typed by hand: the experiment's name, every parameter that differs from the
model's defaults, and per study its role, policies, regimes, sensors, terrain, grids and seed
come from the manifest the runner stored, so a run under ``--grids 3 --k 4`` is described as
that run. The file's free-text ``description`` is quoted only when the command line changed
nothing it could describe (the manifest's ``changed`` list is empty).
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from touchdown.experiments.report.base import Rows
from touchdown.metrics import HAZARD_TAU_DEM, HAZARD_TAU_SMOOTH
from touchdown.params import Params
from touchdown.policies import PolicySpec

#: Parameters that are regimes (each study's own lists), not part of the setup.
REGIME_PARAMS = ("k", "sigma_noise")


def _plain(value: Any) -> Any:
    """A manifest value comparable with a default (JSON turns tuples into lists)."""
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, float) and value.is_integer():
        return value
    return value


def _value_text(name: str, value: Any) -> str:
    """``theta = 0.3927 (π/8)`` style text of one parameter value."""
    if value is None:
        return "(default)"
    if isinstance(value, float):
        if name == "theta":
            return f"{value:.4g} rad ({math.degrees(value):.3g}°)"
        return f"{value:g}"
    if isinstance(value, list):
        return "(" + ", ".join(str(v) for v in value) + ")"
    return str(value)


def setup_differences(manifest: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """(name, value here, model default) of every parameter of ``manifest`` that differs
    from the model's defaults (:class:`touchdown.Params`), regimes (k, σ_noise) aside.
    """
    defaults = Params().to_dict()
    stored = manifest.get("params", {})
    out = []
    for name, default in defaults.items():
        if name in REGIME_PARAMS or name not in stored:
            continue
        if _plain(stored[name]) != _plain(default):
            out.append((name, stored[name], default))
    return out


def is_paper_setup(manifest: dict[str, Any]) -> bool:
    """Whether the experiment runs the paper's setup: every model parameter at its default
    (the regimes, sensors, terrains and grids of its studies may be any).
    """
    return not setup_differences(manifest)


def parameters_text(manifest: dict[str, Any]) -> str:
    """One sentence: the model's defaults, or every parameter that differs from them."""
    diffs = setup_differences(manifest)
    if not diffs:
        d = Params()
        return (
            "Parameters: the model's defaults (docs/model.md), the paper's setup "
            f"({d.rows}×{d.cols} grid, z0 = {d.z0}, z_upd = {d.z_upd}, "
            f"θ = {_value_text('theta', d.theta)}, c_move = {d.c_move:g}, β = {d.beta:g})."
        )
    items = ", ".join(
        f"{name} = {_value_text(name, here)} (default {_value_text(name, default)})"
        for name, here, default in diffs
    )
    return f"Parameters: the model's defaults (docs/model.md) except {items}."


def _regimes_text(study: dict[str, Any]) -> str:
    if study.get("terrain", "smooth") != "smooth":
        ks = ", ".join(f"{k:g}" for k in study["k"])
        return f"k ∈ {{{ks}}}, σ_noise per grid"
    if study.get("regimes") is not None:
        return ", ".join(f"({k:g}, {s:g})" for k, s in study["regimes"])
    ks, sigmas = study["k"], study["sigma_noise"]
    if len(ks) * len(sigmas) == 1:
        return f"({ks[0]:g}, {sigmas[0]:g})"
    return (
        "{" + ", ".join(f"{k:g}" for k in ks) + "} × {" + ", ".join(f"{s:g}" for s in sigmas) + "}"
    )


def _terrain_text(study: dict[str, Any]) -> str:
    name = study.get("terrain", "smooth")
    options = study.get("terrain_params") or {}
    if not options:
        return str(name)
    return f"{name}(" + ", ".join(f"{k}={v}" for k, v in sorted(options.items())) + ")"


def _policies_text(policies: list[str]) -> str:
    labels = [PolicySpec.parse(p).label for p in policies]
    if len(labels) > 8:
        return ", ".join(labels[:6]) + f" and {len(labels) - 6} more"
    return ", ".join(labels)


def studies_table(manifest: dict[str, Any]) -> pd.DataFrame:
    """One row per study of the manifest: what it ran."""
    sensor = manifest.get("params", {}).get("sensor", "designed")
    out = []
    for study in manifest.get("studies", []):
        out.append(
            {
                "study": study["name"],
                "role": study.get("role", "eval"),
                "policies": _policies_text(list(study["policies"])),
                "regimes (k, σ_noise)": _regimes_text(study),
                "sensors": ", ".join(study.get("sensors") or [sensor]),
                "terrain": _terrain_text(study),
                "grids per regime": int(study["grids"]),
                "seed": int(study["seed"]),
                "baseline": study.get("baseline") or "",
            }
        )
    table = pd.DataFrame(out)
    if not table.empty and not table["baseline"].astype(bool).any():
        table = table.drop(columns=["baseline"])
    return table


def _markdown(table: pd.DataFrame) -> str:
    return str(table.to_markdown(index=False))


def header(manifest: dict[str, Any], rows: Rows, paper: bool) -> str:
    """The title and the header block of ``OUT/REPORT.md``."""
    name = manifest.get("name", "experiment")
    title = (
        f"# touchdown reproduction report: `{name}`"
        if paper
        else f"# Report of the experiment `{name}`"
    )
    stored = f"{len(rows.all)} episodes in `episodes/`"
    if len(rows.raw) != len(rows.all):
        stored = (
            f"{len(rows.all)} distinct episodes; `episodes/` holds {len(rows.raw)} rows, as an "
            "episode that several studies run is stored in each"
        )
    terrains = {s.get("terrain", "smooth") for s in manifest.get("studies", [])}
    tau = [f"τ = {HAZARD_TAU_SMOOTH:g} on the default terrain"] if "smooth" in terrains else []
    if terrains - {"smooth"}:
        tau.append(f"τ = {HAZARD_TAU_DEM:g} (a hazardous pad) on DEM terrains")
    parts = [
        title,
        "What ran, from `experiment.json`:",
        "- " + parameters_text(manifest),
        f"- β = {rows.beta:g} (the metric's, model §7); hazard rate = P(landing value ≤ τ), "
        + " and ".join(tau)
        + ".",
        f"- {stored}.",
    ]
    changed = manifest.get("changed") or []
    description = str(manifest.get("description") or "").strip()
    if description and not changed:
        parts.append(f"- The experiment file describes it as: “{description}”")
    elif description:
        parts.append(
            "- The experiment file's description is left out: the command line changed "
            + ", ".join(f"`{c}`" for c in changed)
            + "."
        )
    table = studies_table(manifest)
    body = "\n".join(parts[2:])
    text = f"{parts[0]}\n\n{parts[1]}\n\n{body}\n\n"
    if not table.empty:
        text += _markdown(table) + "\n\n"
    text += (
        "Every number below is computed from the stored episode rows. Regimes are "
        "(k, σ_noise). Intervals of single policies are 95 % percentile bootstraps (1000 "
        "resamples); paired tables and claims use paired bootstraps of differences on the same "
        "grids."
    )
    if not paper:
        text += (
            " The paper's products and claims are shown only where this experiment asks for "
            "them, under a heading that says they compare with the paper: its setup is not the "
            "paper's."
        )
    return text
