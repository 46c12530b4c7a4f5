"""Headless Chromium for the viewer's pages: the browser tests, the load-time benchmark and
the README's screenshot open pages through here (Playwright for Python, the ``browser``
extra, driving Debian's ``chromium``; Playwright's own browser download is never used).

``python -m touchdown.viewer.browser PAGE.html OUT.png [--frame T] [--width W]`` writes a
screenshot of a page at frame T.
"""

from __future__ import annotations

import argparse
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from touchdown.errors import TouchdownError

#: Chromium switches: headless, no sandbox (containers), and nothing that reaches the network.
CHROMIUM_ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
#: Where Debian's package puts the browser; ``TOUCHDOWN_CHROMIUM`` names another one.
DEFAULT_CHROMIUM = "/usr/bin/chromium"


def find_chromium() -> str | None:
    """The Chromium executable: ``$TOUCHDOWN_CHROMIUM``, Debian's, or ``chromium`` on PATH."""
    given = os.environ.get("TOUCHDOWN_CHROMIUM")
    for candidate in (given, DEFAULT_CHROMIUM, shutil.which("chromium")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    return None


def missing() -> str | None:
    """Why no browser can be had here (one line), or None when Playwright and Chromium are."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install 'touchdown[browser]')"
    if find_chromium() is None:
        return f"no chromium at {DEFAULT_CHROMIUM} or on PATH (apt-get install chromium)"
    return None


@contextmanager
def chromium() -> Iterator[Any]:
    """A running headless Chromium (a Playwright ``Browser``), closed on exit."""
    reason = missing()
    if reason is not None:
        raise TouchdownError(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=find_chromium(), args=list(CHROMIUM_ARGS))
        try:
            yield browser
        finally:
            browser.close()


def open_page(
    browser: Any, path: str | os.PathLike[str], width: int = 1400, height: int = 1000
) -> tuple[Any, list[str], float]:
    """Open ``path`` from ``file://`` in a new page and wait for ``window.viewerReady``.

    Returns ``(page, problems, ready_ms)``: ``problems`` collects console errors and page
    errors as they come (a list the caller may read later); ``ready_ms`` is the page's own
    ``performance.now()`` when it was ready (milliseconds since navigation began).
    """
    page = browser.new_page(viewport={"width": width, "height": height})
    problems: list[str] = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.on(
        "request",
        lambda r: (
            None
            if r.url.startswith(("file:", "data:", "blob:"))
            else problems.append(f"network request {r.url}")
        ),
    )
    page.goto(Path(path).resolve().as_uri())
    wait_for(page, "window.viewerReady === true")
    return page, problems, float(page.evaluate("window.viewerReadyMs"))


def wait_for(page: Any, expression: str, timeout: float = 60.0) -> None:
    """Poll ``expression`` in ``page`` until it is true (the pages' Content-Security-Policy
    forbids the ``eval`` that Playwright's ``wait_for_function`` needs).
    """
    deadline = time.monotonic() + timeout
    while not page.evaluate(expression):
        if time.monotonic() > deadline:
            raise TimeoutError(f"{expression} still false after {timeout:g} s")
        time.sleep(0.02)


def screenshot(
    page_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    frame: int | None = None,
    width: int = 1400,
) -> Path:
    """Write a PNG of the page at ``page_path`` (the episode viewer at ``frame``)."""
    with chromium() as browser:
        page, problems, _ = open_page(browser, page_path, width=width, height=900)
        if frame is not None:
            page.evaluate(f"window.viewer.setFrame({int(frame)})")
        time.sleep(0.1)
        page.screenshot(path=str(out), full_page=True)
        if problems:
            raise TouchdownError(f"{page_path}: {problems[0]}")
    return Path(out)


def _main() -> None:
    parser = argparse.ArgumentParser(description="Screenshot a touchdown viewer page.")
    parser.add_argument("page")
    parser.add_argument("out")
    parser.add_argument("--frame", type=int, default=None)
    parser.add_argument("--width", type=int, default=1400)
    args = parser.parse_args()
    print(screenshot(args.page, args.out, args.frame, args.width))


if __name__ == "__main__":
    _main()
