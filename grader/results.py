"""The result document: one JSON shape for the CLI, the REST API and batch ``results.jsonl``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Literal

Severity = Literal["error", "warning", "info"]

# How a task's term is told apart from the rest of the image, as the document reports it.
# Per task, ``isolation`` lists the manifest's quantities:
#   difference    the term is the part of the image multiplied by all of these: the grader renders every
#                 combination of them on and set to zero and sums the renders with alternating signs;
#   vary          quantities the term also depends on: a check whose term fails by a constant is rendered
#                 again with each changed, and the differences of the renders are compared;
#   independent   quantities the term does not depend on: a NaN that changing one removes is another
#                 term's, and the pixel is judged in the render where it is a number;
#   explained_by  the tasks whose failure explains what another term leaks into the task's factors, by
#                 kind: "constant" (a constant the `vary` quantities do not change) and "independent"
#                 (a part that changes with an `independent` quantity); that task is charged for it.
# Per check, ``isolation`` says what the verdict was judged on:
ISOLATION = {
    "image": "the whole image matched a reference: every term is right in this situation (one render)",
    "term": "the task's own term (the sum over `difference`), against the reference's",
    "varied": "the term is the reference's plus what another term leaks into the task's factors (a constant "
              "the `vary` quantities do not change, a part that moves with an `independent` one); with that "
              "left out, the renders and their differences matched, and a task of `explained_by` fails "
              "and is charged for it",
}
# Per task, ``state`` says what the verdict means for the student (``passed`` stays the boolean it was):
#   passed         every check passed (or, with partial credit, the task earned all its points);
#   failed         the task was attempted and fails (a wrong attempt at a bonus task is failed too);
#   not_attempted  a bonus task that no graded program of the submission attempts: the task has attempt
#                  rules in the manifest (``attempt_uniforms``, ``attempt_words``) and no program reads one
#                  of those uniforms or has one of those words in its file names or in its fragment
#                  shader's code outside comments and uniform declarations.  It earns nothing, gets no hint
#                  and one message saying how that was decided.
TaskState = Literal["passed", "failed", "not_attempted"]
# Per failing task, ``measurements`` lists the parameters of the reference's formula that its failing
# checks measure (grader/measure.py): ``family`` (gain, offset, exponent, falloff, gamma), the
# ``quantity`` in words, the median ``value`` and the reference's ``expected`` one, their ``range`` and
# ``checks`` (name, value, expected), ``holds_in`` of ``measured_in`` checks, the median share of
# ``pixels`` the fitted model reproduces, and ``confidence`` (holds_in / measured_in × pixels).  The
# task's hint names the first one (id ``measured:<family>``) when no catalogued mistake explains it.
Status = Literal["graded", "compile_error", "link_error", "invalid_submission", "timeout", "crashed"]


@dataclass(frozen=True)
class Message:
    """A note for the student, tied to a file and line where there is one."""

    severity: Severity
    text: str
    file: str | None = None
    line: int | None = None
    column: int | None = None
    source_line: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The message as a JSON object (absent positions are omitted)."""
        out: dict[str, Any] = {"severity": self.severity}
        for key in ("file", "line", "column"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        out["text"] = self.text
        if self.source_line is not None:
            out["source_line"] = self.source_line
        return out


@dataclass(frozen=True)
class CheckResult:
    """One check of one task: a scene, its uniform values, and whether the image matched."""

    name: str
    scene: str
    passed: bool
    match: float
    uniforms: dict[str, Any]
    camera: dict[str, Any]
    reference: str | None = None
    largest_cluster: int = 0
    message: str | None = None
    # What the verdict was judged on (see ISOLATION): "image", "term" or "varied".
    isolation: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The check as a JSON object."""
        out: dict[str, Any] = {
            "name": self.name,
            "scene": self.scene,
            "passed": self.passed,
            "match": round(self.match, 4),
            "largest_cluster": self.largest_cluster,
            "reference": self.reference,
            "uniforms": self.uniforms,
            "camera": self.camera,
        }
        if self.isolation is not None:
            out["isolation"] = self.isolation
        if self.message:
            out["message"] = self.message
        return out


@dataclass(frozen=True)
class TaskResult:
    """One task's verdict, credited from the best program for it."""

    id: str
    title: str
    passed: bool
    score: float
    points: float
    max_points: float
    bonus: bool
    program: str | None
    checks: tuple[CheckResult, ...] = ()
    messages: tuple[str, ...] = ()
    hint: dict[str, str] | None = None
    # How the task's term is isolated (see ISOLATION): the manifest's quantities, one list per role.
    isolation: dict[str, Any] | None = None
    # Parameters of the reference's formula measured in the failing checks (see ``measurements`` above).
    measurements: tuple[dict[str, Any], ...] = ()
    state: TaskState | None = None  # None: derived from ``passed``

    @property
    def verdict(self) -> TaskState:
        """``passed``, ``failed`` or ``not_attempted`` (see TaskState)."""
        return self.state or ("passed" if self.passed else "failed")

    def to_json(self) -> dict[str, Any]:
        """The task as a JSON object."""
        out: dict[str, Any] = {
            "id": self.id,
            "title": self.title,
            "passed": self.passed,
            "state": self.verdict,
            "score": round(self.score, 4),
            "points": self.points,
            "max_points": self.max_points,
            "bonus": self.bonus,
            "program": self.program,
            "checks": [c.to_json() for c in self.checks],
            "messages": list(self.messages),
            "hint": self.hint,
        }
        if self.isolation is not None:
            out["isolation"] = self.isolation
        if self.measurements:
            out["measurements"] = list(self.measurements)
        return out


@dataclass(frozen=True)
class GradeResult:
    """The whole result document of one submission."""

    status: Status
    score: float
    max_score: float
    bonus_score: float
    tasks: tuple[TaskResult, ...]
    messages: tuple[Message, ...]
    renderer: str
    assignment_id: str
    assignment_version: str
    programs: tuple[dict[str, Any], ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        """The document as plain JSON types, in a fixed key order."""
        return {
            "status": self.status,
            "score": round(self.score, 4),
            "max_score": self.max_score,
            "bonus_score": round(self.bonus_score, 4),
            "tasks": [t.to_json() for t in self.tasks],
            "messages": [m.to_json() for m in self.messages],
            "programs": list(self.programs),
            "renderer": self.renderer,
            "assignment": {"id": self.assignment_id, "version": self.assignment_version},
        }

    def dumps(self) -> str:
        """Serialise byte-for-byte deterministically."""
        return dumps_document(self.to_json())


def dumps_document(document: dict[str, Any]) -> str:
    """The one serialisation of a result document (CLI ``--json``, ``results.jsonl`` lines aside)."""
    return json.dumps(document, indent=2, sort_keys=False, ensure_ascii=False) + "\n"
