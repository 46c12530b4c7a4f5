"""The documentation in the repository: every section citation resolves in docs/model.md and
every relative link in README.md and docs/ points at a file (and heading) that exists."""

from __future__ import annotations

import re
from pathlib import Path

import click
import pytest

from touchdown.cli import cli

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "model.md"
#: "§3", "model §3", "model §3", and ranges "§1–§5", "§1-§3" (both ends and what lies between).
CITATION = re.compile(r"§(\d+)(?:\s*[–-]\s*§?(\d+))?")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _sources() -> list[Path]:
    return sorted((ROOT / "src" / "touchdown").rglob("*.py"))


def _help_texts() -> dict[str, str]:
    texts = {}
    with click.Context(cli, info_name="touchdown") as ctx:
        texts["touchdown"] = cli.get_help(ctx)
        for name, command in cli.commands.items():  # type: ignore[attr-defined]
            with click.Context(command, parent=ctx, info_name=name) as sub:
                texts[f"touchdown {name}"] = command.get_help(sub)
    return texts


def _cited(text: str) -> set[int]:
    out: set[int] = set()
    for match in CITATION.finditer(text):
        first = int(match.group(1))
        last = int(match.group(2)) if match.group(2) else first
        out.update(range(first, last + 1))
    return out


def _sections() -> set[int]:
    return {int(n) for n in re.findall(r"^## §(\d+) ", MODEL.read_text(), flags=re.M)}


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_model_has_sections_1_to_12_in_order():
    found = [int(n) for n in re.findall(r"^## §(\d+) ", MODEL.read_text(), flags=re.M)]
    assert found == list(range(1, 13))


def test_every_citation_resolves_in_docs_model():
    sections = _sections()
    texts = {str(p.relative_to(ROOT)): p.read_text() for p in [*_sources(), *_documents()]}
    texts.update(_help_texts())
    missing = {
        where: sorted(_cited(text) - sections)
        for where, text in texts.items()
        if _cited(text) - sections
    }
    assert missing == {}
    cited = set().union(*(_cited(t) for t in texts.values()))
    assert cited >= {1, 2, 3, 5, 9, 10}  # the test reads real citations, not nothing


def test_citation_forms():
    assert _cited("model §3 and model §10; §1–§5 and §2-§4") == {1, 2, 3, 4, 5, 10}


def test_help_texts_are_read():
    texts = _help_texts()
    assert {"touchdown run", "touchdown episode", "touchdown policies"} <= set(texts)
    assert "--sigma-noise" in texts["touchdown episode"]


@pytest.mark.parametrize("document", _documents(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(document):
    for target in LINK.findall(document.read_text()):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path, _, anchor = target.partition("#")
        resolved = (document.parent / path).resolve()
        assert resolved.exists(), f"{document.name}: link {target} points nowhere"
        if anchor and resolved.suffix == ".md":
            headings = re.findall(r"^#+ (.+)$", resolved.read_text(), flags=re.M)
            assert anchor in {slug(h) for h in headings}, f"{document.name}: no #{anchor}"


def test_readme_points_to_the_documentation():
    readme = (ROOT / "README.md").read_text()
    for name in ("docs/model.md", "docs/experiments.md", "docs/environment.md"):
        assert f"]({name})" in readme
