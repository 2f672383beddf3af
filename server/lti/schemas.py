"""The LTI API's request and answer bodies."""

from __future__ import annotations

import datetime as dt
from typing import Literal

from pydantic import BaseModel, Field


class PlatformCreate(BaseModel):
    """A platform registration (values from the LMS's tool registration page)."""

    name: str = Field(default="", max_length=200)
    issuer: str = Field(max_length=500, description="the platform's issuer (iss), e.g. https://moodle.example.edu")
    client_id: str = Field(min_length=1, max_length=500)
    auth_url: str = Field(max_length=2000, description="OIDC authentication request URL")
    token_url: str = Field(max_length=2000, description="OAuth2 access token URL")
    jwks_url: str = Field(max_length=2000, description="the platform's public keyset URL")
    deployment_ids: list[str] = Field(min_length=1, max_length=100)


class PlatformPublic(BaseModel):
    """A registered platform."""

    id: int
    name: str
    issuer: str
    client_id: str
    auth_url: str
    token_url: str
    jwks_url: str
    deployment_ids: list[str]


PostState = Literal["idle", "sent", "pending", "retrying", "failed"]


class ScorePostPublic(BaseModel):
    """A student's grade post to an LMS line item: ``state`` is sent, pending, retrying or failed."""

    id: int
    student: str | None
    assignment: str
    resource_link_id: str
    state: PostState
    attempts: int
    next_try: dt.datetime | None
    last_error: str | None
    sent_score: float | None
    done_at: dt.datetime | None


class ScoreMode(BaseModel):
    """Which score of a student's submissions goes to the gradebook (after the late penalty)."""

    mode: Literal["latest", "best"]


class RosterImported(BaseModel):
    """The students an NRPS roster import added or updated."""

    students: list[str]
