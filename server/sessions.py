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


_STUDENT = b"shadergrade-session"
_INSTRUCTOR = b"shadergrade-instructor"
_SKEW = 60  # seconds of clock skew between workers


def _mac(secret: str, payload: bytes, domain: bytes) -> str:
    digest = hmac.new(secret.encode(), domain + b"\0" + payload, hashlib.sha256).digest()
    return base64.urlsafe_b64encode(digest).decode().rstrip("=")


def _seal(secret: str, domain: bytes, claims: dict[str, object], now: float | None) -> str:
    """``claims`` plus the issue time, as ``payload.mac`` (both unpadded URL-safe base64)."""
    issued = {**claims, "t": int(time.time() if now is None else now)}
    payload = base64.urlsafe_b64encode(json.dumps(issued, separators=(",", ":")).encode()).rstrip(b"=")
    return f"{payload.decode()}.{_mac(secret, payload, domain)}"


def _unseal(secret: str, domain: bytes, value: str, max_age: int, now: float | None) -> dict[str, object] | None:
    """The claims of a genuine value of this domain issued less than ``max_age`` seconds ago, else None."""
    payload, _, mac = value.partition(".")
    if not payload or not hmac.compare_digest(mac, _mac(secret, payload.encode(), domain)):
        return None
    try:
        claims = json.loads(base64.urlsafe_b64decode(payload + "=" * (-len(payload) % 4)))
    except ValueError:
        return None
    issued = claims.get("t") if isinstance(claims, dict) else None
    if not isinstance(issued, int):
        return None
    age = (time.time() if now is None else now) - issued
    return claims if -_SKEW <= age <= max_age else None


def sign(secret: str, student: str, link_digest: str | None, now: float | None = None) -> str:
    """A cookie value for this student's session, issued now."""
    return _seal(secret, _STUDENT, {"s": student, "l": link_tag(link_digest)}, now)


def verify(secret: str, value: str, max_age: int = MAX_AGE, now: float | None = None) -> SessionClaims | None:
    """The claims of a genuine, unexpired cookie value; None for anything else."""
    claims = _unseal(secret, _STUDENT, value, max_age, now)
    if claims is None:
        return None
    student, tag, issued = claims.get("s"), claims.get("l"), claims["t"]
    if not isinstance(student, str) or not isinstance(tag, str) or not isinstance(issued, int):
        return None
    return SessionClaims(student, tag, issued)


@dataclass(frozen=True)
class InstructorClaims:
    """What a valid instructor cookie says."""

    token_id: int
    token_tag: str
    issued_at: int


def sign_instructor(secret: str, token_id: int, token_digest: str, now: float | None = None) -> str:
    """A cookie value for an instructor's browser session opened with this token."""
    return _seal(secret, _INSTRUCTOR, {"k": token_id, "d": link_tag(token_digest)}, now)


def verify_instructor(secret: str, value: str, now: float | None = None) -> InstructorClaims | None:
    """The claims of a genuine, unexpired instructor cookie value; None for anything else."""
    claims = _unseal(secret, _INSTRUCTOR, value, INSTRUCTOR_MAX_AGE, now)
    if claims is None:
        return None
    token_id, tag, issued = claims.get("k"), claims.get("d"), claims["t"]
    if not isinstance(token_id, int) or not isinstance(tag, str) or not isinstance(issued, int):
        return None
    return InstructorClaims(token_id, tag, issued)
