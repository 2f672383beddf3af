"""Deep Linking: an instructor picks an assignment in the LMS, and the tool answers with a signed
``LtiDeepLinkingResponse`` carrying an LTI resource link whose custom parameter names it."""

from __future__ import annotations

import secrets
import time
from dataclasses import dataclass
from typing import Any

import jwt
from sqlalchemy.orm import Session

from grader import Assignment
from server.lti import keys
from server.lti import messages as m
from server.lti.launch import LaunchRejected
from server.lti.models import Platform

REQUEST_LIFETIME = 30 * 60  # seconds an instructor has to pick (30 minutes)
_AUDIENCE = "shadergrade-deep-linking"


@dataclass(frozen=True)
class Request:
    """What the answer to a deep linking request needs of it (sealed into the picking form)."""

    platform_id: int
    deployment_id: str
    return_url: str
    data: str | None


def seal(secret: str, request: Request) -> str:
    """The request as a signed value the picking form carries (so no server state waits for the pick)."""
    return jwt.encode({"p": request.platform_id, "d": request.deployment_id, "r": request.return_url,
                       "x": request.data, "aud": _AUDIENCE,
                       "exp": int(time.time()) + REQUEST_LIFETIME}, secret, algorithm="HS256")


def unseal(secret: str, value: str) -> Request:
    """The request a picking form carried; LaunchRejected when it is forged or too old."""
    try:
        claims = jwt.decode(value, secret, algorithms=["HS256"], audience=_AUDIENCE)
    except jwt.PyJWTError:
        raise LaunchRejected("This choice expired", "the assignment choice form is too old or not from this "
                             "service: start Deep Linking from the LMS again") from None
    return Request(int(claims["p"]), str(claims["d"]), str(claims["r"]), claims.get("x"))


def response(db: Session, platform: Platform, request: Request, assignment: Assignment, launch_url: str) -> str:
    """The signed deep linking response placing ``assignment`` (a gradable resource link)."""
    item: dict[str, Any] = {
        "type": "ltiResourceLink", "title": assignment.title, "url": launch_url,
        "custom": {"assignment": assignment.id},
        "lineItem": {"scoreMaximum": assignment.max_score, "label": assignment.title, "resourceId": assignment.id,
                     "tag": "shadergrade"}}
    claims: dict[str, Any] = {
        "iss": platform.client_id, "aud": platform.issuer, "azp": platform.client_id,
        "nonce": secrets.token_urlsafe(16), m.MESSAGE_TYPE: m.DEEP_LINKING_RESPONSE, m.VERSION: m.LTI_VERSION,
        m.DEPLOYMENT_ID: request.deployment_id, m.DL_CONTENT_ITEMS: [item]}
    if request.data is not None:
        claims[m.DL_DATA] = request.data
    return keys.sign(db, claims)
