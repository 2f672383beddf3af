"""Batch throughput: ``run_batch`` on N distinct submissions, cold (extraction, grading with feedback images,
the grade files) and again (everything from the cache), plus the HTML report.

Run: .venv/bin/python benchmarks/batch_throughput.py [--students 100]   (throughput.py prints it too)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from grader.assignment import find_assignment
from grader.batch import run_batch
from grader.report import write_report

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "submission"


def batch_figures(students: int, tag: str) -> tuple[float, float, float, float]:
    """(cold seconds, re-run seconds, report seconds, cold seconds without images) for ``students``
    Moodle-style folders of the example."""
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "class"
        for i in range(students):
            folder = source / f"Student {i}_{1000 + i}_assignsubmission_file_"
            folder.mkdir(parents=True)
            for path in sorted(EXAMPLE.iterdir()):
                (folder / path.name).write_bytes(path.read_bytes() + f"\n// {tag} {i}\n".encode())
        out = Path(tmp) / "out"
        assignment = find_assignment("exercise4")
        start = time.perf_counter()
        result = run_batch(source, assignment, out)
        cold = time.perf_counter() - start
        assert result.graded == students and all(r.status == "graded" for r in result.rows)
        report_start = time.perf_counter()
        write_report(result)
        report = time.perf_counter() - report_start
        start = time.perf_counter()
        again = run_batch(source, assignment, out)
        rerun = time.perf_counter() - start
        assert again.graded == 0
        start = time.perf_counter()
        bare = run_batch(source, assignment, Path(tmp) / "bare", images=False)
        plain = time.perf_counter() - start
        assert bare.graded == students
    return cold, rerun, report, plain


def main() -> None:
    """Print the batch figures."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--students", type=int, default=100, help="distinct submissions in the class")
    args = parser.parse_args()
    cold, rerun, report, plain = batch_figures(args.students, str(time.time_ns()))
    cores = len(os.sched_getaffinity(0))
    print(f"{f'batch, {cores} workers, {args.students} students, cold':<40} {args.students / cold:8.2f} "
          f"submissions/s   ({cold:.1f} s incl. pool start, unpacking, feedback images)")
    print(f"{'  the same without images (--no-report)':<40} {args.students / plain:8.2f} submissions/s   "
          f"({plain:.1f} s)")
    print(f"{'  re-run, all from the cache':<40} {rerun:8.2f} s")
    print(f"{'  report/index.html + student pages':<40} {report:8.2f} s")


if __name__ == "__main__":
    main()
