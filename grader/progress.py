"""A progress bar for long runs: count, rate and ETA, redrawn in place on a terminal, plain lines otherwise."""

from __future__ import annotations

import time
from typing import TextIO


def _clock(seconds: float) -> str:
    seconds = max(0, int(seconds + 0.5))
    return f"{seconds // 60}:{seconds % 60:02d}"


class Progress:
    """Counts finished items; ``advance`` after each one, ``finish`` at the end."""

    def __init__(self, total: int, stream: TextIO, label: str = "grading", width: int = 30) -> None:
        self.total, self.stream, self.label, self.width = total, stream, label, width
        self.done = 0
        self.start = time.monotonic()
        self.tty = stream.isatty()
        self._last_step = -1  # the last tenth printed as a plain line

    def line(self) -> str:
        """The bar as text: ``grading [#####.....] 12/40  3.1/s  ETA 0:09``."""
        elapsed = time.monotonic() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        filled = self.width * self.done // self.total if self.total else self.width
        bar = "#" * filled + "." * (self.width - filled)
        return (f"{self.label} [{bar}] {self.done}/{self.total}  {rate:.1f}/s  "
                f"{'ETA ' + _clock(eta) if self.done < self.total else 'in ' + _clock(elapsed)}")

    def advance(self, count: int = 1) -> None:
        """Record finished items and redraw (a terminal) or print a line per tenth (a log)."""
        self.done += count
        if self.tty:
            self.stream.write("\r" + self.line())
            self.stream.flush()
            return
        step = 10 * self.done // self.total if self.total else 10
        if step != self._last_step:
            self._last_step = step
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def finish(self) -> None:
        """End the bar's line on a terminal."""
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
