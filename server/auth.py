"""Bearer tokens: created with a role, stored as SHA-256 digests, revoked by id."""

from __future__ import annotations

import hashlib
import secrets

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.models import Token, now

ROLES = ("instructor", "lms")


def digest(secret: str) -> str:
    """The stored form of a token (tokens are 256-bit random, so a plain hash is enough)."""
    return hashlib.sha256(secret.encode()).hexdigest()


def create_token(session: Session, name: str, role: str) -> tuple[Token, str]:
    """A new token and its secret (shown once, never stored)."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r} (one of {', '.join(ROLES)})")
    secret = "sg_" + secrets.token_urlsafe(32)
    token = Token(name=name, role=role, digest=digest(secret))
    session.add(token)
    session.commit()
    return token, secret


def lookup(session: Session, secret: str) -> Token | None:
    """The live token with this secret, if any."""
    token = session.scalars(select(Token).where(Token.digest == digest(secret))).first()
    return token if token is not None and token.revoked_at is None else None


def revoke(session: Session, token_id: int) -> bool:
    """Revoke a token; False when there is no such live token."""
    token = session.get(Token, token_id)
    if token is None or token.revoked_at is not None:
        return False
    token.revoked_at = now()
    session.commit()
    return True
