"""shadergrade's grading library: renders student GLSL headlessly and scores it against references.

Its public face is ``__all__``: the service and other front ends import these names from the package
(``from grader import GradingPool, GradeResult``), not from the modules that define them.  Each loads on
first use (PEP 562 ``__getattr__``), so ``import grader`` stays cheap for a command that needs none of them
(``shadergrade --help``, a worker process starting).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# Name -> the module that defines it.
_PUBLIC = {
    "Assignment": "grader.assignment", "Check": "grader.assignment", "builtin_assignments_dir": "grader.assignment",
    "describe_values": "grader.assignment", "find_assignment": "grader.assignment",
    "load_assignment": "grader.assignment",
    "package_dir": "grader.bundled",
    "safe_cell": "grader.csvsafe",
    "content_hash": "grader.digest",
    "AssignmentError": "grader.errors", "AssignmentMismatch": "grader.errors", "GraderError": "grader.errors",
    "RendererUnavailable": "grader.errors", "ResultDocumentError": "grader.errors",
    "SubmissionError": "grader.errors", "WorkerFailed": "grader.errors", "WorkerStartError": "grader.errors",
    "Grader": "grader.grade", "ungraded_result": "grader.grade",
    "IMAGE_KINDS": "grader.images", "image_name": "grader.images",
    "GradingPool": "grader.pool",
    "CheckResult": "grader.results", "GradeResult": "grader.results", "Message": "grader.results",
    "TaskResult": "grader.results", "dumps_document": "grader.results",
    "NotReproducible": "grader.shadered", "Project": "grader.shadered", "check_project": "grader.shadered",
    "starter_project": "grader.shadered",
    "ProgramSource": "grader.submission", "SourceFile": "grader.submission", "read_sources": "grader.submission",
}

__all__ = [
    "IMAGE_KINDS", "Assignment", "AssignmentError", "AssignmentMismatch", "Check", "CheckResult", "GradeResult",
    "Grader", "GraderError", "GradingPool", "Message", "NotReproducible", "ProgramSource", "Project",
    "RendererUnavailable", "ResultDocumentError", "SourceFile", "SubmissionError", "TaskResult", "WorkerFailed",
    "WorkerStartError", "builtin_assignments_dir", "check_project", "content_hash", "describe_values",
    "dumps_document", "find_assignment", "image_name", "load_assignment", "package_dir", "read_sources",
    "safe_cell", "starter_project", "ungraded_result",
]

if TYPE_CHECKING:  # what the type checker sees; at run time __getattr__ imports on first use
    from grader.assignment import Assignment as Assignment
    from grader.assignment import Check as Check
    from grader.assignment import builtin_assignments_dir as builtin_assignments_dir
    from grader.assignment import describe_values as describe_values
    from grader.assignment import find_assignment as find_assignment
    from grader.assignment import load_assignment as load_assignment
    from grader.bundled import package_dir as package_dir
    from grader.csvsafe import safe_cell as safe_cell
    from grader.digest import content_hash as content_hash
    from grader.errors import AssignmentError as AssignmentError
    from grader.errors import AssignmentMismatch as AssignmentMismatch
    from grader.errors import GraderError as GraderError
    from grader.errors import RendererUnavailable as RendererUnavailable
    from grader.errors import ResultDocumentError as ResultDocumentError
    from grader.errors import SubmissionError as SubmissionError
    from grader.errors import WorkerFailed as WorkerFailed
    from grader.errors import WorkerStartError as WorkerStartError
    from grader.grade import Grader as Grader
    from grader.grade import ungraded_result as ungraded_result
    from grader.images import IMAGE_KINDS as IMAGE_KINDS
    from grader.images import image_name as image_name
    from grader.pool import GradingPool as GradingPool
    from grader.results import CheckResult as CheckResult
    from grader.results import GradeResult as GradeResult
    from grader.results import Message as Message
    from grader.results import TaskResult as TaskResult
    from grader.results import dumps_document as dumps_document
    from grader.shadered import NotReproducible as NotReproducible
    from grader.shadered import Project as Project
    from grader.shadered import check_project as check_project
    from grader.shadered import starter_project as starter_project
    from grader.submission import ProgramSource as ProgramSource
    from grader.submission import SourceFile as SourceFile
    from grader.submission import read_sources as read_sources


def __getattr__(name: str) -> Any:
    """A public name, imported from its module on first use."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'grader' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups find it without coming here
    return value
