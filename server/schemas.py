"""The HTTP edge's models (pydantic), named by role."""

from __future__ import annotations

import datetime as dt
from typing import Any

from pydantic import BaseModel, Field


class SourceFileIn(BaseModel):
    """One shader file sent as JSON."""

    name: str = Field(max_length=500, examples=["phong.frag"])
    content: str = Field(examples=["#version 330 core\n..."])


class SubmissionCreate(BaseModel):
    """A submission sent as JSON instead of multipart."""

    assignment: str = Field(default="exercise4", max_length=100)
    student: str | None = Field(default=None, max_length=200)
    files: list[SourceFileIn] = Field(min_length=1, max_length=50)
    callback_url: str | None = Field(default=None, max_length=2000)


class SubmissionAccepted(BaseModel):
    """The answer to an accepted submission (202)."""

    id: str
    status: str
    status_url: str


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
    result: dict[str, Any] | None = None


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
    """An assignment: tasks, points, the interface with published defaults, the starter vertex shader."""

    id: str
    title: str
    version: str
    max_score: float
    tasks: list[TaskPublic]
    interface: list[UniformPublic]
    starter_vertex: str
