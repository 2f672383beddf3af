"""The LTI API for instructors: platform registrations, the grade posts and their errors, the roster
import from a course (NRPS), which score goes to the gradebook, and the tool's key rotation; and the
instructor page listing registrations and grade posts."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from sqlalchemy import select

from server import policy, sessions
from server.api.deps import DB, Instructor, ServiceState, instructor_session
from server.lti import keys, nrps, registration
from server.lti.ags import PlatformCallFailed
from server.lti.models import LtiUser, Platform, ResourceLink, ScorePost
from server.lti.routes import Lti, render
from server.lti.schemas import PlatformCreate, PlatformPublic, PostState, RosterImported, ScoreMode, ScorePostPublic
from server.models import AssignmentSettings
from server.web.pages import form_token

router = APIRouter(prefix="/api/v1/lti", tags=["lti"])
LinkId = Annotated[int, Path(ge=1, le=2**31 - 1, description="a resource link's id")]  # an SQL integer


def _public(db: DB, platform: Platform) -> PlatformPublic:
    return PlatformPublic(id=platform.id, name=platform.name, issuer=platform.issuer, client_id=platform.client_id,
                          auth_url=platform.auth_url, token_url=platform.token_url, jwks_url=platform.jwks_url,
                          deployment_ids=registration.deployment_ids(db, platform))


@router.post("/platforms", status_code=201)
def register_platform(body: PlatformCreate, db: DB, who: Instructor) -> PlatformPublic:
    """Register an LMS (or add deployment ids to one registered with the same issuer and client id)."""
    try:
        platform = registration.register(db, registration.PlatformConfig(
            body.name, body.issuer, body.client_id, body.auth_url, body.token_url, body.jwks_url,
            tuple(body.deployment_ids)))
    except registration.RegistrationError as exc:
        raise HTTPException(422, str(exc)) from None
    return _public(db, platform)


@router.get("/platforms")
def platforms(db: DB, who: Instructor) -> list[PlatformPublic]:
    """The registered platforms."""
    return all_platforms(db)


def all_platforms(db: DB) -> list[PlatformPublic]:
    """The registered platforms (the API's answer and the instructor page's table)."""
    return [_public(db, p) for p in db.scalars(select(Platform).order_by(Platform.id))]


def _state(post: ScorePost) -> PostState:
    if post.next_try is not None:
        return "retrying" if post.last_error else "pending"
    if post.last_error:
        return "failed"
    return "sent" if post.done_at is not None else "idle"


@router.get("/posts")
def score_posts(db: DB, who: Instructor, failing: bool = False) -> list[ScorePostPublic]:
    """Every student's grade post to the LMS, with attempts and the last error (``failing``: only those)."""
    return all_posts(db, failing)


def all_posts(db: DB, failing: bool = False) -> list[ScorePostPublic]:
    """The grade posts (the API's answer and the instructor page's table)."""
    rows = db.execute(select(ScorePost, LtiUser, ResourceLink).join(LtiUser, ScorePost.user_id == LtiUser.id)
                      .join(ResourceLink, ScorePost.link_id == ResourceLink.id).order_by(ScorePost.id))
    found = [ScorePostPublic(id=p.id, student=u.student, assignment=link.assignment,
                             resource_link_id=link.resource_link_id, state=_state(p), attempts=p.attempts,
                             next_try=p.next_try, last_error=p.last_error, sent_score=p.sent_score, done_at=p.done_at)
             for p, u, link in rows]
    return [p for p in found if p.state in ("retrying", "failed")] if failing else found


@router.post("/links/{link_id}/roster")
def import_roster(link_id: LinkId, db: DB, lti: Lti, who: Instructor) -> RosterImported:
    """Import the learners of the link's course (Names and Role Provisioning) into the roster."""
    link = db.get(ResourceLink, link_id)
    if link is None:
        raise HTTPException(404, "no such resource link")
    try:
        return RosterImported(students=nrps.import_members(db, lti.client, link))
    except PlatformCallFailed as exc:
        raise HTTPException(502, str(exc)) from None


@router.put("/assignments/{assignment}/score")
def score_mode(assignment: str, body: ScoreMode, db: DB, service: ServiceState, who: Instructor) -> ScoreMode:
    """Send the latest or the best score of each student to the gradebook (both after the late penalty)."""
    if assignment not in service.assignments:
        raise HTTPException(404, "no such assignment")
    rules = db.get(AssignmentSettings, assignment)
    if rules is None:
        rules = policy.rules(db, assignment)
        db.add(rules)
    rules.lti_score = body.mode
    db.commit()
    return body


@router.post("/keys/rotate")
def rotate_key(db: DB, who: Instructor) -> dict[str, str]:
    """Make a new signing key (the old one stays in the JWKS for a week); its kid."""
    return {"kid": keys.rotate(db).kid}


page = APIRouter(include_in_schema=False)


@page.get("/instructor/lti", response_class=HTMLResponse, response_model=None)
def posts_page(request: Request, service: ServiceState, db: DB) -> Response:
    """The instructor's page of LMS registrations and grade posts (retrying and failed ones with their error)."""
    secret = service.settings.secret_key
    token = instructor_session(request, secret, db) if secret is not None else None
    if token is None or secret is None:
        return RedirectResponse("/instructor/login?next=/instructor/lti", status_code=303)
    csrf = form_token(secret, request.cookies.get(sessions.INSTRUCTOR_COOKIE, ""), "instructor")
    return render("lti_posts.html", token=token, csrf=csrf, platforms=all_platforms(db), posts=all_posts(db))
