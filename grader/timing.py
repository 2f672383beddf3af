"""Where grading time goes: compile, first draw (the driver's JIT), render, compare, encode."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

PHASES = ("compile", "first_draw", "render", "compare", "encode")


class Timings:
    """Accumulated seconds per phase (for benchmarks; never used to decide a verdict)."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(PHASES, 0.0)

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        """Add the time spent inside the block to ``name``."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - start

    def reset(self) -> None:
        """Zero every phase."""
        self.seconds = dict.fromkeys(PHASES, 0.0)
