"""Re-decide every claim of a results folder under bootstrap seeds 0–9 and count the verdicts
that change (model §8; issue 19). A verdict must not depend on the bootstrap seed: the count
printed last must be 0.

Every claim the report decides is re-decided from the stored rows of ``OUT`` (no episode is
run): the claims table (f), its re-test under ``gaussian`` (g), the physical-terrain claims (h)
and the deployable planners' claims (i) — each where its rows exist, so a folder still being
written is re-decided on what it holds. Run:
``.venv/bin/python benchmarks/verdict_stability.py OUT [--seeds 10] [--claims REGEX]
[--products f,g,h,i] [--jobs N]``
(``--claims`` re-decides only the claims whose text matches REGEX, e.g. the ones that changed
before; every product is still evaluated, only the table and the count are filtered.
``--products`` evaluates only the products named. ``--jobs`` decides the seeds in N worker
processes forked after the rows are loaded, so they share them: at 20,000 grids a seed of
every product costs about 20 CPU-minutes.)
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import os
import re
import time
from collections.abc import Sequence
from dataclasses import replace

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from touchdown.experiments.report import CLAIMS, load_rows  # noqa: E402
from touchdown.experiments.report.base import Rows  # noqa: E402
from touchdown.experiments.report.claims import (  # noqa: E402
    CLAIM_RESAMPLES,
    LEVEL,
    MAX_RESAMPLES,
    TOLERANCE,
    ClaimResult,
    evaluate,
)
from touchdown.experiments.report.deployable import deployable_claims  # noqa: E402
from touchdown.experiments.report.physical import physical_claims  # noqa: E402

PRODUCTS = ("f", "g", "h", "i")


def every_claim(rows: Rows, products: Sequence[str] = PRODUCTS) -> list[tuple[str, ClaimResult]]:
    """(product, claim) for every claim the report decides on ``rows``, of ``products``."""
    out = []
    if "f" in products:
        out += [("f", c) for c in evaluate(CLAIMS, rows)]
    if "g" in products and "gaussian" in rows.sensors:
        out += [("g", c) for c in evaluate(CLAIMS, rows.for_sensor("gaussian"))]
    lunar = rows.all[(rows.all["terrain"] != "smooth") & (rows.all["role"] == "eval")]
    if "h" in products and not lunar.empty:
        out += [("h", c) for c in physical_claims(lunar, rows.beta, rows.seed)]
    if "i" in products:
        out += [("i", c) for c in deployable_claims(rows)]
    return out


#: The loaded rows and the run's settings, set before the worker processes fork.
_SHARED: dict[str, object] = {}


def _decide(seed: int) -> tuple[int, float, list[tuple[str, ClaimResult]]]:
    """Every wanted claim under bootstrap ``seed``, and the seconds it took."""
    base, products, wanted = _SHARED["base"], _SHARED["products"], _SHARED["wanted"]
    assert isinstance(base, Rows) and isinstance(wanted, re.Pattern)
    tick = time.perf_counter()
    decided = [
        (p, c) for p, c in every_claim(replace(base, seed=seed, cache={}), products)  # type: ignore[arg-type]
        if wanted.search(c.claim)
    ]  # fmt: skip
    return seed, time.perf_counter() - tick, decided


def main(argv: list[str] | None = None) -> int:
    """Print each claim's verdict under seed 0, the seeds under which it differs, and the
    number of verdicts that changed; return 1 if any did.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="a results folder (OUT of touchdown run)")
    parser.add_argument("--seeds", type=int, default=10, help="bootstrap seeds 0 … N−1")
    parser.add_argument("--claims", default="", help="only claims whose text matches REGEX")
    parser.add_argument(
        "--products", default=",".join(PRODUCTS), help="products to re-decide (default f,g,h,i)"
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes over the seeds")
    args = parser.parse_args(argv)
    products = tuple(p.strip() for p in args.products.split(",") if p.strip())
    unknown = sorted(set(products) - set(PRODUCTS))
    if unknown:
        parser.error(f"unknown products {', '.join(unknown)} (known: {', '.join(PRODUCTS)})")
    start = time.perf_counter()
    base = load_rows(args.out)
    _SHARED.update(base=base, products=products, wanted=re.compile(args.claims))
    print(f"# {args.out}: {len(base.all)} episodes; {CLAIM_RESAMPLES} resamples "
          f"(doubled up to {MAX_RESAMPLES:,} near a threshold), "
          f"level {LEVEL:g} per side (Holm), tie tolerance {TOLERANCE:g}")  # fmt: skip
    print(f"# products {', '.join(products)}; {args.jobs} job(s)", flush=True)
    by_seed: dict[int, list[tuple[str, ClaimResult]]] = {}
    pool = multiprocessing.get_context("fork").Pool(args.jobs) if args.jobs > 1 else None
    with pool or contextlib.nullcontext():
        runs = (
            pool.imap_unordered(_decide, range(args.seeds))
            if pool
            else map(_decide, range(args.seeds))
        )
        for seed, seconds, claims in runs:
            by_seed[seed] = claims
            print(f"# seed {seed}: {len(claims)} claims in {seconds:.1f} s", flush=True)
    decided = [by_seed[seed] for seed in range(args.seeds)]
    first = decided[0]
    changed = 0
    print(f"| {'product':<7} | {'verdict (seed 0)':<28} | {'seeds that differ':<17} | claim")
    print(f"|{'-' * 9}|{'-' * 30}|{'-' * 19}|{'-' * 40}")
    for n, (product, claim) in enumerate(first):
        moved = [s for s in range(1, args.seeds) if decided[s][n][1].verdict != claim.verdict]
        changed += len(moved)
        seeds = ", ".join(str(s) for s in moved) or "none"
        print(f"| {product:<7} | {claim.verdict[:28]:<28} | {seeds:<17} | {claim.claim[:110]}")
    close = sum("borderline at" in c.numbers for run in decided for _, c in run)
    print(f"\nborderline claims (a piece within Monte Carlo error at {MAX_RESAMPLES:,} "
          f"resamples, not resolved): {close} of {sum(len(run) for run in decided)}")  # fmt: skip
    total = len(first) * (args.seeds - 1)
    print(f"\nverdicts changed: {changed} of {total} (claims x seeds 1-{args.seeds - 1} "
          f"against seed 0), in {time.perf_counter() - start:.0f} s")  # fmt: skip
    return 1 if changed else 0


if __name__ == "__main__":
    raise SystemExit(main())
