"""A pool of warm grading workers: each job runs in a spawned process with its own GL context.

Student shaders are untrusted programs that run inside the GL driver, so the pool contains them.  The
worker reports which program and check it is on; a program that runs longer than ``program_timeout``
has its worker's process group killed, and one that takes its worker down (a driver crash) is treated
the same way: a fresh worker takes the dead one's place and grades the job again without that program,
which ends as ``timeout`` or ``crashed`` with a message naming it and the check.  A good program beside
it keeps its points.  A second death on the same job ends the job as ``crashed``.  Every submitted job
gets exactly one answer.

Each worker slot has one thread in this process that feeds its worker jobs from the shared queue and
watches the clock while the worker grades (the watchdog).
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import multiprocessing
import os
import pickle
import queue
import signal
import threading
import time
from collections.abc import Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import TracebackType
from typing import Any

from grader.assignment import Assignment, load_assignment
from grader.errors import SubmissionError, WorkerFailed, WorkerStartError
from grader.grade import invalid_result, ungraded_result
from grader.interface import is_lighting_uniform
from grader.results import Message, Status
from grader.submission import SourceFile, load_submission, load_submission_bytes
from grader.worker import DEFAULT_ADDRESS_SPACE, serve

Files = Sequence[tuple[str, bytes]]
Document = dict[str, Any]

log = logging.getLogger(__name__)

CRASHED_TEXT = "the graphics driver crashed while running your shader"
_STOP_GRACE = 5.0  # seconds a worker gets to exit after the sentinel before it is killed


@dataclass
class _Job:
    """One submission waiting for, or on, a worker."""

    id: int
    # What to grade: {"files": [(name, bytes), ...]} or {"paths": [str, ...]}, each with "images": str | None.
    request: dict[str, Any]
    future: Future[Document]
    # Programs the worker must not run again, with the (status, message) they end with.
    skip: dict[str, tuple[str, str]] = field(default_factory=dict)
    deaths: int = 0


class _Slot:
    """One worker process and the thread of this process that feeds and watches it."""

    def __init__(self, pool: GradingPool, index: int) -> None:
        self.pool = pool
        self.index = index
        self.process: BaseProcess | None = None
        self.conn: Connection | None = None
        self.pid: int | None = None
        self.job: _Job | None = None
        self.started = 0.0
        self.program: str | None = None  # what the worker reported it is on (for the watchdog's message)
        self.step: str | None = None
        self.jobs_done = 0
        self.ready = threading.Event()
        self.start_error: BaseException | None = None
        self.thread = threading.Thread(target=self._loop, name=f"shadergrade-pool-{index}", daemon=True)

    # --- the worker process -------------------------------------------------------------------

    def spawn(self) -> None:
        """Start the worker process (without waiting for it to be ready)."""
        pool = self.pool
        parent, child = pool.mp.Pipe()
        process = pool.mp.Process(
            target=serve, args=(child, str(pool.assignment_path), pool.renderer, pool.address_space),
            name=f"shadergrade-worker-{self.index}", daemon=True)
        process.start()
        child.close()  # so the parent's end reads EOF when the worker dies
        self.process, self.conn, self.pid, self.jobs_done = process, parent, None, 0

    def wait_ready(self) -> None:
        """Wait for the worker's ready message; raise WorkerStartError when it never comes."""
        assert self.conn is not None and self.process is not None
        try:
            if self.conn.poll(self.pool.start_timeout):
                kind, pid, renderer = self.conn.recv()
                if kind == "ready":
                    self.pid = pid
                    self.pool.renderer_info = renderer
                    return
                if kind == "failed":  # the worker said why (``renderer`` holds its message)
                    self.kill()
                    raise WorkerStartError(f"grading worker {self.index} did not start: {renderer}")
        except (EOFError, OSError):
            pass
        code = self.process.exitcode
        self.kill()
        raise WorkerStartError(f"grading worker {self.index} did not start (exit code {code})")

    def start(self) -> None:
        """Start a fresh worker and wait until it can grade."""
        self.spawn()
        self.wait_ready()

    def kill(self) -> None:
        """Kill the worker's whole process group and reap it."""
        process, conn = self.process, self.conn
        self.process = self.conn = self.pid = None
        if process is None:
            return
        if process.pid is not None:
            try:
                os.killpg(process.pid, signal.SIGKILL)  # the worker leads its own group (worker.confine)
            except (ProcessLookupError, PermissionError):
                process.kill()  # it died, or never reached setpgid
        process.join(_STOP_GRACE)
        if conn is not None:
            conn.close()

    def stop(self) -> None:
        """Ask the worker to exit; kill it when it does not within the grace period."""
        if self.process is None or self.conn is None:
            return
        with contextlib.suppress(OSError):
            self.conn.send(None)
        self.process.join(_STOP_GRACE)
        self.kill()

    def _restart(self) -> None:
        self.kill()
        if self.pool.terminating:
            raise WorkerFailed("the grading pool was terminated before this job finished")
        try:
            self.start()
        except WorkerStartError:
            log.exception("could not restart grading worker %d; retrying on its next job", self.index)

    # --- jobs ---------------------------------------------------------------------------------

    def _loop(self) -> None:
        # The worker is started from this thread, not the caller's: its parent-death signal (worker.confine)
        # fires when the thread that started it ends, and this thread lives exactly as long as the pool.
        try:
            self.start()
        except BaseException as exc:
            self.start_error = exc
        finally:
            self.ready.set()
        if self.start_error is not None:
            return
        while True:
            job = self.pool.jobs.get()
            if job is None:
                self.stop()
                return
            if not job.future.set_running_or_notify_cancel():
                continue
            try:
                document = self._run(job)
            except BaseException as exc:  # any failure is the job's answer: a job is never dropped
                job.future.set_exception(exc)
            else:
                job.future.set_result(document)
            if self.jobs_done >= self.pool.max_jobs_per_worker:
                self.stop()  # after the answer, so the job does not wait for its successor's start-up
                self._restart()

    def _run(self, job: _Job) -> Document:
        """Run the job until it has an answer: a program that hangs or kills its worker is skipped and the
        job sent again to a fresh worker, so the programs beside it are still graded."""
        while True:
            self._send(job)
            self.job, self.started = job, time.monotonic()
            try:
                document = self._await(job)
            finally:
                self.job = None
            if document is not None:
                return document

    def _send(self, job: _Job) -> None:
        if self.process is None or not self.process.is_alive():
            self._restart()
        if self.process is None or self.conn is None:
            raise WorkerStartError(f"grading worker {self.index} is not running")
        try:
            self.conn.send((job.id, job.request, job.skip))
        except OSError:  # it died while idle: the job has not started, so it goes to a fresh worker
            self._restart()
            if self.conn is None:
                raise
            self.conn.send((job.id, job.request, job.skip))

    def _await(self, job: _Job) -> Document | None:
        """The worker's answer, or None when the job must be sent again with one more program skipped."""
        assert self.conn is not None
        limit = self.pool.program_timeout
        deadline = self.started + limit
        self.program = self.step = None
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self._restart()
                return self._lost(job, "timeout", f"grading stopped after {limit:g} s")
            try:
                if not self.conn.poll(remaining):
                    continue
                kind, job_id, payload = self.conn.recv()
            except (EOFError, OSError, pickle.UnpicklingError):  # the worker died, perhaps mid-answer
                self._restart()
                job.deaths += 1
                return self._lost(job, "crashed", CRASHED_TEXT)
            if job_id != job.id:
                raise WorkerFailed(f"worker {self.index} answered job {job_id} while on job {job.id}")
            if kind == "progress":
                program, self.step = payload
                if program != self.program:  # each program gets its own time limit
                    self.program, deadline = program, time.monotonic() + limit
                continue
            self.jobs_done += 1
            if kind == "failed":
                raise WorkerFailed(f"the grader failed on job {job.id}:\n{payload}")
            result: Document = payload
            return result

    def _lost(self, job: _Job, status: Status, what: str) -> Document | None:
        """After a timeout or a crash: skip the program it happened in, or give the whole job up when no
        program is known (before the first compile), it is a second death, or the program was skipped."""
        program, step = self.program, self.step
        if program is None or job.deaths >= 2 or program in job.skip:
            text = (f"{what}: the shader ran too long (an endless or very heavy loop?)" if status == "timeout"
                    else what)
            return self.pool.stopped(status, text)
        where = "while compiling it" if step == "compile" else f"on check '{step}'"
        detail = ("the shader ran too long (an endless or very heavy loop?)" if status == "timeout"
                  else "it was not graded")
        job.skip[program] = (status, f"{program}: {what} {where}; {detail}")
        return None


class GradingPool:
    """Long-lived grading workers (one GL context each) behind a queue of submissions."""

    def __init__(self, assignment_path: Path, workers: int | None = None, program_timeout: float = 20.0,
                 max_jobs_per_worker: int = 200, renderer: str | None = None,
                 address_space: int | None = DEFAULT_ADDRESS_SPACE, start_timeout: float = 120.0) -> None:
        """Start the workers and wait until every one can grade.

        Args:
            assignment_path: the assignment folder (as ``load_assignment`` takes it).
            workers: how many worker processes; None means one per CPU this process may run on.
            program_timeout: wall-clock seconds allowed per program of a submission.
            max_jobs_per_worker: a worker is replaced by a fresh one after this many jobs.
            renderer: the GL backend (``egl``, ``osmesa``, ``gpu``); None reads ``$SHADERGRADE_RENDERER``.
            address_space: RLIMIT_AS of each worker in bytes; None leaves it unlimited.
            start_timeout: seconds a worker may take to create its GL context and grader.
        """
        self.assignment_path = Path(assignment_path)
        self.assignment: Assignment = load_assignment(self.assignment_path)
        self.program_timeout = program_timeout
        self.max_jobs_per_worker = max_jobs_per_worker
        self.renderer = renderer
        self.address_space = address_space
        self.start_timeout = start_timeout
        self.renderer_info = ""  # GL_RENDERER and GL_VERSION, as the workers report them
        self._starter = SourceFile(self.assignment.starter_vertex_name, self.assignment.starter_vertex_source)
        self.mp = multiprocessing.get_context("spawn")  # never fork: a forked GL context is undefined
        self.jobs: queue.Queue[_Job | None] = queue.Queue()
        self._ids = itertools.count(1)  # jobs are numbered 1, 2, ... in submission order (see busy())
        self._lock = threading.Lock()
        self._closed = False
        self.terminating = False
        size = workers if workers is not None else len(os.sched_getaffinity(0))
        self._slots = [_Slot(self, i) for i in range(max(1, size))]
        for slot in self._slots:
            slot.thread.start()  # each starts its worker: their start-up (imports, GL context) overlaps
        for slot in self._slots:
            slot.ready.wait()
        failed = next((slot.start_error for slot in self._slots if slot.start_error is not None), None)
        if failed is not None:
            self.close()
            raise failed

    # --- the public API -----------------------------------------------------------------------

    def submit(self, files: Files, images: Path | None = None) -> Future[Document]:
        """Queue a submission (uploaded files as ``(name, content)``); the future holds its result document.
        Feedback images go to ``images`` when given."""
        return self._queue({"files": list(files), "images": str(images) if images else None})

    def submit_paths(self, paths: Sequence[Path], images: Path | None = None) -> Future[Document]:
        """Queue a submission on disk (files, folders, a zip, a .sprj); feedback images go to ``images``."""
        return self._queue({"paths": [str(p) for p in paths], "images": str(images) if images else None})

    def _queue(self, request: dict[str, Any]) -> Future[Document]:
        future: Future[Document] = Future()
        try:  # size limits, unsafe zips and the like are refused here, before a worker sees the job
            if "files" in request:
                load_submission_bytes(request["files"], self._starter, self._is_lighting)
            else:
                load_submission([Path(p) for p in request["paths"]], self._starter, self._is_lighting)
        except SubmissionError as exc:
            refused: SubmissionError | None = exc
        else:
            refused = None
        with self._lock:
            if self._closed:
                raise RuntimeError("the grading pool is closed")
            job = _Job(next(self._ids), request, future)  # every submission has its number
            if refused is None:
                self.jobs.put(job)
        if refused is not None:
            future.set_result(invalid_result(self.assignment, refused, self.renderer_info).to_json())
        return future

    def grade(self, files: Files) -> Document:
        """Grade a submission and wait for its result document."""
        return self.submit(files).result()

    def worker_pids(self) -> list[int]:
        """The process ids of the running workers (one per slot)."""
        return [slot.pid for slot in self._slots if slot.pid is not None]

    def busy(self) -> dict[int, tuple[int, float]]:
        """For each worker on a job: its pid -> (job id, seconds the job has run)."""
        now = time.monotonic()
        out: dict[int, tuple[int, float]] = {}
        for slot in self._slots:
            job, pid = slot.job, slot.pid
            if job is not None and pid is not None:
                out[pid] = (job.id, now - slot.started)
        return out

    def close(self) -> None:
        """Finish the queued jobs, then stop every worker (sentinel, grace period, kill)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            for _ in self._slots:
                self.jobs.put(None)  # after every queued job: none is dropped
        for slot in self._slots:
            slot.thread.join()

    def terminate(self) -> None:
        """Stop now (e.g. on SIGTERM): kill every worker; queued and running jobs fail with WorkerFailed."""
        with self._lock:
            self._closed = self.terminating = True
        while True:
            try:
                job = self.jobs.get_nowait()
            except queue.Empty:
                break
            if job is not None and job.future.set_running_or_notify_cancel():
                job.future.set_exception(WorkerFailed("the grading pool was terminated before this job started"))
        for _ in self._slots:
            self.jobs.put(None)
        for slot in self._slots:
            slot.kill()  # a slot thread waiting on its worker sees it die and fails that job
        for slot in self._slots:
            slot.thread.join(_STOP_GRACE)

    def __enter__(self) -> GradingPool:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def _is_lighting(self, name: str) -> bool:
        return is_lighting_uniform(self.assignment, name)

    # --- documents ------------------------------------------------------------------------------

    def stopped(self, status: Status, text: str) -> Document:
        """The result document of a job its worker could not finish."""
        return ungraded_result(self.assignment, status, Message("error", text), self.renderer_info).to_json()
