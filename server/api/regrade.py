"""Regrade (instructor): one submission or a whole assignment (or only its submissions graded with an older
version) is queued again; each regrade adds a Result and keeps the old ones (``results_history``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from server import submissions
from server.api.assignments import known
from server.api.deps import DB, Instructor, ServiceState
from server.models import Submission
from server.schemas import AssignmentId, OutdatedPublic, RegradeAccepted, SubmissionId

router = APIRouter(tags=["regrade"])


@router.post("/api/v1/submissions/{submission_id}/regrade", status_code=202)
def regrade_submission(submission_id: SubmissionId, service: ServiceState, db: DB, token: Instructor
                       ) -> RegradeAccepted:
    """Queue one submission again (409 while it is queued or running)."""
    sub = db.get(Submission, submission_id)
    if sub is None:
        raise submissions.NoSuchSubmission("no such submission")
    known(service, sub.assignment)  # 404 when the assignment is no longer served
    return RegradeAccepted(queued=[submissions.regrade_one(db, service.dispatcher, service.assignments, sub)])


@router.get("/api/v1/assignments/{assignment_id}/outdated")
def outdated_submissions(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor
                         ) -> list[OutdatedPublic]:
    """The submissions whose shown result was graded with an older version of the assignment (instructor)."""
    assignment = known(service, assignment_id)
    return [OutdatedPublic(id=s.id, student=s.student, status=s.status, graded_version=s.results[-1].assignment_version,
                           current_version=assignment.version)
            for s in submissions.of_assignment(db, assignment_id) if submissions.outdated(s, assignment.version)]


@router.post("/api/v1/assignments/{assignment_id}/regrade", status_code=202)
def regrade_assignment(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor,
                       outdated: Annotated[bool, Query(description="only those graded with an older version")] = False
                       ) -> RegradeAccepted:
    """Queue every submission of the assignment again (with ``outdated``: only those graded with an older
    version); those already queued or running are skipped."""
    return submissions.regrade(db, service.dispatcher, known(service, assignment_id), outdated)
