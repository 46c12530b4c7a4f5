"""``touchdown report OUT``: the products of model §8 from the stored rows only.

Nothing here runs an episode: every number comes from ``OUT/episodes/*.parquet``. Figures go
to ``OUT/figures`` (PNG and PDF), tables to ``OUT/tables`` (Markdown, CSV, LaTeX), and
``OUT/REPORT.md`` ties them together. A product whose rows are missing is reported as
missing, never invented.

One module per product — a function ``product(report, rows)`` of the stored rows that adds
its tables and figures and returns the claims it decides, if any:
(a) :mod:`.primary`, (b) :mod:`.compute`, (c) :mod:`.gap`, (d) :mod:`.alpha`, the λ and β
sweeps :mod:`.tuning`, (e) :mod:`.heatmap`, (f) :mod:`.claims` (the table of every claim the
products declare in their ``CLAIMS``), (g) :mod:`.sensing`, and :mod:`.studies` (every study
and regime of any experiment). A further product plugs in with :func:`register_product`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd

from touchdown.errors import TouchdownError
from touchdown.experiments.report import (
    alpha,
    compute,
    deployable,
    gap,
    heatmap,
    physical,
    primary,
    sensing,
    studies,
    tuning,
)
from touchdown.experiments.report.base import Report, Rows, read_manifest
from touchdown.experiments.report.claims import Claim, ClaimResult, claims_product, evaluate
from touchdown.files import atomic_write
from touchdown.results import load_results

#: A report product: adds its sections to the report and returns the claims it decides.
Product = Callable[[Report, Rows], Sequence[ClaimResult] | None]

#: Every claim the products declare, in the order of the claims table.
CLAIMS: tuple[Claim, ...] = (
    *primary.CLAIMS,
    *heatmap.CLAIMS,
    *compute.CLAIMS,
    *gap.CLAIMS,
    *alpha.CLAIMS,
    *tuning.CLAIMS,
)

#: The products before the claims table, in the report's order.
PRODUCTS: list[tuple[str, Product]] = [
    ("a", primary.primary_product),
    ("b", compute.compute_product),
    ("c", gap.gap_product),
    ("d", alpha.alpha_product),
    ("lambda", tuning.lambda_product),
    ("beta", tuning.beta_product),
    ("e", heatmap.heatmap_product),
]
#: Products after (f) and (g), e.g. ``("h", physical_product)``; see :func:`register_product`.
EXTRA_PRODUCTS: list[tuple[str, Product]] = [
    ("h", physical.physical_product),
    ("i", deployable.deployable_product),
]


def register_product(name: str, product: Product) -> None:
    """Add a product after (g): ``product(report, rows)`` of the stored rows (``rows.all``
    holds every sensor and terrain), returning the claims it decides (added to the report
    under its own heading) or None. Registering a name again replaces it.
    """
    EXTRA_PRODUCTS[:] = [(n, p) for n, p in EXTRA_PRODUCTS if n != name]
    EXTRA_PRODUCTS.append((name, product))


def product_names() -> list[str]:
    """Every product's name, in the report's order (an experiment's ``products`` key)."""
    return [*(n for n, _ in PRODUCTS), "f", "g", *(n for n, _ in EXTRA_PRODUCTS), "studies"]


def _wanted(manifest: dict[str, object]) -> set[str]:
    """The products the experiment asks for (its ``products`` key), else every product."""
    names = product_names()
    asked = manifest.get("products") or names
    assert isinstance(asked, list)
    unknown = [n for n in asked if n not in names]
    if unknown:
        raise TouchdownError(
            f"unknown report product {unknown[0]!r} in the experiment's products "
            f"(known: {', '.join(names)})"
        )
    return set(asked)


def load_rows(out: str | Path) -> Rows:
    """The stored rows of ``OUT`` split for the products (sensor ``designed``, terrain
    ``smooth`` for the paper's products; every row in ``rows.all``).
    """
    out = Path(out)
    frame = load_results(out)
    manifest = read_manifest(out)
    return Rows.from_frame(frame, float(manifest["params"]["beta"]), out, manifest)


def headline_table(out: str | Path) -> pd.DataFrame | None:
    """The summary table of the headline regime (k = 15, σ_noise = 5), or None if absent."""
    return primary.primary_table(load_rows(out))


def write_report(out: str | Path, baseline: str | None = None, per_study: bool = True) -> Path:
    """Write ``OUT/REPORT.md`` and its figures and tables; return the report's path.

    Args:
        out: The experiment folder.
        baseline: A policy to compare every other one with, per study and regime.
        per_study: Add the per-study section (every study, sensor, terrain and regime).

    Raises:
        TouchdownError: ``OUT`` is not an experiment folder, or ``baseline`` never ran.

    """
    out = Path(out)
    rows = load_rows(out)
    if baseline is not None:
        from touchdown.policies import PolicySpec

        key = PolicySpec.parse(baseline).key
        if key not in set(rows.all["policy"]):
            raise TouchdownError(f"baseline {baseline!r} did not run in {out}")
    manifest = rows.manifest
    report = Report(out, rows.beta)
    stored = f"{len(rows.all)} episodes in `episodes/`"
    if len(rows.raw) != len(rows.all):
        stored = (
            f"{len(rows.all)} distinct episodes; `episodes/` holds {len(rows.raw)} rows, as an "
            "episode that several studies run is stored in each"
        )
    report.add(
        f"# touchdown reproduction report: `{manifest['name']}`\n\n{manifest['description']}\n\n"
        f"Every number below is computed from the stored episode rows "
        f"({stored}); β = {rows.beta:g} (the metric's). Regimes "
        "are (k, σ_noise). Intervals of single policies are 95 % percentile bootstraps (1000 "
        "resamples); claims use paired bootstraps of differences on the same grids."
    )
    wanted = _wanted(manifest)
    for name, product in PRODUCTS:
        if name in wanted:
            product(report, rows)
    if "f" in wanted:
        results = evaluate(CLAIMS, rows)
        claims_product(report, results, rows)
        if "g" in wanted:
            sensing.sensing_product(report, rows, CLAIMS, results)
    for name, product in EXTRA_PRODUCTS:
        if name not in wanted:
            continue
        declared = product(report, rows)
        if declared:
            table = pd.DataFrame([c.to_dict() for c in declared])
            report.add(f"Claims of product ({name}):\n\n" + report.table(table, f"claims_{name}"))
    if per_study and "studies" in wanted:
        studies.study_product(report, rows, baseline)
    path = out / "REPORT.md"
    text = "\n\n".join(report.sections) + "\n"
    atomic_write(path, lambda p: p.write_text(text))
    return path


__all__ = [
    "CLAIMS",
    "PRODUCTS",
    "Product",
    "headline_table",
    "load_rows",
    "register_product",
    "write_report",
]
