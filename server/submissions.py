"""Submissions, one service for the API, the pages and the regrade path: the access check, a submission as
it is shown, admitting and storing a new one under its assignment's rules, and queueing one again.

"Commit, then wake the queue" is written once, in ``committed``: a submission is stored before a grader can
be told about it.  The errors are the domain errors of ``server.errors``; the API and the pages translate them.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Protocol

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from grader.assignment import Assignment
from grader.digest import content_hash
from grader.images import IMAGE_KINDS, image_name
from server import policy
from server.course import choose
from server.errors import (
    AlreadyQueued,
    AttemptLimitReached,
    InvalidSubmission,
    LateRefused,
    NoSuchSubmission,
    NotAllowed,
    SubmissionProblem,
    UnknownAssignment,
    UploadTooLarge,
)
from server.grading import queue_position
from server.models import AssignmentSettings, Submission, SubmissionFile, now
from server.schemas import (
    CheckImages,
    FileName,
    LatePublic,
    RegradeAccepted,
    RegradePublic,
    ResultPublic,
    SubmissionPublic,
    checked,
)

__all__ = ["PENDING", "AlreadyQueued", "AttemptLimitReached", "InvalidSubmission", "LateRefused", "NoSuchSubmission",
           "NotAllowed", "SubmissionProblem", "UnknownAssignment", "UploadTooLarge", "admit", "assignment_for",
           "check_files", "check_names", "committed", "images_dir", "new_submission", "of_assignment", "outdated",
           "public", "regrade", "regrade_one", "store", "visible"]

PENDING = ("queued", "running")


class Reader(Protocol):
    """Who reads a submission (``server.api.deps.Principal``): the one access check."""

    def can_see(self, sub: Submission) -> bool:
        """Whether this caller may read the submission."""


class Waker(Protocol):
    """The grading queue as this module uses it (``server.grading.GradingQueue``)."""

    def notify(self) -> None:
        """A submission was queued (committed)."""


# --- reading -----------------------------------------------------------------------------------------

def visible(db: Session, who: Reader, submission_id: str) -> Submission:
    """The submission if this caller may read it; ``NoSuchSubmission`` otherwise (what you may not see does
    not exist)."""
    sub = db.get(Submission, submission_id)
    if sub is None or not who.can_see(sub):
        raise NoSuchSubmission("no such submission")
    return sub


def outdated(sub: Submission, version: str | None) -> bool:
    """Its shown (latest) result was graded with another version of the assignment than ``version`` (the one
    the service holds now; None when the assignment is no longer served: nothing to compare with)."""
    return version is not None and bool(sub.results) and sub.results[-1].assignment_version != version


def images_dir(artifacts: Path, sub: Submission) -> Path | None:
    """Where the shown (latest) result's feedback images are, or None before the first result."""
    return artifacts / sub.id / str(sub.results[-1].id) if sub.results else None


def _images(artifacts: Path, sub: Submission) -> dict[str, list[CheckImages]]:
    folder = images_dir(artifacts, sub)
    if folder is None or not folder.is_dir():
        return {}
    out: dict[str, list[CheckImages]] = {}
    for task in sub.results[-1].document.get("tasks", []):
        base = f"/api/v1/submissions/{sub.id}/images/{task['id']}"
        rows = [CheckImages(check=check["name"], **{k: f"{base}/{image_name(i, k)}" for k in IMAGE_KINDS})
                for i, check in enumerate(task["checks"], 1)
                if (folder / task["id"] / image_name(i, IMAGE_KINDS[0])).is_file()]
        if rows:
            out[task["id"]] = rows
    return out


def public(db: Session, sub: Submission, artifacts: Path, assignments: Mapping[str, Assignment],
           rules: AssignmentSettings | None = None) -> SubmissionPublic:
    """The submission as the API and the pages show it: its place in line, the shown result with the late
    penalty, the attempts, every grading, the feedback images, and whether the result is from an older
    version of the assignment."""
    position = queue_position(db, sub)  # in the student's own line: what runs before it under the fair rule
    rules = rules or policy.rules(db, sub.assignment)
    result = sub.results[-1].document if sub.results else None
    late = policy.late(rules, sub.created_at, float(result["score"]) if result is not None else None)
    used = policy.attempts_used(db, sub.assignment, sub.student)
    current = assignments[sub.assignment].version if sub.assignment in assignments else None
    history = [ResultPublic(id=r.id, score=r.score, status=r.status, created_at=r.created_at,
                            assignment_version=r.assignment_version) for r in sub.results]
    return SubmissionPublic(id=sub.id, assignment=sub.assignment, assignment_version=sub.assignment_version,
                            student=sub.student, status=sub.status, attempts=sub.attempts,
                            created_at=sub.created_at, queue_position=position,
                            files=[f.name for f in sub.files], result=result,
                            late=LatePublic(**vars(late)) if late is not None else None,
                            attempts_used=used, attempts_remaining=policy.remaining(rules, used),
                            results_history=history, images=_images(artifacts, sub),
                            current_version=current, outdated=outdated(sub, current))


# --- a new submission --------------------------------------------------------------------------------

def assignment_for(assignments: Mapping[str, Assignment], wanted: str | None) -> str:
    """The assignment a submission is for: the one it names, or the only one (never a silent default among
    several); ``UnknownAssignment`` says the choices."""
    try:
        return choose(dict(assignments), wanted)
    except ValueError as exc:
        raise UnknownAssignment(str(exc)) from None


def check_names(files: list[tuple[str, bytes]]) -> None:
    """``InvalidSubmission`` for a file name that breaks ``FileName``."""
    for name, _ in files:
        try:
            checked(FileName, name, "file name")
        except ValueError as exc:
            raise InvalidSubmission(str(exc)) from None


def check_files(files: list[tuple[str, bytes]], limit: int) -> None:
    """``InvalidSubmission`` without files or for a file name that breaks ``FileName``; ``UploadTooLarge``
    over ``limit`` bytes in all."""
    if not files:
        raise InvalidSubmission("no files: send one or more `files`")
    check_names(files)
    if sum(len(data) for _, data in files) > limit:
        raise UploadTooLarge(f"the upload is over {limit // 2**20} MiB")


def admit(db: Session, assignment: str, student: str, also: Callable[[], None] | None = None
          ) -> tuple[AssignmentSettings, int]:
    """Apply the assignment's due date, late policy and attempt limit, then ``also`` (the caller's own check,
    e.g. the per-student rate limit); the rules and the attempts already used (counted only under an
    attempt limit, 0 without: a count per submission is a burst's cost for nothing).  Under an attempt limit
    the caller must commit (or roll back) promptly: admissions to the assignment wait for that."""
    rules = policy.rules(db, assignment)
    used = 0
    if rules.attempt_limit is not None:
        policy.serialise_admissions(db, assignment)  # held until the caller commits the new submission
        used = policy.attempts_used(db, assignment, student)
    try:
        policy.admit(rules, used, now())
        if also is not None:
            also()
    except BaseException:
        db.rollback()  # let the next admission go
        raise
    return rules, used


def new_submission(assignments: Mapping[str, Assignment], assignment: str, student: str,
                   files: list[tuple[str, bytes]], token_id: int | None = None, idempotency_key: str | None = None,
                   callback: str | None = None) -> Submission:
    """A submission row with its files, content hash and the assignment's current version (not yet stored)."""
    check_names(files)
    return Submission(id=str(uuid.uuid4()), assignment=assignment, assignment_version=assignments[assignment].version,
                      student=student, content_hash=content_hash(files), token_id=token_id,
                      idempotency_key=idempotency_key, callback_url=callback,
                      files=[SubmissionFile(name=n, content=d) for n, d in files])


def committed(db: Session, queue: Waker | None, woke: bool = True) -> None:
    """Commit, then wake the grading queue (``woke=False``: nothing was queued): a grader never hears of a
    submission that is not stored yet."""
    db.commit()
    if queue is not None and woke:
        queue.notify()


def store(db: Session, queue: Waker | None, sub: Submission) -> Submission:
    """Store a new submission and queue it (an ``IntegrityError`` of the commit reaches the caller)."""
    db.add(sub)
    committed(db, queue)
    return sub


# --- grading again -----------------------------------------------------------------------------------

def _requeue(sub: Submission, version: str) -> RegradePublic:
    last = sub.results[-1] if sub.results else None
    sub.status, sub.attempts, sub.assignment_version = "queued", 0, version
    return RegradePublic(id=sub.id, status=sub.status, status_url=f"/api/v1/submissions/{sub.id}",
                         previous_score=last.score if last else None, previous_status=last.status if last else None)


def of_assignment(db: Session, assignment_id: str) -> list[Submission]:
    """Every submission of the assignment, oldest first, with its results."""
    return list(db.scalars(select(Submission).where(Submission.assignment == assignment_id)
                           .options(selectinload(Submission.results)).order_by(Submission.created_at, Submission.id)))


def regrade_one(db: Session, queue: Waker | None, assignments: Mapping[str, Assignment], sub: Submission
                ) -> RegradePublic:
    """Queue one submission again with its assignment's current version (``AlreadyQueued`` while it waits or
    is graded, ``UnknownAssignment`` when its assignment is no longer served)."""
    if sub.status in PENDING:
        raise AlreadyQueued(f"submission {sub.id} is already {sub.status}")
    if sub.assignment not in assignments:
        raise UnknownAssignment(f"no assignment {sub.assignment!r}")
    queued = _requeue(sub, assignments[sub.assignment].version)
    committed(db, queue)
    return queued


def regrade(db: Session, queue: Waker | None, assignment: Assignment, only_outdated: bool = False
            ) -> RegradeAccepted:
    """Queue every submission of the assignment again (``only_outdated``: those whose shown result is from
    an older version); those queued or running are skipped."""
    answer = RegradeAccepted(queued=[])
    for sub in of_assignment(db, assignment.id):
        if only_outdated and not outdated(sub, assignment.version):
            continue
        if sub.status in PENDING:
            answer.skipped.append(sub.id)
        else:
            answer.queued.append(_requeue(sub, assignment.version))
    committed(db, queue, woke=bool(answer.queued))
    return answer
