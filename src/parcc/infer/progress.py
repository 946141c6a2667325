"""Progress of a long search: a line on stderr, and a :class:`Watch` for callers on another thread.

:class:`Progress` draws a progress line on stderr for the command line.  A
:class:`Watch` lets another thread (a web server's) read how far a run is and
stop it: run the inference inside ``with watching(w):``, read
``w.snapshot()`` from anywhere, and ``w.cancel()`` makes the run raise
:class:`Cancelled` at its next :func:`checkpoint` (between solves, rounds and
candidate batches, so within about one planner time limit).

>>> w = Watch()
>>> with watching(w):
...     checkpoint("candidates", 1, 4)
>>> w.snapshot()["stage"], w.snapshot()["done"], w.snapshot()["total"]
('candidates', 1, 4)
>>> w.cancel()
>>> with watching(w):
...     checkpoint("round 1")
Traceback (most recent call last):
...
parcc.infer.progress.Cancelled: the inference was cancelled (during candidates)
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

from ..errors import InferenceError

__all__ = ["Progress", "StageLine", "Watch", "Cancelled", "watching", "checkpoint", "current"]


class Cancelled(InferenceError):
    """An inference run stopped because its :class:`Watch` was cancelled."""


class Watch:
    """How far one inference run is, and a switch that stops it; safe to read from any thread."""

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self.started = time.monotonic()
        self.stage = "starting"
        self.done: int | None = None
        self.total: int | None = None

    def report(self, stage: str, done: int | None = None, total: int | None = None) -> None:
        with self._lock:
            self.stage, self.done, self.total = stage, done, total

    def cancel(self) -> None:
        """Ask the run to stop at its next checkpoint."""
        self._stop.set()

    @property
    def cancelled(self) -> bool:
        return self._stop.is_set()

    def check(self) -> None:
        """Raise :class:`Cancelled` once :meth:`cancel` was called."""
        if self._stop.is_set():
            raise Cancelled(f"the inference was cancelled (during {self.stage})")

    def snapshot(self) -> dict[str, Any]:
        with self._lock:
            return {"stage": self.stage, "done": self.done, "total": self.total,
                    "seconds": round(time.monotonic() - self.started, 1), "cancelled": self.cancelled}


_WATCH: ContextVar[Watch | None] = ContextVar("parcc_infer_watch", default=None)


@contextmanager
def watching(w: Watch) -> Iterator[Watch]:
    """Run the block under ``w``: its checkpoints report to it and stop when it is cancelled."""
    token = _WATCH.set(w)
    try:
        yield w
    finally:
        _WATCH.reset(token)


def current() -> Watch | None:
    """The watch of this thread's run, if any (worker threads must be handed it)."""
    return _WATCH.get()


def checkpoint(stage: str | None = None, done: int | None = None, total: int | None = None) -> None:
    """Report ``stage`` to the current watch (if any) and stop if it was cancelled."""
    w = _WATCH.get()
    if w is None:
        return
    w.check()
    if stage is not None:
        w.report(stage, done, total)


class Progress:
    """A progress line on stderr for runs longer than ~2 s; silent when not a terminal.

    Call it with the number of steps just done; :meth:`close` ends the line.
    It also reports to the current :class:`Watch` and stops when it is cancelled.
    """

    def __init__(self, total: int, enabled: bool) -> None:
        self.total = max(total, 1)
        self.done = 0
        self.start = time.monotonic()
        self.enabled = enabled and sys.stderr.isatty()
        self.shown = False

    def __call__(self, n: int) -> None:
        self.done += n
        checkpoint("candidate clauses", self.done, self.total)
        if not self.enabled:
            return
        el = time.monotonic() - self.start
        if el < 2.0:
            return
        frac = min(1.0, self.done / self.total)
        bar = "#" * int(frac * 30)
        sys.stderr.write(f"\rinfer: [{bar:<30}] {frac:5.1%} {el:5.1f}s")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


class StageLine(Watch):
    """A :class:`Watch` that shows its stages on stderr, for runs longer than ~2 s; silent when not a terminal.

    For methods that report stages (``round 3: scoring rules 1200/19068``)
    rather than a count of candidates; :meth:`close` ends the line.
    """

    def __init__(self, enabled: bool = True) -> None:
        super().__init__()
        self.enabled = enabled and sys.stderr.isatty()
        self.shown = False

    def report(self, stage: str, done: int | None = None, total: int | None = None) -> None:
        super().report(stage, done, total)
        el = time.monotonic() - self.started
        if not self.enabled or el < 2.0:
            return
        count = f" {done}/{total}" if done is not None and total else ""
        sys.stderr.write(f"\rinfer: {stage}{count}  {el:5.1f}s".ljust(72))
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
