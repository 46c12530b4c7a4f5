"""The progress bar of long commands (``run``/``reproduce``, ``train``): rich's, on stderr
like every status line, so that stdout stays the results (a table to pipe).
"""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


def progress_bar(
    label: str, unit: str = "", *after: Any, console: Console | None = None
) -> Progress:
    """``label  ━━━━  done/total [unit]  elapsed  ETA remaining  [after …]``, kept on screen
    when it ends; ``after`` are more rich columns (e.g. a ``TextColumn`` of a task field).
    """
    columns = [
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        *([TextColumn(unit)] if unit else []),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        *after,
    ]
    return Progress(*columns, transient=False, console=console or Console(stderr=True))
