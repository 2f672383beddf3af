"""The instructor's pages, opened by signing in with an instructor token: the course gradebook (students x
assignments, with its CSV), each assignment's class table (latest and best score per student, late flags),
rules and regrade under ``/a/<assignment>/``, a submission's full result with regrade, the roster, tokens,
and the webhook delivery log.  A course of one assignment keeps the old addresses: ``/instructor`` is its
class page, and ``/instructor/settings`` and ``/instructor/regrade`` act on it.

The sign-in stores a session and sets a signed, HttpOnly, SameSite=Strict cookie naming it and the token;
signing out or revoking the token ends it on the server.  Every form that changes something carries a
CSRF token bound to that cookie.
"""

from __future__ import annotations

from typing import Any
from urllib.parse import quote

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from sqlalchemy import func, select

from grader.assignment import Assignment
from server import policy, sessions, submissions
from server.api.deps import DB, Principal, ServiceState, instructor_session
from server.api.webhooks import deliveries as delivery_log
from server.api.webhooks import delivery_public
from server.auth import ROLES, SCOPE_HELP, create_token, lookup, revoke
from server.models import Student, Submission, Token, WebhookDelivery, now
from server.schemas import AssignmentId, StudentId, SubmissionId, TokenName, checked
from server.students import RosterError, delete_student, import_roster, parse_roster
from server.web import classlist, gradebook
from server.web.pages import form_token, message, only_assignment, render, token_matches
from server.web.student import result_context

router = APIRouter(prefix="/instructor", include_in_schema=False)
per_assignment = APIRouter(prefix="/a/{assignment_id}", include_in_schema=False)  # beside the student's pages

# What a page says after an action: only these texts, picked by a key in the address (never text from it).
NOTICES = {
    "rules-saved": "The rules are saved.",
    "regrade-queued": "{count} submission(s) queued for regrading.",
    "regrade-none": "No submission needed regrading.",
    "regrade-one": "The submission is queued for regrading; this page shows the new grading when it is done.",
    "token-revoked": "The token is revoked: it no longer signs in or calls the API.",
    "student-deleted": "The student and everything stored about them are deleted.",
    "delivery-retried": "The delivery is queued to be sent again.",
}


def notice(request: Request) -> str | None:
    """The notice the address asks for, from ``NOTICES`` (an unknown key shows nothing)."""
    text = NOTICES.get(request.query_params.get("notice", ""))
    if text is None:
        return None
    count = request.query_params.get("count", "")
    return text.format(count=int(count) if count.isdigit() else 0)


def _csrf(request: Request, secret: str) -> str:
    return form_token(secret, request.cookies.get(sessions.INSTRUCTOR_COOKIE, ""), "instructor")


def _secret(service: ServiceState) -> str | None:
    return service.settings.secret_key


def _signed_in(request: Request, service: ServiceState, db: DB) -> Token | None:
    secret = _secret(service)
    return instructor_session(request, secret, db) if secret is not None else None


def _login_redirect(request: Request) -> RedirectResponse:
    return RedirectResponse(f"/instructor/login?next={quote(request.url.path)}", status_code=303)


def _page(request: Request, service: ServiceState, name: str, token: Token, status_code: int = 200,
          **context: Any) -> HTMLResponse:
    secret = _secret(service)
    assert secret is not None
    return render(name, status_code, csrf=_csrf(request, secret), token=token, **context)


async def _form(request: Request, service: ServiceState) -> dict[str, Any] | None:
    """The posted form's fields (and files, as bytes); None when its CSRF token is not this session's."""
    secret = _secret(service)
    limit = service.settings.max_upload_bytes
    length = request.headers.get("content-length")
    if secret is None or (length is not None and length.isdigit() and int(length) > limit):
        return None
    fields: dict[str, Any] = {}
    async with request.form(max_files=2, max_fields=20, max_part_size=limit) as form:
        for key, value in form.multi_items():
            fields[key] = value if isinstance(value, str) else await value.read()
    return fields if token_matches(fields.get("csrf"), _csrf(request, secret)) else None


async def _posted(request: Request, service: ServiceState, db: DB) -> tuple[Token, dict[str, Any]] | Response:
    """The signed-in token and the posted form; else the answer to give (sign in, or form expired)."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    form = await _form(request, service)
    return _expired() if form is None else (token, form)


def _expired() -> HTMLResponse:
    return message("Form expired", "This form is not from your current session: reload the page and try again.",
                   403, "/instructor")


# --- signing in and out ------------------------------------------------------------------------------

def _target(sent: object) -> str:
    """Where to go after signing in: an instructor page of this service (never another site)."""
    return sent if isinstance(sent, str) and sent.startswith(("/instructor", "/a/")) else "/instructor"


@router.get("/login", response_class=HTMLResponse)
def login_page(service: ServiceState, next: str = "/instructor") -> HTMLResponse:
    """The sign-in form."""
    if _secret(service) is None:
        return message("Sign-in is off", "The service runs without SHADERGRADE_SECRET_KEY, so browser sessions "
                       "are off; use the REST API with your token.", 503)
    return render("login.html", next=_target(next), error=None)


@router.post("/login", response_model=None)
async def login(request: Request, service: ServiceState, db: DB) -> Response:
    """Check the token and open the instructor's session."""
    secret = _secret(service)
    if secret is None:
        return message("Sign-in is off", "The service runs without SHADERGRADE_SECRET_KEY.", 503)
    async with request.form(max_files=0, max_fields=3, max_part_size=4096) as form:
        sent, target = form.get("token"), form.get("next")
    target = _target(target)
    token = lookup(db, sent.strip()) if isinstance(sent, str) and sent.strip() else None
    if token is None or token.role != "instructor":
        error = ("This is an LMS token; the instructor pages need an instructor token."
                 if token is not None else "This token is not valid (mistyped, or revoked).")
        return render("login.html", 401, next=target, error=error)
    response = RedirectResponse(target, status_code=303)
    response.set_cookie(sessions.INSTRUCTOR_COOKIE, sessions.open_instructor(db, secret, token),
                        max_age=sessions.INSTRUCTOR_MAX_AGE, httponly=True, samesite="strict",
                        secure=service.settings.https, path="/")
    return response


@router.post("/logout")
async def logout(request: Request, service: ServiceState, db: DB) -> Response:
    """End the instructor's session on the server (a copy of the cookie is worthless after it)."""
    secret = _secret(service)
    if _signed_in(request, service, db) is not None:
        if await _form(request, service) is None:
            return _expired()
        assert secret is not None
        sessions.end(db, secret, request.cookies[sessions.INSTRUCTOR_COOKIE])
    response = RedirectResponse("/instructor/login", status_code=303)
    response.delete_cookie(sessions.INSTRUCTOR_COOKIE, path="/")
    return response


# --- the course and each assignment's class -----------------------------------------------------------

@router.get("", response_class=HTMLResponse, response_model=None)
def home(request: Request, service: ServiceState, db: DB) -> Response:
    """The course gradebook (a course of one assignment: its class page)."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    only = only_assignment(service.assignments)
    if only is not None:
        return _class_page(request, service, db, token, service.assignments[only], "/instructor")
    rows = gradebook.gradebook(db, service.assignments)
    return _page(request, service, "gradebook.html", token, assignments=list(service.assignments.values()),
                 rows=rows, pending=sum(r.pending for r in rows), notice=notice(request))


@router.get("/gradebook.csv", response_model=None)
def gradebook_csv(request: Request, service: ServiceState, db: DB) -> Response:
    """The gradebook as CSV (cells a spreadsheet could run as formulas are quoted: ``grader/csvsafe.py``)."""
    if _signed_in(request, service, db) is None:
        return _login_redirect(request)
    text = gradebook.to_csv(gradebook.gradebook(db, service.assignments), service.assignments)
    return Response(text, media_type="text/csv; charset=utf-8", headers={
        "Content-Disposition": 'attachment; filename="gradebook.csv"', "Cache-Control": "no-store"})


def _class_page(request: Request, service: ServiceState, db: DB, token: Token, assignment: Assignment,
                here: str) -> HTMLResponse:
    outdated = sum(1 for s in submissions.of_assignment(db, assignment.id)
                   if submissions.outdated(s, assignment.version))
    return _page(request, service, "class.html", token, assignment=assignment, rules=policy.rules(db, assignment.id),
                 rows=classlist.rows(db, assignment), pending=classlist.pending(db, assignment.id),
                 notice=notice(request), outdated=outdated, here=here, course=len(service.assignments) > 1)


@per_assignment.get("/class", response_class=HTMLResponse, response_model=None)
def class_page(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """One assignment's class table, its rules and the class-wide actions."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    if assignment_id not in service.assignments:
        return message("No such assignment", f"This course has no assignment {assignment_id!r}.", 404, "/instructor")
    return _class_page(request, service, db, token, service.assignments[assignment_id], f"/a/{assignment_id}/class")


def _pending(request: Request, service: ServiceState, db: DB, assignment_id: str | None) -> Response:
    if _signed_in(request, service, db) is None:
        return JSONResponse({"detail": "sign in"}, status_code=401)
    count = classlist.pending(db, assignment_id) if assignment_id is not None else \
        sum(classlist.pending(db, a) for a in service.assignments)
    answer = JSONResponse({"pending": count})
    answer.headers["Cache-Control"] = "no-store"
    return answer


@per_assignment.get("/class/pending", response_model=None)
def pending_count(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """How many submissions of the assignment wait for or are in grading (its class page refreshes its count)."""
    return _pending(request, service, db, assignment_id)


@router.get("/pending", response_model=None)
def course_pending_count(request: Request, service: ServiceState, db: DB) -> Response:
    """How many submissions of the course wait for or are in grading (the gradebook refreshes its count)."""
    return _pending(request, service, db, None)


def _single(service: ServiceState) -> str | Response:
    """The assignment an old class-wide address acts on: the only one; else the page that says to choose."""
    only = only_assignment(service.assignments)
    return only if only is not None else message(
        "Choose the assignment", "This course has several assignments: use the assignment's class page.", 422,
        "/instructor")


async def _rules(request: Request, service: ServiceState, db: DB, assignment_id: str, back: str) -> Response:
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    if assignment_id not in service.assignments:
        return message("No such assignment", f"This course has no assignment {assignment_id!r}.", 404, "/instructor")
    try:
        classlist.apply_rules(db, assignment_id, posted[1])
    except ValueError as exc:
        return message("Rules not changed", str(exc), 422, back)
    return RedirectResponse(f"{back}?notice=rules-saved", status_code=303)


@per_assignment.post("/rules", response_model=None)
async def rules(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """Set the assignment's due date, late policy and attempt limit."""
    return await _rules(request, service, db, assignment_id, f"/a/{assignment_id}/class")


@router.post("/settings", response_model=None)
async def settings(request: Request, service: ServiceState, db: DB) -> Response:
    """The rules form's old address (a course of one assignment)."""
    only = _single(service)
    return only if isinstance(only, Response) else await _rules(request, service, db, only, "/instructor")


async def _regrade(request: Request, service: ServiceState, db: DB, assignment_id: str, back: str) -> Response:
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    if assignment_id not in service.assignments:
        return message("No such assignment", f"This course has no assignment {assignment_id!r}.", 404, "/instructor")
    answer = submissions.regrade(db, service.dispatcher, service.assignments[assignment_id],
                                 only_outdated=posted[1].get("outdated") == "1")
    count = len(answer.queued)
    return RedirectResponse(f"{back}?notice=regrade-queued&count={count}" if count else f"{back}?notice=regrade-none",
                            status_code=303)


@per_assignment.post("/regrade", response_model=None)
async def regrade_all(assignment_id: AssignmentId, request: Request, service: ServiceState, db: DB) -> Response:
    """Queue every submission of the assignment again (field ``outdated=1``: only those graded with an older
    version); those queued or running are left alone."""
    return await _regrade(request, service, db, assignment_id, f"/a/{assignment_id}/class")


@router.post("/regrade", response_model=None)
async def regrade_only(request: Request, service: ServiceState, db: DB) -> Response:
    """The class-wide regrade's old address (a course of one assignment)."""
    only = _single(service)
    return only if isinstance(only, Response) else await _regrade(request, service, db, only, "/instructor")


# --- one submission ----------------------------------------------------------------------------------

@router.get("/submissions/{submission_id}", response_class=HTMLResponse, response_model=None)
def submission_page(submission_id: SubmissionId, request: Request, service: ServiceState, db: DB) -> Response:
    """A submission's result as the student sees it, with its grading history, deliveries and regrade."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    sub = db.get(Submission, submission_id)
    if sub is None:
        return message("No such submission", f"There is no submission {submission_id}.", 404, "/instructor")
    deliveries = [delivery_public(row) for row in db.scalars(
        select(WebhookDelivery).where(WebhookDelivery.submission_id == sub.id).order_by(WebhookDelivery.id))]
    back = "/instructor" if only_assignment(service.assignments) is not None or sub.assignment not in \
        service.assignments else f"/a/{sub.assignment}/class"
    return _page(request, service, "result.html", token, **result_context(db, service, sub), back=back,
                 instructor=True, deliveries=deliveries, notice=notice(request))


@router.post("/submissions/{submission_id}/regrade", response_model=None)
async def regrade(submission_id: SubmissionId, request: Request, service: ServiceState, db: DB) -> Response:
    """Queue one submission again; its result page shows the new grading when it is done."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    sub = db.get(Submission, submission_id)
    if sub is None:
        return message("No such submission", f"There is no submission {submission_id}.", 404, "/instructor")
    try:
        submissions.regrade_one(db, service.dispatcher, service.assignments, sub)
    except submissions.AlreadyQueued:
        return message("Already queued", f"This submission is {sub.status}; wait for its result.", 409,
                       f"/instructor/submissions/{sub.id}")
    except submissions.UnknownAssignment as exc:
        return message("Not regraded", f"{exc}: the service no longer grades it.", 409,
                       f"/instructor/submissions/{sub.id}")
    return RedirectResponse(f"/instructor/submissions/{sub.id}?notice=regrade-one", status_code=303)


# --- one student -------------------------------------------------------------------------------------

@router.get("/students/{student_id}", response_class=HTMLResponse, response_model=None)
def student_page(student_id: StudentId, request: Request, service: ServiceState, db: DB) -> Response:
    """One student: the roster entry and every submission with its status and score."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    student = db.get(Student, student_id)
    subs = list(db.scalars(select(Submission).where(Submission.student == student_id)
                           .order_by(Submission.created_at.desc(), Submission.id)))
    if student is None and not subs:
        return message("No such student", "Nothing is stored about this student.", 404, "/instructor")
    rules = {a: policy.rules(db, a) for a in {*service.assignments, *(s.assignment for s in subs)}}
    rows = [{"id": s.id, "assignment": s.assignment, "created_at": s.created_at, "status": s.status,
             "score": s.results[-1].score if s.results else None,
             "outdated": submissions.outdated(s, service.assignments[s.assignment].version
                                              if s.assignment in service.assignments else None),
             "days_late": policy.days_late(s.created_at, rules[s.assignment].due_at)}
            for s in subs]
    attempts = [{"assignment": a, "used": policy.attempts_used(db, a.id, student_id),
                 "limit": rules[a.id].attempt_limit} for a in service.assignments.values()]
    return _page(request, service, "student.html", token, student=student, student_id=student_id, rows=rows,
                 attempts=attempts)


@router.post("/students/{student_id}/delete", response_model=None)
async def student_delete(student_id: StudentId, request: Request, service: ServiceState, db: DB) -> Response:
    """Delete everything stored about a student (the page asks to confirm first)."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    if not delete_student(db, student_id, service.settings.artifacts):
        return message("Not deleted", "Nothing is stored about this student.", 404, "/instructor")
    return RedirectResponse("/instructor?notice=student-deleted", status_code=303)


# --- roster, tokens, webhooks ------------------------------------------------------------------------

def _roster(request: Request, service: ServiceState, db: DB, token: Token, status_code: int = 200,
            **context: Any) -> HTMLResponse:
    students = list(db.scalars(select(Student).order_by(Student.id)))
    return _page(request, service, "roster.html", token, status_code, students=students,
                 base=service.settings.origin, **context)


@router.get("/roster", response_class=HTMLResponse, response_model=None)
def roster_page(request: Request, service: ServiceState, db: DB) -> Response:
    """The roster and the import form."""
    token = _signed_in(request, service, db)
    return _login_redirect(request) if token is None else _roster(request, service, db, token)


@router.post("/roster", response_model=None)
async def roster_import(request: Request, service: ServiceState, db: DB) -> Response:
    """Import a roster CSV (uploaded or pasted); new links are shown on this page only."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    token, form = posted
    raw = form.get("file") if isinstance(form.get("file"), bytes) and form.get("file") else form.get("text", "")
    try:
        text = raw.decode("utf-8-sig") if isinstance(raw, bytes) else str(raw)
        entries = parse_roster(text)
    except UnicodeDecodeError:
        return _roster(request, service, db, token, 422, error="The roster is not UTF-8 text.")
    except RosterError as exc:
        return _roster(request, service, db, token, 422, error=str(exc))
    done = import_roster(db, entries, form.get("regenerate") == "1")
    return _roster(request, service, db, token, imported=done)


def _tokens(request: Request, service: ServiceState, db: DB, token: Token, status_code: int = 200,
            **context: Any) -> HTMLResponse:
    tokens = list(db.scalars(select(Token).order_by(Token.id)))
    return _page(request, service, "tokens.html", token, status_code, tokens=tokens, roles=ROLES,
                 scope_help=SCOPE_HELP, notice=notice(request), **context)


@router.get("/tokens", response_class=HTMLResponse, response_model=None)
def tokens_page(request: Request, service: ServiceState, db: DB) -> Response:
    """Every token (never a secret) and the form to create one."""
    token = _signed_in(request, service, db)
    return _login_redirect(request) if token is None else _tokens(request, service, db, token)


@router.post("/tokens", response_model=None)
async def token_create(request: Request, service: ServiceState, db: DB) -> Response:
    """Create a token; its secret is shown on this page only."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    token, form = posted
    name, role = str(form.get("name", "")).strip(), str(form.get("role", ""))
    try:
        checked(TokenName, name, "the name")
    except ValueError as exc:
        return _tokens(request, service, db, token, 422, error=f"Give the token a name and a role ({exc}).")
    if role not in ROLES:
        return _tokens(request, service, db, token, 422, error="Give the token a name and a role.")
    try:
        created, secret = create_token(db, name, role, str(form.get("scope", "")).strip() or None)
    except ValueError as exc:
        return _tokens(request, service, db, token, 422, error=f"Token not created: {exc}.")
    return _tokens(request, service, db, token, created=created, secret=secret)


@router.post("/tokens/{token_id}/revoke", response_model=None)
async def token_revoke(token_id: int, request: Request, service: ServiceState, db: DB) -> Response:
    """Revoke a token (revoking your own ends this session)."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    if not revoke(db, token_id):
        return message("Not revoked", f"There is no live token {token_id}.", 404, "/instructor/tokens")
    return RedirectResponse("/instructor/tokens?notice=token-revoked", status_code=303)


@router.get("/webhooks", response_class=HTMLResponse, response_model=None)
def webhooks_page(request: Request, service: ServiceState, db: DB, failed: bool = False) -> Response:
    """The latest webhook delivery attempts, or only those that failed."""
    token = _signed_in(request, service, db)
    if token is None:
        return _login_redirect(request)
    rows = delivery_log(db, Principal("instructor", token=token), failed=failed, limit=500)
    rows.sort(key=lambda d: (d.created_at, d.id), reverse=True)  # in time order, the latest first
    latest = {sub: attempt for sub, attempt in db.execute(
        select(WebhookDelivery.submission_id, func.max(WebhookDelivery.attempt))
        .group_by(WebhookDelivery.submission_id))}
    return _page(request, service, "webhooks.html", token, rows=rows, failed=failed, latest=latest,
                 notice=notice(request))


@router.post("/webhooks/{delivery_id}/retry", response_model=None)
async def webhook_retry(delivery_id: int, request: Request, service: ServiceState, db: DB) -> Response:
    """Send a failed delivery's result again now, as a new attempt after the submission's last one."""
    posted = await _posted(request, service, db)
    if isinstance(posted, Response):
        return posted
    row = db.get(WebhookDelivery, delivery_id)
    waiting = row is not None and db.scalar(select(func.count()).select_from(WebhookDelivery).where(
        WebhookDelivery.submission_id == row.submission_id, WebhookDelivery.next_attempt_at.is_not(None)))
    if row is None or row.delivered or waiting:
        return message("Not retried", "This delivery was sent, has an attempt waiting, or does not exist.",
                       409, "/instructor/webhooks")
    last = db.scalar(select(func.max(WebhookDelivery.attempt)).where(
        WebhookDelivery.submission_id == row.submission_id)) or row.attempt
    db.add(WebhookDelivery(submission_id=row.submission_id, url=row.url, attempt=last + 1, next_attempt_at=now()))
    db.commit()
    return RedirectResponse("/instructor/webhooks?notice=delivery-retried", status_code=303)
