"""Browser sessions: a cookie naming a stored session (by a random id), the student (or the instructor
token) and its issue time, signed with HMAC-SHA256; and the CSRF tokens bound to such a cookie.

Every request looks the session up (``browser_sessions``), so signing out, revoking the token that opened
it, or deleting the student ends it on the server whatever a captured cookie says.  A student's cookie
also carries a tag of the student's link digest, so regenerating a student's link ends the sessions it
opened; an instructor's carries a tag of the token's digest.
"""

from __future__ import annotations

import base64
import datetime as dt
import hashlib
import hmac
import json
import secrets
import time
from dataclasses import dataclass

from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session

from server.models import BrowserSession, Student, Token, now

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
    session_id: str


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


def sign(secret: str, student: str, link_digest: str | None, session_id: str, now: float | None = None) -> str:
    """A cookie value for this student's session, issued now."""
    return _seal(secret, _STUDENT, {"s": student, "l": link_tag(link_digest), "i": session_id}, now)


def verify(secret: str, value: str, max_age: int = MAX_AGE, now: float | None = None) -> SessionClaims | None:
    """The claims of a genuine, unexpired cookie value; None for anything else."""
    claims = _unseal(secret, _STUDENT, value, max_age, now)
    if claims is None:
        return None
    student, tag, issued, sid = claims.get("s"), claims.get("l"), claims["t"], claims.get("i")
    if not isinstance(student, str) or not isinstance(tag, str) or not isinstance(issued, int) \
            or not isinstance(sid, str):
        return None
    return SessionClaims(student, tag, issued, sid)


@dataclass(frozen=True)
class InstructorClaims:
    """What a valid instructor cookie says."""

    token_id: int
    token_tag: str
    issued_at: int
    session_id: str


def sign_instructor(secret: str, token_id: int, token_digest: str, session_id: str, now: float | None = None
                    ) -> str:
    """A cookie value for an instructor's browser session opened with this token."""
    return _seal(secret, _INSTRUCTOR, {"k": token_id, "d": link_tag(token_digest), "i": session_id}, now)


def verify_instructor(secret: str, value: str, now: float | None = None) -> InstructorClaims | None:
    """The claims of a genuine, unexpired instructor cookie value; None for anything else."""
    claims = _unseal(secret, _INSTRUCTOR, value, INSTRUCTOR_MAX_AGE, now)
    if claims is None:
        return None
    token_id, tag, issued, sid = claims.get("k"), claims.get("d"), claims["t"], claims.get("i")
    if not isinstance(token_id, int) or not isinstance(tag, str) or not isinstance(issued, int) \
            or not isinstance(sid, str):
        return None
    return InstructorClaims(token_id, tag, issued, sid)


# --- the stored sessions ------------------------------------------------------------------------------

def _digest(session_id: str) -> str:
    return hashlib.sha256(session_id.encode()).hexdigest()


def _open(db: Session, kind: str, max_age: int, student: str | None = None, token_id: int | None = None) -> str:
    """Store a new session (and drop expired ones); its random id, which only the cookie holds."""
    session_id = secrets.token_urlsafe(24)
    db.execute(delete(BrowserSession).where(BrowserSession.expires_at < now()))
    db.add(BrowserSession(digest=_digest(session_id), kind=kind, student=student, token_id=token_id,
                          expires_at=now() + dt.timedelta(seconds=max_age + _SKEW)))
    db.commit()
    return session_id


def _live(db: Session, session_id: str, kind: str) -> BrowserSession | None:
    row = db.scalars(select(BrowserSession).where(BrowserSession.digest == _digest(session_id))).first()
    if row is None or row.kind != kind or row.ended_at is not None or row.expires_at <= now():
        return None
    return row


def open_student(db: Session, secret: str, student: str, link_digest: str | None) -> str:
    """Open a stored session for this student; the cookie value."""
    return sign(secret, student, link_digest, _open(db, "student", MAX_AGE, student=student))


def open_instructor(db: Session, secret: str, token: Token) -> str:
    """Open a stored session with this instructor token; the cookie value."""
    return sign_instructor(secret, token.id, token.digest, _open(db, "instructor", INSTRUCTOR_MAX_AGE,
                                                                  token_id=token.id))


def student_of(db: Session, secret: str, value: str) -> str | None:
    """The student of a cookie whose stored session is live and whose link is still the student's; else None."""
    claims = verify(secret, value)
    row = _live(db, claims.session_id, "student") if claims is not None else None
    student = db.get(Student, claims.student) if row is not None and claims is not None else None
    if student is None or claims is None or row is None or row.student != student.id \
            or student.link_digest is None or link_tag(student.link_digest) != claims.link_tag:
        return None
    return student.id


def instructor_of(db: Session, secret: str, value: str) -> Token | None:
    """The live instructor token behind an instructor cookie whose stored session is live; None otherwise."""
    claims = verify_instructor(secret, value)
    row = _live(db, claims.session_id, "instructor") if claims is not None else None
    token = db.get(Token, claims.token_id) if row is not None and claims is not None else None
    if token is None or claims is None or row is None or row.token_id != token.id or token.revoked_at is not None \
            or token.role != "instructor" or link_tag(token.digest) != claims.token_tag:
        return None
    return token


def end(db: Session, secret: str, value: str) -> None:
    """End the stored session a cookie names (signing out); nothing for a value that names none."""
    claims = verify(secret, value) or verify_instructor(secret, value)
    if claims is not None:
        db.execute(update(BrowserSession).where(BrowserSession.digest == _digest(claims.session_id),
                                                BrowserSession.ended_at.is_(None)).values(ended_at=now()))
        db.commit()


def end_token_sessions(db: Session, token_id: int) -> None:
    """End every session opened with this token (the caller commits)."""
    db.execute(update(BrowserSession).where(BrowserSession.token_id == token_id,
                                            BrowserSession.ended_at.is_(None)).values(ended_at=now()))


def forget_student(db: Session, student: str) -> None:
    """Delete the student's stored sessions (erasure; the caller commits)."""
    db.execute(delete(BrowserSession).where(BrowserSession.student == student))


# --- CSRF ---------------------------------------------------------------------------------------------

CSRF_HEADER = "X-CSRF-Token"


def csrf_token(secret: str, cookie: str, purpose: str) -> str:
    """The CSRF token of the browser session holding ``cookie`` (form field ``csrf`` or the header)."""
    return hmac.new(secret.encode(), f"shadergrade-csrf-{purpose}\0{cookie}".encode(), hashlib.sha256).hexdigest()


def csrf_matches(sent: object, expected: str) -> bool:
    """Whether a sent CSRF token is this session's."""
    return isinstance(sent, str) and hmac.compare_digest(sent, expected)
