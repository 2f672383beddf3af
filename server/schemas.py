"""The HTTP edge's models (pydantic), named by role."""

from __future__ import annotations

import datetime as dt
import functools
import re
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, Field, StringConstraints, TypeAdapter, ValidationError

# --- one rule per kind of field a caller sends -----------------------------------------------------
# Each length is its column's (server/models.py): PostgreSQL refuses a longer value, and NUL in any text,
# with an error that would otherwise be a 500.  JSON bodies, multipart fields, the roster CSV, query and
# path parameters all go through these types.

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def _printable(value: str) -> str:
    """The value, when it holds no control character (none belongs in an id, a name or a URL)."""
    if _CONTROL.search(value):
        raise ValueError("must not contain control characters (NUL, tab, newline, ...)")
    return value


def _no_slash(value: str) -> str:
    """The value, when it holds no '/' (a student id is a path segment: /api/v1/students/{id})."""
    if "/" in value:
        raise ValueError("must not contain '/'")
    return value


def _text(min_length: int, max_length: int) -> StringConstraints:
    return StringConstraints(min_length=min_length, max_length=max_length)


StudentId = Annotated[str, _text(1, 200), AfterValidator(_printable), AfterValidator(_no_slash)]
AssignmentId = Annotated[str, _text(1, 100), AfterValidator(_printable)]
SubmissionId = Annotated[str, _text(1, 36), AfterValidator(_printable)]  # a UUID
Status = Annotated[str, _text(1, 30), AfterValidator(_printable)]
FileName = Annotated[str, _text(1, 500), AfterValidator(_printable)]
Name = Annotated[str, _text(0, 300), AfterValidator(_printable)]  # a person's name or e-mail address
TokenName = Annotated[str, _text(1, 200), AfterValidator(_printable)]
CallbackUrl = Annotated[str, _text(0, 2000), AfterValidator(_printable)]  # empty: no callback
IdempotencyKey = Annotated[str, _text(1, 200), AfterValidator(_printable)]


@functools.cache
def _adapter(kind: Any) -> TypeAdapter[Any]:
    return TypeAdapter(kind)


def checked(kind: Any, value: str, field: str) -> str:
    """``value`` checked as ``kind`` (one of the types above); ValueError naming the field and the rule."""
    try:
        result: str = _adapter(kind).validate_python(value)
    except ValidationError as exc:
        message = exc.errors(include_url=False)[0]["msg"].removeprefix("Value error, ")
        raise ValueError(f"{field}: {message}") from None
    return result


# --- submissions ------------------------------------------------------------------------------------

class SourceFileIn(BaseModel):
    """One shader file sent as JSON."""

    name: FileName = Field(examples=["phong.frag"])
    content: str = Field(examples=["#version 330 core\n..."])


class SubmissionFields(BaseModel):
    """The fields of a submission besides its files (multipart form fields, or part of the JSON body)."""

    assignment: AssignmentId | None = Field(
        default=None, description="the assignment's id (GET /api/v1/assignments); may be left out only while the "
        "service grades a single assignment")
    student: StudentId | None = Field(default=None, description="the student id (lms and instructor tokens)")
    callback_url: CallbackUrl | None = Field(default=None, description="lms and instructor tokens only")


class SubmissionCreate(SubmissionFields):
    """A submission sent as JSON instead of multipart."""

    files: list[SourceFileIn] = Field(min_length=1, max_length=50)


class SubmissionAccepted(BaseModel):
    """The answer to an accepted submission (202)."""

    id: str
    status: str
    status_url: str
    attempts_remaining: int | None = Field(default=None, description="submissions left under the attempt limit")


class LatePublic(BaseModel):
    """How late a submission was and what that cost; the result document itself is left as graded."""

    days_late: int = Field(description="started days after the due date (a minute late is one day)")
    penalty: float = Field(description="points taken off the document's score")
    score_before: float
    score_after: float


class ResultPublic(BaseModel):
    """One grading of a submission (a regrade adds another)."""

    id: int
    score: float
    status: str
    created_at: dt.datetime
    assignment_version: str


class CheckImages(BaseModel):
    """The feedback image URLs of one check."""

    check: str
    student: str
    reference: str
    diff: str
    composite: str


class SubmissionPublic(BaseModel):
    """A submission as the API shows it: its state and, once graded, the result document."""

    id: str
    assignment: str
    assignment_version: str
    student: str
    status: str
    attempts: int
    created_at: dt.datetime
    queue_position: int | None = None
    files: list[str]
    result: dict[str, Any] | None = Field(
        default=None, description="the result document (grader/results.py): per task `passed`, `state` (passed, "
        "failed, or not_attempted: a bonus task no program attempts), messages, `hint` and `measurements`")
    late: LatePublic | None = Field(default=None, description="set when submitted after the due date")
    attempts_used: int = Field(default=0, description="this student's submissions to this assignment")
    attempts_remaining: int | None = Field(default=None, description="None without an attempt limit")
    results_history: list[ResultPublic] = Field(default_factory=list, description="every grading, oldest first")
    images: dict[str, list[CheckImages]] = Field(default_factory=dict,
                                                 description="feedback image URLs of the shown result, by task")
    current_version: str | None = Field(default=None, description="the version of the assignment the service "
                                        "holds now (None when it no longer serves the assignment)")
    outdated: bool = Field(default=False, description="the shown result was graded with another (older) version "
                           "of the assignment than ``current_version``")


class TaskPublic(BaseModel):
    """A task of an assignment."""

    id: str
    title: str
    points: float
    bonus: bool


class UniformPublic(BaseModel):
    """One row of the interface table."""

    name: str
    type: str
    aliases: list[str]
    description: str
    default: Any = None


class AssignmentPublic(BaseModel):
    """An assignment: tasks, points, the interface with published defaults, the starter shaders."""

    id: str
    title: str
    version: str
    max_score: float
    tasks: list[TaskPublic]
    interface: list[UniformPublic]
    starter_vertex: str
    starter_fragment: str | None = Field(default=None, description="a fragment template, when published")
    starter_files: dict[str, str] = Field(default_factory=dict,
                                          description="download URLs: vertex, fragment, shadered (a project preset)")
    textures: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="the textures a sampler2D quantity can be bound to, by id: file, "
        "colorspace (srgb or linear), wrap, filter, mipmaps and the image's download URL")
    handout: str | None = Field(default=None, description="the handout students read (Markdown), when the "
                                "manifest names one (`handout = \"handout.md\"`)")


LatePolicy = Literal["none", "penalty", "refuse"]
MAX_ATTEMPT_LIMIT = 10_000  # far below the column's 32-bit integer


def _in_utc_range(value: dt.datetime | None) -> dt.datetime | None:
    """The value, when it is still a date once converted to UTC (9999-12-31T23:00-05:00 is not)."""
    if value is not None and value.tzinfo is not None:
        try:
            value.astimezone(dt.UTC)
        except OverflowError:
            raise ValueError("is out of range once converted to UTC") from None
    return value


class AssignmentSettingsUpdate(BaseModel):
    """The rules an instructor sets for an assignment."""

    due_at: Annotated[dt.datetime | None, AfterValidator(_in_utc_range)] = Field(
        default=None, description="ISO 8601; without a zone it is UTC")
    late_policy: LatePolicy = "none"
    penalty_per_day: float = Field(default=0.0, ge=0.0, le=1.0,
                                   description="fraction of the score taken off per started day late (penalty)")
    attempt_limit: int | None = Field(default=None, ge=1, le=MAX_ATTEMPT_LIMIT, description="submissions per student")


class AssignmentSettingsPublic(AssignmentSettingsUpdate):
    """An assignment's rules (the defaults until an instructor sets them)."""

    assignment: str


class RegradePublic(BaseModel):
    """One submission queued again: its score before; the new one appears in ``results_history``."""

    id: str
    status: str
    status_url: str
    previous_score: float | None
    previous_status: str | None


class OutdatedPublic(BaseModel):
    """A submission whose shown result was graded with another version of its assignment than the current."""

    id: str
    student: str
    status: str
    graded_version: str
    current_version: str


class RegradeAccepted(BaseModel):
    """The answer to a regrade (202): the submissions queued again and those left alone."""

    queued: list[RegradePublic]
    skipped: list[str] = Field(default_factory=list, description="already queued or running")


# --- the roster -------------------------------------------------------------------------------------

class RosterStudentIn(BaseModel):
    """One student sent as JSON."""

    id: StudentId
    name: Name = ""
    email: Name = ""


class RosterImport(BaseModel):
    """A roster sent as JSON instead of CSV."""

    students: list[RosterStudentIn] = Field(min_length=1, max_length=5000)
    regenerate: bool = False
