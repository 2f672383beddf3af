"""The student's web pages (server-rendered, Jinja2 with autoescaping): the assignment page with the submit
form and the history, and a submission's result page, which refreshes itself until the submission is graded.

Everything the student wrote (source, file names, compile logs) reaches the page only through autoescaped
template variables.  The submit form carries a per-session CSRF token derived from the session cookie.
"""

from __future__ import annotations

import hashlib
import hmac
from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from jinja2 import Environment, FileSystemLoader
from sqlalchemy import select

from server import policy, sessions
from server.api.deps import DB, Principal, ServiceState, caller
from server.api.submissions import _public, _visible, admit_submission, new_submission
from server.models import Student, Submission

router = APIRouter(include_in_schema=False)

ASSIGNMENT = "exercise4"
PENDING = ("queued", "running")
_templates = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True,
                         trim_blocks=True, lstrip_blocks=True)


def _render(name: str, status_code: int = 200, **context: Any) -> HTMLResponse:
    response = HTMLResponse(_templates.get_template(name).render(**context), status_code=status_code)
    response.headers["Cache-Control"] = "no-store"
    return response


def _student(request: Request, service: ServiceState, db: DB) -> Principal | None:
    """The caller when it is a student's browser session, else None."""
    try:
        who = caller(request, service, db)
    except HTTPException:
        return None
    return who if who.role == "student" and who.student is not None else None


def csrf_token(request: Request, secret: str) -> str:
    """The form token of this browser session (bound to the session cookie)."""
    cookie = request.cookies.get(sessions.COOKIE, "")
    return hmac.new(secret.encode(), b"shadergrade-csrf\0" + cookie.encode(), hashlib.sha256).hexdigest()


def _no_session() -> HTMLResponse:
    return _render("message.html", 401, title="Sign in with your link",
                   text="Open the personal link your instructor sent you to see your assignment.")


def _interface(service: ServiceState) -> list[dict[str, Any]]:
    assignment = service.assignments[ASSIGNMENT]
    defaults = dict(assignment.defaults)
    return [{"id": q.id, "type": q.type, "role": q.role, "aliases": ", ".join(q.aliases),
             "description": q.description,
             "default": ", ".join(f"{v:g}" for v in defaults[q.id]) if q.id in defaults else
             ("set by the grader" if q.role in ("matrix", "camera") else "")}
            for q in assignment.quantities]


def _home(request: Request, service: ServiceState, db: DB, who: Principal, error: str | None = None,
          status_code: int = 200) -> HTMLResponse:
    assert who.student is not None and service.settings.secret_key is not None
    student = db.get(Student, who.student)
    rules = policy.rules(db, ASSIGNMENT)
    used = policy.attempts_used(db, ASSIGNMENT, who.student)
    history = list(db.scalars(select(Submission).where(Submission.student == who.student,
                                                       Submission.assignment == ASSIGNMENT)
                              .order_by(Submission.created_at.desc(), Submission.id)))
    rows = [{"id": s.id, "created_at": s.created_at, "status": s.status,
             "score": s.results[-1].score if s.results else None} for s in history]
    assignment = service.assignments[ASSIGNMENT]
    return _render("index.html", status_code, assignment=assignment, student=student, student_id=who.student,
                   interface=_interface(service), rules=rules, remaining=policy.remaining(rules, used),
                   history=rows, csrf=csrf_token(request, service.settings.secret_key), error=error)


@router.get("/", response_class=HTMLResponse)
def home(request: Request, service: ServiceState, db: DB) -> HTMLResponse:
    """The student's assignment page: tasks, the interface, the submit form and the history."""
    who = _student(request, service, db)
    if who is None:
        return _no_session()
    return _home(request, service, db, who)


async def _uploads(request: Request, limit: int) -> tuple[str, list[tuple[str, bytes]]]:
    """The form's CSRF token and the submitted files (empty file inputs and an empty textarea skipped)."""
    length = request.headers.get("content-length")
    if length is not None and length.isdigit() and int(length) > limit:
        raise HTTPException(413, f"the upload is over {limit // 2**20} MiB")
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
        pasted = form.get("source")
        if isinstance(pasted, str) and pasted.strip():
            files.append(("pasted.frag", pasted.replace("\r\n", "\n").encode()))
    return token if isinstance(token, str) else "", files


def _store(request: Request, service: ServiceState, db: DB, student: str, files: list[tuple[str, bytes]]
           ) -> Submission:
    """Store and queue a submission under the same rules as ``POST /api/v1/submissions``."""
    admit_submission(request, db, ASSIGNMENT, student)
    sub = new_submission(service, ASSIGNMENT, student, files)
    db.add(sub)
    db.commit()  # stored before it is queued
    if service.dispatcher is not None:
        service.dispatcher.notify()
    return sub


@router.post("/submit")
async def submit(request: Request, service: ServiceState, db: DB) -> Response:
    """The submit form: check the CSRF token, store the submission, go to its result page."""
    who = _student(request, service, db)
    if who is None or who.student is None or service.settings.secret_key is None:
        return _no_session()
    try:
        token, files = await _uploads(request, service.settings.max_upload_bytes)
    except HTTPException as exc:
        return _home(request, service, db, who, str(exc.detail), exc.status_code)
    if not hmac.compare_digest(token, csrf_token(request, service.settings.secret_key)):
        return _render("message.html", 403, title="Form expired",
                       text="This form is not from your current session: reload the page and submit again.")
    if not files:
        return _home(request, service, db, who, "Choose your shader files (or a zip), or paste your fragment "
                                                "shader, before submitting.", 422)
    if sum(len(data) for _, data in files) > service.settings.max_upload_bytes:
        return _home(request, service, db, who, "The upload is too large.", 413)
    try:
        sub = _store(request, service, db, who.student, files)
    except HTTPException as exc:
        return _home(request, service, db, who, str(exc.detail), exc.status_code)
    return RedirectResponse(f"/results/{sub.id}", status_code=303)


def _sources(sub: Submission, document: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The submitted text files, line-numbered, with the lines that compile errors point at marked."""
    marked: dict[str, set[int]] = {}
    for m in (document or {}).get("messages", []):
        if m.get("severity") == "error" and m.get("file") and m.get("line"):
            marked.setdefault(Path(str(m["file"])).name, set()).add(int(m["line"]))
    out = []
    for f in sub.files:
        if f.name.lower().endswith(".zip") or b"\0" in f.content[:4096]:
            continue
        lines = f.content.decode("utf-8", errors="replace").split("\n")
        bad = marked.get(Path(f.name).name, set())
        out.append({"name": f.name, "has_error": bool(bad),
                    "lines": [{"number": i, "text": text, "error": i in bad} for i, text in enumerate(lines, 1)]})
    return out


@router.get("/results/{submission_id}", response_class=HTMLResponse)
def result(submission_id: str, request: Request, service: ServiceState, db: DB) -> HTMLResponse:
    """A submission's result; refreshes itself while the submission waits or is being graded."""
    who = _student(request, service, db)
    if who is None:
        return _no_session()
    try:
        sub = _visible(db, who, submission_id)  # another student's submission is a 404
    except HTTPException:
        return _render("message.html", 404, title="No such submission",
                       text="There is no submission with this address among yours.")
    public = _public(db, sub, service.settings.artifacts)
    document = public.result
    images = {task: [row.model_dump() for row in rows] for task, rows in public.images.items()}
    return _render("result.html", sub=public, document=document, images=images, pending=sub.status in PENDING,
                   sources=_sources(sub, document))
