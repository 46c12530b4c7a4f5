"""The README's runnable Python block runs as written (issue 20, finding 10)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def python_api_block() -> str:
    """The ```python block of the README's "Python API" section."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert match, "the README's Python API section has no python block"
    return match.group(1)


def test_the_readme_python_block_runs_as_written(tmp_path):
    block = python_api_block()
    assert 'td.load_results("OUT")' in block
    # in a fresh interpreter (its registrations stay there) and a fresh folder (its OUT)
    done = subprocess.run(
        [sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "OUT" / "episodes").is_dir()
