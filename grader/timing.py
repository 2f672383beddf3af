"""Where grading time goes (compile, first draw, render, compare, encode), and the CPU a submission may use."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager

PHASES = ("compile", "first_draw", "render", "compare", "encode")

_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")  # the unit of the times in /proc/<pid>/stat


class Timings:
    """Accumulated seconds per phase (for benchmarks; never used to decide a verdict)."""

    def __init__(self, on_phase: Callable[[str], None] | None = None) -> None:
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.on_phase = on_phase  # told each phase's name as it begins (the pool's worker watches "encode")

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        """Add the time spent inside the block to ``name``."""
        if self.on_phase is not None:
            self.on_phase(name)
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - start

    def reset(self) -> None:
        """Zero every phase."""
        self.seconds = dict.fromkeys(PHASES, 0.0)


def process_cpu_seconds(pid: int) -> float:
    """User and system CPU seconds of a process, every thread of it included (from /proc/<pid>/stat);
    OSError once the process is reaped."""
    with open(f"/proc/{pid}/stat", "rb") as fh:
        # The command name (field 2) is in parentheses and may hold spaces or ')': split after its last ')'.
        fields = fh.read().rsplit(b")", 1)[1].split()
    # fields[0] is field 3 of proc(5); utime, stime, cutime and cstime are fields 14 to 17.
    return sum(int(f) for f in fields[11:15]) / _CLOCK_TICKS


class Budget:
    """The CPU seconds one submission's programs may use in all, split across them as they start.

    Each program gets an equal share of what is left among the programs still to run: a program that
    loops cannot take its siblings' time, and what a quick program leaves goes to the ones after it.  A
    program with a verdict (not run again) keeps its charge at its place in the order.
    """

    def __init__(self, total: float) -> None:
        self.total = total
        self.charged: dict[str, float] = {}  # programs with a verdict -> the CPU seconds charged to them

    def share(self, programs: Sequence[str], program: str, used: Mapping[str, float]) -> float:
        """The seconds of ``program`` (one of ``programs``, in the order they run), when the programs run
        before it have ``used`` what they have."""
        index = programs.index(program) if program in programs else len(programs)
        spent = sum(self.charged.get(p, used.get(p, 0.0)) for p in programs[:index])
        still_to_run = 1 + sum(p not in self.charged for p in programs[index + 1:])
        return max(0.0, self.total - spent) / still_to_run
