"""Size and load time of viewer pages (issue 21): file size of the page, time to build it
in Python, and time until the page is ready in headless Chromium (``window.viewerReady``,
measured by the page's own ``performance.now()`` from the start of navigation, median of
``--repeat`` fresh loads), plus the time of one frame step and one hover.

Cases: 30×30 z0 = 30 with three policies (the issue's target: ≤ 1 s, ≤ 3 MB), 200×200 with
z0 = 30 and with z0 = 100 (downsampled display, full-resolution hover).
Needs the ``browser`` extra and Debian's chromium. Run:
``.venv/bin/python benchmarks/view_size.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from touchdown import Params, make_terrain, view
from touchdown.viewer.browser import chromium, open_page

CASES = (
    ("30x30, z0 30", Params(), "mean,cvar:explore:alpha=0.25,mcts-belief"),
    ("200x200, z0 30", Params(rows=200, cols=200), "mean,cvar:explore:alpha=0.25,entropic-max"),
    (
        "200x200, z0 100",
        Params(rows=200, cols=200, z0=100),
        "mean,cvar:explore:alpha=0.25,entropic-max",
    ),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="page loads per case")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    header = "| case | policies | file MB | build s | ready ms (median) | step ms | hover ms |"
    print(header)
    print("|---|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp, chromium() as browser:
        blank = Path(tmp) / "blank.html"  # the browser's own floor: a page that only says ready
        blank.write_text(
            "<!DOCTYPE html><script>window.viewerReadyMs = performance.now();"
            " window.viewerReady = true;</script>"
        )
        floor = []
        for _ in range(args.repeat):
            page, _, ms = open_page(browser, blank)
            floor.append(ms)
            page.close()
        ready_ms = statistics.median(floor)
        print(f"| empty page (browser floor) | — | 0.00 | — | {ready_ms:.0f} | — | — |")
        for name, params, policies in CASES:
            t0 = time.perf_counter()
            page_html = view(make_terrain(params, args.seed), policies, params=params)
            build = time.perf_counter() - t0
            path = Path(tmp) / "v.html"
            page_html.save(path)
            ready = []
            for _ in range(args.repeat):
                page, problems, ms = open_page(browser, path)
                ready.append(ms)
                if problems:
                    raise SystemExit(f"{name}: {problems[0]}")
                step = page.evaluate(
                    "(() => { const t0 = performance.now();"
                    " for (let t = 1; t <= 10; t++) window.viewer.setFrame(t);"
                    " return (performance.now() - t0) / 10; })()"
                )
                box = page.locator('canvas[data-kind="mu"][data-policy="0"]').bounding_box()
                t1 = time.perf_counter()
                for k in range(10):
                    page.mouse.move(box["x"] + 5 + 7 * k, box["y"] + 5 + 6 * k)
                hover = (time.perf_counter() - t1) / 10 * 1e3
                page.close()
            print(
                f"| {name} | {policies} | {page_html.nbytes / 1e6:.2f} | {build:.1f} | "
                f"{statistics.median(ready):.0f} | {step:.1f} | {hover:.1f} |"
            )


if __name__ == "__main__":
    main()
