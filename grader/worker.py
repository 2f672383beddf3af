"""One grading worker: a spawned process with its own GL context, grading jobs from a pipe until told to stop.

The protocol on the pipe (all pickled tuples):
  worker -> pool  ("ready", pid, renderer) once the Grader exists; per job ("progress", job_id, (program, step))
                  before each compile and check, then ("done", job_id, document) or
                  ("failed", job_id, traceback text);
  pool -> worker  (job_id, request, skip) per job: request is {"files": [(name, bytes)]} or
                  {"paths": [str]}, with "images": str | None; skip maps a program to the (status, message) it
                  ends with unrun; None to stop.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
import signal
import traceback
from multiprocessing.connection import Connection
from pathlib import Path

GIB = 1024 ** 3
# Measured on llvmpipe (2 cores, threads=1): a warm worker grading the example peaks at 0.75 GiB of
# address space (VmPeak) but only 190 MiB resident (VmHWM); LLVM reserves the rest without touching it.
# 4 GiB leaves room for a fair student program and stops a runaway one before it can take the machine down.
DEFAULT_ADDRESS_SPACE = 4 * GIB
_PR_SET_PDEATHSIG = 1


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
    # The pool, not the terminal, decides when a worker stops: Ctrl-C reaches the parent only.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def serve(conn: Connection, assignment_path: str, renderer: str | None, address_space: int | None) -> None:
    """The worker's entry point (a spawn target): grade jobs until the sentinel or the pipe closes."""
    confine(address_space)
    # Imported here, after the limits, so the GL driver is loaded inside them.
    from grader.assignment import load_assignment
    from grader.errors import GraderError
    from grader.grade import Grader

    try:
        grader = Grader(load_assignment(Path(assignment_path)), backend=renderer, threads=1)
    except GraderError as exc:  # no renderer, a broken assignment: the pool says why, without a traceback
        conn.send(("failed", os.getpid(), str(exc)))
        return
    conn.send(("ready", os.getpid(), grader.gl.info.describe()))
    try:
        while True:
            try:
                message = conn.recv()
            except EOFError:
                break
            if message is None:
                break
            job_id, request, skip = message

            def progress(program: str, step: str, job_id: int = job_id) -> None:
                conn.send(("progress", job_id, (program, step)))

            try:
                images = Path(request["images"]) if request.get("images") else None
                if "paths" in request:
                    result = grader.grade_paths([Path(p) for p in request["paths"]], images, skip, progress)
                else:
                    result = grader.grade_files(request["files"], images, skip, progress)
                document = result.to_json()
            except Exception:  # the grader's own fault: reported to the pool, which fails the future
                conn.send(("failed", job_id, traceback.format_exc()))
            else:
                conn.send(("done", job_id, document))
    finally:
        grader.close()
        conn.close()
