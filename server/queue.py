"""The scale-out grading queue on Celery and Redis (``SHADERGRADE_QUEUE=celery``).

The database stays the record of what is to be graded; a Celery message is only a nudge carrying a
submission id.  The web process (``Sender``) sends one for every queued submission that may run under the
fair rule of ``server.grading`` (one in flight per student, students in turn) and sends it again,
with backoff, while the submission stays queued, so a send lost to a Redis outage costs time, never the
submission.  A worker (``shadergrade worker``, ``run_worker``) holds one warm GradingPool, claims the
submission with the compare-and-set of ``server.grading.Results`` and stores the result with the same
hooks, so a duplicate message changes nothing.  While it grades it holds a lease in Redis, refreshed by
a heartbeat; a running submission whose lease expired (its worker was killed) is queued again by the
web process, and one started ``MAX_ATTEMPTS`` times without an answer ends as ``crashed``.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import kombu.exceptions
import redis
import sqlalchemy.exc
from celery import Celery
from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from grader import AssignmentMismatch, GradingPool
from server.background import BackgroundLoop
from server.config import Settings
from server.course import load_course
from server.db import open_database
from server.grading import Claim, Results, queue_depth, runnable
from server.lti.ags import owed_hook
from server.metrics import Metrics
from server.models import Submission
from server.webhooks import Deliverer

log = logging.getLogger(__name__)

TASK = "shadergrade.grade"
LEASE_SECONDS = 10  # a grading whose worker has not refreshed its lease for this long is given up
HEARTBEAT_SECONDS = 2.0  # how often a worker refreshes the leases of what it grades
SWEEP_SECONDS = 1.0  # how often the web process looks for submissions to send or to recover
RESEND_SECONDS = 10.0  # a submission still queued this long after its send is sent again (then 20, 40 ...)
MAX_RESEND_SECONDS = 300.0

# What a sweep meets when Redis or the database is away for a while.
UNREACHABLE = (kombu.exceptions.OperationalError, redis.RedisError, sqlalchemy.exc.OperationalError)

# Deletes a lease only while it still holds this holder's token (it may have expired and been taken).
_RELEASE = "if redis.call('get', KEYS[1]) == ARGV[1] then return redis.call('del', KEYS[1]) end return 0"


def celery_app(settings: Settings) -> Celery:
    """The Celery application of the web process and the workers (no result backend: results go to the
    database)."""
    app = Celery("shadergrade", broker=settings.broker_url, set_as_current=False)
    app.conf.update(
        task_default_queue=settings.celery_queue,
        task_ignore_result=True,
        worker_prefetch_multiplier=1,  # a busy worker must not hold messages an idle one could take
        broker_connection_retry_on_startup=True,  # a worker started before Redis waits for it
        broker_connection_timeout=3.0,  # seconds; the web process's sender must not hang on a dead broker
        worker_hijack_root_logger=False,
    )
    return app


class Leases:
    """Redis keys saying "a live worker grades this submission"; they expire unless refreshed."""

    def __init__(self, client: redis.Redis, prefix: str) -> None:
        self.client = client
        self.prefix = prefix
        self.token = uuid.uuid4().hex  # this holder's, so it never releases another worker's lease
        self.held: set[str] = set()
        self.lock = threading.Lock()

    def key(self, submission_id: str) -> str:
        """The lease's Redis key."""
        return f"{self.prefix}:lease:{submission_id}"

    def hold(self, submission_id: str) -> bool:
        """Take the lease; False when another worker holds it."""
        if not self.client.set(self.key(submission_id), self.token, nx=True, ex=LEASE_SECONDS):
            return False
        with self.lock:
            self.held.add(submission_id)
        return True

    def release(self, submission_id: str) -> None:
        """Give the lease back."""
        with self.lock:
            self.held.discard(submission_id)
        self.client.eval(_RELEASE, 1, self.key(submission_id), self.token)

    def refresh(self) -> None:
        """Extend every held lease (set again, should Redis have lost them in a restart)."""
        with self.lock:
            held = list(self.held)
        pipe = self.client.pipeline()
        for submission_id in held:
            pipe.set(self.key(submission_id), self.token, ex=LEASE_SECONDS)
        pipe.execute()

    def missing(self, submission_ids: Sequence[str]) -> list[str]:
        """Those of the submissions nobody holds a lease on."""
        if not submission_ids:
            return []
        values = self.client.mget([self.key(i) for i in submission_ids])
        return [i for i, value in zip(submission_ids, values, strict=True) if value is None]


class Sender:
    """The web process's side: sends a task per queued submission (again while it stays queued) and queues
    again running submissions whose worker's lease expired."""

    def __init__(self, sessions: sessionmaker[Session], settings: Settings) -> None:
        self.sessions = sessions
        self.app = celery_app(settings)
        self.app.conf.broker_transport_options = {"max_retries": 0}  # one try a send: the next sweep is the retry
        self.queue = settings.celery_queue
        self.leases = Leases(redis.Redis.from_url(settings.broker_url, socket_timeout=3.0), settings.celery_queue)
        self.due: dict[str, tuple[float, float]] = {}  # submission id -> (monotonic time to send again, backoff)
        self.failing = False  # the last sweep could not reach Redis or the database (logged once)
        self.loop = BackgroundLoop("shadergrade-celery-sender", self._sweep, SWEEP_SECONDS)

    def start(self) -> None:
        """Start sending (what is queued already included)."""
        self.loop.start()

    def stop(self) -> None:
        """Stop sending; what is queued stays in the database for the next start."""
        self.loop.stop(10)
        self.leases.client.close()
        self.app.close()

    def notify(self) -> None:
        """A submission was queued: send it now (from the sender's thread: a request never waits on Redis)."""
        self.loop.wake()

    def queue_depth(self) -> int:
        """Submissions waiting for a worker."""
        return queue_depth(self.sessions)

    def _sweep(self) -> None:
        try:
            self._recover()
            self._send_due()
        except UNREACHABLE as exc:  # everything stays queued in the database for the next sweep
            if not self.failing:
                log.warning("grading queue: cannot send submissions now (%s); retrying", exc)
            self.failing = True
        except Exception:  # a bug, not an outage: said every time, and the thread carries on
            log.exception("grading queue: sweep failed")
            self.failing = True
        else:
            if self.failing:
                log.warning("grading queue: sending again")
            self.failing = False

    def _recover(self) -> None:
        """Queue again the running submissions whose worker stopped refreshing its lease."""
        with self.sessions() as session:
            running = {i: n for i, n in session.execute(select(Submission.id, Submission.attempts)
                                                        .where(Submission.status == "running"))}
            for submission_id in self.leases.missing(list(running)):
                # Only the very start the lease was missing for (a fresh claim has its own lease).
                session.execute(update(Submission).where(Submission.id == submission_id,
                                                         Submission.status == "running",
                                                         Submission.attempts == running[submission_id])
                                .values(status="queued"))
                log.warning("submission %s: its worker stopped answering; queued again", submission_id)
            session.commit()

    def _send_due(self) -> None:
        """Send every submission that may run now under the fair rule (one in flight per student, students
        in turn) not sent yet, or sent long enough ago to try again; the rest wait in the database."""
        with self.sessions() as session:
            queued = runnable(session)
        self.due = {i: self.due[i] for i in queued if i in self.due}
        for submission_id in queued:
            at, backoff = self.due.get(submission_id, (0.0, RESEND_SECONDS / 2))
            if time.monotonic() < at:
                continue
            self.app.send_task(TASK, args=[submission_id], queue=self.queue, retry=False)
            backoff = min(backoff * 2, MAX_RESEND_SECONDS)
            self.due[submission_id] = (time.monotonic() + backoff, backoff)


class Worker:
    """A worker's side: claims a submission, grades it in the warm pool, and stores the result."""

    def __init__(self, results: Results, pool: GradingPool, leases: Leases, assignments_dir: Path) -> None:
        self.results = results
        self.pool = pool
        self.leases = leases
        self.assignments_dir = assignments_dir  # SHADERGRADE_ASSIGNMENTS, read again for an unknown version
        self.reload_lock = threading.Lock()
        self.heartbeat = BackgroundLoop("shadergrade-lease-heartbeat", self._beat, HEARTBEAT_SECONDS)

    def grade(self, submission_id: str) -> None:
        """The Celery task: grade the submission if it is still queued (a duplicate message is a no-op)."""
        if not self.leases.hold(submission_id):
            return  # another worker grades it right now
        try:
            claim = self.results.claim(submission_id)
            if claim is None:
                return  # answered already, deleted, or taken by another worker
            if claim.exhausted:
                self.results.store(claim, self.results.crashed(claim, self.pool.renderer_info))
                return
            images = self.results.images(claim)
            started = time.monotonic()
            # A grader failure raises here: the lease goes, and the web process queues it again (attempts count).
            document = self._graded(claim, images)
            self.results.store(claim, document, images, time.monotonic() - started)
        finally:
            self.leases.release(submission_id)

    def _graded(self, claim: Claim, images: Path | None) -> dict[str, Any]:
        """The claim's result document from the pool; a version this worker does not hold is loaded from
        its assignments directory first (the web service took an update this worker has not seen)."""
        if claim.assignment not in self.pool.assignments \
                or self.pool.assignments[claim.assignment].version != claim.version:
            self.reload()
        try:
            return self.pool.submit(claim.files, images, claim.assignment, claim.version).result()
        except (AssignmentMismatch, ValueError):
            log.error("submission %s asks for %s version %s, which this worker does not hold (%s); not graded here",
                      claim.submission_id, claim.assignment, claim.version, self.assignments_dir)
            raise

    def reload(self) -> None:
        """Load the assignments directory again, into the pool and the results (their hooks need the same)."""
        with self.reload_lock:
            assignments, _ = load_course(self.assignments_dir)
            if assignments:
                self.pool.reload([a.root for a in assignments.values()])
                self.results.assignments.clear()
                self.results.assignments.update(assignments)

    def _beat(self) -> None:
        try:
            self.leases.refresh()
        except redis.RedisError:  # the next beat tries again; a lease outlives a few missed ones
            log.exception("could not refresh the grading leases")


def run_worker(settings: Settings, concurrency: int | None = None) -> int:
    """Run a Celery worker with one warm grading pool of ``concurrency`` processes until it is stopped;
    its exit code."""
    database = open_database(settings)
    assignments, _ = load_course(settings.assignments_dir)  # the skipped folders are logged by name
    if not assignments:
        log.error("no assignment to grade in %s", settings.assignments_dir)
        database.close()
        return 1
    results = Results(database.sessions, assignments, settings.artifacts)
    # The worker only schedules webhook deliveries (rows in the storing transaction); the web process sends them.
    results.hooks += [Deliverer(results.sessions, settings).schedule, Metrics().observe_grading, owed_hook]
    pool = GradingPool([a.root for a in assignments.values()], workers=concurrency or settings.workers,
                       program_timeout=settings.program_timeout)
    client = redis.Redis.from_url(settings.broker_url, socket_timeout=5.0)
    grader = Worker(results, pool, Leases(client, settings.celery_queue), settings.assignments_dir)
    app = celery_app(settings)
    app.task(name=TASK, ignore_result=True)(grader.grade)
    grader.heartbeat.start()
    try:
        # Threads, not Celery's forked processes: every task shares this process's one warm GradingPool.
        worker = app.Worker(pool="threads", concurrency=len(pool.worker_pids()), queues=[settings.celery_queue],
                            hostname=f"{settings.celery_queue}-{os.getpid()}@{socket.gethostname()}",
                            without_gossip=True, without_mingle=True, without_heartbeat=True, loglevel="INFO")
        worker.start()
        return int(worker.exitcode or 0)
    finally:
        grader.heartbeat.stop(5)
        pool.terminate()
        client.close()
        database.close()
