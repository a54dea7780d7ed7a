"""The one progress display of the ``shm`` command line (docs/spec/interfaces.md: long work shows a progress bar
on stderr when stderr is a terminal).

A rich ``Progress`` on stderr, shown only when stderr is a terminal and the command was not asked for ``--json``
(so captured or piped output never holds control sequences). Without a display every method is a no-op: the
commands drive it unconditionally.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.console import Console
    from rich.progress import Progress


def wanted(args) -> bool:
    """Whether the command of ``args`` shows progress: stderr is a terminal and ``--json`` was not given."""
    return sys.stderr.isatty() and not getattr(args, "json", False)


class Display:
    """Tasks of one progress display; ``progress`` None means no display (every call does nothing)."""

    def __init__(self, progress: Progress | None):
        self._progress = progress

    @property
    def shown(self) -> bool:
        return self._progress is not None

    def add(self, description: str, total: int | None = None) -> int | None:
        """A new task (a bar with ``total`` steps, or a pulsing bar when the amount of work is unknown)."""
        if self._progress is None:
            return None
        return self._progress.add_task(description, total=total)

    def update(self, task: int | None, *, description: str | None = None, completed: int | None = None,
               total: int | None = None) -> None:
        if self._progress is None or task is None:
            return
        fields = {"description": description, "completed": completed, "total": total}
        self._progress.update(task, **{key: value for key, value in fields.items() if value is not None})

    def advance(self, task: int | None, steps: int = 1) -> None:
        if self._progress is not None and task is not None:
            self._progress.advance(task, steps)

    def finish(self, task: int | None) -> None:
        """Mark the task complete (a task of unknown size gets a total of 1 so its bar ends full)."""
        if self._progress is None or task is None:
            return
        total = self._progress.tasks[self._task_index(task)].total or 1
        self._progress.update(task, total=total, completed=total)

    def _task_index(self, task: int) -> int:
        return next(i for i, t in enumerate(self._progress.tasks) if t.id == task)


@contextmanager
def progress_display(enabled: bool, *, console: Console | None = None) -> Iterator[Display]:
    """A display on ``console`` (default: stderr) when ``enabled``, else a display that shows nothing."""
    if not enabled:
        yield Display(None)
        return
    # rich only when a display is shown: every command module imports this one at `shm` start-up (~0.1 s)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    columns = (SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    with Progress(*columns, console=console or Console(stderr=True)) as progress:
        yield Display(progress)
