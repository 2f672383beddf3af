"""Assignment rules: the due date, the late policy (none, penalty per day, refuse) and the attempt limit."""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

from sqlalchemy import func, select, update
from sqlalchemy.orm import Session

from server.errors import AttemptLimitReached, LateRefused
from server.models import AssignmentSettings, Submission

DAY = 24 * 60 * 60  # seconds


@dataclass(frozen=True)
class Late:
    """What lateness costs one graded submission."""

    days_late: int
    penalty: float
    score_before: float
    score_after: float


def rules(db: Session, assignment: str) -> AssignmentSettings:
    """The assignment's settings row, or the defaults (no due date, no limit) when none is stored."""
    row = db.get(AssignmentSettings, assignment)
    return row if row is not None else AssignmentSettings(assignment=assignment, due_at=None, late_policy="none",
                                                          penalty_per_day=0.0, attempt_limit=None)


def days_late(submitted: dt.datetime, due: dt.datetime | None) -> int:
    """Started days after the due date (0 when on time); both naive UTC."""
    if due is None or submitted <= due:
        return 0
    return math.ceil((submitted - due).total_seconds() / DAY)


def late(settings: AssignmentSettings, submitted: dt.datetime, score: float | None) -> Late | None:
    """The lateness of a submission with this score, or None when it was on time or is not graded yet."""
    days = days_late(submitted, settings.due_at)
    if days == 0 or score is None:
        return None
    fraction = min(1.0, days * settings.penalty_per_day) if settings.late_policy == "penalty" else 0.0
    penalty = round(score * fraction, 4)
    return Late(days, penalty, score, round(score - penalty, 4))


# A submission the grader could not grade (not a shader, or it does not compile or link) uses no attempt,
# as in PrairieLearn: the student learns nothing about the tasks from it.
UNGRADABLE = ("compile_error", "link_error", "invalid_submission")


def counts_as_attempt(status: str) -> bool:
    """Whether a submission with this status uses an attempt (queued and running ones do, until graded)."""
    return status not in UNGRADABLE


def attempts_used(db: Session, assignment: str, student: str) -> int:
    """How many submissions of the student to the assignment count as attempts (see ``UNGRADABLE``)."""
    return db.scalar(select(func.count()).select_from(Submission).where(
        Submission.assignment == assignment, Submission.student == student,
        Submission.status.not_in(UNGRADABLE))) or 0


def serialise_admissions(db: Session, assignment: str) -> None:
    """Hold the assignment's settings row for writing until this transaction ends, so two simultaneous
    submissions cannot both pass the attempt limit: the second one counts after the first is stored.

    A no-op UPDATE is the portable lock: PostgreSQL locks the row, SQLite takes its write lock (and the
    transaction reads the newest data after it).
    """
    db.execute(update(AssignmentSettings).where(AssignmentSettings.assignment == assignment)
               .values(attempt_limit=AssignmentSettings.attempt_limit))


def remaining(settings: AssignmentSettings, used: int) -> int | None:
    """Submissions left under the attempt limit (None without a limit)."""
    return None if settings.attempt_limit is None else max(0, settings.attempt_limit - used)


def admit(settings: AssignmentSettings, used: int, now: dt.datetime) -> None:
    """Refuse a new submission that is late under ``refuse`` (``LateRefused``) or over the attempt limit
    (``AttemptLimitReached``)."""
    if settings.late_policy == "refuse" and days_late(now, settings.due_at) > 0:
        assert settings.due_at is not None
        raise LateRefused(f"the due date of {settings.assignment} was {settings.due_at:%Y-%m-%d %H:%M} UTC; "
                          "late submissions are refused")
    if settings.attempt_limit is not None and used >= settings.attempt_limit:
        raise AttemptLimitReached(f"the attempt limit of {settings.attempt_limit} submissions to "
                                  f"{settings.assignment} is reached ({used} made)")
