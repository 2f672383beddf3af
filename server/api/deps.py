"""Dependencies shared by the routers: the service state, a database session, the caller's token."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from sqlalchemy.orm import Session, sessionmaker

from grader.assignment import Assignment
from server import sessions
from server.auth import lookup
from server.config import Settings
from server.grading import GradingQueue
from server.models import Student, Token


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
    """Who is calling: a bearer token (role ``instructor`` or ``lms``) or a student's browser session."""

    role: str  # "instructor", "lms" or "student"
    token: Token | None = None
    student: str | None = None

    def can_see(self, student: str) -> bool:
        """Tokens act for any student; a student sees only their own submissions."""
        return self.role != "student" or self.student == student

    def acting_for(self, requested: str | None) -> str | None:
        """The student a new submission belongs to: the session's own, or the one a token names."""
        return self.student if self.role == "student" else requested


def caller(request: Request, service: Annotated[State, Depends(state)],
           db: Annotated[Session, Depends(session)]) -> Principal:
    """The caller from an ``Authorization: Bearer`` header (or a student session); 401 without either."""
    header = request.headers.get("authorization", "")
    scheme, _, secret = header.partition(" ")
    token = lookup(db, secret.strip()) if scheme.lower() == "bearer" and secret else None
    if token is not None:
        return Principal(token.role, token=token)
    key = service.settings.secret_key
    # An instructor's browser session reads through the API (images, SHADERed zips, grades export); it
    # changes things only through the instructor pages' CSRF-protected forms.
    if not header and key and request.method in ("GET", "HEAD"):
        signed_in = instructor_session(request, key, db)
        if signed_in is not None:
            return Principal("instructor", token=signed_in)
    cookie = request.cookies.get(sessions.COOKIE)
    if not header and cookie and key:  # a wrong bearer token is never rescued by a cookie
        claims = sessions.verify(key, cookie)
        student = db.get(Student, claims.student) if claims is not None else None
        # The link it was opened with must still be the student's (a regenerated link ends old sessions).
        if claims is not None and student is not None and student.link_digest is not None \
                and sessions.link_tag(student.link_digest) == claims.link_tag:
            return Principal("student", student=student.id)
    raise HTTPException(401, "a valid bearer token is required", headers={"WWW-Authenticate": "Bearer"})


def instructor_session(request: Request, secret: str, db: Session) -> Token | None:
    """The live instructor token behind the request's instructor cookie, if any."""
    value = request.cookies.get(sessions.INSTRUCTOR_COOKIE)
    claims = sessions.verify_instructor(secret, value) if value else None
    token = db.get(Token, claims.token_id) if claims is not None else None
    if token is None or claims is None or token.revoked_at is not None or token.role != "instructor" \
            or sessions.link_tag(token.digest) != claims.token_tag:
        return None
    return token


def instructor(who: Annotated[Principal, Depends(caller)]) -> Principal:
    """The caller, who must hold an instructor token (403 otherwise)."""
    if who.role != "instructor":
        raise HTTPException(403, "this needs an instructor token")
    return who


ServiceState = Annotated[State, Depends(state)]
DB = Annotated[Session, Depends(session)]
Caller = Annotated[Principal, Depends(caller)]
Instructor = Annotated[Principal, Depends(instructor)]
