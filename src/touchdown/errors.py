"""The one exception type for bad input: its message is the single line a user sees."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class TouchdownError(ValueError):
    """Bad input (a malformed terrain file, an unknown policy, a parameter out of range)."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` (difflib), or ``""``."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
