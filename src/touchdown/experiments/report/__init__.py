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
    header,
    heatmap,
    learned,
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
    ("j", learned.learned_product),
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


#: The paper's products (and those that test its claims): written where the experiment is
#: the paper's setup, else only when its ``products`` ask, under a heading that says so.
PAPER_PRODUCTS = ("a", "b", "c", "d", "lambda", "beta", "e", "f", "g", "h")


#: Presets that reproduce the paper: run under other parameters (``reproduce --preset paper
#: --z0 20``) they still ask for its products, which then compare with the paper.
PAPER_PRESETS = ("quick", "paper", "paper-large")


def _wanted(manifest: dict[str, object], paper: bool) -> set[str]:
    """The products the experiment asks for (its ``products`` key); without the key, every
    product for the paper's setup or a preset of the paper's, and the per-study section alone
    for any other.
    """
    names = product_names()
    default = names if paper or manifest.get("name") in PAPER_PRESETS else ["studies"]
    asked = manifest.get("products") or default
    assert isinstance(asked, list)
    unknown = [n for n in asked if n not in names]
    if unknown:
        raise TouchdownError(
            f"unknown report product {unknown[0]!r} in the experiment's products "
            f"(known: {', '.join(names)})"
        )
    return set(asked)


def _not_tested(result: ClaimResult) -> bool:
    return result.verdict.startswith("not tested")


def load_rows(out: str | Path, seed: int = 0) -> Rows:
    """The stored rows of ``OUT`` split for the products (sensor ``designed``, terrain
    ``smooth`` for the paper's products; every row in ``rows.all``); ``seed`` is the claims'
    bootstrap seed.
    """
    out = Path(out)
    frame = load_results(out)
    manifest = read_manifest(out)
    return Rows.from_frame(frame, float(manifest["params"]["beta"]), out, manifest, seed=seed)


def headline_table(out: str | Path) -> pd.DataFrame | None:
    """The summary table of the headline regime (k = 15, σ_noise = 5), or None if absent."""
    return primary.primary_table(load_rows(out))


def write_report(
    out: str | Path, baseline: str | None = None, per_study: bool = True, seed: int = 0
) -> Path:
    """Write ``OUT/REPORT.md`` and its figures and tables; return the report's path.

    The title and header say what ran (:mod:`.header`). Where the experiment is the paper's
    setup (every model parameter at its default) the paper's products follow; otherwise the
    per-study section comes first and the paper's products are written only when the
    experiment's ``products`` ask for them, under a heading that says they compare with the
    paper. A section without its rows, and a claim without them, is left out and listed once
    at the end.

    Args:
        out: The experiment folder.
        baseline: A policy to compare every other one with, per study and regime (default:
            each study's ``baseline``, else ``mean`` if it ran, else its first policy).
        per_study: Add the per-study section (every study, sensor, terrain and regime).
        seed: The claims' bootstrap seed.

    Raises:
        TouchdownError: ``OUT`` is not an experiment folder, or ``baseline`` never ran.

    """
    out = Path(out)
    rows = load_rows(out, seed=seed)
    if baseline is not None:
        from touchdown.policies import PolicySpec

        key = PolicySpec.parse(baseline).key
        if key not in set(rows.all["policy"]):
            raise TouchdownError(f"baseline {baseline!r} did not run in {out}")
    manifest = rows.manifest
    paper = header.is_paper_setup(manifest)
    report = Report(out, rows.beta)
    report.add(header.header(manifest, rows, paper))
    wanted = _wanted(manifest, paper)
    untested: list[ClaimResult] = []
    if not paper and per_study and "studies" in wanted:
        studies.study_product(report, rows, baseline)
    asked_paper = [n for n in PAPER_PRODUCTS if n in wanted]
    if not paper and asked_paper:
        why = "`products`" if manifest.get("products") else "preset, named for the paper"
        report.add(
            "## Compared with the paper\n\nThe products below are the paper's (model §8), "
            f"asked for by this experiment's {why}. Its setup is not the paper's ("
            + ", ".join(f"{n} = {v}" for n, v, _ in header.setup_differences(manifest))
            + "), so they compare this experiment with the paper's questions; its claims are "
            "the paper's, tested on these rows."
        )
        report.demote = 1
    for name, product in PRODUCTS:
        if name in wanted:
            product(report, rows)
    if "f" in wanted:
        results = evaluate(CLAIMS, rows)
        tested = [r for r in results if not _not_tested(r)]
        untested += [r for r in results if _not_tested(r)]
        if tested:
            claims_product(report, tested, rows)
        else:
            report.missing("(f) Claims of the paper", "none of them has its rows here")
        if "g" in wanted:  # re-tests under the gaussian sensor the claims tested in (f)
            kept = [c for c, r in zip(CLAIMS, results, strict=True) if not _not_tested(r)]
            sensing.sensing_product(report, rows, kept, tested)
    for name, product in EXTRA_PRODUCTS:
        if name not in wanted:
            continue
        report.demote = 1 if (not paper and name in PAPER_PRODUCTS) else 0
        declared = product(report, rows)
        if declared:
            shown = [c for c in declared if not _not_tested(c)]
            untested += [c for c in declared if _not_tested(c)]
            if shown:
                table = pd.DataFrame([c.to_dict() for c in shown])
                report.add(
                    f"Claims of product ({name}):\n\n" + report.table(table, f"claims_{name}")
                )
    report.demote = 0
    if paper and per_study and "studies" in wanted:
        studies.study_product(report, rows, baseline)
    if not paper and not asked_paper:
        report.missing(
            "The paper's products (a)–(h) and its claims",
            "this experiment's setup is not the paper's ("
            + ", ".join(f"{n} = {v}" for n, v, _ in header.setup_differences(manifest))
            + "); list them in the experiment's `products` to compare with the paper",
        )
    if untested:
        table = pd.DataFrame([c.to_dict() for c in untested])
        report.table(table, "claims_not_tested")
        report.missing(
            f"{len(untested)} of the paper's claims",
            "not tested, as their rows did not run (listed in "
            "[a table](tables/claims_not_tested.csv))",
        )
    closing = report.omitted_section()
    if closing is not None:
        report.sections.append(closing)
    path = out / "REPORT.md"
    text = "\n\n".join(report.sections) + "\n"
    atomic_write(path, lambda p: p.write_text(text))
    return path


__all__ = [
    "CLAIMS",
    "PAPER_PRODUCTS",
    "PRODUCTS",
    "Product",
    "headline_table",
    "load_rows",
    "register_product",
    "write_report",
]
