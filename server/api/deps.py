"""Dependencies shared by the routers: the service state, a database session, the caller's token."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from sqlalchemy.orm import Session, sessionmaker

from grader.assignment import Assignment
from server.auth import lookup
from server.config import Settings
from server.grading import Dispatcher
from server.models import Token


@dataclass
class State:
    """What the app holds while it runs."""

    settings: Settings
    sessions: sessionmaker[Session]
    assignments: dict[str, Assignment]
    dispatcher: Dispatcher | None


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


def caller(request: Request, db: Annotated[Session, Depends(session)]) -> Principal:
    """The caller from an ``Authorization: Bearer`` header (or a student session); 401 without either."""
    header = request.headers.get("authorization", "")
    scheme, _, secret = header.partition(" ")
    token = lookup(db, secret.strip()) if scheme.lower() == "bearer" and secret else None
    if token is not None:
        return Principal(token.role, token=token)
    raise HTTPException(401, "a valid bearer token is required", headers={"WWW-Authenticate": "Bearer"})


def instructor(who: Annotated[Principal, Depends(caller)]) -> Principal:
    """The caller, who must hold an instructor token (403 otherwise)."""
    if who.role != "instructor":
        raise HTTPException(403, "this needs an instructor token")
    return who


ServiceState = Annotated[State, Depends(state)]
DB = Annotated[Session, Depends(session)]
Caller = Annotated[Principal, Depends(caller)]
Instructor = Annotated[Principal, Depends(instructor)]
