"""Dependencies shared by the routers: the service state, a database session, the caller (token or browser
session, with the CSRF check of a session's writes), and the one access check for submissions."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.responses import JSONResponse
from sqlalchemy import Select
from sqlalchemy.orm import Session, sessionmaker

from grader import Assignment
from server import errors, sessions, submissions
from server.auth import Scope, lookup, scope_of
from server.config import Settings
from server.grading import GradingQueue
from server.models import Submission, Token
from server.security import SAFE_METHODS, cross_origin


@dataclass
class State:
    """What the app holds while it runs."""

    settings: Settings
    sessions: sessionmaker[Session]
    assignments: dict[str, Assignment]
    dispatcher: GradingQueue | None  # the local Dispatcher or the Celery Sender


def state(request: Request) -> State:
    """The running service's state."""
    value: State = request.app.state.shadergrade
    return value


def session(service: Annotated[State, Depends(state)]) -> Iterator[Session]:
    """A database session for one request."""
    with service.sessions() as s:
        yield s


@dataclass(frozen=True)
class Principal:
    """Who is calling: a bearer token (role ``instructor`` or ``lms``, with its scope) or a browser session
    (``cookie`` holds its value, which the CSRF token is bound to)."""

    role: str  # "instructor", "lms" or "student"
    token: Token | None = None
    student: str | None = None
    cookie: str | None = None

    @property
    def scope(self) -> Scope:
        """What this caller reads: a token's scope; a student reads their own, which ``can_see`` decides."""
        return scope_of(self.token) if self.token is not None else Scope("own")

    def can_see(self, sub: Submission) -> bool:
        """The one access check for a submission: a student sees their own, a token what its scope names."""
        if self.role == "student":
            return self.student == sub.student
        scope = self.scope
        if scope.kind == "own":
            return self.token is not None and sub.token_id == self.token.id
        return scope.kind == "all" or sub.assignment in scope.assignments

    def visible(self, query: Select[Submission]) -> Select[Submission]:
        """``query`` narrowed to the submissions ``can_see`` lets this caller read."""
        if self.role == "student":
            return query.where(Submission.student == self.student)
        scope = self.scope
        if scope.kind == "own":
            return query.where(Submission.token_id == (self.token.id if self.token is not None else None))
        return query if scope.kind == "all" else query.where(Submission.assignment.in_(scope.assignments))

    def may_submit(self, assignment: str) -> bool:
        """Whether this caller may submit to the assignment (a token scoped to assignments: only those)."""
        return self.scope.kind != "assignments" or assignment in self.scope.assignments

    def acting_for(self, requested: str | None) -> str | None:
        """The student a new submission belongs to: the session's own, or the one a token names."""
        return self.student if self.role == "student" else requested


def caller(request: Request, service: Annotated[State, Depends(state)],
           db: Annotated[Session, Depends(session)]) -> Principal:
    """The caller from an ``Authorization: Bearer`` header (or a browser session); 401 without either.

    Pages call this directly and check their form's CSRF field; the API's dependency is ``api_caller``."""
    header = request.headers.get("authorization", "")
    scheme, _, secret = header.partition(" ")
    token = lookup(db, secret.strip()) if scheme.lower() == "bearer" and secret.strip() else None
    if token is not None:
        return Principal(token.role, token=token)
    key = service.settings.secret_key
    # An instructor's browser session reads through the API (images, SHADERed zips, grades export); it
    # changes things only through the instructor pages' CSRF-protected forms.
    if not header and key and request.method in ("GET", "HEAD"):
        signed_in = instructor_session(request, key, db)
        if signed_in is not None:
            return Principal("instructor", token=signed_in, cookie=request.cookies[sessions.INSTRUCTOR_COOKIE])
    cookie = request.cookies.get(sessions.COOKIE)
    if not header and cookie and key:  # a wrong bearer token is never rescued by a cookie
        student = sessions.student_of(db, key, cookie)
        if student is not None:
            return Principal("student", student=student, cookie=cookie)
    raise HTTPException(401, "a valid bearer token is required", headers={"WWW-Authenticate": "Bearer"})


def api_caller(request: Request, who: Annotated[Principal, Depends(caller)],
               service: Annotated[State, Depends(state)]) -> Principal:
    """The caller of an API route: a browser session's write must come from the service's origin and send
    its CSRF token in the ``X-CSRF-Token`` header (``GET /api/v1/me`` gives it); 403 otherwise."""
    if who.cookie is not None and request.method not in SAFE_METHODS:
        refusal = cross_origin(request, service.settings.origin)
        if refusal is not None:
            raise HTTPException(403, refusal)
        key = service.settings.secret_key
        assert key is not None  # a cookie session exists only with a key
        purpose = "student" if who.role == "student" else "instructor"
        if not sessions.csrf_matches(request.headers.get(sessions.CSRF_HEADER),
                                     sessions.csrf_token(key, who.cookie, purpose)):
            raise HTTPException(403, f"a browser session's write needs its CSRF token in {sessions.CSRF_HEADER}")
    return who


def instructor_session(request: Request, secret: str, db: Session) -> Token | None:
    """The live instructor token behind the request's instructor cookie (its stored session live), if any."""
    value = request.cookies.get(sessions.INSTRUCTOR_COOKIE)
    return sessions.instructor_of(db, secret, value) if value else None


def visible_submission(db: Session, who: Principal, submission_id: str) -> Submission:
    """The submission if this caller may read it; 404 otherwise (what you may not see does not exist)."""
    return submissions.visible(db, who, submission_id)  # NoSuchSubmission: 404 by ``problem_answer``


# How the API answers each domain error (server/errors.py); the pages write their own messages.
STATUS: dict[type[errors.SubmissionProblem], int] = {
    errors.NoSuchSubmission: 404, errors.UnknownAssignment: 422, errors.InvalidSubmission: 422,
    errors.UploadTooLarge: 413, errors.NotAllowed: 403, errors.LateRefused: 403, errors.AttemptLimitReached: 409,
    errors.AlreadyQueued: 409,
}


def http_error(exc: errors.SubmissionProblem) -> HTTPException:
    """The HTTP error for a domain error (500 for one ``STATUS`` does not name: a bug, said as such)."""
    status = next((code for kind, code in STATUS.items() if isinstance(exc, kind)), 500)
    return HTTPException(status, str(exc))


async def problem_answer(request: Request, exc: Exception) -> JSONResponse:
    """The app's handler of domain errors: ``{"detail": message}`` with the status ``STATUS`` gives."""
    assert isinstance(exc, errors.SubmissionProblem)
    error = http_error(exc)
    return JSONResponse({"detail": error.detail}, status_code=error.status_code)


def instructor(who: Annotated[Principal, Depends(api_caller)]) -> Principal:
    """The caller, who must hold an instructor token (403 otherwise)."""
    if who.role != "instructor":
        raise HTTPException(403, "this needs an instructor token")
    return who


ServiceState = Annotated[State, Depends(state)]
DB = Annotated[Session, Depends(session)]
Caller = Annotated[Principal, Depends(api_caller)]
Instructor = Annotated[Principal, Depends(instructor)]
