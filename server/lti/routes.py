"""The LTI endpoints a platform and its browsers use: login initiation, launch, Deep Linking, the JWKS."""

from __future__ import annotations

import logging
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from jinja2 import ChoiceLoader, Environment, PackageLoader

from server import sessions
from server.api.deps import DB, ServiceState
from server.lti import accounts, deeplinking, keys, launch, registration
from server.lti import messages as m
from server.lti.models import Platform
from server.lti.service import LtiService, lti_service
from server.security import PAGES_CSP, origin_of
from server.web.pages import message

log = logging.getLogger(__name__)

router = APIRouter(prefix="/lti", include_in_schema=False)
Lti = Annotated[LtiService, Depends(lti_service)]

# The LTI pages extend the web pages' base.html.
_templates = Environment(loader=ChoiceLoader([PackageLoader("server.lti"), PackageLoader("server.web")]),
                         autoescape=True)


def render(name: str, **context: Any) -> HTMLResponse:
    """An LTI template as an uncached HTML answer."""
    answer = HTMLResponse(_templates.get_template(name).render(**context))
    answer.headers["Cache-Control"] = "no-store"
    return answer


def _rejected(request: Request, exc: launch.LaunchRejected) -> HTMLResponse:
    log.warning("LTI launch rejected (%s): %s: %s", request.url.path, exc.title, exc)
    return message(exc.title, f"{exc} Nothing was signed in.", 400)


async def _params(request: Request) -> dict[str, str]:
    """The query parameters, and on a POST the form fields too (platforms send either)."""
    values = {k: v for k, v in request.query_params.items()}
    if request.method == "POST":
        async with request.form(max_files=0, max_fields=20, max_part_size=64 * 1024) as form:
            values.update({k: v for k, v in form.items() if isinstance(v, str)})
    return values


@router.api_route("/login", methods=["GET", "POST"], response_model=None)
async def login(request: Request, service: ServiceState, db: DB) -> Response:
    """OIDC third-party login initiation: remember a state and nonce, send the browser to the platform."""
    params = await _params(request)
    platform = registration.find(db, params.get("iss", ""), params.get("client_id"))
    if platform is None or not params.get("login_hint"):
        exc = launch.LaunchRejected("This LMS is not registered", f"no platform with issuer {params.get('iss')!r}"
                                    f" and client id {params.get('client_id')!r} is registered (or no login_hint)")
        return _rejected(request, exc)
    aimed = params.get("target_link_uri")
    if aimed and origin_of(aimed) != service.settings.origin:
        return _rejected(request, launch.LaunchRejected(
            "This link points elsewhere", f"the LMS asked to launch {aimed!r}, which is not this tool "
            f"({service.settings.origin}); check the tool URL registered in the LMS (or SHADERGRADE_PUBLIC_URL)"))
    target = launch.login_redirect(db, platform, params["login_hint"], params.get("lti_message_hint"),
                                   f"{service.settings.origin}/lti/launch")
    return RedirectResponse(target, status_code=302)


@router.post("/launch", response_model=None)
async def launch_(request: Request, service: ServiceState, db: DB, lti: Lti) -> Response:
    """The launch: verify the id_token, sign the user in, go to their page (or pick an assignment)."""
    params = await _params(request)
    try:
        message_ = launch.verify(db, lti.keys, params.get("state", ""), params.get("id_token", ""))
        if message_.message_type == m.DEEP_LINKING_REQUEST:
            return _pick(request, service, db, message_)
        return _sign_in(service, db, message_)
    except launch.LaunchRejected as exc:
        return _rejected(request, exc)


def _sign_in(service: ServiceState, db: DB, launched: m.Launch) -> Response:
    secret = service.settings.secret_key
    if secret is None:
        raise launch.LaunchRejected("Sign-in is off", "the service runs without SHADERGRADE_SECRET_KEY")
    platform = db.get(Platform, launched.platform_id)
    assert platform is not None
    user = accounts.user_for(db, platform.id, launched.sub, launched.name, launched.email, launched.roles)
    link = accounts.link_for(db, launched, accounts.assignment_for(db, launched, service.assignments))
    single = len(service.assignments) == 1  # a course of one keeps its old addresses (server/web/student.py)
    # A cookie set by the answer to a cross-site post is kept; the page then goes on from this origin
    # (a meta refresh), so even the instructor's SameSite=Strict cookie goes with the next request.
    if launched.teacher:
        token = accounts.instructor_for(db, platform, user)
        answer = render("lti_continue.html", target="/instructor" if single else f"/a/{link.assignment}/class",
                        platform=platform.name, who=user.name or user.sub)
        answer.set_cookie(sessions.INSTRUCTOR_COOKIE, sessions.open_instructor(db, secret, token),
                          max_age=sessions.INSTRUCTOR_MAX_AGE, httponly=True, samesite="strict",
                          secure=service.settings.https, path="/")
        log.info("LTI launch: instructor %s of %s on link %s", user.sub, platform.name, link.resource_link_id)
        return answer
    student = accounts.student_for(db, user)
    accounts.enrol(db, link, user)
    answer = render("lti_continue.html", target="/" if single else f"/a/{link.assignment}/", platform=platform.name,
                    who=user.name or student.id)
    answer.set_cookie(sessions.COOKIE, sessions.open_student(db, secret, student.id, student.link_digest),
                      max_age=sessions.MAX_AGE, httponly=True, samesite="lax", secure=service.settings.https,
                      path="/")
    log.info("LTI launch: student %s (%s) on link %s", student.id, platform.name, link.resource_link_id)
    return answer


def _pick(request: Request, service: ServiceState, db: DB, launched: m.Launch) -> Response:
    secret = service.settings.secret_key
    if not launched.teacher:
        raise launch.LaunchRejected("Only instructors place assignments", "Deep Linking needs an instructor role")
    if secret is None or launched.deep_link_return_url is None:
        raise launch.LaunchRejected("Deep Linking is off", "the service runs without SHADERGRADE_SECRET_KEY")
    platform = db.get(Platform, launched.platform_id)
    assert platform is not None
    sealed = deeplinking.seal(secret, deeplinking.Request(platform.id, launched.deployment_id,
                                                          launched.deep_link_return_url, launched.deep_link_data))
    return render("lti_pick.html", platform=platform.name, sealed=sealed,
                   assignments=sorted(service.assignments.values(), key=lambda a: a.id))


@router.post("/deep-link", response_model=None)
async def deep_link(request: Request, service: ServiceState, db: DB) -> Response:
    """The instructor's pick: answer the platform with a signed deep linking response (a form they send)."""
    params = await _params(request)
    secret = service.settings.secret_key
    try:
        if secret is None:
            raise launch.LaunchRejected("Deep Linking is off", "the service runs without SHADERGRADE_SECRET_KEY")
        picked = deeplinking.unseal(secret, params.get("request", ""))
        assignment = service.assignments.get(params.get("assignment", ""))
        platform = db.get(Platform, picked.platform_id)
        if assignment is None or platform is None:
            raise launch.LaunchRejected("No such assignment", "choose one of the assignments listed")
    except launch.LaunchRejected as exc:
        return _rejected(request, exc)
    signed = deeplinking.response(db, platform, picked, assignment, f"{service.settings.origin}/lti/launch")
    answer = render("lti_return.html", platform=platform.name, title=assignment.title,
                     return_url=picked.return_url, jwt=signed)
    back = origin_of(picked.return_url) or "'none'"
    answer.headers["Content-Security-Policy"] = PAGES_CSP.replace("form-action 'self'", f"form-action {back}")
    return answer


@router.get("/jwks", response_model=None)
def jwks(db: DB) -> Response:
    """The tool's public keys (what the LMS's "public keyset URL" points to)."""
    return JSONResponse(keys.jwks(db), headers={"Cache-Control": "max-age=300"})
