"""Checking an assignment folder as an instructor authors it: load it, lint it, render and grade every program.

1. the manifest, scenes and reference shaders load and validate (``load_assignment``; errors name file
   and key), and the checks that need no GL pass (``grader.lints.static_problems``);
2. in a watched worker process, step by step (``grader.lints.rendered_problems``): the starter, every
   reference and every mistake variant compile; each reference passes its own checks, saturates no
   check and reads only declared uniforms; ``vary`` and ``independent`` alternatives do what they
   claim; no check's term is about zero; every catalogued mistake fails its tasks and differs from the
   others; with ``mutants``, the mutation report of the reference programs and their checked-in list;
3. a step (one program's compile or grading, one task's renders, one mistake's or mutant's grading)
   that uses more than ``step_seconds`` of CPU is stopped and reported as a problem at its key, as is a
   worker that dies (a driver crash): an endless loop in a reference never hangs the validator;

and the preview images (student = reference, reference, diff) of every check are written per program.
"""

from __future__ import annotations

import multiprocessing
import time
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentError, GraderError, WorkerStartError
from grader.lints import Problem, manifest_of, static_problems
from grader.timing import process_cpu_seconds

__all__ = ["Problem", "Validation", "check_folder", "validate"]

STEP_SECONDS = 60.0  # CPU seconds one step may use: a reference's full grading takes a few
START_SECONDS = 120.0  # wall seconds the worker may take to import and create its GL context
BACKSTOP_FACTOR = 5  # wall seconds of a step, in units of step_seconds, for a worker that waits without CPU
_POLL = 0.1


@dataclass
class Validation:
    """What validating a folder found: the assignment (None when it does not load), the problems (none:
    valid) and, when the mutation report ran, its summary text."""

    assignment: Assignment | None
    problems: list[Problem] = field(default_factory=list)
    summary: str | None = None


def validate(path: Path, previews: Path, renderer: str | None = None, step_seconds: float = STEP_SECONDS
             ) -> tuple[Assignment | None, list[Problem]]:
    """Validate the assignment at ``path``, writing previews under ``previews/<program>/<task>/``.

    Returns:
        The assignment (None when it does not load) and every problem found (empty: valid).
    """
    found = check_folder(path, previews, renderer, step_seconds)
    return found.assignment, found.problems


def check_folder(path: Path, previews: Path, renderer: str | None = None, step_seconds: float = STEP_SECONDS,
                 mutants: bool = False) -> Validation:
    """``validate``, and with ``mutants`` the mutation report when nothing else is wrong.

    Raises:
        WorkerStartError: the worker could not create its GL context (no renderer).
    """
    try:
        assignment = load_assignment(path)
    except AssignmentError as exc:
        return Validation(None, [Problem(exc.path, exc.key, exc.problem)])
    except (GraderError, OSError, ValueError) as exc:
        return Validation(None, [Problem(str(path / "assignment.toml"), "", str(exc))])
    found = Validation(assignment, static_problems(assignment))
    _Watch(assignment, step_seconds).run(found, previews, renderer, mutants)
    return found


class _Watch:
    """Runs the rendered checks in a spawned worker, one step at a time under a CPU budget."""

    def __init__(self, assignment: Assignment, step_seconds: float) -> None:
        self.assignment = assignment
        self.step_seconds = step_seconds
        self.key, self.doing = "", "starting the renderer"
        self.cpu, self.since = 0.0, time.monotonic()

    def run(self, found: Validation, previews: Path, renderer: str | None, mutants: bool) -> None:
        """Start the worker and collect its problems (and summary) into ``found`` until it is done."""
        context = multiprocessing.get_context("spawn")  # never fork: a forked GL context is undefined
        parent, child = context.Pipe()
        process = context.Process(target=serve, args=(child, str(self.assignment.root), str(previews), renderer,
                                                      mutants and not found.problems), daemon=True)
        process.start()
        child.close()  # so the parent's end reads EOF when the worker dies
        try:
            self._collect(found, parent, process)
        finally:
            process.kill()
            process.join()
            parent.close()

    def _collect(self, found: Validation, conn: Connection, process: Any) -> None:
        started = False
        while True:
            if not conn.poll(_POLL):
                stopped = self._overrun(process.pid, started)
                if stopped:
                    found.problems.append(self._problem(stopped))
                    return
                continue
            try:
                kind, payload = conn.recv()
            except (EOFError, OSError):
                process.join(5)
                found.problems.append(self._problem(f"the renderer died (exit code {process.exitcode}) while "
                                                    f"{self.doing}: a driver crash?"))
                return
            if kind == "failed":
                raise WorkerStartError(f"the validator's renderer did not start: {payload}")
            if kind == "step":
                started = True
                self.key, self.doing = payload
                self.cpu, self.since = self._cpu_of(process.pid), time.monotonic()
            elif kind == "problem":
                found.problems.append(payload)
            elif kind == "summary":
                found.summary = payload
            elif kind == "error":
                found.problems.append(self._problem(f"the validator failed while {self.doing}: {payload}"))
                return
            elif kind == "done":
                return

    def _overrun(self, pid: int, started: bool) -> str | None:
        """Why the current step is stopped, or None while it may go on."""
        waited = time.monotonic() - self.since
        if not started:
            if waited > START_SECONDS:
                raise WorkerStartError(f"the validator's renderer did not start within {START_SECONDS:g} s")
            return None
        if self._cpu_of(pid) - self.cpu > self.step_seconds:
            return (f"{self.doing} did not finish within {self.step_seconds:g} CPU seconds (an endless or very "
                    "heavy loop?); the checks after it were not run")
        if waited > BACKSTOP_FACTOR * self.step_seconds:
            return f"{self.doing} did not finish within {waited:.0f} s; the checks after it were not run"
        return None

    @staticmethod
    def _cpu_of(pid: int) -> float:
        try:
            return process_cpu_seconds(pid)
        except OSError:  # reaped: its death is read from the pipe next
            return 0.0

    def _problem(self, text: str) -> Problem:
        return Problem(manifest_of(self.assignment), self.key, text)


def serve(conn: Connection, path: str, previews: str, renderer: str | None, mutants: bool) -> None:
    """The worker's entry point (a spawn target): send each step, problem and the summary, then ``done``."""
    from grader.context import create_context
    from grader.grade import Grader
    from grader.lints import rendered_problems

    try:
        gl = create_context(renderer, 1)
    except GraderError as exc:
        conn.send(("failed", str(exc)))
        return
    grader = Grader(load_assignment(Path(path)), gl=gl, hints=False)
    try:
        problems = 0
        for problem in rendered_problems(grader, Path(previews), lambda key, text: conn.send(("step", (key, text)))):
            problems += 1
            conn.send(("problem", problem))
        if mutants and not problems:
            _mutation_report(grader, conn)
        conn.send(("done", None))
    except Exception as exc:  # the validator's own failure: reported at the step it happened in
        conn.send(("error", repr(exc)))
    finally:
        grader.close()
        conn.close()


def _mutation_report(grader: Any, conn: Connection) -> None:
    """The mutation report of every reference program, with the checked-in list; its failures as problems."""
    from grader.mutants import MUTANTS_FILE, analyse, checked_in_verdict, format_summary, load_mutant_file, mutants_of

    assignment = grader.assignment
    listed_file = assignment.root / MUTANTS_FILE
    listed = load_mutant_file(listed_file, assignment) if listed_file.is_file() else []
    report = analyse(grader, mutants_of(assignment), listed,
                     before=lambda what: conn.send(("step", (MUTANTS_FILE, f"grading {what}"))))
    conn.send(("summary", format_summary(report)))
    for index, result in enumerate(report.checked_in):
        verdict = checked_in_verdict(result)
        if verdict in ("UNEXPECTED SURVIVOR", "stillborn"):
            text = (f"must fail {', '.join(result.mutant.kills)}; fails "
                    f"{', '.join(sorted(result.failed_tasks)) or 'nothing'}" if verdict != "stillborn"
                    else f"does not compile: {result.message}")
            conn.send(("problem", Problem(str(listed_file), f"mutants[{index}] ({result.mutant.name})",
                                          f"{verdict.lower()}: {text}")))
