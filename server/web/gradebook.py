"""The course at a glance: the instructor's gradebook (students x assignments, each cell the student's best
score after any late penalty) with its CSV, and the student's own row of it (due date, attempts left, best
score per assignment)."""

from __future__ import annotations

import csv
import datetime as dt
import io
from collections.abc import Mapping
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from grader.assignment import Assignment
from grader.csvsafe import safe_cell
from server import policy
from server.exports import GradeRow, grade_rows
from server.models import AssignmentSettings, Student, Submission, now
from server.submissions import PENDING


@dataclass(frozen=True)
class BookRow:
    """One student in the gradebook: the best grade per assignment id (None before a first result)."""

    student: str
    name: str
    best: dict[str, GradeRow | None]
    pending: int

    @property
    def total(self) -> float:
        """The sum of the best scores (after late penalties)."""
        return sum(row.score for row in self.best.values() if row is not None)


def gradebook(db: Session, assignments: Mapping[str, Assignment]) -> list[BookRow]:
    """Everyone on the roster or with a submission, by student id."""
    best = {aid: {r.student: r for r in grade_rows(db, a, "best")} for aid, a in assignments.items()}
    waiting = dict(db.execute(select(Submission.student, func.count()).where(Submission.status.in_(PENDING))
                              .group_by(Submission.student)).all())
    submitted = set(db.scalars(select(Submission.student).distinct()))
    names = {s.id: s.name for s in db.scalars(select(Student))}
    return [BookRow(s, names.get(s, ""), {aid: best[aid].get(s) for aid in assignments}, int(waiting.get(s, 0)))
            for s in sorted(set(names) | submitted)]


def to_csv(rows: list[BookRow], assignments: Mapping[str, Assignment]) -> str:
    """The gradebook as CSV: student, name, the best score per assignment (empty before a result), total."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["student", "name", *(safe_cell(aid) for aid in assignments), "total"])
    for r in rows:
        writer.writerow([safe_cell(r.student), safe_cell(r.name),
                         *("" if (g := r.best[aid]) is None else f"{g.score:g}" for aid in assignments),
                         f"{r.total:g}"])
    return out.getvalue()


@dataclass(frozen=True)
class Standing:
    """Where a student stands in one assignment (their course home's row)."""

    assignment: Assignment
    rules: AssignmentSettings
    overdue: bool
    used: int
    remaining: int | None
    submissions: int
    best: GradeRow | None


def standings(db: Session, assignments: Mapping[str, Assignment], student: str,
              moment: dt.datetime | None = None) -> list[Standing]:
    """The student's row of every assignment, in course order."""
    moment = moment or now()
    counts = dict(db.execute(select(Submission.assignment, func.count()).where(Submission.student == student)
                             .group_by(Submission.assignment)).all())
    out = []
    for aid, assignment in assignments.items():
        rules = policy.rules(db, aid)
        used = policy.attempts_used(db, aid, student)
        best = grade_rows(db, assignment, "best", student)
        out.append(Standing(assignment, rules, policy.days_late(moment, rules.due_at) > 0, used,
                            policy.remaining(rules, used), int(counts.get(aid, 0)), best[0] if best else None))
    return out
