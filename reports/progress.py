"""Progress display for long work: one bar per stage with an overall ETA, or nothing.

The writer (:func:`trispec.reports.writer.write_outputs`) reports its stages through
a *progress hook*: any callable ``hook(stage, done, total)`` where ``stage`` names
the work (``"pictures 2008-10-14_hoekselijn/231507"``, ``"report"``), ``done`` is
the number of items finished and ``total`` the number of items of the stage.
:class:`ProgressBar` is such a hook that draws a text bar on a terminal (one line
redrawn in place).  It also keeps an *overall* count (:meth:`ProgressBar.overall`,
e.g. runs finished of runs to do) and shows its ETA on every line::

    pictures 2008-10-14_hoekselijn/231507   [######......] 12/40  0:03 | runs 2/8, ETA 0:41

A stage that reports nothing for a while (reading and syncing a run, the rheology
fits) still shows that it is alive: on a terminal a ticker thread redraws the line
every :data:`TICK_S` with the elapsed time.

When the stream is not a terminal (log files, CI) nothing is printed unless asked
(``always=True``, ``run --progress``); then one line per finished stage.  It never
writes into outputs, only to its stream.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Callable, TextIO

#: A progress hook: ``hook(stage, done, total)``.
ProgressHook = Callable[[str, int, int], None]
#: Seconds between redraws of a stage that reports nothing (terminal only).
TICK_S = 0.5
#: A stage shows its elapsed time once it has run this long [s].
SHOW_ELAPSED_S = 2.0


def null_progress(stage: str, done: int, total: int) -> None:
    """Show nothing (the hook of quiet mode)."""


def _clock(seconds: float) -> str:
    s = int(round(max(seconds, 0.0)))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ProgressBar:
    """Text progress bar per stage, with an overall ETA.

    Parameters
    ----------
    stream : file-like, default sys.stderr
    quiet : bool
        Show nothing.
    width : int
        Bar width [characters].
    tty : bool, optional
        Redraw in place (default: ``stream.isatty()``).
    always : bool
        Also print (one line per finished stage) when the stream is not a terminal;
        by default a non-terminal gets nothing.
    clock : callable
        Seconds, monotonic (tests pass a fake one).
    ticker : bool
        Redraw the open line every :data:`TICK_S` on a terminal (a thread).
    """

    def __init__(self, stream: TextIO | None = None, quiet: bool = False, width: int = 28,
                 tty: bool | None = None, always: bool = False, clock=time.monotonic,
                 ticker: bool = True):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.width = int(width)
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty()) if tty is None else bool(tty)
        self.always = bool(always)
        self.clock = clock
        self._open = None
        self._last = None
        self._state = None          # (stage, done, total) of the open line
        self._stage_t0 = {}
        self._overall = None        # (label, done, total)
        self._t0 = None
        self._lock = threading.Lock()
        self._ticker = None
        self._stop = threading.Event()
        self._use_ticker = ticker

    @property
    def active(self) -> bool:
        """Whether anything is shown at all."""
        return not self.quiet and (self.tty or self.always)

    # ----------------------------------------------------------------- text
    def line(self, stage: str, done: int, total: int) -> str:
        """Return the text of the bar for one state (without times)."""
        frac = 1.0 if total <= 0 else min(1.0, max(0.0, done / total))
        n = int(round(frac * self.width))
        return f"{stage:<44.44s} [{'#' * n}{'.' * (self.width - n)}] {done}/{total}"

    def eta(self) -> float | None:
        """Seconds left of the overall work (None before the first unit is done)."""
        if self._overall is None or self._t0 is None:
            return None
        _, done, total = self._overall
        if done <= 0 or total <= 0:
            return None
        elapsed = self.clock() - self._t0
        return elapsed * (total - done) / done

    def _suffix(self, stage: str) -> str:
        parts = []
        t0 = self._stage_t0.get(stage)
        if t0 is not None and self.clock() - t0 >= SHOW_ELAPSED_S:
            parts.append(f" {_clock(self.clock() - t0)}")
        if self._overall is not None:
            label, done, total = self._overall
            eta = self.eta()
            parts.append(f" | {label} {done}/{total}, ETA "
                         f"{'?' if eta is None else _clock(eta)}")
        return "".join(parts)

    # ----------------------------------------------------------------- hooks
    def overall(self, label: str, done: int, total: int) -> None:
        """Set the overall count (e.g. ``("runs", 2, 8)``) behind the ETA."""
        if self._t0 is None:
            self._t0 = self.clock()
        self._overall = (str(label), int(done), int(total))
        if self._state is not None and self.tty and self.active:
            self._draw(*self._state, force=True)

    def __call__(self, stage: str, done: int, total: int) -> None:
        """Show the state of ``stage``: ``done`` of ``total`` items."""
        if not self.active:
            return
        if self._t0 is None:
            self._t0 = self.clock()
        if stage not in self._stage_t0 or done == 0:
            self._stage_t0.setdefault(stage, self.clock())
        self._draw(stage, done, total)
        if self.tty and self._use_ticker and self._ticker is None:
            self._ticker = threading.Thread(target=self._tick, daemon=True,
                                            name="trispec-progress")
            self._ticker.start()

    def _draw(self, stage, done, total, force=False) -> None:
        finished = done >= total
        with self._lock:
            if self.tty:
                pct = 100 if total <= 0 else int(100 * done / total)
                if not finished and not force and (stage, pct) == self._last:
                    return  # redraw at most once per per cent
                self._last = (stage, pct)
                end = "\n" if finished else ""
                text = self.line(stage, done, total) + self._suffix(stage)
                self.stream.write("\r" + text + "\x1b[K" * (not finished) + end)
                self._open = None if finished else stage
                self._state = None if finished else (stage, done, total)
            elif finished:
                self.stream.write(self.line(stage, done, total) + self._suffix(stage) + "\n")
            if finished:
                self._stage_t0.pop(stage, None)
            self.stream.flush()

    def _tick(self) -> None:
        while not self._stop.wait(TICK_S):
            state = self._state
            if state is not None:
                try:
                    self._draw(*state, force=True)
                except (ValueError, OSError):  # stream closed
                    return

    def clear(self) -> None:
        """Blank the open line (before other text is printed); the next redraw, or the
        ticker, draws it again below that text.
        """
        with self._lock:
            if self._open and self.tty and not self.quiet:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
                self._last = None

    def close(self) -> None:
        """End an unfinished bar line and stop the ticker."""
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join(timeout=2 * TICK_S)
            self._ticker = None
        with self._lock:
            if self._open and self.tty and not self.quiet:
                self.stream.write("\n")
                self.stream.flush()
            self._open = None
            self._state = None


def stage_iter(items, stage: str, progress: ProgressHook | None):
    """Iterate over ``items`` (a sized collection), reporting each finished item."""
    items = list(items)
    hook = progress or null_progress
    total = len(items)
    hook(stage, 0, total)
    for i, item in enumerate(items, 1):
        yield item
        hook(stage, i, total)
