"""One self-contained HTML page from a template of the package and the page's data.

The templates, scripts and style sheet are package resources (``touchdown/viewer/assets``);
every one is inlined, so the page needs no server and fetches nothing. The data goes in a
``<script type="application/json">`` element that the page's script parses.
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from touchdown.files import atomic_write


def asset(name: str) -> str:
    """The text of one of the viewer's package resources."""
    return resources.files("touchdown.viewer").joinpath("assets", name).read_text("utf-8")


def data_json(payload: dict[str, Any]) -> str:
    """``payload`` as JSON that is safe inside a ``<script>`` element (no ``</``, no NaN)."""
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False, ensure_ascii=False)
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def build_page(kind: str, payload: dict[str, Any]) -> str:
    """The page of ``kind`` (``episode`` or ``index``): its template with the shared style,
    its script and ``payload`` inlined.
    """
    template = asset(f"{kind}.html")
    parts = {
        "{{title}}": html.escape(str(payload.get("title", "touchdown"))),
        "{{style}}": asset("viewer.css"),
        "{{script}}": asset(f"{kind}.js"),
        "{{data}}": data_json(payload),
    }
    for key in ("{{title}}", "{{style}}", "{{script}}"):
        template = template.replace(key, parts[key])
    return template.replace("{{data}}", parts["{{data}}"])  # last: the data may hold anything


@dataclass(frozen=True)
class View:
    """A viewer page: ``html`` is the whole self-contained document.

    In Jupyter the object displays itself inline (``_repr_html_``: the page in a sandboxed
    ``iframe``, so its script and style stay apart from the notebook's); :meth:`save`
    writes it to a file that opens offline in any browser.
    """

    html: str
    title: str = "touchdown"
    height: int = 900

    def _repr_html_(self) -> str:
        """The page in an ``iframe`` of ``height`` pixels, its document inline (``srcdoc``)."""
        return (
            f'<iframe srcdoc="{html.escape(self.html, quote=True)}" '
            f'style="width:100%;height:{self.height}px;border:0" '
            'sandbox="allow-scripts" title="touchdown viewer"></iframe>'
        )

    @property
    def nbytes(self) -> int:
        """Size of the page in bytes (UTF-8)."""
        return len(self.html.encode("utf-8"))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the page to ``path`` atomically (a temporary file renamed when complete)."""
        return atomic_write(path, lambda tmp: tmp.write_text(self.html, encoding="utf-8"))
