"""Submissions: create (multipart or JSON, idempotent, under the assignment's rules), get with the result
document, list; a check's feedback images and its SHADERed project."""

from __future__ import annotations

import hashlib
import re
from typing import Annotated, Any

from fastapi import APIRouter, Header, HTTPException, Query, Request, Response
from fastapi.responses import FileResponse
from pydantic import ValidationError
from sqlalchemy import Select, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from grader import IMAGE_KINDS, NotReproducible, check_project, content_hash
from server import policy, submissions
from server.api.deps import DB, Caller, Principal, ServiceState, State, api_caller, caller, http_error
from server.models import AssignmentSettings, Submission
from server.ratelimit import check_caller_rate, check_student_rate
from server.schemas import (
    AssignmentId,
    IdempotencyKey,
    Status,
    StudentId,
    SubmissionAccepted,
    SubmissionCreate,
    SubmissionFields,
    SubmissionId,
    SubmissionPublic,
)
from server.webhooks import check_callback_url

router = APIRouter(prefix="/api/v1/submissions", tags=["submissions"])

_BODY = {"requestBody": {"required": True, "content": {
    "multipart/form-data": {"schema": {"type": "object", "required": ["files"], "properties": {
        "assignment": {"type": "string", "description": "the assignment's id (GET /api/v1/assignments); may be "
                       "left out only while the service grades a single assignment"},
        "student": {"type": "string", "description": "the student id (lms and instructor tokens)"},
        "callback_url": {"type": "string"},
        "files": {"type": "array", "items": {"type": "string", "format": "binary"}}}}},
    "application/json": {"schema": {"$ref": "#/components/schemas/SubmissionCreate"}}}}}


Body = SubmissionCreate | tuple[SubmissionFields, list[tuple[str, bytes]]]  # JSON, or multipart (fields, files)


async def _read(request: Request, limit: int) -> Body:
    """The body as JSON (a SubmissionCreate) or as multipart (fields, files); 413 over the limit (counted by
    ``server.uploads.UploadLimit`` as the bytes arrive), 422 for a field that breaks its rule (server/schemas.py)."""
    kind = request.headers.get("content-type", "")
    if kind.startswith("application/json"):
        try:
            return SubmissionCreate.model_validate_json(await request.body())
        except ValidationError as exc:
            raise HTTPException(422, _errors(exc)) from None
    if not kind.startswith("multipart/form-data"):
        raise HTTPException(415, "send multipart/form-data (fields assignment, student, files) or JSON")
    async with request.form(max_files=50, max_fields=20, max_part_size=limit) as form:
        fields = {k: v for k, v in form.items() if isinstance(v, str) and v}  # an empty field is no field
        files = [(f.filename or "upload", await f.read()) for f in form.getlist("files") if not isinstance(f, str)]
    try:
        sent = SubmissionFields.model_validate(fields)
    except ValidationError as exc:
        raise HTTPException(422, _errors(exc)) from None
    _checked_files(files)
    return sent, files


def _errors(exc: ValidationError) -> list[Any]:
    # Without the input: undecodable bytes are not JSON, and the student's own text need not echo back.
    return exc.errors(include_url=False, include_context=False, include_input=False)


def _checked_files(files: list[tuple[str, bytes]]) -> None:
    """422 unless every file name is a valid ``FileName`` (multipart uploads)."""
    try:
        submissions.check_names(files)
    except submissions.SubmissionProblem as exc:
        raise http_error(exc) from None


_TASK = re.compile(r"[A-Za-z0-9_-]{1,100}")
_IMAGE = re.compile(r"(\d{2})-(" + "|".join(IMAGE_KINDS) + ")")


def _public(db: Session, service: State, sub: Submission, rules: AssignmentSettings | None = None
            ) -> SubmissionPublic:
    return submissions.public(db, sub, service.settings.artifacts, service.assignments, rules)


def _scoped_key(student: str, key: str) -> str:
    """How an Idempotency-Key is stored: bound to its student (the token is its own column), so one key
    sent for two students names two submissions."""
    return hashlib.sha256(f"{student}\0{key}".encode()).hexdigest()


def _request_digest(assignment: str, student: str, callback: str | None, files: list[tuple[str, bytes]]) -> str:
    """What a request asked for, to tell a retry from another request under the same key (multipart
    boundaries and JSON spacing differ between retries, so the parsed request, not the raw body)."""
    parts = [assignment, student, callback or "", content_hash(files)]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _same_request(token_id: int | None, student: str, key: str) -> Select[Submission]:
    """An earlier submission with this Idempotency-Key of this caller (token, else student session) and student."""
    query = select(Submission).where(Submission.idempotency_key == _scoped_key(student, key),
                                     Submission.student == student)
    return query.where(Submission.token_id.is_(None) if token_id is None else Submission.token_id == token_id)


def _earlier(db: Session, token_id: int | None, student: str, key: str | None, digest: str
             ) -> SubmissionAccepted | None:
    """The answer to a retry: the first submission under this key; 422 when the key was used for another request."""
    existing = db.scalars(_same_request(token_id, student, key)).first() if key else None
    if existing is None:
        return None
    if existing.request_digest not in (None, digest):  # None: stored before keys were checked against bodies
        raise HTTPException(422, "this Idempotency-Key was already used for a different request")
    return SubmissionAccepted(id=existing.id, status=existing.status, status_url=f"/api/v1/submissions/{existing.id}")


@router.post("", status_code=202, openapi_extra=_BODY, responses={
    403: {"description": "late submissions are refused"}, 409: {"description": "the attempt limit is reached"},
    413: {"description": "the upload is too large"}, 429: {"description": "too many submissions; see Retry-After"}})
async def create_submission(request: Request,
                            idempotency_key: Annotated[IdempotencyKey | None, Header()] = None
                            ) -> SubmissionAccepted:
    """Accept a submission: it is stored before it is queued, and graded exactly once.

    A retry with the same ``Idempotency-Key`` (per caller and student) returns the first submission; the
    same key with a different request answers 422.  Only lms and instructor tokens may set ``callback_url``.
    """
    # The database work runs in two worker-thread calls (who is calling; then the store), never on the event
    # loop, and without the per-dependency hops of ServiceState/DB/Caller: under a burst each hop waits for
    # the GIL behind the others, and /healthz waits behind them all.
    service: State = request.app.state.shadergrade
    db = service.sessions()
    try:
        token = await run_in_threadpool(_caller_within_rate, request, service, db)  # before reading the body
        body = await _read(request, service.settings.max_upload_bytes)
    except BaseException:
        db.close()
        raise
    return await run_in_threadpool(_create_closing, request, service, db, token, body, idempotency_key)


def _caller_within_rate(request: Request, service: State, db: Session) -> Principal:
    """The authenticated caller (``Caller``: a cookie's write checked for origin and CSRF token), with one of
    its submissions this minute spent (401, 403 or 429 otherwise): neither a stranger, nor another site's
    page, nor a caller over its limit gets its body read, and a forged request spends nothing."""
    who = api_caller(request, caller(request, service, db), service)
    check_caller_rate(request, who)
    return who


def _create_closing(request: Request, service: State, db: Session, token: Principal, body: Body,
                    idempotency_key: str | None) -> SubmissionAccepted:
    """``_create``, then close its session (in the same worker thread)."""
    with db:
        return _create(request, service, db, token, body, idempotency_key)


def _create(request: Request, service: State, db: Session, token: Principal, body: Body,
            idempotency_key: str | None) -> SubmissionAccepted:
    """Store the read submission under the assignment's rules (in a worker thread: it blocks on the database)."""
    fields: SubmissionFields
    if isinstance(body, SubmissionCreate):
        fields, files = body, [(f.name, f.content.encode()) for f in body.files]
    else:
        fields, files = body
    student, callback = fields.student, fields.callback_url or None
    if callback is not None and token.role == "student":
        # The service would POST a result wherever a student pointed it: only tokens choose where results go.
        raise HTTPException(422, "callback_url is set by the LMS (an lms or instructor token), not by a student")
    assignment = submissions.assignment_for(service.assignments, fields.assignment)  # none silently among several
    if not token.may_submit(assignment):
        raise submissions.NotAllowed(f"this token's scope ({token.scope}) does not include {assignment!r}")
    student = token.acting_for(student)
    if not student:
        raise HTTPException(422, "`student` is required: this token acts for a student id")
    submissions.check_files(files, service.settings.max_upload_bytes)
    token_id = token.token.id if token.token is not None else None
    digest = _request_digest(assignment, student, callback, files)
    earlier = _earlier(db, token_id, student, idempotency_key, digest)
    if earlier is not None:
        return earlier
    if callback:
        problem = check_callback_url(callback, service.settings.allow_private_callbacks)
        if problem:
            raise HTTPException(422, f"callback_url refused: {problem}")
    rules, used = submissions.admit(db, assignment, student,  # after the idempotent answer
                                    lambda: check_student_rate(request, student))
    sub = submissions.new_submission(service.assignments, assignment, student, files, token_id,
                                     _scoped_key(student, idempotency_key) if idempotency_key else None, callback)
    sub.request_digest = digest if idempotency_key else None
    try:
        submissions.store(db, service.dispatcher, sub)  # stored before it is queued
    except IntegrityError:  # a concurrent retry with the same key won the race
        db.rollback()
        earlier = _earlier(db, token_id, student, idempotency_key, digest)
        if earlier is None:
            raise
        return earlier
    return SubmissionAccepted(id=sub.id, status=sub.status, status_url=f"/api/v1/submissions/{sub.id}",
                              attempts_remaining=policy.remaining(rules, used + 1))


@router.get("/{submission_id}")
def get_submission(submission_id: SubmissionId, service: ServiceState, db: DB, token: Caller) -> SubmissionPublic:
    """A submission's status (queue position while waiting) and, once graded, its result document, with
    the late penalty beside it, every grading (``results_history``) and the feedback image URLs."""
    return _public(db, service, submissions.visible(db, token, submission_id))


@router.get("/{submission_id}/images/{task}/{name}.png", response_class=FileResponse,
            responses={200: {"content": {"image/png": {}}}})
def get_image(submission_id: SubmissionId, task: str, name: str, service: ServiceState, db: DB, token: Caller
              ) -> FileResponse:
    """A feedback image of the shown result: ``NN-student``, ``-reference``, ``-diff`` or ``-composite``."""
    sub = submissions.visible(db, token, submission_id)
    folder = submissions.images_dir(service.settings.artifacts, sub)
    if not _TASK.fullmatch(task) or not _IMAGE.fullmatch(name) or folder is None:
        raise HTTPException(404, "no such image")
    path = folder / task / f"{name}.png"
    if not path.is_file():
        raise HTTPException(404, "no such image")
    return FileResponse(path, media_type="image/png")


@router.get("/{submission_id}/checks/{task}/{index}.zip", response_class=Response,
            responses={200: {"content": {"application/zip": {}}}})
def get_check_project(submission_id: SubmissionId, task: str, index: int, service: ServiceState, db: DB, token: Caller
                      ) -> Response:
    """Check ``index`` (1-based) of a task as a SHADERed project: the student's shaders with that check's
    uniform values and camera."""
    sub = submissions.visible(db, token, submission_id)
    if not sub.results or sub.assignment not in service.assignments:
        raise HTTPException(404, "this submission has no result yet")
    try:
        project = check_project([(f.name, f.content) for f in sub.files], sub.results[-1].document,
                                service.assignments[sub.assignment], task, index)
    except NotReproducible as exc:
        raise HTTPException(404, str(exc)) from None
    return Response(project.content, media_type="application/zip",
                    headers={"Content-Disposition": f'attachment; filename="{project.filename}"'})


@router.get("")
def list_submissions(service: ServiceState, db: DB, token: Caller, student: StudentId | None = None,
                     assignment: AssignmentId | None = None, status: Status | None = None,
                     limit: Annotated[int, Query(ge=1, le=500)] = 100
                     ) -> list[SubmissionPublic]:
    """The submissions the caller may read (a token's scope, a student's own), newest first, filtered by
    student, assignment and status."""
    query = token.visible(select(Submission).order_by(Submission.created_at.desc(), Submission.id).limit(limit))
    filters: dict[str, Any] = {"student": student, "assignment": assignment, "status": status}
    for column, value in filters.items():
        if value is not None:
            query = query.where(getattr(Submission, column) == value)
    subs = list(db.scalars(query))
    rules = {a: policy.rules(db, a) for a in {sub.assignment for sub in subs}}
    return [_public(db, service, sub, rules[sub.assignment]) for sub in subs]
