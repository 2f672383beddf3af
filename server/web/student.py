"""The student's pages: the assignment page (tasks, interface, starter files, the submit form, the
history) and a submission's result page, which result.js updates in place until the submission is graded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from sqlalchemy import select
from starlette.concurrency import run_in_threadpool

from grader.assignment import Assignment, Quantity, Value
from server import policy, sessions
from server.api.deps import DB, Principal, ServiceState, caller, instructor_session
from server.api.submissions import _public, _visible, admit_submission, new_submission
from server.models import Student, Submission, now
from server.ratelimit import check_caller_rate
from server.schemas import SubmissionId
from server.web import resultview
from server.web.pages import PENDING, form_token, message, page_assignment, render, token_matches

router = APIRouter(include_in_schema=False)


def _student(request: Request, service: ServiceState, db: DB) -> Principal | None:
    """The caller when it is a student's browser session, else None."""
    try:
        who = caller(request, service, db)
    except HTTPException:
        return None
    return who if who.role == "student" and who.student is not None else None


def csrf_token(request: Request, secret: str) -> str:
    """The form token of this student's browser session."""
    return form_token(secret, request.cookies.get(sessions.COOKIE, ""), "student")


def _no_session() -> HTMLResponse:
    return message("Sign in with your link", "Open the personal link your instructor sent you to see your "
                   "assignment. Instructors sign in at /instructor/login.", 401)


def _default_text(assignment: Assignment, q: Quantity, value: Value) -> str:
    """A published default as the table shows it: numbers, an array's elements, a texture's file."""
    if isinstance(value, str):
        texture = assignment.texture(value)
        return f"texture {value} ({texture.path.name}, {'sRGB' if texture.srgb else 'linear'})"
    if q.length:
        return "; ".join(", ".join(f"{v:g}" for v in value[i:i + q.size]) for i in range(0, len(value), q.size))
    return ", ".join(f"{v:g}" for v in value)


def interface_rows(assignment: Assignment) -> list[dict[str, Any]]:
    """The interface table: each uniform with its type (an array with its length), meaning, aliases and
    published default."""
    defaults = dict(assignment.defaults)
    return [{"id": q.id, "type": f"{q.type}[{q.length}]" if q.length else q.type, "role": q.role,
             "aliases": ", ".join(q.aliases), "description": q.description,
             "default": _default_text(assignment, q, defaults[q.id]) if q.id in defaults else
             ("set by the grader" if q.role in ("matrix", "camera") else "")}
            for q in assignment.quantities]


def _home(request: Request, service: ServiceState, db: DB, who: Principal, error: str | None = None,
          status_code: int = 200, kept: dict[str, Any] | None = None) -> HTMLResponse:
    assert who.student is not None and service.settings.secret_key is not None
    student = db.get(Student, who.student)
    rules = policy.rules(db, page_assignment(service.assignments))
    used = policy.attempts_used(db, page_assignment(service.assignments), who.student)
    history = list(db.scalars(select(Submission).where(Submission.student == who.student,
                                                       Submission.assignment == page_assignment(service.assignments))
                              .order_by(Submission.created_at.desc(), Submission.id)))
    rows = [{"id": s.id, "created_at": s.created_at, "status": s.status, "score": s.results[-1].score if s.results
             else None, "counted": policy.counts_as_attempt(s.status)} for s in history]
    assignment = service.assignments[page_assignment(service.assignments)]
    return render("index.html", status_code, assignment=assignment, student=student, student_id=who.student,
                  interface=interface_rows(assignment), rules=rules, remaining=policy.remaining(rules, used),
                  history=rows, csrf=csrf_token(request, service.settings.secret_key), error=error,
                  starter=f"/api/v1/assignments/{assignment.id}/starter", kept=kept or {},
                  overdue=policy.days_late(now(), rules.due_at) > 0)


@router.get("/", response_class=HTMLResponse, response_model=None)
def home(request: Request, service: ServiceState, db: DB) -> Response:
    """The student's assignment page: tasks, the interface, starter files, the submit form and the history."""
    who = _student(request, service, db)
    if who is None:
        key = service.settings.secret_key
        if key is not None and instructor_session(request, key, db) is not None:
            return RedirectResponse("/instructor", status_code=303)
        return _no_session()
    return _home(request, service, db, who)


_PASTED = {"vertex_source": "pasted.vert", "source": "pasted.frag"}


async def _uploads(request: Request, limit: int, kept: dict[str, Any]) -> tuple[str, list[tuple[str, bytes]]]:
    """The form's CSRF token and the submitted files (empty file inputs and empty textareas skipped); 413 over
    the limit (counted by ``server.uploads.UploadLimit`` as the bytes arrive).  ``kept`` gets what the
    student typed and the names of the files chosen, to show again after an error."""
    files: list[tuple[str, bytes]] = []
    async with request.form(max_files=20, max_fields=10, max_part_size=limit) as form:
        token = form.get("csrf")
        for field in ("vertex", "fragment", "zip"):
            for upload in form.getlist(field):
                if isinstance(upload, str):
                    continue
                data = await upload.read()
                name = Path((upload.filename or "").replace("\\", "/")).name
                if name or data:
                    files.append((name or f"{field}.glsl", data))
                    kept.setdefault("chosen", []).append(name or f"{field}.glsl")
        for field, name in _PASTED.items():
            pasted = form.get(field)
            if isinstance(pasted, str):
                kept[field] = pasted
            if isinstance(pasted, str) and pasted.strip():
                files.append((name, pasted.replace("\r\n", "\n").encode()))
    return token if isinstance(token, str) else "", files


def _store(request: Request, service: ServiceState, db: DB, student: str, files: list[tuple[str, bytes]]
           ) -> Submission:
    """Store and queue a submission under the same rules as ``POST /api/v1/submissions``."""
    admit_submission(request, db, page_assignment(service.assignments), student)
    sub = new_submission(service, page_assignment(service.assignments), student, files)
    db.add(sub)
    db.commit()  # stored before it is queued
    if service.dispatcher is not None:
        service.dispatcher.notify()
    return sub


@router.post("/submit")
async def submit(request: Request, service: ServiceState, db: DB) -> Response:
    """The submit form: check the CSRF token, store the submission, go to its result page."""
    # Database work runs in worker threads, never on the event loop (/healthz must not wait for it).
    who = await run_in_threadpool(_student, request, service, db)
    if who is None or who.student is None or service.settings.secret_key is None:
        return _no_session()
    kept: dict[str, Any] = {}
    try:
        upload: tuple[str, list[tuple[str, bytes]]] | HTTPException = await _uploads(
            request, service.settings.max_upload_bytes, kept)
    except HTTPException as exc:
        upload = exc
    return await run_in_threadpool(_submitted, request, service, db, who, upload, kept)


def _submitted(request: Request, service: ServiceState, db: DB, who: Principal,
               upload: tuple[str, list[tuple[str, bytes]]] | HTTPException, kept: dict[str, Any]) -> Response:
    """The answer to a read submit form: the result page's address, or the assignment page with the error
    (and what the student typed)."""
    assert who.student is not None and service.settings.secret_key is not None
    if isinstance(upload, HTTPException):
        return _home(request, service, db, who, str(upload.detail), upload.status_code, kept)
    token, files = upload
    if not token_matches(token, csrf_token(request, service.settings.secret_key)):
        return message("Form expired", "This form is not from your current session: reload the page and "
                       "submit again.", 403)
    try:  # after the CSRF check: another site's form must not spend the student's submissions
        check_caller_rate(request, who)  # the session's bucket, and a practice session's address's
    except HTTPException as exc:
        page = _home(request, service, db, who, str(exc.detail), exc.status_code, kept)
        page.headers.update(exc.headers or {})  # Retry-After
        return page
    if not files:
        return _home(request, service, db, who, "Choose your shader files (or a zip), or paste your shaders, "
                                                "before submitting.", 422, kept)
    if sum(len(data) for _, data in files) > service.settings.max_upload_bytes:
        return _home(request, service, db, who, "The upload is too large.", 413, kept)
    try:
        sub = _store(request, service, db, who.student, files)
    except HTTPException as exc:
        return _home(request, service, db, who, str(exc.detail), exc.status_code, kept)
    return RedirectResponse(f"/results/{sub.id}", status_code=303)


def _values(value: Any) -> str:
    if isinstance(value, list):
        return "(" + ", ".join(f"{float(v):g}" for v in value) + ")"
    return f"{float(value):g}" if isinstance(value, int | float) else str(value)


def result_context(db: DB, service: ServiceState, sub: Submission) -> dict[str, Any]:
    """What the result page shows of a submission (the student's view; instructors see the same)."""
    public = _public(db, sub, service.settings.artifacts)
    document = public.result
    images = {task: [row.model_dump() for row in rows] for task, rows in public.images.items()}
    return {"sub": public, "document": document, "images": images, "pending": sub.status in PENDING,
            "sources": resultview.sources(sub, document), "values": _values,
            "project": f"/api/v1/submissions/{sub.id}/checks", "rules": policy.rules(db, sub.assignment),
            **resultview.context(public, document)}


@router.get("/results/{submission_id}", response_class=HTMLResponse)
def result(submission_id: SubmissionId, request: Request, service: ServiceState, db: DB) -> HTMLResponse:
    """A submission's result (result.js updates it in place while the submission waits or is graded)."""
    who = _student(request, service, db)
    if who is None:
        return _no_session()
    try:
        sub = _visible(db, who, submission_id)  # another student's submission is a 404
    except HTTPException:
        return message("No such submission", "There is no submission with this address among yours.", 404, "/")
    return render("result.html", **result_context(db, service, sub), back="/")
