"""The grading queue: submissions stored in the database are handed to a grading pool, and results
stored back.  Nothing lives only in memory: on start-up, submissions left queued or running are queued
again, and one that has already been started twice without an answer ends as ``crashed``.

``Results`` is the part every front end shares (this module's in-process ``Dispatcher`` and the Celery
workers of ``server/queue.py``): the compare-and-set claim and the storing transaction with its hooks."""

from __future__ import annotations

import logging
import shutil
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from sqlalchemy import func, select, update
from sqlalchemy.orm import Session, sessionmaker

from grader.assignment import Assignment
from grader.grade import ungraded_result
from grader.pool import GradingPool
from grader.results import Message
from server.models import Result, Submission

log = logging.getLogger(__name__)

MAX_ATTEMPTS = 2  # starts without an answer (service restarts mid-grading) before a submission is crashed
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


class Results:
    """Claims submissions and stores their results (with the result hooks) for any grading front end."""

    def __init__(self, sessions: sessionmaker[Session], assignments: dict[str, Assignment],
                 artifacts: Path | None = None) -> None:
        self.sessions = sessions
        self.assignments = assignments
        self.artifacts = artifacts  # feedback images go to <artifacts>/<submission>/<result id>/
        self.hooks: list[ResultHook] = []

    def claim(self, submission_id: str) -> Claim | None:
        """Mark the submission running if it is still queued; None when it is not (another grader took it,
        it was answered already, or deleted), so a duplicate request is harmless."""
        with self.sessions() as session:
            claimed = session.execute(update(Submission).where(Submission.id == submission_id,
                                                               Submission.status == "queued")
                                      .values(status="running", attempts=Submission.attempts + 1))
            session.commit()
            if getattr(claimed, "rowcount", 1) == 0:
                return None
            sub = session.get(Submission, submission_id)
            if sub is None:
                return None
            return Claim(sub.id, sub.assignment, sub.attempts, [(f.name, f.content) for f in sub.files])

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
        """Claim the oldest queued submission and hand it to the pool, which holds the acquired slot until
        its result is stored; False when nothing is queued."""
        with self.results.sessions() as session:
            oldest = session.scalars(select(Submission.id).where(Submission.status == "queued")
                                     .order_by(Submission.created_at, Submission.id).limit(1)).first()
        if oldest is None:
            return False
        claim = self.results.claim(oldest)
        if claim is None or claim.exhausted:  # another dispatcher took it, or it ends crashed: no pool job
            if claim is not None:
                self.results.store(claim, self.results.crashed(claim, self.pool.renderer_info))
            self.slots.release()
            return True
        images = self.results.images(claim)
        started = time.monotonic()
        future = self.pool.submit(claim.files, images)
        future.add_done_callback(lambda f: self._finished(claim, f, images, started))
        return True

    def _finished(self, claim: Claim, future: Future[dict[str, Any]], images: Path | None, started: float) -> None:
        try:
            document = future.result()
        except Exception:  # the grader's fault (or a pool shutting down): requeue at the next start
            log.exception("grading submission %s failed", claim.submission_id)
            self.slots.release()
            return
        try:
            self.results.store(claim, document, images, time.monotonic() - started)
        finally:
            self.slots.release()
            self.wake.set()
