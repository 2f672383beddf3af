"""Names and Role Provisioning: the course's members imported as students (learners) of the roster."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from server.lti.accounts import student_for, user_for
from server.lti.ags import PlatformCallFailed, PlatformClient
from server.lti.messages import SCOPE_MEMBERSHIP, teaches
from server.lti.models import Platform, ResourceLink

MEMBERSHIPS = "application/vnd.ims.lti-nrps.v2.membershipcontainer+json"
MAX_PAGES = 100  # a course of 100 pages of members is far beyond any class; a loop of "next" links ends here
LEARNER = "http://purl.imsglobal.org/vocab/lis/v2/membership#Learner"


@dataclass(frozen=True)
class Member:
    """A course member as the platform lists them."""

    sub: str
    name: str
    email: str
    roles: list[str]
    active: bool


def _member(entry: dict[str, Any]) -> Member | None:
    sub = entry.get("user_id")
    if not isinstance(sub, str) or not sub:
        return None
    roles = [r for r in entry.get("roles", []) if isinstance(r, str)] if isinstance(entry.get("roles"), list) else []
    name = entry.get("name") if isinstance(entry.get("name"), str) else ""
    email = entry.get("email") if isinstance(entry.get("email"), str) else ""
    return Member(sub, str(name), str(email), roles, entry.get("status", "Active") == "Active")


def members(db: Session, client: PlatformClient, platform: Platform, url: str) -> list[Member]:
    """Every member of the course (following ``Link: rel="next"`` pages)."""
    found: list[Member] = []
    next_url: str | None = url
    for _ in range(MAX_PAGES):
        if next_url is None:
            break
        answer = client.call(db, platform, [SCOPE_MEMBERSHIP], "GET", next_url, headers={"Accept": MEMBERSHIPS})
        body = answer.json()
        entries = body.get("members") if isinstance(body, dict) else None
        if not isinstance(entries, list):
            raise PlatformCallFailed(f"the membership service {next_url} answered without members")
        found += [m for m in (_member(e) for e in entries if isinstance(e, dict)) if m is not None]
        next_url = answer.links.get("next", {}).get("url")
    return found


def import_members(db: Session, client: PlatformClient, link: ResourceLink) -> list[str]:
    """Add the link's course's active learners to the roster (as their launches would); their student ids."""
    platform = db.get(Platform, link.platform_id)
    if platform is None or not link.nrps_url:
        raise PlatformCallFailed("this link's launch gave no names and roles service")
    imported = []
    for member in members(db, client, platform, link.nrps_url):
        if member.active and not teaches(member.roles):
            user = user_for(db, platform.id, member.sub, member.name, member.email, member.roles)
            imported.append(student_for(db, user).id)
    return imported
