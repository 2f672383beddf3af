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


def caller(request: Request, db: Annotated[Session, Depends(session)]) -> Token:
    """The token of an ``Authorization: Bearer`` header; 401 without a valid one."""
    header = request.headers.get("authorization", "")
    scheme, _, secret = header.partition(" ")
    token = lookup(db, secret.strip()) if scheme.lower() == "bearer" and secret else None
    if token is None:
        raise HTTPException(401, "a valid bearer token is required", headers={"WWW-Authenticate": "Bearer"})
    return token


ServiceState = Annotated[State, Depends(state)]
DB = Annotated[Session, Depends(session)]
Caller = Annotated[Token, Depends(caller)]
