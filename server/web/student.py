"""The student's pages: the course home (every assignment with its due date, attempts left and best score),
each assignment's page under ``/a/<assignment>/`` (handout, tasks, interface, starter files, the submit form,
the history), the student's results of it and a result page, which result.js updates in place until the
submission is graded.

A course of one assignment keeps its old addresses: ``/`` is that assignment's page and ``POST /submit``
submits to it; ``/results/<id>`` leads to the result's address under its assignment.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from sqlalchemy import select
from starlette.concurrency import run_in_threadpool

from grader.assignment import Assignment, Quantity, Value
from server import policy, sessions, submissions
from server.api.deps import DB, Principal, ServiceState, caller, http_error, instructor_session
from server.models import Student, Submission, now
from server.ratelimit import check_caller_rate, check_student_rate
from server.schemas import AssignmentId, SubmissionId
from server.web import gradebook, resultview
from server.web.handout import render_handout
from server.web.pages import PENDING, form_token, message, only_assignment, render, token_matches

router = APIRouter(include_in_schema=False)


def signed_in_student(request: Request, service: ServiceState, db: DB) -> Principal | None:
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
                   "assignments. Instructors sign in at /instructor/login.", 401)


def _no_assignment(assignment_id: str) -> HTMLResponse:
    return message("No such assignment", f"This course has no assignment {assignment_id!r}.", 404, "/")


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


def history(db: DB, assignment: Assignment, student: str) -> list[dict[str, Any]]:
    """The student's submissions to the assignment, newest first, each saying whether its result is from an
    older version of the assignment."""
    subs = db.scalars(select(Submission).where(Submission.student == student, Submission.assignment == assignment.id)
                      .order_by(Submission.created_at.desc(), Submission.id))
    return [{"id": s.id, "created_at": s.created_at, "status": s.status,
             "score": s.results[-1].score if s.results else None, "counted": policy.counts_as_attempt(s.status),
             "outdated": submissions.outdated(s, assignment.version),
             "href": f"/a/{assignment.id}/results/{s.id}"} for s in subs]


def _assignment_page(request: Request, service: ServiceState, db: DB, who: Principal, assignment: Assignment,
                     error: str | None = None, status_code: int = 200, kept: dict[str, Any] | None = None
                     ) -> HTMLResponse:
    assert who.student is not None and service.settings.secret_key is not None
    rules = policy.rules(db, assignment.id)
    used = policy.attempts_used(db, assignment.id, who.student)
    return render("index.html", status_code, assignment=assignment, student=db.get(Student, who.student),
                  student_id=who.student, interface=interface_rows(assignment), rules=rules,
                  remaining=policy.remaining(rules, used), history=history(db, assignment, who.student),
                  csrf=csrf_token(request, service.settings.secret_key), error=error,
                  starter=f"/api/v1/assignments/{assignment.id}/starter", kept=kept or {},
                  overdue=policy.days_late(now(), rules.due_at) > 0, course=len(service.assignments) > 1,
                  handout=render_handout(assignment.handout_source) if assignment.handout_source else None)


def _signed_in_or_away(request: Request, service: ServiceState, db: DB) -> Principal | Response:
    who = signed_in_student(request, service, db)
    if who is not None:
        return who
    key = service.settings.secret_key
    if key is not None and instructor_session(request, key, db) is not None:
        return RedirectResponse("/instructor", status_code=303)
    return _no_session()


@router.get("/", response_class=HTMLResponse, response_model=None)
def home(request: Request, service: ServiceState, db: DB) -> Response:
    """The student's course home: every assignment with its due date, attempts left and best score (a course
    of one assignment: that assignment's page)."""
    who = _signed_in_or_away(request, service, db)
    if isinstance(who, Response):
        return who
    assert who.student is not None
    only = only_assignment(service.assignments)
    if only is not None:
        return _assignment_page(request, service, db, who, service.assignments[only])
    return render("course.html", student=db.get(Student, who.student), student_id=who.student,
                  standings=gradebook.standings(db, service.assignments, who.student))


@router.get("/a/{assignment_id}/", response_class=HTMLResponse, response_model=None)
def assignment_page(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """An assignment's page: the handout, tasks, the interface, starter files, the submit form and the history."""
    who = _signed_in_or_away(request, service, db)
    if isinstance(who, Response):
        return who
    if assignment_id not in service.assignments:
        return _no_assignment(assignment_id)
    return _assignment_page(request, service, db, who, service.assignments[assignment_id])


@router.get("/a/{assignment_id}/results", response_class=HTMLResponse, response_model=None)
def results_page(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """The student's submissions to one assignment with their status and score."""
    who = signed_in_student(request, service, db)
    if who is None or who.student is None:
        return _no_session()
    if assignment_id not in service.assignments:
        return _no_assignment(assignment_id)
    assignment = service.assignments[assignment_id]
    return render("results.html", assignment=assignment, history=history(db, assignment, who.student))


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


@router.post("/a/{assignment_id}/submit")
async def submit(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """The submit form: check the CSRF token, store the submission, go to its result page."""
    return await _submit(request, service, db, assignment_id)


@router.post("/submit")
async def submit_only(request: Request, service: ServiceState, db: DB) -> Response:
    """The submit form's old address: a course of one assignment submits to it."""
    only = only_assignment(service.assignments)
    if only is None:
        return message("Choose the assignment", "This course has several assignments: submit from the "
                       "assignment's own page.", 422, "/")
    return await _submit(request, service, db, only)


async def _submit(request: Request, service: ServiceState, db: DB, assignment_id: str) -> Response:
    # Database work runs in worker threads, never on the event loop (/healthz must not wait for it).
    who = await run_in_threadpool(signed_in_student, request, service, db)
    if who is None or who.student is None or service.settings.secret_key is None:
        return _no_session()
    if assignment_id not in service.assignments:
        return _no_assignment(assignment_id)
    kept: dict[str, Any] = {}
    try:
        upload: tuple[str, list[tuple[str, bytes]]] | HTTPException = await _uploads(
            request, service.settings.max_upload_bytes, kept)
    except HTTPException as exc:
        upload = exc
    return await run_in_threadpool(_submitted, request, service, db, who, service.assignments[assignment_id],
                                   upload, kept)


def _submitted(request: Request, service: ServiceState, db: DB, who: Principal, assignment: Assignment,
               upload: tuple[str, list[tuple[str, bytes]]] | HTTPException, kept: dict[str, Any]) -> Response:
    """The answer to a read submit form: the result page's address, or the assignment page with the error
    (and what the student typed)."""
    assert who.student is not None and service.settings.secret_key is not None

    def again(error: str, status_code: int, headers: dict[str, str] | None = None) -> HTMLResponse:
        page = _assignment_page(request, service, db, who, assignment, error, status_code, kept)
        page.headers.update(headers or {})  # Retry-After
        return page

    if isinstance(upload, HTTPException):
        return again(str(upload.detail), upload.status_code)
    token, files = upload
    if not token_matches(token, csrf_token(request, service.settings.secret_key)):
        return message("Form expired", "This form is not from your current session: reload the page and "
                       "submit again.", 403)
    try:  # after the CSRF check: another site's form must not spend the student's submissions
        check_caller_rate(request, who)  # the session's bucket, and a practice session's address's
    except HTTPException as exc:
        return again(str(exc.detail), exc.status_code, dict(exc.headers or {}))
    if not files:
        return again("Choose your shader files (or a zip), or paste your shaders, before submitting.", 422)
    student = who.student
    try:
        submissions.check_files(files, service.settings.max_upload_bytes)
        submissions.admit(db, assignment.id, student, lambda: check_student_rate(request, student))
        sub = submissions.store(db, service.dispatcher,
                                submissions.new_submission(service.assignments, assignment.id, student, files))
    except submissions.UploadTooLarge:
        return again("The upload is too large.", 413)
    except submissions.SubmissionProblem as exc:
        return again(str(exc), http_error(exc).status_code)  # the status the API gives it
    except HTTPException as exc:  # the per-student rate limit
        return again(str(exc.detail), exc.status_code, dict(exc.headers or {}))
    return RedirectResponse(f"/a/{assignment.id}/results/{sub.id}", status_code=303)


def _values(value: Any) -> str:
    if isinstance(value, list):
        return "(" + ", ".join(f"{float(v):g}" for v in value) + ")"
    return f"{float(value):g}" if isinstance(value, int | float) else str(value)


def result_context(db: DB, service: ServiceState, sub: Submission) -> dict[str, Any]:
    """What the result page shows of a submission (the student's view; instructors see the same)."""
    public = submissions.public(db, sub, service.settings.artifacts, service.assignments)
    document = public.result
    images = {task: [row.model_dump() for row in rows] for task, rows in public.images.items()}
    assignment = service.assignments.get(sub.assignment)
    return {"sub": public, "document": document, "images": images, "pending": sub.status in PENDING,
            "sources": resultview.sources(sub, document), "values": _values,
            "project": f"/api/v1/submissions/{sub.id}/checks", "rules": policy.rules(db, sub.assignment),
            "assignment_title": assignment.title if assignment is not None else sub.assignment,
            **resultview.context(public, document)}


def _readable(request: Request, service: ServiceState, db: DB, submission_id: str) -> Submission | Response:
    who = signed_in_student(request, service, db)
    if who is None:
        return _no_session()
    try:
        return submissions.visible(db, who, submission_id)  # another student's submission does not exist
    except submissions.NoSuchSubmission:
        return message("No such submission", "There is no submission with this address among yours.", 404, "/")


@router.get("/a/{assignment_id}/results/{submission_id}", response_class=HTMLResponse, response_model=None)
def result(assignment_id: AssignmentId, submission_id: SubmissionId, request: Request, service: ServiceState,
           db: DB) -> Response:
    """A submission's result (result.js updates it in place while the submission waits or is graded)."""
    sub = _readable(request, service, db, submission_id)
    if isinstance(sub, Response):
        return sub
    if sub.assignment != assignment_id:
        return RedirectResponse(f"/a/{sub.assignment}/results/{sub.id}", status_code=303)
    return render("result.html", **result_context(db, service, sub), back=f"/a/{sub.assignment}/",
                  here=f"/a/{sub.assignment}/results/{sub.id}")


@router.get("/results/{submission_id}", response_model=None)
def result_moved(submission_id: SubmissionId, request: Request, service: ServiceState, db: DB) -> Response:
    """A result's old address: its address under its assignment."""
    sub = _readable(request, service, db, submission_id)
    if isinstance(sub, Response):
        return sub
    return RedirectResponse(f"/a/{sub.assignment}/results/{sub.id}", status_code=303)
