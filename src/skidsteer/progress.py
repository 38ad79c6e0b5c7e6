"""Progress of the long commands on stderr:
``[i/n] what ━━━━ 2.5/s elapsed 0:00:12 left 0:01:30``.

A thin adapter over :mod:`rich.progress` (the rate in steps a second and the time left, both
from rich's speed estimate over the steps done so far, and the elapsed time). The library's
long functions take a plain callback
``progress(done, total, what)`` (:class:`Steps` is one), so they depend on nothing here. On a
terminal the line is redrawn in place, as wide as the terminal; elsewhere (a log, a pipe, CI)
it is printed as plain text, one line a stage: when the step's name changes, at every tenth
of the total and at the end, never cut to a width.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from rich.console import Console
from rich.progress import (
    BarColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text


class RateColumn(ProgressColumn):
    """Steps a second, ``2.5/s`` (three significant figures; ``-/s`` until rich has a speed
    estimate, after the second update)."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-/s" if speed is None else f"{speed:.3g}/s")


class Steps:
    """A ``progress(done, total, what)`` callback that shows ``[done/total] what``, a bar, the
    rate (steps a second), the elapsed time and the time left. Use as a context manager (the
    display stops on exit).

    Parameters
    ----------
    description : str
        What is counted, shown until the first update names the step.
    file : file-like, optional
        Where to write (default ``sys.stderr``).
    clock : callable, optional
        Seconds, monotonic (default rich's ``time.monotonic``); for tests.
    """

    def __init__(self, description: str = "", file=None,
                 clock: Callable[[], float] | None = None):
        self.console = Console(file=file or sys.stderr, highlight=False, soft_wrap=True)
        kw = {"get_time": clock} if clock is not None else {}
        self.progress = Progress(
            TextColumn("[{task.completed}/{task.total}]", markup=False),
            TextColumn("{task.description}", markup=False), BarColumn(bar_width=20),
            RateColumn(), TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"),
            TimeRemainingColumn(), console=self.console, **kw)
        self.description = description
        self.task = None
        self._printed: tuple[str, int] | None = None  # (what, done) of the last plain line
        self._columns = (RateColumn(), TimeElapsedColumn(), TimeRemainingColumn())

    def __enter__(self) -> Steps:  # noqa: PYI034 (a plain class, not subclassed)
        if self.console.is_terminal:  # elsewhere each update prints its own line
            self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.console.is_terminal:
            self.progress.stop()

    def __call__(self, done: int, total: int, what: str | None = None) -> None:
        """``done`` of ``total`` steps finished; ``what`` is the step now under way."""
        desc = self.description if what is None else what
        if self.task is None:
            self.task = self.progress.add_task(desc, total=total, completed=done)
        else:
            self.progress.update(self.task, total=total, completed=done, description=desc)
        if not self.console.is_terminal and self._new_line(desc, done, total):
            self._printed = (desc, done)
            task = self.progress.tasks[self.task]
            rate, elapsed, left = (c.render(task).plain for c in self._columns)
            self.console.file.write(f"[{done}/{total}] {desc} {rate} elapsed {elapsed} "
                                    f"left {left}\n")
            self.console.file.flush()

    def _new_line(self, what: str, done: int, total: int) -> bool:
        """Off a terminal: a line for a new step name, each tenth of the total, the end."""
        if self._printed is None or done >= total or what != self._printed[0]:
            return True
        return done - self._printed[1] >= max(total, 1) / 10


__all__ = ["Steps"]
