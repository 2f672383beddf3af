"""Grades per assignment: one row per student from their best or latest graded submission, late
penalty applied, as JSON rows or CSV."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Any, Literal

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from grader import Assignment, safe_cell
from server import policy
from server.models import AssignmentSettings, Submission

Pick = Literal["best", "latest"]


@dataclass(frozen=True)
class GradeRow:
    """One student's grade: the submission it comes from, points per task, the late penalty."""

    student: str
    submission: str
    submitted_at: str
    status: str
    tasks: dict[str, float]
    bonus: float
    score_before: float
    days_late: int
    late_penalty: float
    score: float
    submissions: int

    def to_json(self) -> dict[str, Any]:
        """The row as a JSON object."""
        return dict(vars(self))


def grade_rows(db: Session, assignment: Assignment, pick: Pick, student: str | None = None) -> list[GradeRow]:
    """Every student with a graded submission (or only ``student``), by student id."""
    rules = policy.rules(db, assignment.id)
    query = select(Submission).where(Submission.assignment == assignment.id)
    if student is not None:
        query = query.where(Submission.student == student)
    subs = db.scalars(query.options(selectinload(Submission.results))
                      .order_by(Submission.created_at, Submission.id)).all()
    counts: dict[str, int] = {}
    chosen: dict[str, tuple[tuple[float, ...], GradeRow]] = {}
    for order, sub in enumerate(subs):
        counts[sub.student] = counts.get(sub.student, 0) + 1
        if not sub.results:
            continue
        row = _row(sub, rules)
        key = (float(order),) if pick == "latest" else (row.score, float(order))
        if sub.student not in chosen or key > chosen[sub.student][0]:
            chosen[sub.student] = (key, row)
    return [_with_count(row, counts[student]) for student, (_, row) in sorted(chosen.items())]


def _row(sub: Submission, rules: AssignmentSettings) -> GradeRow:
    result = sub.results[-1]
    document = result.document
    late = policy.late(rules, sub.created_at, result.score)
    return GradeRow(
        student=sub.student, submission=sub.id, submitted_at=sub.created_at.isoformat() + "Z",
        status=result.status, tasks={t["id"]: float(t["points"]) for t in document.get("tasks", [])},
        bonus=float(document.get("bonus_score", 0.0)), score_before=result.score,
        days_late=late.days_late if late else 0, late_penalty=late.penalty if late else 0.0,
        score=late.score_after if late else result.score, submissions=0)


def _with_count(row: GradeRow, count: int) -> GradeRow:
    return GradeRow(**{**vars(row), "submissions": count})


def to_csv(rows: list[GradeRow], assignment: Assignment) -> str:
    """The rows as CSV: one column per task (points), then bonus, score before and after the penalty."""
    task_ids = [t.id for t in assignment.tasks]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["student", "submission", "submitted_at", "status", *task_ids, "bonus", "score_before",
                     "days_late", "late_penalty", "score", "submissions"])
    for r in rows:
        writer.writerow([safe_cell(r.student), r.submission, r.submitted_at, safe_cell(r.status),
                         *(_number(r.tasks.get(t, 0.0)) for t in task_ids), _number(r.bonus),
                         _number(r.score_before), r.days_late, _number(r.late_penalty), _number(r.score),
                         r.submissions])
    return out.getvalue()


def _number(value: float) -> str:
    return f"{value:g}"
