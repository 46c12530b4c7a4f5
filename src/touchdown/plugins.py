"""Modules holding a user's own registrations — scores, policies, terrain generators —
imported by name, so that the command line and every worker process of a run know them.

``touchdown --import mymodule run study.toml`` imports ``mymodule`` (found from the current
folder too) before the command runs; the experiment runner imports the same modules in each
of its worker processes and Dask workers before their first task.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Iterable

from touchdown.errors import TouchdownError

#: The modules imported so far, in order (what worker processes import too).
LOADED: list[str] = []


def load_plugins(names: Iterable[str]) -> None:
    """Import each module of ``names`` once; a failure is one :class:`TouchdownError` line."""
    for name in names:
        if name in LOADED:
            continue
        here = os.getcwd()
        if here not in sys.path:
            sys.path.insert(0, here)
        try:
            importlib.import_module(name)
        except Exception as exc:  # the user's module: say which one failed and why
            raise TouchdownError(
                f"cannot import module {name!r} given to --import: {type(exc).__name__}: {exc}"
            ) from None
        LOADED.append(name)
