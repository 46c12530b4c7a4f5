"""UCT baselines of model §6: compiled search (``search``), a plain reference (``reference``)
and the policies built on them (``policies``). Imports the model and the scores only.

The compiled parts (and numba) are imported on first use of :class:`MCTSPolicy`,
:class:`SearchResult` or :func:`build_mcts_policy`, so naming the variants costs nothing.
"""

from typing import Any

from touchdown.mcts.settings import VARIANTS, MCTSSettings

_COMPILED_EXPORTS = ("MCTSPolicy", "SearchResult", "build_mcts_policy")


def __getattr__(name: str) -> Any:
    if name in _COMPILED_EXPORTS:
        from touchdown.mcts import policies

        return getattr(policies, name)
    raise AttributeError(f"module 'touchdown.mcts' has no attribute {name!r}")


__all__ = ["VARIANTS", "MCTSPolicy", "MCTSSettings", "SearchResult", "build_mcts_policy"]
