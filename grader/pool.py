"""A pool of warm grading workers: each job runs in a spawned process with its own GL context.

Student shaders are untrusted programs that run inside the GL driver, so the pool contains them.  A
worker does the grader's own work (``Grader.warm``) before its first job, reads each submission itself
(student text is never parsed in this process, which may be a web service), and reports which program
and check it is on.

Limits are on CPU time, not wall time, so that no verdict depends on the machine's load.  The programs of
one submission share ``program_timeout`` CPU seconds of their worker (every thread, so llvmpipe's too):
each program starts with an equal share of what is left among the programs still to run (``Budget``).
Reading the submission may use the whole budget but is not taken from the programs' shares, and the
grader's own work after the last program (hints, the document) is not counted.  A wall-clock backstop of
``BACKSTOP_FACTOR`` x the budget + ``BACKSTOP_SECONDS`` per run of a job only catches a worker that
stops using CPU, or one starved of it for far longer than any load seen.

A program that uses up its share, or during which its worker dies (a driver crash, the OOM killer, a
kill -9), is run again on a fresh worker (with the same share) before anything is charged; only a second
timeout or death in the same program is its verdict, ``timeout`` or ``crashed`` with a message naming it
and the check, and the job is graded again without it, so a good program beside it keeps its points.  A
looping submission so costs at most twice its budget, plus the reruns of its quick programs.  Every
submitted job gets exactly one answer.

Each worker slot has one thread in this process that feeds its worker jobs from the shared queue and
watches the worker's CPU clock while it grades (the watchdog).

A pool grades one or several assignments: every worker holds a warm grader of each, and every job names
its assignment and the version it must be graded with (a worker holding another version refuses it, and
the job fails with ``AssignmentMismatch``).  ``reload`` changes the set: each worker is replaced by one
holding the new set before its next job.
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
from collections.abc import Iterable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import TracebackType
from typing import Any

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentMismatch, SubmissionError, WorkerFailed, WorkerStartError
from grader.grade import invalid_result, ungraded_result
from grader.results import Message, Status
from grader.submission import MAX_ARCHIVE_BYTES, MAX_FILES
from grader.timing import Budget, process_cpu_seconds
from grader.worker import DEFAULT_ADDRESS_SPACE, GradeRequest, serve

Files = Sequence[tuple[str, bytes]]
Document = dict[str, Any]

log = logging.getLogger(__name__)

CRASHED_TEXT = "the graphics driver crashed while running your shader"
LOOP_TEXT = "the shader ran too long (an endless or very heavy loop?)"
# 2 cores shared by ten busy processes leave a worker a fifth of a core: ten times the budget is twice
# that slowdown, and the constant covers a short budget's process start-up and pipe latency.
BACKSTOP_FACTOR = 10.0
BACKSTOP_SECONDS = 60.0
_TICK = 0.1  # seconds between the watchdog's readings of a quiet worker's CPU clock
_STOP_GRACE = 5.0  # seconds a worker gets to exit after the sentinel before it is killed
# Cheap checks in this process, on sizes only: no valid upload comes near twice the largest zip accepted.
_MAX_UPLOAD_BYTES = 2 * MAX_ARCHIVE_BYTES


@dataclass
class _Job:
    """One submission waiting for, or on, a worker."""

    id: int
    request: GradeRequest  # what the worker grades
    future: Future[Document]
    budget: Budget
    # Programs the worker must not run again, with the (status, message) they end with.
    skip: dict[str, tuple[str, str]] = field(default_factory=dict)
    # Timeouts and deaths so far, per program, or per step of the grader's own ((None, "load"), (None, "hints")).
    incidents: dict[tuple[str | None, str], int] = field(default_factory=dict)
    # Programs that used up their share once -> that share, so the run that confirms it gives the same.
    confirm: dict[str, float] = field(default_factory=dict)


@dataclass
class _Run:
    """One run of a job on one worker: where the worker is, and its CPU clock."""

    pid: int  # the worker's
    started: float  # time.monotonic() when the job was sent
    share: float | None  # CPU seconds the current step may use; None while the grader does its own work
    mark: float  # the worker's CPU clock when the current program (or the reading of the submission) began
    cpu: float  # its latest reading
    programs: tuple[str, ...] = ()  # as the worker read them from the submission
    program: str | None = None
    step: str = "load"  # "load", "compile", a check ("task: check"), or "hints"
    used: dict[str, float] = field(default_factory=dict)  # CPU seconds of this run's finished programs


def _seconds(value: float) -> str:
    return f"{value:.1f}".removesuffix(".0")


class _Slot:
    """One worker process and the thread of this process that feeds and watches it."""

    def __init__(self, pool: GradingPool, index: int) -> None:
        self.pool = pool
        self.index = index
        self.process: BaseProcess | None = None
        self.conn: Connection | None = None
        self.pid: int | None = None
        self.job: _Job | None = None
        self.run: _Run | None = None
        self.started = 0.0
        self.jobs_done = 0
        self.generation = 0  # of the pool's assignment set this slot's worker holds
        self.ready = threading.Event()
        self.start_error: BaseException | None = None
        self.thread = threading.Thread(target=self._loop, name=f"shadergrade-pool-{index}", daemon=True)

    # --- the worker process -------------------------------------------------------------------

    def spawn(self) -> None:
        """Start the worker process (without waiting for it to be ready)."""
        pool = self.pool
        parent, child = pool.mp.Pipe()
        with pool._lock:
            paths, self.generation = [str(a.root) for a in pool.assignments.values()], pool.generation
        process = pool.mp.Process(
            target=serve, args=(child, paths, pool.renderer, pool.address_space),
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
        """Run the job until it has an answer: after a timeout or a death it is sent again to a fresh
        worker, to confirm it the first time, without the program the second time."""
        while True:
            self._send(job)
            self.job, self.started = job, time.monotonic()
            try:
                document = self._await(job)
            finally:
                self.job = self.run = None
            if document is not None:
                return document

    def _send(self, job: _Job) -> None:
        if self.process is not None and self.generation != self.pool.generation:
            self.stop()  # it holds an older set of assignments (``reload``): its successor holds the new one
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
        """The worker's answer, or None when the job must be sent again (see ``_incident``)."""
        assert self.conn is not None and self.pid is not None
        conn, pid = self.conn, self.pid
        cpu = self._cpu(pid, 0.0)
        run = self.run = _Run(pid, time.monotonic(), job.budget.total, cpu, cpu)  # reading it: not the programs' time
        backstop = run.started + self.pool.backstop
        while True:
            run.cpu = self._cpu(pid, run.cpu)
            if run.share is not None and run.cpu - run.mark > run.share:
                return self._incident(job, run, "timeout", self._cpu_text(job, run.share))
            remaining = backstop - time.monotonic()
            if remaining <= 0:
                return self._incident(job, run, "timeout", f"{self.pool.backstop:g} s (the wall-clock limit)")
            try:
                if not conn.poll(min(_TICK, remaining)):
                    continue
                kind, job_id, payload = conn.recv()
            except (EOFError, OSError, pickle.UnpicklingError):  # the worker died, perhaps mid-answer
                run.cpu = self._cpu(pid, run.cpu)  # a dead worker's clock reads until it is reaped
                return self._incident(job, run, "crashed", CRASHED_TEXT)
            if job_id != job.id:
                raise WorkerFailed(f"worker {self.index} answered job {job_id} while on job {job.id}")
            if kind == "programs":
                run.programs = tuple(payload)
            elif kind == "progress":
                self._advance(job, run, *payload)
            else:
                self.jobs_done += 1
                if kind == "failed":
                    raise WorkerFailed(f"the grader failed on job {job.id}:\n{payload}")
                if kind == "refused":
                    raise AssignmentMismatch(f"job {job.id}: {payload}")
                result: Document = payload
                return result

    @staticmethod
    def _cpu(pid: int, last: float) -> float:
        try:
            return process_cpu_seconds(pid)
        except OSError:  # gone: the pipe tells the watchdog so on its next read
            return last

    def _advance(self, job: _Job, run: _Run, program: str | None, step: str) -> None:
        """The worker moved on to ``step`` of ``program`` (None: to the grader's own work)."""
        if program != run.program:
            if run.program is not None:
                run.used[run.program] = run.cpu - run.mark
            run.program, run.mark = program, run.cpu
            if program is None:
                run.share = None
            elif program in job.confirm:
                run.share = job.confirm[program]
            else:
                run.share = job.budget.share(run.programs, program, run.used)
        run.step = step

    @staticmethod
    def _cpu_text(job: _Job, share: float) -> str:
        total = _seconds(job.budget.total)
        if _seconds(share) == total:
            return f"{total} s of CPU time"
        return f"{_seconds(share)} s of CPU time (its share of the submission's {total} s)"

    def _incident(self, job: _Job, run: _Run, status: Status, what: str) -> Document | None:
        """After a timeout or a death: run the job again on a fresh worker the first time it happens in a
        program (or in a step of the grader's own), settle it the second time."""
        self.run = None  # over: what the next worker reports is the next run's
        self._restart()
        program, step = run.program, run.step
        key = (program, step if program is None else "")
        count = job.incidents[key] = job.incidents.get(key, 0) + 1
        if count == 1:
            if status == "timeout" and program is not None and run.share is not None:
                job.confirm[program] = run.share
            log.warning("job %d: %s (%s, step %s); running it again on a fresh worker to confirm",
                        job.id, "timeout" if status == "timeout" else "worker died", program or "the grader", step)
            return None
        if program is None and step == "load":
            text = (f"reading the submission stopped after {what}" if status == "timeout"
                    else "the grading worker died twice while reading the submission; it was not graded")
            return self.pool.stopped(status, text, job.request.assignment)
        if program is None:  # the grader's own work: not the student's fault, and not a verdict
            raise WorkerFailed(f"grading worker {self.index} was lost twice in the grader's own work on job "
                               f"{job.id} ({status})")
        where = "while compiling it" if step == "compile" else f"on check '{step}'"
        text = (f"{program}: grading stopped after {what} {where}; {LOOP_TEXT}" if status == "timeout"
                else f"{program}: {what} {where}; it was not graded")
        job.skip[program] = (status, text)
        used = run.cpu - run.mark
        job.budget.charged[program] = min(used, run.share) if run.share is not None else used
        return None


class GradingPool:
    """Long-lived grading workers (one GL context each) behind a queue of submissions."""

    def __init__(self, assignment_paths: Path | Iterable[Path], workers: int | None = None,
                 program_timeout: float = 20.0,
                 max_jobs_per_worker: int = 200, renderer: str | None = None,
                 address_space: int | None = DEFAULT_ADDRESS_SPACE, start_timeout: float = 120.0) -> None:
        """Start the workers and wait until every one can grade.

        Args:
            assignment_paths: the assignment folder (as ``load_assignment`` takes it), or several; their ids
                must differ.
            workers: how many worker processes; None means one per CPU this process may run on.
            program_timeout: CPU seconds a submission's programs may use in all (shared as the module says);
                the wall-clock backstop of a run is ``BACKSTOP_FACTOR`` times this plus ``BACKSTOP_SECONDS``.
            max_jobs_per_worker: a worker is replaced by a fresh one after this many jobs.
            renderer: the GL backend (``egl``, ``osmesa``, ``gpu``); None reads ``$SHADERGRADE_RENDERER``.
            address_space: RLIMIT_AS of each worker in bytes; None leaves it unlimited.
            start_timeout: seconds a worker may take to create its GL context and grader.
        """
        self.assignments: dict[str, Assignment] = {}
        self.generation = 0  # bumped by ``reload``: a worker started with an older set is replaced
        self._lock = threading.Lock()
        self.assignments = self._load(assignment_paths)
        self.program_timeout = program_timeout
        self.backstop = BACKSTOP_FACTOR * program_timeout + BACKSTOP_SECONDS
        self.max_jobs_per_worker = max_jobs_per_worker
        self.renderer = renderer
        self.address_space = address_space
        self.start_timeout = start_timeout
        self.renderer_info = ""  # GL_RENDERER and GL_VERSION, as the workers report them
        self.mp = multiprocessing.get_context("spawn")  # never fork: a forked GL context is undefined
        self.jobs: queue.Queue[_Job | None] = queue.Queue()
        self._ids = itertools.count(1)  # jobs are numbered 1, 2, ... in submission order (see busy())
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

    @property
    def assignment(self) -> Assignment:
        """The pool's only assignment (ValueError when it holds several)."""
        return self._assignment(None)

    def submit(self, files: Files, images: Path | None = None, assignment: str | None = None,
               version: str | None = None) -> Future[Document]:
        """Queue a submission (uploaded files as ``(name, content)``) of ``assignment`` (may be left out when
        the pool holds one) at ``version`` (default: the pool's); the future holds its result document.
        Feedback images go to ``images`` when given."""
        return self._queue(assignment, version, files=tuple(files), images=images)

    def submit_paths(self, paths: Sequence[Path], images: Path | None = None, assignment: str | None = None,
                     version: str | None = None) -> Future[Document]:
        """Queue a submission on disk (files, folders, a zip, a .sprj); the rest as for ``submit``."""
        return self._queue(assignment, version, paths=tuple(Path(p) for p in paths), images=images)

    def reload(self, assignment_paths: Path | Iterable[Path]) -> None:
        """Grade this set of assignments from now on: every worker is replaced, before its next job, by one
        holding it (jobs already queued keep the version they asked for, and fail if it is gone)."""
        loaded = self._load(assignment_paths)
        with self._lock:
            self.assignments = loaded
            self.generation += 1

    @staticmethod
    def _load(assignment_paths: Path | Iterable[Path]) -> dict[str, Assignment]:
        paths = [assignment_paths] if isinstance(assignment_paths, Path | str) else list(assignment_paths)
        loaded: dict[str, Assignment] = {}
        for path in paths:
            a = load_assignment(Path(path))
            if a.id in loaded:
                raise ValueError(f"two assignments with the id {a.id!r}: {loaded[a.id].root} and {path}")
            loaded[a.id] = a
        if not loaded:
            raise ValueError("a grading pool needs at least one assignment")
        return loaded

    def _assignment(self, assignment_id: str | None) -> Assignment:
        with self._lock:
            held = self.assignments
        if assignment_id is None:
            if len(held) != 1:
                raise ValueError(f"name the assignment: this pool grades {', '.join(sorted(held))}")
            return next(iter(held.values()))
        if assignment_id not in held:
            raise ValueError(f"this pool does not grade {assignment_id!r} (it grades {', '.join(sorted(held))})")
        return held[assignment_id]

    def _queue(self, assignment_id: str | None, version: str | None, files: Files = (),
               paths: tuple[Path, ...] | None = None, images: Path | None = None) -> Future[Document]:
        future: Future[Document] = Future()
        assignment = self._assignment(assignment_id)
        request = GradeRequest(assignment.id, version or assignment.version, tuple(files), paths, images)
        refused = self._oversized(request.files)
        with self._lock:
            if self._closed:
                raise RuntimeError("the grading pool is closed")
            job = _Job(next(self._ids), request, future, Budget(self.program_timeout))  # every one has its number
            if refused is None:
                self.jobs.put(job)
        if refused is not None:
            future.set_result(invalid_result(assignment, refused, self.renderer_info).to_json())
        return future

    @staticmethod
    def _oversized(files: Files) -> SubmissionError | None:
        """An upload refused on its sizes alone; everything else about it is read in a worker."""
        if len(files) > MAX_FILES:
            return SubmissionError(f"the upload holds {len(files)} files; at most {MAX_FILES} are read")
        size = sum(len(data) for _, data in files)
        if size > _MAX_UPLOAD_BYTES:
            return SubmissionError(f"the upload is {size / 2**20:.1f} MiB in all, over the "
                                   f"{_MAX_UPLOAD_BYTES // 2**20} MiB limit; hand in only your shader files")
        return None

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

    def activity(self) -> dict[int, tuple[int, str | None, str]]:
        """For each worker on a job: its pid -> (job id, the program it is on or None, the step), as the
        worker last reported them (the step is "load" until it has read the submission)."""
        out: dict[int, tuple[int, str | None, str]] = {}
        for slot in self._slots:
            job, run, pid = slot.job, slot.run, slot.pid
            if job is not None and run is not None and run.pid == pid:
                out[pid] = (job.id, run.program, run.step)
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

    # --- documents ------------------------------------------------------------------------------

    def stopped(self, status: Status, text: str, assignment_id: str | None = None) -> Document:
        """The result document of a job of ``assignment_id`` its worker could not finish."""
        assignment = self._assignment(assignment_id)
        return ungraded_result(assignment, status, Message("error", text), self.renderer_info).to_json()
