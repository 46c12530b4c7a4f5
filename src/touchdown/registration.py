"""Registration of ``touchdown/SiteSelection-v0`` with Gymnasium, importable cheaply.

Three ways reach :func:`register_env`, and it is idempotent so any combination is harmless:

- ``import touchdown.env`` (and so ``import touchdown``) calls it;
- Gymnasium 0.26–0.29 call it on ``import gymnasium`` through the ``gymnasium.envs`` entry
  point group declared in ``pyproject.toml`` (namespace ``touchdown``), so
  ``gymnasium.make("touchdown/SiteSelection-v0")`` works without importing touchdown;
- Gymnasium 1.0 removed that plugin loader; there the id with a module prefix,
  ``gymnasium.make("touchdown.env:touchdown/SiteSelection-v0")``, imports and registers it
  in a fresh interpreter.

This module imports nothing heavy at import time: the entry point runs while Gymnasium itself
is still being imported.
"""

from __future__ import annotations

#: Registered id of the environment.
ENV_ID = "touchdown/SiteSelection-v0"
#: Where Gymnasium finds the single environment and the vector environment.
ENTRY_POINT = "touchdown.env:SiteSelectionEnv"
VECTOR_ENTRY_POINT = "touchdown.vector_env:make_vector_env"


def register_env() -> None:
    """Register ``touchdown/SiteSelection-v0`` (and its vector entry point) once."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT)
