"""Regrade (instructor): one submission or a whole assignment is queued again; each regrade adds a
Result and keeps the old ones (``results_history`` of the submission)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException
from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from server.api.assignments import known
from server.api.deps import DB, Instructor, ServiceState
from server.models import Submission
from server.schemas import AssignmentId, RegradeAccepted, RegradePublic, SubmissionId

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


@router.post("/api/v1/assignments/{assignment_id}/regrade", status_code=202)
def regrade_assignment(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor
                       ) -> RegradeAccepted:
    """Queue every submission of the assignment again; those already queued or running are skipped."""
    assignment = known(service, assignment_id)
    subs = db.scalars(select(Submission).where(Submission.assignment == assignment_id)
                      .options(selectinload(Submission.results)).order_by(Submission.created_at, Submission.id))
    answer = RegradeAccepted(queued=[])
    for sub in subs:
        if sub.status in PENDING:
            answer.skipped.append(sub.id)
        else:
            answer.queued.append(_requeue(sub, assignment.version))
    return _commit(db, service, answer)
