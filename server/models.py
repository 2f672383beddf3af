"""The stored records: tokens, browser sessions, submissions with their files, and results (one per grading)."""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import JSON, ForeignKey, Index, LargeBinary, String, UniqueConstraint, text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


def now() -> dt.datetime:
    """The current time in UTC (stored naive, always UTC)."""
    return dt.datetime.now(dt.UTC).replace(tzinfo=None)


class Base(DeclarativeBase):
    """The declarative base of every table."""


class Token(Base):
    """A bearer token; only its SHA-256 is stored.  ``scope`` says which submissions it reads (server/auth.py)."""

    __tablename__ = "tokens"
    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    role: Mapped[str] = mapped_column(String(20))
    digest: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)
    revoked_at: Mapped[dt.datetime | None] = mapped_column(default=None)
    scope: Mapped[str] = mapped_column(String(1000), default="all")


class BrowserSession(Base):
    """A signed-in browser (a student's link or an instructor's token); its cookie names it by a random id
    stored here only as a SHA-256, so ending the row ends the cookie."""

    __tablename__ = "browser_sessions"
    id: Mapped[int] = mapped_column(primary_key=True)
    digest: Mapped[str] = mapped_column(String(64), unique=True)
    kind: Mapped[str] = mapped_column(String(20))  # "student" or "instructor"
    student: Mapped[str | None] = mapped_column(String(200), index=True, default=None)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("tokens.id"), index=True, default=None)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)
    expires_at: Mapped[dt.datetime] = mapped_column()
    ended_at: Mapped[dt.datetime | None] = mapped_column(default=None)


class Submission(Base):
    """An accepted submission: committed before it is queued, graded exactly once per version."""

    __tablename__ = "submissions"
    # ``idempotency_key`` holds the key scoped to its student (server/api/submissions.py), so the first
    # constraint makes it unique per token and student; NULL tokens are distinct, hence the partial index
    # for student sessions.
    __table_args__ = (UniqueConstraint("token_id", "idempotency_key"),
                      Index("uq_submissions_session_key", "idempotency_key", unique=True,
                            sqlite_where=text("token_id IS NULL"), postgresql_where=text("token_id IS NULL")),
                      Index("ix_submissions_status", "status"))
    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    assignment: Mapped[str] = mapped_column(String(100))
    assignment_version: Mapped[str] = mapped_column(String(100))
    student: Mapped[str] = mapped_column(String(200), index=True)
    content_hash: Mapped[str] = mapped_column(String(64))
    status: Mapped[str] = mapped_column(String(30), default="queued")
    attempts: Mapped[int] = mapped_column(default=0)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("tokens.id"), default=None)
    idempotency_key: Mapped[str | None] = mapped_column(String(200), default=None)  # SHA-256 of student and key
    request_digest: Mapped[str | None] = mapped_column(String(64), default=None)  # what the key was sent with
    callback_url: Mapped[str | None] = mapped_column(String(2000), default=None)
    files: Mapped[list[SubmissionFile]] = relationship(back_populates="submission", order_by="SubmissionFile.id",
                                                      cascade="all, delete-orphan")
    results: Mapped[list[Result]] = relationship(back_populates="submission", order_by="Result.id",
                                                 cascade="all, delete-orphan")


class SubmissionFile(Base):
    """One uploaded file, stored as sent."""

    __tablename__ = "submission_files"
    id: Mapped[int] = mapped_column(primary_key=True)
    submission_id: Mapped[str] = mapped_column(ForeignKey("submissions.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(500))
    content: Mapped[bytes] = mapped_column(LargeBinary)
    submission: Mapped[Submission] = relationship(back_populates="files")


class Result(Base):
    """The result document of one grading (a regrade adds another and keeps the old one)."""

    __tablename__ = "results"
    id: Mapped[int] = mapped_column(primary_key=True)
    submission_id: Mapped[str] = mapped_column(ForeignKey("submissions.id", ondelete="CASCADE"), index=True)
    assignment_version: Mapped[str] = mapped_column(String(100))
    status: Mapped[str] = mapped_column(String(30))
    score: Mapped[float] = mapped_column()
    document: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)
    submission: Mapped[Submission] = relationship(back_populates="results")


class Student(Base):
    """A student of the roster; their personal access link carries a key stored only as a digest."""

    __tablename__ = "students"
    id: Mapped[str] = mapped_column(String(200), primary_key=True)
    name: Mapped[str] = mapped_column(String(300), default="")
    email: Mapped[str] = mapped_column(String(300), default="")
    link_digest: Mapped[str | None] = mapped_column(String(64), unique=True, default=None)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)


class AssignmentSettings(Base):
    """Per-assignment rules: due date, late policy (none, penalty per day, refuse), attempt limit."""

    __tablename__ = "assignment_settings"
    assignment: Mapped[str] = mapped_column(String(100), primary_key=True)
    due_at: Mapped[dt.datetime | None] = mapped_column(default=None)
    late_policy: Mapped[str] = mapped_column(String(20), default="none")
    penalty_per_day: Mapped[float] = mapped_column(default=0.0)
    attempt_limit: Mapped[int | None] = mapped_column(default=None)
    lti_score: Mapped[str] = mapped_column(String(20), default="latest")  # sent to an LMS: "latest" or "best"


class WebhookDelivery(Base):
    """One attempt to deliver a result to a submission's callback URL."""

    __tablename__ = "webhook_deliveries"
    id: Mapped[int] = mapped_column(primary_key=True)
    submission_id: Mapped[str] = mapped_column(ForeignKey("submissions.id", ondelete="CASCADE"), index=True)
    url: Mapped[str] = mapped_column(String(2000))
    attempt: Mapped[int] = mapped_column(default=1)
    status_code: Mapped[int | None] = mapped_column(default=None)
    response_excerpt: Mapped[str | None] = mapped_column(String(300), default=None)  # the answer's body, its start
    error: Mapped[str | None] = mapped_column(String(2000), default=None)
    delivered: Mapped[bool] = mapped_column(default=False)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)
    next_attempt_at: Mapped[dt.datetime | None] = mapped_column(default=None)
