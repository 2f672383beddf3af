"""Grading a whole class: unpack the submissions, grade what is new through the pool, write the grade files.

``DIR`` after a run:

- ``submissions/<student>/``: each student's files, unpacked safely (``grader.extract``);
- ``cache/<key>.json``: one result document per (content hash, assignment version), written as each
  submission finishes, so an interrupted run resumes and a re-run grades only what is new;
- ``grades.csv``: student, name, points per task, score, bonus, status;
- ``results.jsonl``: one line per student, ``{"student", "name", "result"}`` where ``result`` is the
  unchanged result document of ``shadergrade grade --json`` (``null`` with an ``"error"`` when the grader
  itself failed on that submission);
- ``refused.csv``: every entry that was not unpacked, with the reason.
"""

from __future__ import annotations

import concurrent.futures
import csv
import hashlib
import io
import json
import os
import shutil
import time
from collections import Counter
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from grader.assignment import Assignment, load_assignment
from grader.csvsafe import safe_cell
from grader.extract import Extraction, Refusal, Student, content_hash, extract
from grader.progress import Progress
from grader.results import GradeResult

Document = dict[str, Any]
FAILED = "grader_failed"  # the status column of a submission the grader itself failed on


@dataclass
class Row:
    """One student's outcome: their result document, or the grader's own failure."""

    student: Student
    digest: str
    document: Document | None
    error: str | None = None
    cached: bool = False

    @property
    def result(self) -> GradeResult | None:
        """The document, read (``GradeResult.from_json``); None where the grader failed."""
        return GradeResult.from_json(self.document) if self.document is not None else None

    @property
    def status(self) -> str:
        """The document's status, or ``grader_failed``."""
        graded = self.result
        return graded.status if graded is not None else FAILED

    @property
    def images(self) -> Path:
        """Where this student's feedback images are (``DIR/report/students/<student>/img``)."""
        return self.student.folder.parent.parent / "report" / "students" / self.student.folder.name / "img"


@dataclass
class BatchResult:
    """The class's rows (ordered by student id), the refused entries, and how the run went."""

    assignment: Assignment
    out: Path
    rows: list[Row]
    refused: list[Refusal]
    graded: int
    cached: int
    seconds: float


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8", newline="")
    os.replace(tmp, path)


def _cache_path(out: Path, digest: str, assignment: Assignment) -> Path:
    key = hashlib.sha256(f"{digest}\0{assignment.id}\0{assignment.version}".encode()).hexdigest()
    return out / "cache" / f"{key}.json"


def _cached(row: Row, path: Path, images: bool) -> Document | None:
    if not path.is_file():
        return None
    document: Document = json.loads(path.read_text(encoding="utf-8"))
    if images and document.get("status") == "graded" and not row.images.is_dir():
        return None  # the report needs its images: grade again rather than show none
    return document


def run_batch(source: Path, assignment_path: Path, out: Path, *, jobs: int | None = None, force: bool = False,
              id_pattern: str | None = None, timeout: float = 20.0, renderer: str | None = None,
              stream: TextIO | None = None, images: bool = True) -> BatchResult:
    """Grade every student's submission in ``source`` into ``out``.

    Args:
        source: a folder or zip of per-student folders or files (an LMS bulk download).
        assignment_path: the assignment folder.
        out: the output folder (created; only what this module owns in it is replaced).
        jobs: grading workers; None means one per core.
        force: grade every submission again, ignoring the cache.
        id_pattern: overrides how the student id is read from a name (see ``grader.extract.extract``).
        timeout: CPU seconds a submission's programs may use in all (see ``grader.pool``).
        renderer: the GL backend, as for the pool.
        stream: where the progress bar goes (None: nowhere).
        images: write each student's feedback images (for the report; about half the grading time).

    Returns:
        The rows in student order; ``grades.csv``, ``results.jsonl`` and ``refused.csv`` are written.
    """
    start = time.monotonic()
    assignment = load_assignment(assignment_path)
    out.mkdir(parents=True, exist_ok=True)
    (out / "cache").mkdir(exist_ok=True)
    extraction: Extraction = extract(source, out / "submissions", id_pattern)
    rows: list[Row] = []
    todo: list[tuple[Row, Path]] = []
    for student in extraction.students:
        row = Row(student, content_hash(student.folder), None)
        path = _cache_path(out, row.digest, assignment)
        document = None if force else _cached(row, path, images)
        if document is not None:
            row.document, row.cached = document, True
        else:
            todo.append((row, path))
        rows.append(row)
    if todo:
        _grade(todo, assignment_path, jobs, timeout, renderer, stream, images)
    result = BatchResult(assignment, out, rows, extraction.refused, len(todo), len(rows) - len(todo),
                         time.monotonic() - start)
    write_outputs(result)
    return result


def _grade(todo: list[tuple[Row, Path]], assignment_path: Path, jobs: int | None, timeout: float,
           renderer: str | None, stream: TextIO | None, images: bool) -> None:
    from grader.pool import GradingPool

    progress = Progress(len(todo), stream) if stream is not None else None
    pool = GradingPool(assignment_path, workers=jobs, program_timeout=timeout, renderer=renderer)
    try:
        futures: dict[Future[Document], tuple[Row, Path]] = {}
        for row, path in todo:
            if row.images.exists():
                shutil.rmtree(row.images)
            futures[pool.submit_paths([row.student.folder], row.images if images else None)] = (row, path)
        for future in concurrent.futures.as_completed(futures):
            row, path = futures[future]
            try:
                row.document = future.result()
            except Exception as exc:  # the grader's fault on this one submission: the batch goes on
                row.error = f"the grader failed: {exc}"
            else:
                _write_atomic(path, json.dumps(row.document, ensure_ascii=False))
            if progress is not None:
                progress.advance()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.close()
        if progress is not None:
            progress.finish()


def _number(value: float) -> str:
    return f"{value:g}"


def grades_csv(result: BatchResult) -> str:
    """``grades.csv``: student, name, points per task, score, bonus, status."""
    tasks = [t.id for t in result.assignment.tasks]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["student", "name", *tasks, "score", "bonus", "status"])
    for row in result.rows:
        graded = row.result
        if graded is None:
            writer.writerow([safe_cell(row.student.id), safe_cell(row.student.name), *([""] * len(tasks)), "", "",
                             row.status])
            continue
        points = {t.id: t.points for t in graded.tasks}
        writer.writerow([safe_cell(row.student.id), safe_cell(row.student.name),
                         *(_number(points.get(t, 0.0)) for t in tasks),
                         _number(graded.score), _number(graded.bonus_score), graded.status])
    return buffer.getvalue()


def results_jsonl(result: BatchResult) -> str:
    """``results.jsonl``: ``{"student", "name", "result"}`` per line, the document itself unchanged."""
    lines = []
    for row in result.rows:
        line: dict[str, Any] = {"student": row.student.id, "name": row.student.name, "result": row.document}
        if row.error is not None:
            line["error"] = row.error
        lines.append(json.dumps(line, ensure_ascii=False, separators=(",", ":")) + "\n")
    return "".join(lines)


def write_outputs(result: BatchResult) -> None:
    """Write ``grades.csv``, ``results.jsonl`` and ``refused.csv`` into the output folder."""
    _write_atomic(result.out / "grades.csv", grades_csv(result))
    _write_atomic(result.out / "results.jsonl", results_jsonl(result))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["entry", "student", "reason"])
    for refusal in result.refused:
        writer.writerow([safe_cell(refusal.entry), safe_cell(refusal.student or ""), safe_cell(refusal.reason)])
    _write_atomic(result.out / "refused.csv", buffer.getvalue())


def summary(result: BatchResult, extra: list[str] | None = None) -> str:
    """A one-screen summary: counts by status, scores, per-task pass rates, refusals, where the files are."""
    rows = result.rows
    statuses = Counter(r.status for r in rows)
    results = [r.result for r in rows]
    scores = [g.score for g in results if g is not None]
    lines = [f"{len(rows)} submissions of {result.assignment.id} in {result.seconds:.1f} s: "
             f"{result.graded} graded now, {result.cached} from the cache",
             "status: " + ", ".join(f"{s} {n}" for s, n in sorted(statuses.items()))]
    if scores:
        lines.append(f"score: mean {sum(scores) / len(scores):.2f}, min {min(scores):g}, max {max(scores):g} "
                     f"(of {result.assignment.max_score:g} + bonus)")
    for task in result.assignment.tasks:
        passed = sum(1 for g in results if g is not None and any(t.id == task.id and t.passed for t in g.tasks))
        lines.append(f"  {task.id:<14} passed by {passed}/{len(rows)}")
    if result.refused:
        lines.append(f"refused {len(result.refused)} entries (see refused.csv):")
        lines.extend(f"  {r.entry}: {r.reason}" for r in result.refused[:8])
        if len(result.refused) > 8:
            lines.append(f"  ... and {len(result.refused) - 8} more")
    failed = [r.student.id for r in rows if r.error is not None]
    if failed:
        lines.append(f"the grader failed on: {', '.join(failed)}")
    lines.extend(extra or [])
    lines.append(f"wrote {result.out / 'grades.csv'} and {result.out / 'results.jsonl'}")
    return "\n".join(lines)
