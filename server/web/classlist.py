"""The instructor's class table (per student: submissions, the latest and the best score, late flags) and
the rules form."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from grader.assignment import Assignment
from server.exports import GradeRow, grade_rows
from server.models import AssignmentSettings, Student, Submission
from server.schemas import MAX_ATTEMPT_LIMIT
from server.web.pages import PENDING

LATE_POLICIES = ("none", "penalty", "refuse")


@dataclass(frozen=True)
class ClassRow:
    """One student in the class table; ``latest`` and ``best`` are None before a first result."""

    student: str
    name: str
    submissions: int
    pending: int
    latest: GradeRow | None
    best: GradeRow | None


def rows(db: Session, assignment: Assignment) -> list[ClassRow]:
    """Everyone on the roster or with a submission, by student id."""
    latest = {r.student: r for r in grade_rows(db, assignment, "latest")}
    best = {r.student: r for r in grade_rows(db, assignment, "best")}
    counts: dict[str, tuple[int, int]] = {}
    for student, status, n in db.execute(
            select(Submission.student, Submission.status, func.count())
            .where(Submission.assignment == assignment.id).group_by(Submission.student, Submission.status)):
        total, pending = counts.get(student, (0, 0))
        counts[student] = (total + n, pending + (n if status in PENDING else 0))
    names = {s.id: s.name for s in db.scalars(select(Student))}
    everyone = sorted(set(names) | set(counts))
    return [ClassRow(s, names.get(s, ""), *counts.get(s, (0, 0)), latest.get(s), best.get(s)) for s in everyone]


def pending(db: Session, assignment_id: str) -> int:
    """Submissions of the assignment waiting for or in grading."""
    return int(db.scalar(select(func.count()).select_from(Submission).where(
        Submission.assignment == assignment_id, Submission.status.in_(PENDING))) or 0)


def apply_rules(db: Session, assignment_id: str, form: dict[str, Any]) -> None:
    """Store the rules form (due date in UTC, late policy, penalty per day, attempt limit); ValueError with a
    message for the instructor when a field is invalid."""
    due_text = str(form.get("due_at", "")).strip()
    try:
        due = dt.datetime.fromisoformat(due_text) if due_text else None
    except ValueError:
        raise ValueError(f"The due date {due_text!r} is not a date and time (YYYY-MM-DDTHH:MM, UTC).") from None
    if due is not None and due.tzinfo is not None:
        try:
            due = due.astimezone(dt.UTC)
        except OverflowError:
            raise ValueError(f"The due date {due_text!r} is out of range in UTC.") from None
    due = due.replace(tzinfo=None, second=0, microsecond=0) if due is not None else None  # stored naive, UTC
    late = str(form.get("late_policy", "none"))
    if late not in LATE_POLICIES:
        raise ValueError(f"Unknown late policy {late!r}.")
    try:
        penalty = float(str(form.get("penalty_per_day", "") or 0)) / 100  # the form asks for percent
        limit_text = str(form.get("attempt_limit", "")).strip()
        limit = int(limit_text) if limit_text else None
    except ValueError:
        raise ValueError("The penalty and the attempt limit must be numbers.") from None
    if not 0 <= penalty <= 1:
        raise ValueError("The penalty per day is a percentage between 0 and 100.")
    if limit is not None and not 1 <= limit <= MAX_ATTEMPT_LIMIT:
        raise ValueError(f"The attempt limit must be 1 to {MAX_ATTEMPT_LIMIT} (leave it empty for no limit).")
    if late == "penalty" and (due is None or penalty <= 0):
        raise ValueError("The penalty policy needs a due date and a positive penalty per day.")
    row = db.get(AssignmentSettings, assignment_id) or AssignmentSettings(assignment=assignment_id)
    row.due_at, row.late_policy, row.penalty_per_day, row.attempt_limit = due, late, penalty, limit
    db.add(row)
    db.commit()
