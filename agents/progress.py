"""One progress bar for every long command (rich, on stderr; a no-op when disabled)."""

from __future__ import annotations

from typing import Any

__all__ = ["progress_bar"]


def progress_bar(enabled: bool = True, transient: bool = False) -> Any:
    """A :class:`rich.progress.Progress` on stderr with a bar, ``done/total`` and elapsed time.

    Args:
        enabled: ``False`` gives the same object, disabled (nothing is drawn).
        transient: Remove the bar when it finishes.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        disable=not enabled,
        transient=transient,
    )
