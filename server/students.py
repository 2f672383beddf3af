"""The roster and what is stored about each student: import, personal links, export, erasure, retention."""

from __future__ import annotations

import base64
import csv
import datetime as dt
import hashlib
import io
import logging
import secrets
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import delete, select
from sqlalchemy.orm import Session, sessionmaker

from grader import GraderError
from server import sessions
from server.background import BackgroundLoop
from server.lti.models import LtiUser
from server.models import Result, Student, Submission, SubmissionFile, WebhookDelivery, now
from server.schemas import Name, StudentId, checked

log = logging.getLogger(__name__)

ID_HEADERS = {"id", "student", "studentid", "sid", "username", "login", "user", "userid"}
NAME_HEADERS = {"name", "fullname", "studentname", "displayname"}
EMAIL_HEADERS = {"email", "emailaddress", "mail"}
DAY = 24 * 60 * 60  # seconds


class RosterError(GraderError):
    """A roster file that cannot be read; the message names the line."""


@dataclass(frozen=True)
class RosterEntry:
    """One row of a roster file."""

    id: str
    name: str = ""
    email: str = ""


@dataclass(frozen=True)
class Imported:
    """A student after an import; ``key`` is set only when a new link was made (shown once, never stored)."""

    id: str
    name: str
    email: str
    added: bool
    key: str | None


def link_digest(key: str) -> str:
    """The stored form of a link key (keys are 192-bit random, so a plain hash is enough)."""
    return hashlib.sha256(key.encode()).hexdigest()


def new_link(student: Student) -> str:
    """Give the student a new personal link key (ending the sessions the old one opened); the key."""
    key = secrets.token_urlsafe(24)
    student.link_digest = link_digest(key)
    return key


def link_url(origin: str, key: str) -> str:
    """A personal link at the service's public origin (``Settings.origin``: never the request's Host header)."""
    return f"{origin}/s/{key}"


def student_for_key(session: Session, key: str) -> Student | None:
    """The student whose link carries this key, if any."""
    return session.scalars(select(Student).where(Student.link_digest == link_digest(key))).first()


def _column(header: str) -> str | None:
    norm = "".join(c for c in header.strip().lower() if c.isalnum())
    for column, names in (("id", ID_HEADERS), ("name", NAME_HEADERS), ("email", EMAIL_HEADERS)):
        if norm in names:
            return column
    return None


def parse_roster(text: str) -> list[RosterEntry]:
    """The rows of a roster CSV (columns id, name, email; a header row with common names is recognised)."""
    text = text.lstrip("\ufeff")
    try:
        dialect: Any = csv.Sniffer().sniff(text[:4096], delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    rows = [(n, row) for n, row in enumerate(csv.reader(io.StringIO(text), dialect), 1) if any(c.strip() for c in row)]
    if not rows:
        raise RosterError("the roster is empty")
    columns = {"id": 0, "name": 1, "email": 2}
    named = [_column(cell) for cell in rows[0][1]]
    if any(named):
        if "id" not in named:
            raise RosterError(f"line {rows[0][0]}: the header has no student id column (one of id, student, "
                              "student_id, ...)")
        columns = {column: named.index(column) for column in ("id", "name", "email") if column in named}
        rows = rows[1:]
    entries: dict[str, RosterEntry] = {}
    for line, row in rows:
        cell = {c: row[i].strip() if i < len(row) else "" for c, i in columns.items()}
        try:  # the rules of the JSON roster (server/schemas.py)
            entry = RosterEntry(checked(StudentId, cell["id"], "the student id"),
                                checked(Name, cell.get("name", ""), "the name"),
                                checked(Name, cell.get("email", ""), "the e-mail address"))
        except ValueError as exc:
            raise RosterError(f"line {line}: {exc}") from None
        if entry.id in entries:
            raise RosterError(f"line {line}: student {entry.id!r} appears twice")
        entries[entry.id] = entry
    return list(entries.values())


def import_roster(session: Session, entries: Iterable[RosterEntry], regenerate: bool = False) -> list[Imported]:
    """Add new students with links and update the others' names and emails (their links kept unless
    ``regenerate``); commits."""
    done = []
    for entry in entries:
        student = session.get(Student, entry.id)
        added = student is None
        if student is None:
            student = Student(id=entry.id)
            session.add(student)
        student.name = entry.name or student.name or ""
        student.email = entry.email or student.email or ""
        key = new_link(student) if added or regenerate or student.link_digest is None else None
        done.append(Imported(student.id, student.name, student.email, added, key))
    session.commit()
    return done


def ensure_student(session: Session, student_id: str, name: str = "") -> tuple[Student, str | None]:
    """The student, created with a new link when missing; the new link's key, or None if it existed."""
    student = session.get(Student, student_id)
    if student is not None:
        return student, None
    student = Student(id=student_id, name=name)
    key = new_link(student)
    session.add(student)
    session.commit()
    return student, key


def _file(f: SubmissionFile) -> dict[str, str]:
    try:
        return {"name": f.name, "encoding": "utf-8", "content": f.content.decode("utf-8")}
    except UnicodeDecodeError:
        return {"name": f.name, "encoding": "base64", "content": base64.b64encode(f.content).decode()}


def export_student(session: Session, student_id: str) -> dict[str, Any] | None:
    """Everything stored about a student (roster entry, submissions with files, results, webhook
    deliveries) as a JSON-ready document; None when nothing is stored."""
    student = session.get(Student, student_id)
    subs = session.scalars(select(Submission).where(Submission.student == student_id)
                           .order_by(Submission.created_at, Submission.id)).all()
    if student is None and not subs:
        return None
    deliveries = session.scalars(select(WebhookDelivery).where(
        WebhookDelivery.submission_id.in_([s.id for s in subs])).order_by(WebhookDelivery.id)).all()
    by_submission: dict[str, list[dict[str, Any]]] = {}
    for d in deliveries:
        by_submission.setdefault(d.submission_id, []).append({
            "url": d.url, "attempt": d.attempt, "status_code": d.status_code, "error": d.error,
            "delivered": d.delivered, "created_at": d.created_at.isoformat()})
    roster = None if student is None else {"id": student.id, "name": student.name, "email": student.email,
                                           "has_link": student.link_digest is not None,
                                           "created_at": student.created_at.isoformat()}
    return {"student": student_id, "exported_at": now().isoformat(), "roster": roster, "submissions": [{
        "id": s.id, "assignment": s.assignment, "assignment_version": s.assignment_version, "status": s.status,
        "attempts": s.attempts, "created_at": s.created_at.isoformat(), "content_hash": s.content_hash,
        "callback_url": s.callback_url, "files": [_file(f) for f in s.files],
        "results": [{"id": r.id, "status": r.status, "score": r.score, "assignment_version": r.assignment_version,
                     "created_at": r.created_at.isoformat(), "document": r.document} for r in s.results],
        "webhook_deliveries": by_submission.get(s.id, [])} for s in subs]}


def _delete_submissions(session: Session, ids: list[str], artifacts: Path | None) -> None:
    """Delete submissions with their files, results and deliveries (explicitly: SQLite may run without
    foreign keys), then their feedback images."""
    for chunk in (ids[i:i + 500] for i in range(0, len(ids), 500)):
        for table in (WebhookDelivery, Result, SubmissionFile):
            session.execute(delete(table).where(table.submission_id.in_(chunk)))
        session.execute(delete(Submission).where(Submission.id.in_(chunk)))
    session.commit()
    if artifacts is not None:
        for sid in ids:
            shutil.rmtree(artifacts / sid, ignore_errors=True)


def delete_student(session: Session, student_id: str, artifacts: Path | None = None) -> bool:
    """Delete everything stored about a student; False when nothing was stored."""
    ids = list(session.scalars(select(Submission.id).where(Submission.student == student_id)))
    student = session.get(Student, student_id)
    if student is None and not ids:
        return False
    if student is not None:
        session.delete(student)
    sessions.forget_student(session, student_id)
    session.execute(delete(LtiUser).where(LtiUser.student == student_id))  # their grade posts cascade
    _delete_submissions(session, ids, artifacts)
    return True


def apply_retention(sessions: sessionmaker[Session], days: int, artifacts: Path | None = None) -> int:
    """Delete submissions older than ``days`` days (0 keeps everything); how many were deleted."""
    if days <= 0:
        return 0
    cutoff = now() - dt.timedelta(days=days)
    with sessions() as session:
        ids = list(session.scalars(select(Submission.id).where(Submission.created_at < cutoff)))
        _delete_submissions(session, ids, artifacts)
    if ids:
        log.info("retention: deleted %d submissions older than %d days", len(ids), days)
    return len(ids)


class RetentionSweep:
    """Applies the retention setting now and then once a day, on a daemon thread."""

    def __init__(self, sessions: sessionmaker[Session], days: int, artifacts: Path | None = None) -> None:
        self.sessions, self.days, self.artifacts = sessions, days, artifacts
        # A pass that fails (a database hiccup) is logged, and tomorrow's tries again.
        self.loop = BackgroundLoop("shadergrade-retention", self._sweep, DAY)

    def start(self) -> None:
        """Apply the setting once (at start-up, before requests), then daily."""
        self._sweep()
        if self.days > 0:
            self.loop.start()

    def stop(self) -> None:
        """Stop the daily sweep."""
        self.loop.stop(10)

    def _sweep(self) -> None:
        apply_retention(self.sessions, self.days, self.artifacts)
