"""Browser sessions: a cookie naming the student (or the instructor token) and its issue time, signed
with HMAC-SHA256.

A student's cookie also carries a tag of the student's link digest, so regenerating (or deleting) a
student's link ends the sessions it opened; an instructor's carries a tag of the token's digest, and a
revoked token ends its sessions because the token is looked up on every request.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import json
import time
from dataclasses import dataclass

COOKIE = "shadergrade_session"
MAX_AGE = 14 * 24 * 60 * 60  # 14 days * 24 hours * 60 minutes * 60 seconds
INSTRUCTOR_COOKIE = "shadergrade_instructor"
INSTRUCTOR_MAX_AGE = 12 * 60 * 60  # 12 hours * 60 minutes * 60 seconds: a working day at the desk


@dataclass(frozen=True)
class SessionClaims:
    """What a valid session cookie says."""

    student: str
    link_tag: str
    issued_at: int


def link_tag(link_digest: str | None) -> str:
    """The part of a link digest a cookie carries (enough to tell links apart, useless to open one)."""
    return (link_digest or "")[:16]


def _mac(secret: str, payload: bytes, domain: bytes = b"shadergrade-session") -> str:
    digest = hmac.new(secret.encode(), domain + b"\0" + payload, hashlib.sha256).digest()
    return base64.urlsafe_b64encode(digest).decode().rstrip("=")


def sign(secret: str, student: str, link_digest: str | None, now: float | None = None) -> str:
    """A cookie value for this student's session, issued now."""
    claims = {"s": student, "l": link_tag(link_digest), "t": int(time.time() if now is None else now)}
    payload = base64.urlsafe_b64encode(json.dumps(claims, separators=(",", ":")).encode())
    return f"{payload.decode().rstrip('=')}.{_mac(secret, payload.rstrip(b'='))}"


def verify(secret: str, value: str, max_age: int = MAX_AGE, now: float | None = None) -> SessionClaims | None:
    """The claims of a genuine, unexpired cookie value; None for anything else."""
    payload, _, mac = value.partition(".")
    if not payload or not hmac.compare_digest(mac, _mac(secret, payload.encode())):
        return None
    try:
        claims = json.loads(base64.urlsafe_b64decode(payload + "=" * (-len(payload) % 4)))
        student, tag, issued = claims["s"], claims["l"], claims["t"]
    except (ValueError, KeyError, TypeError):
        return None
    if not isinstance(student, str) or not isinstance(tag, str) or not isinstance(issued, int):
        return None
    age = (time.time() if now is None else now) - issued
    if age > max_age or age < -60:  # a minute of clock skew between workers
        return None
    return SessionClaims(student, tag, issued)


@dataclass(frozen=True)
class InstructorClaims:
    """What a valid instructor cookie says."""

    token_id: int
    token_tag: str
    issued_at: int


_INSTRUCTOR = b"shadergrade-instructor"


def sign_instructor(secret: str, token_id: int, token_digest: str, now: float | None = None) -> str:
    """A cookie value for an instructor's browser session opened with this token."""
    claims = {"k": token_id, "d": link_tag(token_digest), "t": int(time.time() if now is None else now)}
    payload = base64.urlsafe_b64encode(json.dumps(claims, separators=(",", ":")).encode()).rstrip(b"=")
    return f"{payload.decode()}.{_mac(secret, payload, _INSTRUCTOR)}"


def verify_instructor(secret: str, value: str, now: float | None = None) -> InstructorClaims | None:
    """The claims of a genuine, unexpired instructor cookie value; None for anything else."""
    payload, _, mac = value.partition(".")
    if not payload or not hmac.compare_digest(mac, _mac(secret, payload.encode(), _INSTRUCTOR)):
        return None
    try:
        claims = json.loads(base64.urlsafe_b64decode(payload + "=" * (-len(payload) % 4)))
        token_id, tag, issued = claims["k"], claims["d"], claims["t"]
    except (ValueError, KeyError, TypeError):
        return None
    if not isinstance(token_id, int) or not isinstance(tag, str) or not isinstance(issued, int):
        return None
    age = (time.time() if now is None else now) - issued
    if age > INSTRUCTOR_MAX_AGE or age < -60:
        return None
    return InstructorClaims(token_id, tag, issued)
