"""What the LTI routes hold while the app runs: the platforms' key cache, the platform client, the poster."""

from __future__ import annotations

from dataclasses import dataclass

from fastapi import Request
from sqlalchemy.orm import Session, sessionmaker

from grader import Assignment
from server.config import Settings
from server.lti.ags import PlatformClient, ScorePoster
from server.lti.launch import PlatformKeys


@dataclass
class LtiService:
    """The LTI side of a running service."""

    keys: PlatformKeys
    client: PlatformClient
    poster: ScorePoster | None  # None when the app does not grade (no results, so no scores to post)

    @classmethod
    def create(cls, sessions: sessionmaker[Session], settings: Settings, assignments: dict[str, Assignment],
               posting: bool) -> LtiService:
        """The service's LTI side (its poster not started yet)."""
        poster = ScorePoster(sessions, settings, assignments) if posting else None
        client = poster.client if poster is not None else PlatformClient(settings.lti_timeout)
        return cls(PlatformKeys(settings.lti_timeout), client, poster)


def lti_service(request: Request) -> LtiService:
    """The running service's LTI side."""
    value: LtiService = request.app.state.lti
    return value
