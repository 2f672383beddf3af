"""Submissions: create (multipart or JSON, idempotent), get with the result document, list."""

from __future__ import annotations

import hashlib
import uuid
from typing import Annotated, Any

from fastapi import APIRouter, Header, HTTPException, Query, Request
from pydantic import ValidationError
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.api.deps import DB, Caller, ServiceState
from server.models import Submission, SubmissionFile
from server.schemas import SubmissionAccepted, SubmissionCreate, SubmissionPublic

router = APIRouter(prefix="/api/v1/submissions", tags=["submissions"])

_BODY = {"requestBody": {"required": True, "content": {
    "multipart/form-data": {"schema": {"type": "object", "required": ["files"], "properties": {
        "assignment": {"type": "string", "default": "exercise4"},
        "student": {"type": "string", "description": "the student id (lms and instructor tokens)"},
        "callback_url": {"type": "string"},
        "files": {"type": "array", "items": {"type": "string", "format": "binary"}}}}},
    "application/json": {"schema": {"$ref": "#/components/schemas/SubmissionCreate"}}}}}


async def _read(request: Request, limit: int) -> SubmissionCreate | tuple[dict[str, str], list[tuple[str, bytes]]]:
    """The body as JSON (a SubmissionCreate) or as multipart (fields, files); 413 over the limit."""
    length = request.headers.get("content-length")
    if length is not None and length.isdigit() and int(length) > limit:
        raise HTTPException(413, f"the upload is over {limit // 2**20} MiB")
    kind = request.headers.get("content-type", "")
    if kind.startswith("application/json"):
        try:
            return SubmissionCreate.model_validate_json(await request.body())
        except ValidationError as exc:
            raise HTTPException(422, exc.errors(include_url=False, include_context=False)) from None
    if not kind.startswith("multipart/form-data"):
        raise HTTPException(415, "send multipart/form-data (fields assignment, student, files) or JSON")
    async with request.form(max_files=50, max_fields=20, max_part_size=limit) as form:
        fields = {k: v for k, v in form.items() if isinstance(v, str)}
        files = [(f.filename or "upload", await f.read()) for f in form.getlist("files") if not isinstance(f, str)]
    return fields, files


def _public(db: Session, sub: Submission) -> SubmissionPublic:
    position = None
    if sub.status == "queued":
        position = 1 + (db.scalar(select(func.count()).select_from(Submission).where(
            Submission.status == "queued", Submission.created_at < sub.created_at)) or 0)
    result = sub.results[-1].document if sub.results else None
    return SubmissionPublic(id=sub.id, assignment=sub.assignment, assignment_version=sub.assignment_version,
                            student=sub.student, status=sub.status, attempts=sub.attempts,
                            created_at=sub.created_at, queue_position=position,
                            files=[f.name for f in sub.files], result=result)


@router.post("", status_code=202, openapi_extra=_BODY)
async def create_submission(request: Request, service: ServiceState, db: DB, token: Caller,
                            idempotency_key: Annotated[str | None, Header(max_length=200)] = None
                            ) -> SubmissionAccepted:
    """Accept a submission: it is stored before it is queued, and graded exactly once.

    A retry with the same ``Idempotency-Key`` (per token) returns the first submission.
    """
    body = await _read(request, service.settings.max_upload_bytes)
    if isinstance(body, SubmissionCreate):
        assignment, student, callback = body.assignment, body.student, body.callback_url
        files = [(f.name, f.content.encode()) for f in body.files]
    else:
        fields, files = body
        assignment, student = fields.get("assignment", "exercise4"), fields.get("student")
        callback = fields.get("callback_url")
    if assignment not in service.assignments:
        raise HTTPException(422, f"no assignment {assignment!r}")
    student = token.acting_for(student)
    if not student:
        raise HTTPException(422, "`student` is required: this token acts for a student id")
    if not files:
        raise HTTPException(422, "no files: send one or more `files`")
    if sum(len(data) for _, data in files) > service.settings.max_upload_bytes:
        raise HTTPException(413, f"the upload is over {service.settings.max_upload_bytes // 2**20} MiB")
    token_id = token.token.id if token.token is not None else None
    if idempotency_key:
        existing = db.scalars(select(Submission).where(Submission.token_id == token_id,
                                                       Submission.idempotency_key == idempotency_key)).first()
        if existing is not None:
            return SubmissionAccepted(id=existing.id, status=existing.status,
                                      status_url=f"/api/v1/submissions/{existing.id}")
    digest = hashlib.sha256()
    for name, data in sorted(files):
        digest.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
    sub = Submission(id=str(uuid.uuid4()), assignment=assignment,
                     assignment_version=service.assignments[assignment].version, student=student,
                     content_hash=digest.hexdigest(), token_id=token_id, idempotency_key=idempotency_key,
                     callback_url=callback, files=[SubmissionFile(name=n, content=d) for n, d in files])
    db.add(sub)
    try:
        db.commit()  # stored before it is queued
    except IntegrityError:  # a concurrent retry with the same key won the race
        db.rollback()
        existing = db.scalars(select(Submission).where(Submission.token_id == token_id,
                                                       Submission.idempotency_key == idempotency_key)).one()
        return SubmissionAccepted(id=existing.id, status=existing.status,
                                  status_url=f"/api/v1/submissions/{existing.id}")
    if service.dispatcher is not None:
        service.dispatcher.notify()
    return SubmissionAccepted(id=sub.id, status=sub.status, status_url=f"/api/v1/submissions/{sub.id}")


@router.get("/{submission_id}")
def get_submission(submission_id: str, db: DB, token: Caller) -> SubmissionPublic:
    """A submission's status (queue position while waiting) and, once graded, its result document."""
    sub = db.get(Submission, submission_id)
    if sub is None or not token.can_see(sub.student):
        raise HTTPException(404, "no such submission")  # another student's submission does not exist for you
    return _public(db, sub)


@router.get("")
def list_submissions(db: DB, token: Caller, student: str | None = None, assignment: str | None = None,
                     status: str | None = None, limit: Annotated[int, Query(ge=1, le=500)] = 100
                     ) -> list[SubmissionPublic]:
    """Submissions, newest first, filtered by student, assignment and status."""
    query = select(Submission).order_by(Submission.created_at.desc(), Submission.id).limit(limit)
    if token.role == "student":
        student = token.student
    filters: dict[str, Any] = {"student": student, "assignment": assignment, "status": status}
    for column, value in filters.items():
        if value is not None:
            query = query.where(getattr(Submission, column) == value)
    return [_public(db, sub) for sub in db.scalars(query)]
