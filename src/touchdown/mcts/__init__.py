"""UCT baselines of SPEC §6: compiled search (``search``), a plain reference (``reference``)
and the policies built on them (``policies``). Imports the model and the scores only.
"""

from touchdown.mcts.policies import MCTSPolicy, SearchResult, build_mcts_policy
from touchdown.mcts.settings import VARIANTS, MCTSSettings

__all__ = ["VARIANTS", "MCTSPolicy", "MCTSSettings", "SearchResult", "build_mcts_policy"]
