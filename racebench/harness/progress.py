"""Progress of long work, on a terminal and in a log.

On a terminal, :class:`Steps` is a rich progress bar whose line says what is being done now. When
stdout is not a terminal (a log file, CI, a cluster job) a rich bar prints nothing until it
ends, so :class:`Steps` prints a plain line per finished step instead::

    done 3/13: tum:Monza · cl → mintime: ok (152.3 s)

:func:`iteration_line` is the live line of an iterative solver (IPOPT's iterations): inside a
running :class:`Steps` on a terminal it is shown in place on the bar's line; otherwise it is a
plain line every ``every`` iterations (in a dask worker, on the worker's output).

Every command that shows progress uses this module (``bench run``, the ``gt`` expert-line build,
``bench dataset build``, ``bench train``, ``bench calibrate``), so they all behave alike.
"""

from __future__ import annotations

import contextlib
import time
from typing import Callable, Iterator

from rich.console import Console

PLAIN = {"markup": False, "emoji": False, "highlight": False, "soft_wrap": True}
"""How a plain line is printed: as it is (a track path like ``:ring.csv:`` is no emoji)."""
_open: list["Steps"] = []
"""The :class:`Steps` open in this process, innermost last (where a solver's line goes)."""


class Steps:
    """``total`` steps of work: ``now(text)`` says what is being done, ``done(what)`` ends a step.

    ``every``: not on a terminal, a line for every ``every``-th step (and the last) only.
    ``transient``: on a terminal, the bar disappears when the work ends.
    """

    def __init__(self, console: Console, total: int, label: str, *, every: int = 1, transient: bool = False):
        self.console, self.total, self.label = console, total, label
        self.every, self.transient = max(1, every), transient
        self.count = 0
        self.text = label
        self._bar = self._task = None
        self._last_s = time.perf_counter()

    @property
    def live(self) -> bool:
        """True when the progress is a bar updated in place (stdout is a terminal)."""
        return self._bar is not None

    def __enter__(self) -> "Steps":
        if self.console.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), console=self.console, transient=self.transient)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.label, total=self.total)
        _open.append(self)
        return self

    def __exit__(self, *exc) -> None:
        _open.remove(self)
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def now(self, text: str) -> None:
        """What is being done now: the bar's text on a terminal; nothing in a log."""
        self.text = text
        self.show(text)

    def show(self, text: str) -> None:
        """Show ``text`` on the bar's line for now (a solver's iteration), keeping :attr:`text`."""
        if self._bar is not None:
            self._bar.update(self._task, description=text)

    def done(self, what: str = "", seconds: float | None = None, completed: int | None = None) -> None:
        """A step ended: advance the bar, or print ``done i/N: what (t s)`` in a log.

        ``seconds``: the step's own time (default: since the previous line); ``completed``:
        jump to this count instead of advancing by one.
        """
        self.count = self.count + 1 if completed is None else completed
        if self._bar is not None:
            self._bar.update(self._task, completed=self.count)
        elif self.count % self.every == 0 or self.count == self.total:
            now = time.perf_counter()
            seconds = now - self._last_s if seconds is None else seconds
            self._last_s = now
            self.console.print(f"done {self.count}/{self.total}: {what or self.text} ({seconds:.1f} s)", **PLAIN)

    def print(self, text: str) -> None:
        """A line above the bar (or a plain line in a log); ``text`` may hold rich markup."""
        self.console.print(text, highlight=False)


@contextlib.contextmanager
def iteration_line(label: str, every: int) -> Iterator[Callable[[int, str], None]]:
    """``report(iteration, text)`` for one solve: in place on the open bar's line on a terminal,
    else ``label: text`` as a plain line every ``every`` iterations (and the first)."""
    steps = _open[-1] if _open else None
    if steps is not None and steps.live:
        base = steps.text

        def report(iteration: int, text: str) -> None:
            steps.show(f"{base} · {text}")

        try:
            yield report
        finally:
            steps.show(base)
        return
    out = steps.console if steps is not None else Console(soft_wrap=True)

    def report(iteration: int, text: str) -> None:
        if iteration % max(1, every) == 0:
            out.print(f"{label}: {text}", **PLAIN)

    yield report
