"""A one-line text progress bar for the experiments' drivers (Table I and campaigns)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["TextProgress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``seconds`` as ``42s``, ``3m05s`` or ``1h02m`` (whole seconds, rounded)."""
    s = max(int(round(seconds)), 0)
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


class TextProgress:
    """A one-line text progress bar: ``label [#####-----]  40%  ETA 1m20s  note``.

    On a terminal the line is redrawn in place (``\\r``), at most every
    ``min_interval`` seconds. Elsewhere (a log file, CI) nothing is redrawn: each
    :meth:`log` (one finished run) is one line with the count and the ETA, and
    :meth:`finish` prints the finished bar, so a log shows progress without
    thousands of redraws. The ETA is the elapsed time times what is left over what
    is done (``--`` before anything is done); the finished bar shows the time taken.
    """

    def __init__(
        self,
        label: str,
        total: float = 1.0,
        stream: TextIO | None = None,
        width: int = 24,
        min_interval: float = 0.1,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.total = max(float(total), 1e-12)
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.min_interval = min_interval
        self.clock = clock
        self.done = 0.0
        self._start = clock()
        self._last_draw = 0.0
        self._finished = False
        isatty = getattr(self.stream, "isatty", None)
        self.live = bool(isatty and isatty())

    def eta(self) -> str:
        """``ETA 1m20s`` while running, ``ETA --`` before any progress, ``in 3m05s`` once
        finished."""
        elapsed = self.clock() - self._start
        if self._finished or self.done >= self.total:
            return f"in {format_duration(elapsed)}"
        if self.done <= 0:
            return "ETA --"
        return f"ETA {format_duration(elapsed * (self.total - self.done) / self.done)}"

    def render(self, note: str = "") -> str:
        frac = min(max(self.done / self.total, 0.0), 1.0)
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        line = f"{self.label} [{bar}] {frac * 100:3.0f}%  {self.eta()}"
        return line + (f"  {note}" if note else "")

    def update(self, done: float, note: str = "", force: bool = False) -> None:
        """Set the amount done (0..total) and redraw if it is time to."""
        self.done = done
        if not self.live or self._finished:
            return
        now = self.clock()
        if force or now - self._last_draw >= self.min_interval:
            self._last_draw = now
            self.stream.write("\r" + self.render(note) + "\x1b[K")
            self.stream.flush()

    def log(self, text: str) -> None:
        """One finished item: off a terminal a line ``label: text  (done/total, ETA)``;
        on a terminal nothing (the bar shows it)."""
        if self.live or self._finished:
            return
        count = f"{self.done:.0f}/{self.total:.0f}"
        self.stream.write(f"{self.label}: {text}  ({count}, {self.eta()})\n")
        self.stream.flush()

    def finish(self, note: str = "", complete: bool = True) -> None:
        """Draw the full bar and end its line (once). ``complete=False`` (stopped early,
        e.g. by Ctrl-C) draws the bar at the amount done instead of full."""
        if self._finished:
            return
        self._finished = True
        if complete:
            self.done = self.total
        self.stream.write(
            ("\r" if self.live else "") + self.render(note) + ("\x1b[K" if self.live else "") + "\n"
        )
        self.stream.flush()
