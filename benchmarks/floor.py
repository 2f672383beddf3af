"""The floor: median seconds to grade the example submission in one warm process, with its breakdown.

Run: .venv/bin/python benchmarks/floor.py [--runs N] [--renderer egl|osmesa]

Each run grades the two-program example submission with a unique comment appended to every source,
so neither moderngl nor Mesa's shader cache can answer from a previous run (the driver's JIT runs
every time, as it would for a new student).  Reference renders are cached per process, as in service.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # this tree's grader, whichever is installed
from grader.assignment import find_assignment, load_assignment  # noqa: E402
from grader.grade import Grader  # noqa: E402
from grader.timing import PHASES  # noqa: E402

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "submission"


def variant(folder: Path, tag: str) -> Path:
    """A copy of the example whose sources differ by a comment (defeats every cache)."""
    for src in EXAMPLE.iterdir():
        (folder / src.name).write_text(src.read_text() + f"\n// run {tag}\n")
    return folder


def main() -> None:
    """Print the median and the per-phase breakdown."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--renderer", default=None)
    args = parser.parse_args()
    assignment = load_assignment(find_assignment("exercise4"))
    grader = Grader(assignment, backend=args.renderer)
    tag = f"{time.time_ns()}"
    with tempfile.TemporaryDirectory() as tmp:
        warm = Path(tmp) / "warm"
        warm.mkdir()
        variant(warm, tag + "-warm")
        grader.grade_paths([warm])  # references rendered and cached; the process is warm
        totals: list[float] = []
        phases: dict[str, list[float]] = {p: [] for p in PHASES}
        for i in range(args.runs):
            folder = Path(tmp) / f"run{i}"
            folder.mkdir()
            variant(folder, f"{tag}-{i}")
            grader.timings.reset()
            start = time.perf_counter()
            result = grader.grade_paths([folder])
            totals.append(time.perf_counter() - start)
            assert result.status == "graded" and result.score == 5.0, result.dumps()
            for p in PHASES:
                phases[p].append(grader.timings.seconds[p])
    checks = sum(len(t.checks) for t in assignment.tasks)
    print(f"renderer: {grader.gl.info.describe()}")
    print(f"submission: {EXAMPLE.name} (2 programs), {checks} checks per program, "
          f"{assignment.compare.size}x{assignment.compare.size}, runs={args.runs}")
    for p in PHASES:
        print(f"  {p:<11} {statistics.median(phases[p]) * 1000:8.1f} ms")
    other = statistics.median(totals) - sum(statistics.median(v) for v in phases.values())
    print(f"  {'other':<11} {max(other, 0.0) * 1000:8.1f} ms  (loading, binding, bookkeeping)")
    print(f"floor_median_s={statistics.median(totals):.4f}")
    grader.close()


if __name__ == "__main__":
    main()
