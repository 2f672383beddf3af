"""The result document: one JSON shape for the CLI, the REST API and batch ``results.jsonl``."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar, cast, get_args

from grader.errors import ResultDocumentError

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
STATUSES: tuple[Status, ...] = get_args(Status)
T = TypeVar("T")


def _read(kind: str, data: Any, build: Callable[[Mapping[str, Any]], T]) -> T:
    """``build(data)``, a missing key or a wrong type said as a ResultDocumentError naming the part."""
    if not isinstance(data, Mapping):
        raise ResultDocumentError(f"a result document's {kind} is not an object: {data!r:.80}")
    try:
        return build(data)
    except KeyError as exc:
        raise ResultDocumentError(f"a result document's {kind} has no {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ResultDocumentError(f"a result document's {kind} is malformed: {exc}") from None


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

    @classmethod
    def from_json(cls, data: Any) -> Message:
        """The message of a document's JSON object (the inverse of ``to_json``)."""
        return _read("message", data, lambda d: cls(
            severity=d["severity"], text=str(d["text"]), file=d.get("file"), line=d.get("line"),
            column=d.get("column"), source_line=d.get("source_line")))

    @property
    def where(self) -> str:
        """``file:line:column`` as far as they are known ("" for a message about no file)."""
        return ":".join(str(v) for v in (self.file, self.line, self.column) if v is not None)

    def describe(self) -> str:
        """``severity: file:line:column: text`` and the offending source line below it, as tools print it."""
        text = f"{self.severity}: {self.where + ': ' if self.where else ''}{self.text}"
        return text + (f"\n    | {self.source_line}" if self.source_line is not None else "")


@dataclass(frozen=True)
class CheckResult:
    """One check of one task: a scene, its uniform values, and whether the image matched.

    ``uniforms`` maps each quantity to a number, a list (a vector, or an array's elements one after the
    other) or, for a ``sampler2D`` quantity, the id of the texture it was bound to.
    """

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

    @classmethod
    def from_json(cls, data: Any) -> CheckResult:
        """The check of a document's JSON object (the inverse of ``to_json``)."""
        return _read("check", data, lambda d: cls(
            name=str(d["name"]), scene=str(d["scene"]), passed=bool(d["passed"]), match=float(d["match"]),
            uniforms=dict(d.get("uniforms") or {}), camera=dict(d.get("camera") or {}), reference=d.get("reference"),
            largest_cluster=int(d.get("largest_cluster", 0)), message=d.get("message"), isolation=d.get("isolation")))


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

    @classmethod
    def from_json(cls, data: Any) -> TaskResult:
        """The task of a document's JSON object (the inverse of ``to_json``)."""
        return _read("task", data, lambda d: cls(
            id=str(d["id"]), title=str(d.get("title", d["id"])), passed=bool(d["passed"]), score=float(d["score"]),
            points=float(d["points"]), max_points=float(d["max_points"]), bonus=bool(d.get("bonus", False)),
            program=d.get("program"), checks=tuple(CheckResult.from_json(c) for c in d.get("checks") or ()),
            messages=tuple(str(m) for m in d.get("messages") or ()), hint=d.get("hint"),
            isolation=d.get("isolation"), measurements=tuple(d.get("measurements") or ()),
            state=_state(d.get("state"))))


def _state(value: Any) -> TaskState | None:
    """A document's task ``state`` (absent in documents older than it: None, derived from ``passed``)."""
    if value is None or value in get_args(TaskState):
        return cast("TaskState | None", value)
    raise ValueError(f"unknown task state {value!r}")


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

    @classmethod
    def from_json(cls, data: Any) -> GradeResult:
        """The result of a document (``to_json``'s, as stored, sent or read from ``results.jsonl``), checked:
        a missing key, a wrong type or an unknown status is a ResultDocumentError.  Keys added to the shape
        later default, so older stored documents still read."""
        def build(d: Mapping[str, Any]) -> GradeResult:
            if d["status"] not in STATUSES:
                raise ValueError(f"unknown status {d['status']!r}")
            assignment = d.get("assignment") or {}
            return cls(status=d["status"], score=float(d["score"]), max_score=float(d["max_score"]),
                       bonus_score=float(d.get("bonus_score", 0.0)),
                       tasks=tuple(TaskResult.from_json(t) for t in d["tasks"]),
                       messages=tuple(Message.from_json(m) for m in d.get("messages") or ()),
                       renderer=str(d.get("renderer", "")), assignment_id=str(assignment.get("id", "")),
                       assignment_version=str(assignment.get("version", "")),
                       programs=tuple(d.get("programs") or ()))
        return _read("document", data, build)

    @property
    def graded(self) -> bool:
        """Whether the submission was graded (not refused or failed before its tasks were scored)."""
        return self.status == "graded"


def dumps_document(document: dict[str, Any]) -> str:
    """The one serialisation of a result document (CLI ``--json``, ``results.jsonl`` lines aside)."""
    return json.dumps(document, indent=2, sort_keys=False, ensure_ascii=False) + "\n"
