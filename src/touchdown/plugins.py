"""Modules holding a user's own registrations — scores, policies, terrain generators —
imported by name, so that the command line and every worker process of a run know them.

``touchdown --import mymodule run study.toml`` imports ``mymodule`` (found from the current
folder too) before the command runs; the experiment runner imports the same modules in each
of its worker processes and Dask workers before their first task.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

from touchdown.errors import TouchdownError

#: The modules imported so far, in order (what worker processes import too).
LOADED: list[str] = []
#: The sha256 of each imported module's source file as it was imported ("" without one).
DIGESTS: dict[str, str] = {}


def source_digest(name: str) -> str:
    """The sha256 of the source file of the imported module ``name`` ("" without one)."""
    path = getattr(sys.modules.get(name), "__file__", None)
    if not path or not Path(path).is_file():
        return ""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def loaded() -> dict[str, str]:
    """Each module imported so far with the digest of its source as imported, in order."""
    return {name: DIGESTS.get(name, "") for name in LOADED}


def load_plugins(names: Iterable[str], digests: Mapping[str, str] | None = None) -> None:
    """Import each module of ``names`` once; a failure is one :class:`TouchdownError` line.

    With ``digests`` (the run's :func:`loaded`, in a worker) a module whose source, as this
    process imported it, is not the run's is refused: a long-lived Dask worker keeps the
    copy it imported first, and its rows would silently be the old code's.
    """
    for name in names:
        if name not in LOADED:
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
            DIGESTS[name] = source_digest(name)
        if digests is not None and digests.get(name, "") != DIGESTS.get(name, ""):
            where = getattr(sys.modules.get(name), "__file__", None) or name
            raise TouchdownError(
                f"a worker holds another version of module {name!r} given to --import "
                f"({where}: it changed since the worker imported it, or it is another file); "
                "restart the Dask workers (Client.restart) or use a fresh cluster"
            )
