"""Who a launch is and what it opens: the LTI user as a shadergrade student (or instructor token), stable
by platform + ``sub``, and the resource link as one of the service's assignments."""

from __future__ import annotations

import re

from sqlalchemy import select
from sqlalchemy.orm import Session

from grader import Assignment
from server.auth import create_token
from server.lti.launch import LaunchRejected
from server.lti.messages import Launch
from server.lti.models import LtiUser, Platform, ResourceLink, ScorePost
from server.models import Student, Token, now
from server.students import link_digest, new_link

_PLAIN_SUB = re.compile(r"[A-Za-z0-9._@:-]{1,150}")


def student_id(platform_id: int, sub: str) -> str:
    """The student id of a platform's user: ``lti<platform>-<sub>`` (a digest of ``sub`` if it is unusual)."""
    part = sub if _PLAIN_SUB.fullmatch(sub) else link_digest(sub)[:32]
    return f"lti{platform_id}-{part}"


def user_for(db: Session, platform_id: int, sub: str, name: str, email: str, roles: list[str]) -> LtiUser:
    """The stored LTI user (created on first sight), with name, email and roles as the platform sent them."""
    user = db.scalars(select(LtiUser).where(LtiUser.platform_id == platform_id, LtiUser.sub == sub)).first()
    if user is None:
        user = LtiUser(platform_id=platform_id, sub=sub)
        db.add(user)
    user.name, user.email, user.roles, user.updated_at = name[:300], email[:300], " ".join(roles)[:2000], now()
    return user


def student_for(db: Session, user: LtiUser) -> Student:
    """The user's student row (created with a link, which LTI sessions hang off), name and email refreshed."""
    user.student = user.student or student_id(user.platform_id, user.sub)
    student = db.get(Student, user.student)
    if student is None:
        student = Student(id=user.student)
        new_link(student)  # never shown: the session is tied to it, so regenerating it ends LTI sessions too
        db.add(student)
    student.name, student.email = user.name or student.name, user.email or student.email
    db.commit()
    return student


def instructor_for(db: Session, platform: Platform, user: LtiUser) -> Token:
    """The instructor token of a teaching LTI user (created on first launch; its secret is never shown)."""
    token = db.get(Token, user.token_id) if user.token_id is not None else None
    if token is None or token.revoked_at is not None:
        token, _ = create_token(db, f"LTI {platform.name}: {user.name or user.sub}"[:200], "instructor")
        user.token_id = token.id
    db.commit()
    return token


def assignment_for(db: Session, launch: Launch, assignments: dict[str, Assignment]) -> str:
    """The assignment a resource link opens: its ``assignment`` custom parameter (set by Deep Linking or by
    hand), else the one stored for the link, else the only assignment the service has."""
    chosen = launch.custom.get("assignment")
    if chosen is None:
        stored = db.scalars(select(ResourceLink.assignment).where(
            ResourceLink.platform_id == launch.platform_id,
            ResourceLink.resource_link_id == launch.resource_link_id)).first()
        chosen = stored or (next(iter(assignments)) if len(assignments) == 1 else None)
    if chosen is None:
        raise LaunchRejected("Which assignment?", "this link names no assignment: place it with Deep Linking "
                             "or give it the custom parameter assignment=<id>")
    if chosen not in assignments:
        raise LaunchRejected("No such assignment", f"this link opens assignment {chosen!r}, which the service "
                             f"does not serve (it serves {', '.join(sorted(assignments))})")
    return chosen


def link_for(db: Session, launch: Launch, assignment: str) -> ResourceLink:
    """The stored resource link, its assignment and service URLs refreshed from the launch."""
    link = db.scalars(select(ResourceLink).where(ResourceLink.platform_id == launch.platform_id,
                                                 ResourceLink.resource_link_id == launch.resource_link_id)).first()
    if link is None:
        link = ResourceLink(platform_id=launch.platform_id, resource_link_id=launch.resource_link_id)
        db.add(link)
    if link.assignment != assignment or link.lineitems_url != launch.lineitems_url:
        link.lineitem_url = None  # another column: found or created again at the next post
    link.deployment_id, link.context_id, link.title = launch.deployment_id, launch.context_id, \
        launch.resource_link_title[:500]
    link.assignment, link.lineitems_url = assignment, launch.lineitems_url
    link.lineitem_url = launch.lineitem_url or link.lineitem_url
    link.nrps_url, link.updated_at = launch.nrps_url or link.nrps_url, now()
    db.flush()
    return link


def enrol(db: Session, link: ResourceLink, user: LtiUser) -> None:
    """Give the student a cell in the link's line item (scores are posted there from now on)."""
    db.flush()
    exists = db.scalars(select(ScorePost.id).where(ScorePost.link_id == link.id, ScorePost.user_id == user.id)).first()
    if exists is None and (link.lineitems_url or link.lineitem_url):
        db.add(ScorePost(link_id=link.id, user_id=user.id))
    db.commit()
