"""The grading queue: submissions stored in the database are handed to the grading pool, and results
stored back.  Nothing lives only in memory: on start-up, submissions left queued or running are queued
again, and one that has already been started twice without an answer ends as ``crashed``."""

from __future__ import annotations

import logging
import shutil
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from sqlalchemy import select, update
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


class Dispatcher:
    """Feeds queued submissions to the pool, at most one per worker at a time, and stores results."""

    def __init__(self, sessions: sessionmaker[Session], pool: GradingPool, assignments: dict[str, Assignment],
                 concurrency: int, artifacts: Path | None = None) -> None:
        self.sessions = sessions
        self.artifacts = artifacts  # feedback images go to <artifacts>/<submission>/<result id>/
        self.pool = pool
        self.assignments = assignments
        self.slots = threading.Semaphore(concurrency)
        self.wake = threading.Event()
        self.stopping = threading.Event()
        self.hooks: list[ResultHook] = []
        self.started: dict[str, float] = {}  # submission id -> time.monotonic() when handed to the pool
        self.thread = threading.Thread(target=self._loop, name="shadergrade-dispatcher", daemon=True)

    def start(self) -> None:
        """Requeue what a previous run left unfinished, then start feeding the pool."""
        with self.sessions() as session:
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
        with self.sessions() as session:
            return len(session.scalars(select(Submission.id).where(Submission.status == "queued")).all())

    def _loop(self) -> None:
        while not self.stopping.is_set():
            self.wake.wait(1.0)
            self.wake.clear()
            while not self.stopping.is_set() and self.slots.acquire(timeout=0.5):
                claimed = self._claim()
                if claimed is None:
                    self.slots.release()
                    break

    def _claim(self) -> str | None:
        """Mark the oldest queued submission running and hand it to the pool; its id, or None."""
        with self.sessions() as session:
            sub = session.scalars(select(Submission).where(Submission.status == "queued")
                                  .order_by(Submission.created_at, Submission.id).limit(1)).first()
            if sub is None:
                return None
            claimed = session.execute(update(Submission).where(Submission.id == sub.id,
                                                               Submission.status == "queued")
                                      .values(status="running", attempts=Submission.attempts + 1))
            session.commit()
            if getattr(claimed, "rowcount", 1) == 0:
                return sub.id  # another dispatcher took it: try the next
            if sub.attempts + 1 > MAX_ATTEMPTS:
                self._store(sub.id, self._crashed(sub.assignment))
                return sub.id
            files = [(f.name, f.content) for f in sub.files]
            submission_id = sub.id
            images = None
            if self.artifacts is not None:  # named by its result once stored (see _store)
                images = self.artifacts / sub.id / f"pending-{sub.attempts}"
                shutil.rmtree(images, ignore_errors=True)
        self.started[submission_id] = time.monotonic()
        future = self.pool.submit(files, images)
        future.add_done_callback(lambda f: self._finished(submission_id, f, images))
        return submission_id

    def _crashed(self, assignment_id: str) -> dict[str, Any]:
        assignment = self.assignments[assignment_id]
        return ungraded_result(assignment, "crashed", Message("error", CRASHED_TEXT), self.pool.renderer_info).to_json()

    def _finished(self, submission_id: str, future: Future[dict[str, Any]], images: Path | None) -> None:
        try:
            document = future.result()
        except Exception:  # the grader's fault (or a pool shutting down): requeue at the next start
            log.exception("grading submission %s failed", submission_id)
            self.slots.release()
            return
        try:
            self._store(submission_id, document, images)
        finally:
            self.slots.release()
            self.wake.set()

    def _store(self, submission_id: str, document: dict[str, Any], images: Path | None = None) -> None:
        with self.sessions() as session:
            sub = session.get(Submission, submission_id)
            if sub is None or sub.status != "running":
                return  # deleted meanwhile, or already answered: never answered twice
            result = Result(submission_id=sub.id, assignment_version=document["assignment"]["version"],
                            status=document["status"], score=float(document["score"]), document=document)
            session.add(result)
            session.flush()
            if images is not None and images.is_dir():
                images.rename(images.parent / str(result.id))
            sub.status = document["status"]
            self._run_hooks(session, sub, document)
            session.commit()

    def _run_hooks(self, session: Session, sub: Submission, document: dict[str, Any]) -> None:
        started = self.started.pop(sub.id, None)
        seconds = None if started is None else time.monotonic() - started
        for hook in self.hooks:
            try:
                hook(session, sub, document, seconds)
            except Exception:  # a hook must never cost the result
                log.exception("result hook %r failed for submission %s", hook, sub.id)
