"""The grading queue: submissions stored in the database are handed to a grading pool, and results
stored back.  Nothing lives only in memory: on start-up, submissions left queued or running are queued
again, and one that has already been started twice without an answer ends as ``crashed``.

``Results`` is the part every front end shares (this module's in-process ``Dispatcher`` and the Celery
workers of ``server/queue.py``): the compare-and-set claim and the storing transaction with its hooks."""

from __future__ import annotations

import datetime as dt
import logging
import shutil
import threading
import time
from collections.abc import Callable, Collection
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from sqlalchemy import and_, func, or_, select, update
from sqlalchemy.orm import Session, aliased, sessionmaker

from grader.assignment import Assignment
from grader.errors import AssignmentMismatch
from grader.grade import ungraded_result
from grader.pool import GradingPool
from grader.results import Message
from server.models import Result, Submission

log = logging.getLogger(__name__)

MAX_ATTEMPTS = 2  # starts without an answer (service restarts mid-grading) before a submission is crashed
STUDENT_LOCKS = 0x5347  # the seed of the advisory-lock keys of the claim, one key per student
CRASHED_TEXT = "grading was interrupted twice while running this submission; it was not graded"

# Called with (session, submission, document, seconds since grading started or None) in the transaction
# that stores a result, just before its commit (webhooks schedule their delivery there, metrics observe).
ResultHook = Callable[[Session, Submission, dict[str, Any], float | None], None]


class GradingQueue(Protocol):
    """What the routers use of the grading queue, local or Celery."""

    thread: threading.Thread  # alive while the queue works (health check)

    def notify(self) -> None:
        """A submission was queued (committed)."""

    def queue_depth(self) -> int:
        """Submissions waiting for a worker."""


@dataclass(frozen=True)
class Claim:
    """A submission this grader has marked running: what to grade, and which start it is."""

    submission_id: str
    assignment: str
    version: str  # the assignment version it is graded with (a worker holding another refuses it)
    attempt: int  # the submission's attempts counter after this claim
    files: list[tuple[str, bytes]]

    @property
    def exhausted(self) -> bool:
        """Started too often without an answer: it ends as crashed instead of being graded again."""
        return self.attempt > MAX_ATTEMPTS


def queue_depth(sessions: sessionmaker[Session]) -> int:
    """Submissions waiting for a worker."""
    with sessions() as session:
        count = session.scalar(select(func.count()).select_from(Submission).where(Submission.status == "queued"))
        return count or 0


# The fair rule.  A student has at most one submission in flight (running), and students take turns: the
# next to run is the oldest queued submission of the student, among those with nothing running, who was
# served least recently (their newest result is the oldest; never served comes first), oldest first on a
# tie.  Everything is read from the database, so it holds across restarts and for every dispatcher.


def _busy(student: Any) -> Any:
    """SQL: the student has a submission running."""
    running = aliased(Submission)
    return select(running.id).where(running.student == student, running.status == "running").exists()


def _last_served(student: Any) -> Any:
    """SQL: when the student's newest result was stored (NULL when never)."""
    theirs = aliased(Submission)
    return (select(func.max(Result.created_at)).join(theirs, theirs.id == Result.submission_id)
            .where(theirs.student == student).scalar_subquery())


def runnable(session: Session, limit: int | None = None, only: Collection[str] | None = None) -> list[str]:
    """The queued submissions that may run now under the fair rule, the next first: each idle student's
    oldest queued one, students served least recently first; with ``only``, of those assignments alone
    (one whose folder is gone waits, queued, until it is back)."""
    head = aliased(Submission)
    earlier = aliased(Submission)
    older = select(earlier.id).where(
        earlier.student == head.student, earlier.status == "queued",
        or_(earlier.created_at < head.created_at, and_(earlier.created_at == head.created_at, earlier.id < head.id)))
    served = _last_served(head.student)
    query = (select(head.id).where(head.status == "queued", ~_busy(head.student), ~older.exists())
             .order_by(served.is_not(None), served, head.created_at, head.id))
    if only is not None:
        query = query.where(head.assignment.in_(list(only)))
    return list(session.scalars(query.limit(limit) if limit is not None else query))


def take(session: Session, submission_id: str) -> bool:
    """Mark the submission running in the session's transaction (not committed) if it is queued and its
    student has nothing running; whether it was.  On PostgreSQL the student's advisory lock, held until the
    transaction ends, serialises the check with every other claim for that student (two dispatchers, or
    two web processes, would otherwise each see nothing running and start two); SQLite has one writer."""
    student = session.scalar(select(Submission.student).where(Submission.id == submission_id))
    if student is None:
        return False
    if session.get_bind().dialect.name == "postgresql":
        session.execute(select(func.pg_advisory_xact_lock(func.hashtextextended(student, STUDENT_LOCKS))))
    claimed = session.execute(update(Submission).where(Submission.id == submission_id,
                                                       Submission.status == "queued", ~_busy(student))
                              .values(status="running", attempts=Submission.attempts + 1))
    return getattr(claimed, "rowcount", 1) != 0


@dataclass(frozen=True)
class _Turn:
    """A student with queued work, as the fair rule orders them within each round."""

    busy: bool  # a submission is running: their next one waits for it, so they come last
    never_served: bool
    last_served: dt.datetime
    first_queued: dt.datetime
    student: str

    def key(self) -> tuple[bool, bool, dt.datetime, dt.datetime, str]:
        """Earlier in each round sorts first."""
        return self.busy, not self.never_served, self.last_served, self.first_queued, self.student


def queue_position(session: Session, sub: Submission) -> int | None:
    """The queued submission's place in line under the fair rule (1: it runs next), counting only the
    submissions that will run before it: its student's earlier ones, and in each round before its own one
    submission of every other student with work left (None when it is not queued)."""
    if sub.status != "queued":
        return None
    queued = session.execute(select(Submission.student, func.count(), func.min(Submission.created_at))
                             .where(Submission.status == "queued").group_by(Submission.student)).all()
    students = [student for student, _, _ in queued]
    busy = set(session.scalars(select(Submission.student).where(Submission.status == "running",
                                                                Submission.student.in_(students))))
    served = dict(session.execute(select(Submission.student, func.max(Result.created_at))
                                  .join(Result, Result.submission_id == Submission.id)
                                  .where(Submission.student.in_(students)).group_by(Submission.student)).all())
    turns = {student: _Turn(student in busy, student not in served, served.get(student) or dt.datetime.min,
                            first, student).key() for student, _, first in queued}
    mine = sub.student
    if mine not in turns:  # claimed since ``sub`` was read: it waits no more
        return None
    ahead_of_mine = session.scalar(select(func.count()).select_from(Submission).where(
        Submission.student == mine, Submission.status == "queued",
        or_(Submission.created_at < sub.created_at,
            and_(Submission.created_at == sub.created_at, Submission.id < sub.id)))) or 0
    others = sum(min(count, ahead_of_mine + (turns[student] < turns[mine]))
                 for student, count, _ in queued if student != mine)
    return 1 + ahead_of_mine + others


class Results:
    """Claims submissions and stores their results (with the result hooks) for any grading front end."""

    def __init__(self, sessions: sessionmaker[Session], assignments: dict[str, Assignment],
                 artifacts: Path | None = None) -> None:
        self.sessions = sessions
        self.assignments = assignments
        self.artifacts = artifacts  # feedback images go to <artifacts>/<submission>/<result id>/
        self.hooks: list[ResultHook] = []

    def claim(self, submission_id: str) -> Claim | None:
        """Mark the submission running if it is still queued and its student has nothing running; None when
        not (another grader took it, it was answered already, deleted, or the student's other submission
        runs), so a duplicate request is harmless and a student never has two in flight."""
        with self.sessions() as session:
            taken = take(session, submission_id)
            session.commit()
            if not taken:
                return None
            sub = session.get(Submission, submission_id)
            if sub is None:
                return None
            return Claim(sub.id, sub.assignment, sub.assignment_version, sub.attempts,
                         [(f.name, f.content) for f in sub.files])

    def images(self, claim: Claim) -> Path | None:
        """An empty directory for the claim's feedback images (named by its result once stored), or None."""
        if self.artifacts is None:
            return None
        images = self.artifacts / claim.submission_id / f"pending-{claim.attempt}"
        shutil.rmtree(images, ignore_errors=True)
        return images

    def crashed(self, claim: Claim, renderer: str) -> dict[str, Any]:
        """The ``crashed`` document of a submission started too often without an answer."""
        assignment = self.assignments[claim.assignment]
        return ungraded_result(assignment, "crashed", Message("error", CRASHED_TEXT), renderer).to_json()

    def store(self, claim: Claim, document: dict[str, Any], images: Path | None = None,
              seconds: float | None = None) -> bool:
        """Store the claim's result and run the hooks in the same transaction; False when the claim is no
        longer this grader's (answered, deleted, or requeued and claimed again), so nothing is stored twice."""
        with self.sessions() as session:
            sub = session.get(Submission, claim.submission_id)
            if sub is None or sub.status != "running" or sub.attempts != claim.attempt:
                return False
            result = Result(submission_id=sub.id, assignment_version=document["assignment"]["version"],
                            status=document["status"], score=float(document["score"]), document=document)
            session.add(result)
            session.flush()
            if images is not None and images.is_dir():
                images.rename(images.parent / str(result.id))
            sub.status = document["status"]
            self._run_hooks(session, sub, document, seconds)
            session.commit()
            return True

    def requeue(self, claim: Claim, version: str | None = None) -> None:
        """Queue the claimed submission again (while it is still this claim's); with ``version``, to be graded
        with that version, and this start not counted (the worker refused it before grading)."""
        changes: dict[str, Any] = {"status": "queued"}
        if version is not None:
            changes.update(assignment_version=version, attempts=Submission.attempts - 1)
        with self.sessions() as session:
            session.execute(update(Submission).where(Submission.id == claim.submission_id,
                                                     Submission.status == "running",
                                                     Submission.attempts == claim.attempt).values(**changes))
            session.commit()

    def _run_hooks(self, session: Session, sub: Submission, document: dict[str, Any], seconds: float | None) -> None:
        for hook in self.hooks:
            try:
                hook(session, sub, document, seconds)
            except Exception:  # a hook must never cost the result
                log.exception("result hook %r failed for submission %s", hook, sub.id)


class Dispatcher:
    """Feeds queued submissions to an in-process pool, at most one per worker at a time, and stores results."""

    def __init__(self, results: Results, pool: GradingPool, concurrency: int) -> None:
        self.results = results
        self.pool = pool
        self.slots = threading.Semaphore(concurrency)
        self.wake = threading.Event()
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._loop, name="shadergrade-dispatcher", daemon=True)

    def start(self) -> None:
        """Requeue what a previous run left unfinished, then start feeding the pool."""
        with self.results.sessions() as session:
            session.execute(update(Submission).where(Submission.status == "running").values(status="queued"))
            session.commit()
        self.thread.start()
        self.wake.set()

    def stop(self) -> None:
        """Stop taking new submissions (those running finish or are requeued at the next start)."""
        self.stopping.set()
        self.wake.set()
        self.thread.join(10)

    def notify(self) -> None:
        """A submission was queued."""
        self.wake.set()

    def queue_depth(self) -> int:
        """Submissions waiting for a worker."""
        return queue_depth(self.results.sessions)

    def _loop(self) -> None:
        while not self.stopping.is_set():
            self.wake.wait(1.0)
            self.wake.clear()
            while not self.stopping.is_set() and self.slots.acquire(timeout=0.5):
                if not self._feed_one():
                    self.slots.release()
                    break

    def _feed_one(self) -> bool:
        """Claim the next submission under the fair rule and hand it to the pool, which holds the acquired
        slot until its result is stored; False when nothing may run now."""
        with self.results.sessions() as session:
            following = runnable(session, limit=1, only=self.results.assignments)
        if not following:
            return False
        claim = self.results.claim(following[0])
        if claim is None or claim.exhausted:  # another dispatcher took it, or it ends crashed: no pool job
            if claim is not None:
                self.results.store(claim, self.results.crashed(claim, self.pool.renderer_info))
            self.slots.release()
            return True
        images = self.results.images(claim)
        started = time.monotonic()
        future = self.pool.submit(claim.files, images, claim.assignment, claim.version)
        future.add_done_callback(lambda f: self._finished(claim, f, images, started))
        return True

    def _finished(self, claim: Claim, future: Future[dict[str, Any]], images: Path | None, started: float) -> None:
        try:
            document = future.result()
        except AssignmentMismatch as exc:  # the assignment was updated while it waited: graded with the new one
            current = self.results.assignments.get(claim.assignment)
            log.warning("submission %s: %s; queued again for version %s", claim.submission_id, exc,
                        current.version if current else "none (the assignment is gone)")
            self.results.requeue(claim, current.version if current else None)
            self.slots.release()
            self.wake.set()
            return
        except Exception:  # the grader's fault (or a pool shutting down): queued again, ``crashed`` when repeated
            log.exception("grading submission %s failed", claim.submission_id)
            self.results.requeue(claim)  # left running, it would hold its student's turn until a restart
            self.slots.release()
            self.wake.set()
            return
        try:
            self.results.store(claim, document, images, time.monotonic() - started)
        finally:
            self.slots.release()
            self.wake.set()
