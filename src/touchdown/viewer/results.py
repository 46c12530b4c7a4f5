"""The index page of a results directory: the report's tables (sortable, filterable), its
figures, and per study the grids where two policies differ most, each opening in the viewer.

Tables are read from ``OUT/tables/*.csv`` and figures from ``OUT/figures/*.png``, as the
report wrote them; the per-grid differences from the episode rows under ``OUT/episodes``
(:func:`touchdown.results.load_results`), when they are there. An episode page re-runs the
two policies on that grid's world (model §2, §10: the world is fixed by the row's seed, grid,
regime, sensor and terrain) and says whether the re-run lands where the stored row did.
"""

from __future__ import annotations

import base64
import json
import math
import re
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.errors import TouchdownError
from touchdown.files import check_writable
from touchdown.params import Params
from touchdown.policies import PolicySpec
from touchdown.simulate import run_episode
from touchdown.terrain import make_terrain, parse_terrain_label
from touchdown.viewer.episode import PolicyRun, episode_payload
from touchdown.viewer.page import View, build_page

#: Filters of the index, each a column of the tables (``regime`` is the pair k, σ_noise).
FILTERS = ("study", "regime", "sensor", "terrain", "policy")
#: A per-study table or figure of the report: ``study_<study>__<sensor>__<terrain>__k<k>__<s>``.
_STUDY_FILE = re.compile(
    r"^study_(?P<study>.+?)__(?P<sensor>[^_]+)__(?P<terrain>.+?)__k(?P<k>[0-9.eE+-]+)__(?P<s>.+)$"
)
#: Columns of the episode rows the differences need.
_ROW_COLUMNS = (
    "study",
    "role",
    "seed",
    "k",
    "sigma_noise",
    "sensor",
    "terrain",
    "grid",
    "policy",
    "label",
    "landing_value",
    "oracle_value",
    "policy_order",
)
_WORLD = ("seed", "k", "sigma_noise", "sensor", "terrain", "grid")


def study_file_fields(stem: str) -> dict[str, Any] | None:
    """Study, sensor, terrain, k and σ_noise of a per-study table or figure name, or None."""
    match = _STUDY_FILE.match(stem)
    if match is None:
        return None
    sigma = match["s"][1:] if match["s"].startswith("s") else None
    try:
        k = float(match["k"])
        sigma_noise = float(sigma) if sigma is not None else None
    except ValueError:
        return None
    return {
        "study": match["study"],
        "sensor": match["sensor"],
        "terrain": match["terrain"],
        "k": k,
        "sigma_noise": sigma_noise,
    }


def _cell_value(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return value if isinstance(value, int | str | bool) else str(value)


def _table(name: str, frame: pd.DataFrame) -> dict[str, Any]:
    frame = frame.astype(object).where(frame.notna(), None)
    return {
        "name": name,
        "columns": [str(c) for c in frame.columns],
        "rows": [[_cell_value(v) for v in row] for row in frame.itertuples(index=False)],
    }


def report_tables(out: Path) -> list[dict[str, Any]]:
    """Every table of ``OUT/tables``: each product table as written, and the per-study
    tables as one table with the study, sensor, terrain, k and σ_noise of each row in front.
    """
    folder = out / "tables"
    csvs = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    tables = []
    studies = []
    for path in csvs:
        try:
            frame = pd.read_csv(path)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise TouchdownError(f"cannot read table {path} ({exc})") from None
        meta = study_file_fields(path.stem)
        if meta is None:
            tables.append(_table(path.stem, frame))
        else:
            for n, (key, value) in enumerate(meta.items()):
                frame.insert(n, key, value)
            studies.append(frame)
    if studies:
        tables.append(_table("every study and regime", pd.concat(studies, ignore_index=True)))
    return tables


def report_figures(out: Path) -> list[dict[str, Any]]:
    """Every PNG of ``OUT/figures``, embedded (data URI), product figures first; a per-study
    figure carries its study, sensor, terrain and regime for the filters.
    """
    folder = out / "figures"
    paths = sorted(folder.glob("*.png")) if folder.is_dir() else []
    paths.sort(key=lambda p: (p.stem.startswith("study_"), p.stem))
    figures = []
    for path in paths:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        figures.append(
            {
                "name": path.stem,
                "src": f"data:image/png;base64,{data}",
                "meta": study_file_fields(path.stem) or {},
            }
        )
    return figures


def _manifest(out: Path) -> dict[str, Any]:
    path = out / "experiment.json"
    if not path.is_file():
        return {}
    try:
        return dict(json.loads(path.read_text()))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TouchdownError(f"cannot read {path} ({exc})") from None


def _canonical(policy: str) -> str:
    return PolicySpec.parse(policy).key


def largest_differences(
    rows: pd.DataFrame, study: str, pair: tuple[str, str] | None, listed: int
) -> dict[str, Any]:
    """The ``listed`` worlds of ``study`` where the pair's landing values differ most.

    ``pair`` (policy specs) defaults to the study's first two policies. Returns the study,
    the pair with labels, and rows of (world, v_a, v_b, v_a − v_b), largest |difference|
    first (ties in world order); a note instead when the study lacks one of the two.
    """
    mine = rows[rows["study"] == study]
    order = mine.drop_duplicates("policy").sort_values("policy_order", kind="stable")
    present = list(order["policy"])
    labels = dict(zip(order["policy"], order["label"], strict=True))
    entry: dict[str, Any] = {"study": study, "rows": [], "note": None}
    if pair is None:
        if len(present) < 2:
            entry["note"] = f"study {study!r} has one policy: nothing to compare"
            return entry
        a, b = present[0], present[1]
    else:
        a, b = (_canonical(p) for p in pair)
        missing = [p for p in (a, b) if p not in present]
        if missing:
            entry["note"] = f"study {study!r} has no rows of {', '.join(missing)}"
            return entry
    entry["pair"] = [a, b]
    entry["labels"] = [labels.get(a, a), labels.get(b, b)]
    key = list(_WORLD)
    va = mine[mine["policy"] == a].drop_duplicates(key).set_index(key)["landing_value"]
    vb = mine[mine["policy"] == b].drop_duplicates(key).set_index(key)["landing_value"]
    both = pd.concat({"v_a": va, "v_b": vb}, axis=1, join="inner").reset_index()
    both["diff"] = both["v_a"] - both["v_b"]
    both["size"] = both["diff"].abs()
    both = both.sort_values("size", ascending=False, kind="stable").head(listed)
    entry["grids"] = int(len(va.index.intersection(vb.index)))
    entry["rows"] = [
        {
            "seed": int(r.seed),
            "k": float(r.k),
            "sigma_noise": float(r.sigma_noise),
            "sensor": str(r.sensor),
            "terrain": str(r.terrain),
            "grid": int(r.grid),
            "v_a": float(r.v_a),
            "v_b": float(r.v_b),
            "diff": float(r.diff),
            "href": None,
            "check": None,
        }
        for r in both.itertuples(index=False)
    ]
    return entry


def world_params(manifest: dict[str, Any], row: dict[str, Any]) -> Params:
    """The problem of a stored row's world: the experiment's ``[params]`` with the row's
    regime and sensor (a physical terrain then sets its own σ_noise, §2).
    """
    known = {f.name for f in fields(Params)}
    stored = {k: v for k, v in manifest.get("params", {}).items() if k in known}
    return Params.from_dict(stored).with_(
        k=row["k"], sigma_noise=row["sigma_noise"], sensor=row["sensor"]
    )


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=-]+", "-", text).strip("-")


def episode_page(
    manifest: dict[str, Any], entry: dict[str, Any], row: dict[str, Any], folder: Path
) -> tuple[str, str]:
    """Write the viewer page of one listed world (the pair re-run on it) into ``folder``;
    returns the file's name and the re-run's check against the stored landing values.
    """
    params = world_params(manifest, row)
    generator, options = parse_terrain_label(row["terrain"])
    if generator == "smooth" and not options:
        land = make_terrain(params, row["seed"], row["grid"])
    else:
        land = make_terrain(params, row["seed"], row["grid"], generator=generator, **options)
    run_params = land.params_for(params)
    specs = [PolicySpec.parse(p) for p in entry["pair"]]
    title = (
        f"study {entry['study']}, k = {row['k']:g}, σ_noise = {row['sigma_noise']:g}, sensor "
        f"{row['sensor']}, terrain {row['terrain']}, seed {row['seed']}, grid {row['grid']}: "
        f"{entry['labels'][0]} vs {entry['labels'][1]}"
    )
    runs = [PolicyRun(spec, run_episode(spec, land, run_params)) for spec in specs]
    stored = (row["v_a"], row["v_b"])
    again = tuple(run.record.landing_value for run in runs)
    if all(abs(x - y) <= 1e-9 * max(1.0, abs(x)) for x, y in zip(stored, again, strict=True)):
        check = "re-run lands as the stored rows"
    else:
        check = (
            f"re-run differs from the stored rows: v = {again[0]:.4f}, {again[1]:.4f} "
            f"against {stored[0]:.4f}, {stored[1]:.4f}"
        )
    payload = episode_payload(land, run_params, runs, title=title, notes=[check])
    page = View(build_page("episode", payload), title=title)
    name = _slug(
        f"{entry['study']}__{row['sensor']}__{row['terrain']}__k{row['k']:g}"
        f"__s{row['sigma_noise']:g}__seed{row['seed']}__g{row['grid']}"
    )
    page.save(folder / f"{name}.html")
    return f"{name}.html", check


def results_view(
    out: Path,
    index: Path | None = None,
    pair: tuple[str, str] | None = None,
    top: int = 5,
    listed: int = 10,
) -> View:
    """The index page of the results directory ``out``.

    ``pair`` chooses the two policies compared in every study (default: each study's first
    two). With ``index`` (where the page will be written) the ``top`` listed worlds of every
    study get an episode page in ``<index stem>_episodes/`` beside it, linked from the list.
    """
    if not out.is_dir():
        raise TouchdownError(f"results directory {out} does not exist")
    tables = report_tables(out)
    figures = report_figures(out)
    if not tables and not figures and not (out / "episodes").is_dir():
        raise TouchdownError(
            f"{out} holds no tables/, figures/ or episodes/ (not a folder written by "
            "touchdown run or report)"
        )
    if pair is not None:
        pair = (_canonical(pair[0]), _canonical(pair[1]))
    manifest = _manifest(out)
    notes: list[str] = []
    diffs: list[dict[str, Any]] = []
    episodes = out / "episodes"
    if episodes.is_dir() and any(episodes.glob("*.parquet")):
        from touchdown.results import load_results

        rows = load_results(out, columns=list(_ROW_COLUMNS))
        studies = list(dict.fromkeys(rows["study"]))
        diffs = [largest_differences(rows, s, pair, max(listed, top)) for s in studies]
    else:
        notes.append(
            f"{out} holds no episode rows (no {out.name}/episodes/*.parquet): the grids where "
            "two policies differ most need them; run the experiment into this folder "
            "(touchdown run ... --out) to list them."
        )
    if index is not None and top > 0 and diffs:
        check_writable(index)
        folder = index.parent / f"{index.stem}_episodes"
        folder.mkdir(exist_ok=True)
        for entry in diffs:
            for row in entry["rows"][:top]:
                name, check = episode_page(manifest, entry, row, folder)
                row["href"] = f"{folder.name}/{name}"
                row["check"] = check
    payload = {
        "kind": "index",
        "title": f"touchdown results: {manifest.get('name', out.name)}",
        "source": str(out),
        "description": manifest.get("description", ""),
        "notes": notes,
        "filters": list(FILTERS),
        "tables": tables,
        "figures": figures,
        "diffs": diffs,
    }
    return View(build_page("index", payload), title=payload["title"])
