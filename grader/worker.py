"""One grading worker: a spawned process with its own GL context, grading jobs from a pipe until told to stop.

The worker, not the pool's process, reads the student's files: parsing untrusted text is work a watchdog
can stop.  The protocol on the pipe (all pickled tuples):
  worker -> pool  ("ready", pid, renderer) once the Grader exists and has done its own work (``warm``); per
                  job ("programs", job_id, [name, ...]) once the submission is read (not for an unreadable
                  one), ("progress", job_id, (program, step)) before each compile and check, then
                  ("progress", job_id, (None, "hints")) when the student's programs are done and the
                  grader's own work begins (hints, the document), then ("done", job_id, document),
                  ("failed", job_id, traceback text) or ("refused", job_id, reason) for a job naming an
                  assignment or version the worker does not hold;
  pool -> worker  (job_id, request, skip) per job: request is a GradeRequest (uploaded files or paths on
                  disk, where the images go, the assignment and its version); skip maps a program to the
                  (status, message) it ends with unrun; None to stop.

A worker holds one warm Grader per assignment it was started with, all on one GL context.  A job naming
an assignment it does not hold, or another version of it, is refused ("refused", the reason): it is never
graded with the wrong version.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import resource
import signal
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any

from grader.errors import AssignmentMismatch, SubmissionError
from grader.interface import is_lighting_uniform
from grader.submission import SourceFile, load_submission, load_submission_bytes
from grader.timing import Timings

if TYPE_CHECKING:
    from grader.grade import Grader

GIB = 1024 ** 3
# Measured on llvmpipe (2 cores, threads=1): a warm worker grading the example peaks at 0.75 GiB of
# address space (VmPeak) but only 190 MiB resident (VmHWM); LLVM reserves the rest without touching it.
# 4 GiB leaves room for a fair student program and stops a runaway one before it can take the machine down.
DEFAULT_ADDRESS_SPACE = 4 * GIB
_PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class GradeRequest:
    """One job for a worker: the submission as uploaded ``files`` or as ``paths`` on disk (never both), the
    folder its feedback images go to, and the assignment at the version the job asks for."""

    assignment: str
    version: str
    files: tuple[tuple[str, bytes], ...] = ()
    paths: tuple[Path, ...] | None = None  # files, folders, a zip or a .sprj, read by the worker
    images: Path | None = None

    def __post_init__(self) -> None:
        if self.paths is not None and self.files:
            raise ValueError("a grading request holds uploaded files or paths on disk, not both")


def confine(address_space: int | None) -> None:
    """Own process group, no core files, capped address space, and die with the parent."""
    os.setpgid(0, 0)
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if address_space is not None:
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            address_space = min(address_space, hard)  # an inherited, tighter limit cannot be raised
        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))
    # Linux only: a worker whose parent is killed outright must not linger as an orphan.
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:  # it died before the signal was armed
        os._exit(1)
    # The pool, not the terminal, decides when a worker stops: Ctrl-C reaches the parent only.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def serve(conn: Connection, assignment_paths: Sequence[str], renderer: str | None,
          address_space: int | None) -> None:
    """The worker's entry point (a spawn target): grade jobs until the sentinel or the pipe closes."""
    confine(address_space)
    # Imported here, after the limits, so the GL driver is loaded inside them.
    from grader.assignment import load_assignment
    from grader.context import create_context
    from grader.errors import GraderError
    from grader.grade import Grader

    try:
        gl = create_context(renderer, 1)
    except GraderError as exc:  # no renderer: the pool says why, without a traceback
        conn.send(("failed", os.getpid(), str(exc)))
        return
    graders: dict[str, Grader] = {}
    try:
        for path in assignment_paths:
            try:
                grader = Grader(load_assignment(Path(path)), gl=gl)
                # The references' and catalogued mistakes' compiles and first draws are the grader's work:
                # done before "ready", they are never counted in a student's CPU budget.
                grader.warm()
            except GraderError as exc:  # a broken assignment: the pool says which, without a traceback
                conn.send(("failed", os.getpid(), f"{path}: {exc}"))
                return
            graders[grader.assignment.id] = grader
        conn.send(("ready", os.getpid(), gl.info.describe()))
        _grade_jobs(conn, graders)
    finally:
        gl.release()  # the graders share it: released once
        conn.close()


class _Reporter:
    """Tells the pool what the worker is on, for the job being graded."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.job_id = 0

    def send(self, kind: str, payload: Any) -> None:
        """One message about the current job."""
        self.conn.send((kind, self.job_id, payload))

    def progress(self, program: str, step: str) -> None:
        """The grader's progress callback: before each compile and check of a student's program."""
        self.send("progress", (program, step))

    def phase(self, name: str) -> None:
        """The grader's timing hook: ``Grader.grade`` runs the whole document, hints included, in its "encode"
        phase, after the last check of the last program, so that is where the student's time ends."""
        if name == "encode":
            self.send("progress", (None, "hints"))


def _grade_jobs(conn: Connection, graders: dict[str, Grader]) -> None:
    reporter = _Reporter(conn)
    for grader in graders.values():
        grader.timings = Timings(on_phase=reporter.phase)
    while True:
        try:
            message = conn.recv()
        except EOFError:
            break
        if message is None:
            break
        reporter.job_id, request, skip = message
        try:
            document = _grade(_grader_for(graders, request), request, skip, reporter)
        except AssignmentMismatch as exc:  # not a failure of the grader's code: no traceback
            reporter.send("refused", str(exc))
        except Exception:  # the grader's own fault: reported to the pool, which fails the future
            reporter.send("failed", traceback.format_exc())
        else:
            reporter.send("done", document)


def _grader_for(graders: dict[str, Grader], wanted: GradeRequest) -> Grader:
    """The grader of the job's assignment at the job's version; AssignmentMismatch when this worker has none."""
    grader = graders.get(wanted.assignment)
    if grader is None:
        raise AssignmentMismatch(f"this worker does not hold assignment {wanted.assignment!r} "
                                 f"(it holds {', '.join(sorted(graders)) or 'none'})")
    if grader.assignment.version != wanted.version:
        raise AssignmentMismatch(f"assignment {wanted.assignment!r}: the job asks for version {wanted.version}, "
                                 f"this worker holds {grader.assignment.version}; it was not graded")
    return grader


def _grade(grader: Grader, request: GradeRequest, skip: dict[str, tuple[str, str]], reporter: _Reporter
           ) -> dict[str, Any]:
    """Read the submission and grade it, as ``Grader.grade_paths`` and ``grade_files`` do, telling the pool
    which programs it holds (their CPU shares depend on how many are still to run)."""
    from grader.grade import invalid_result  # loaded with the GL driver, in serve

    assignment = grader.assignment
    starter = SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source)
    is_lighting = partial(is_lighting_uniform, assignment)
    try:
        if request.paths is not None:
            submission = load_submission(list(request.paths), starter, is_lighting)
        else:
            submission = load_submission_bytes(list(request.files), starter, is_lighting)
    except SubmissionError as exc:
        return invalid_result(assignment, exc, grader.gl.info.describe()).to_json()
    reporter.send("programs", [p.name for p in submission.programs])
    return grader.grade(submission, request.images, skip, reporter.progress).to_json()
