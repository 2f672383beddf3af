"""Bearer tokens: created with a role and a scope, stored as SHA-256 digests, revoked by id.

A token's scope says which submissions it reads (and may submit): ``all``; ``own``, those it submitted
(the default of an lms token); or ``assignments:ID[,ID...]``, every submission of the named assignments.
Instructor tokens are always ``all``.
"""

from __future__ import annotations

import hashlib
import re
import secrets
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from server import sessions
from server.models import Token, now
from server.roles import ROLES, SCOPE_HELP

__all__ = ["ROLES", "SCOPE_HELP", "Scope", "create_token", "digest", "lookup", "parse_scope", "revoke", "scope_of"]
_ASSIGNMENT = re.compile(r"[A-Za-z0-9_.-]{1,100}")


@dataclass(frozen=True)
class Scope:
    """What a token reads: ``kind`` is all, own or assignments (then ``assignments`` names them)."""

    kind: str
    assignments: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"assignments:{','.join(self.assignments)}" if self.kind == "assignments" else self.kind


def parse_scope(text: str) -> Scope:
    """A scope from its written form; ValueError with the accepted forms for anything else."""
    kind, _, names = text.strip().partition(":")
    if kind in ("all", "own") and not names:
        return Scope(kind)
    listed = tuple(dict.fromkeys(n.strip() for n in names.split(",") if n.strip()))
    if kind == "assignments" and listed and all(_ASSIGNMENT.fullmatch(n) for n in listed) and len(text) <= 1000:
        return Scope("assignments", listed)
    raise ValueError(f"the scope {text!r} is not one of {SCOPE_HELP}")


def scope_of(token: Token) -> Scope:
    """The token's scope (instructor tokens see everything whatever is stored)."""
    return Scope("all") if token.role == "instructor" else parse_scope(token.scope)


def digest(secret: str) -> str:
    """The stored form of a token (tokens are 256-bit random, so a plain hash is enough)."""
    return hashlib.sha256(secret.encode()).hexdigest()


def create_token(session: Session, name: str, role: str, scope: str | None = None) -> tuple[Token, str]:
    """A new token and its secret (shown once, never stored); an lms token reads only its own by default."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r} (one of {', '.join(ROLES)})")
    chosen = parse_scope(scope or ("all" if role == "instructor" else "own"))
    if role == "instructor" and chosen.kind != "all":
        raise ValueError("instructor tokens read everything: a scope is for lms tokens")
    secret = "sg_" + secrets.token_urlsafe(32)
    token = Token(name=name, role=role, digest=digest(secret), scope=str(chosen))
    session.add(token)
    session.commit()
    return token, secret


def lookup(session: Session, secret: str) -> Token | None:
    """The live token with this secret, if any."""
    token = session.scalars(select(Token).where(Token.digest == digest(secret))).first()
    return token if token is not None and token.revoked_at is None else None


def revoke(session: Session, token_id: int) -> bool:
    """Revoke a token and end the browser sessions opened with it; False when there is no such live token."""
    token = session.get(Token, token_id)
    if token is None or token.revoked_at is not None:
        return False
    token.revoked_at = now()
    sessions.end_token_sessions(session, token_id)
    session.commit()
    return True
