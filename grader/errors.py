"""Typed exceptions of the grading library.

Student faults (a submission that cannot be graded) and grader faults (a broken assignment, a missing
renderer) are different classes, so front ends can blame the right party.
"""

from __future__ import annotations


class GraderError(Exception):
    """Base class of every error this library raises on purpose."""


class RendererUnavailable(GraderError):
    """The requested OpenGL backend cannot be created on this machine."""


class AssignmentError(GraderError):
    """An assignment, scene or manifest file is invalid; the message names the file and key."""

    def __init__(self, path: str, key: str, problem: str) -> None:
        self.path = path
        self.key = key
        self.problem = problem
        where = f"{path}: {key}" if key else path
        super().__init__(f"{where}: {problem}")


class SubmissionError(GraderError):
    """A submission cannot be read as shaders (student fault); the message says what to change."""

    def __init__(self, text: str, file: str | None = None, line: int | None = None) -> None:
        self.text = text
        self.file = file
        self.line = line
        where = f"{file}:{line}: " if file and line else (f"{file}: " if file else "")
        super().__init__(f"{where}{text}")


class WorkerFailed(GraderError):
    """A worker raised while grading (the grader's fault, never the student's); carries its traceback."""


class WorkerStartError(GraderError):
    """A worker process could not create its grader (no renderer, a broken assignment, ...)."""


class AssignmentMismatch(WorkerFailed):
    """A job names an assignment (or a version of it) its worker does not hold: it is not graded."""


class ResultDocumentError(GraderError):
    """A stored or received result document does not have the documented shape (grader/results.py)."""
