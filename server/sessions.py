"""Student browser sessions: a cookie naming the student and its issue time, signed with HMAC-SHA256.

The cookie also carries a tag of the student's link digest, so regenerating (or deleting) a student's
link ends the sessions it opened.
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


@dataclass(frozen=True)
class SessionClaims:
    """What a valid session cookie says."""

    student: str
    link_tag: str
    issued_at: int


def link_tag(link_digest: str | None) -> str:
    """The part of a link digest a cookie carries (enough to tell links apart, useless to open one)."""
    return (link_digest or "")[:16]


def _mac(secret: str, payload: bytes) -> str:
    digest = hmac.new(secret.encode(), b"shadergrade-session\0" + payload, hashlib.sha256).digest()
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
