"""Keep numba's on-disk caches of the compiled kernels in step with their sources.

numba's ``cache=True`` keys a cached function on its own file only: when a function calls a
compiled helper from another module (:mod:`touchdown.kernels`, :mod:`touchdown.mcts.rng`) and
only that module changes, the stale machine code is loaded again. So before any kernel
compiles, :func:`refresh` hashes every compiled module's source and, when the hash differs
from the one stored beside the caches, deletes the caches of all of them (they recompile once).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
#: The modules holding ``@njit(cache=True)`` functions that call one another.
COMPILED = (
    "kernels.py",
    "mcts/rng.py",
    "mcts/tree.py",
    "mcts/memo.py",
    "mcts/world.py",
    "mcts/frozen.py",
    "mcts/blackbox.py",
    "mcts/blackbox_local.py",
    "engine/batch.py",
    "deployable/predictive.py",
    "deployable/lookahead.py",
    "deployable/pomcpow.py",
)
_STAMP = _ROOT / "__pycache__" / "compiled-sources.sha256"


def sources_hash() -> str:
    """SHA-256 of the compiled modules' sources, in :data:`COMPILED` order."""
    digest = hashlib.sha256()
    for name in COMPILED:
        digest.update((_ROOT / name).read_bytes())
    return digest.hexdigest()


def refresh() -> bool:
    """Delete the kernels' caches if any compiled source changed since they were written;
    returns whether it did. A read-only install (nothing to delete or write) is left alone.
    """
    try:
        current = sources_hash()
        if _STAMP.is_file() and _STAMP.read_text() == current:
            return False
        for name in COMPILED:
            folder = (_ROOT / name).parent / "__pycache__"
            for cached in (*folder.glob("*.nbi"), *folder.glob("*.nbc")):
                cached.unlink(missing_ok=True)
        _STAMP.parent.mkdir(exist_ok=True)
        _STAMP.write_text(current)
    except OSError:
        return False
    return True
