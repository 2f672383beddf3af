"""Regrade (instructor): one submission or a whole assignment (or only its submissions graded with an older
version) is queued again; each regrade adds a Result and keeps the old ones (``results_history``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query
from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from server.api.assignments import known
from server.api.deps import DB, Instructor, ServiceState
from server.models import Submission
from server.schemas import AssignmentId, OutdatedPublic, RegradeAccepted, RegradePublic, SubmissionId

router = APIRouter(tags=["regrade"])

PENDING = ("queued", "running")


def _requeue(sub: Submission, version: str) -> RegradePublic:
    last = sub.results[-1] if sub.results else None
    sub.status, sub.attempts, sub.assignment_version = "queued", 0, version
    return RegradePublic(id=sub.id, status=sub.status, status_url=f"/api/v1/submissions/{sub.id}",
                         previous_score=last.score if last else None, previous_status=last.status if last else None)


def _commit(db: Session, service: ServiceState, answer: RegradeAccepted) -> RegradeAccepted:
    db.commit()
    if service.dispatcher is not None and answer.queued:
        service.dispatcher.notify()
    return answer


@router.post("/api/v1/submissions/{submission_id}/regrade", status_code=202)
def regrade_submission(submission_id: SubmissionId, service: ServiceState, db: DB, token: Instructor
                       ) -> RegradeAccepted:
    """Queue one submission again (409 while it is queued or running)."""
    sub = db.get(Submission, submission_id)
    if sub is None:
        raise HTTPException(404, "no such submission")
    if sub.status in PENDING:
        raise HTTPException(409, f"submission {sub.id} is already {sub.status}")
    assignment = known(service, sub.assignment)
    return _commit(db, service, RegradeAccepted(queued=[_requeue(sub, assignment.version)]))


def _outdated(sub: Submission, version: str) -> bool:
    """Its shown (latest) result was graded with another version than ``version``."""
    return bool(sub.results) and sub.results[-1].assignment_version != version


def _of(db: Session, assignment_id: str) -> list[Submission]:
    return list(db.scalars(select(Submission).where(Submission.assignment == assignment_id)
                           .options(selectinload(Submission.results)).order_by(Submission.created_at, Submission.id)))


@router.get("/api/v1/assignments/{assignment_id}/outdated")
def outdated_submissions(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor
                         ) -> list[OutdatedPublic]:
    """The submissions whose shown result was graded with an older version of the assignment (instructor)."""
    assignment = known(service, assignment_id)
    return [OutdatedPublic(id=s.id, student=s.student, status=s.status, graded_version=s.results[-1].assignment_version,
                           current_version=assignment.version)
            for s in _of(db, assignment_id) if _outdated(s, assignment.version)]


@router.post("/api/v1/assignments/{assignment_id}/regrade", status_code=202)
def regrade_assignment(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor,
                       outdated: Annotated[bool, Query(description="only those graded with an older version")] = False
                       ) -> RegradeAccepted:
    """Queue every submission of the assignment again (with ``outdated``: only those graded with an older
    version); those already queued or running are skipped."""
    assignment = known(service, assignment_id)
    answer = RegradeAccepted(queued=[])
    for sub in _of(db, assignment_id):
        if outdated and not _outdated(sub, assignment.version):
            continue
        if sub.status in PENDING:
            answer.skipped.append(sub.id)
        else:
            answer.queued.append(_requeue(sub, assignment.version))
    return _commit(db, service, answer)
