"""The LTI 1.3 message claims the tool reads, and the launch message as one typed shape."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

LTI = "https://purl.imsglobal.org/spec/lti/claim/"
MESSAGE_TYPE = LTI + "message_type"
VERSION = LTI + "version"
DEPLOYMENT_ID = LTI + "deployment_id"
TARGET_LINK_URI = LTI + "target_link_uri"
RESOURCE_LINK = LTI + "resource_link"
ROLES = LTI + "roles"
CONTEXT = LTI + "context"
CUSTOM = LTI + "custom"
AGS_ENDPOINT = "https://purl.imsglobal.org/spec/lti-ags/claim/endpoint"
NRPS = "https://purl.imsglobal.org/spec/lti-nrps/claim/namesroleservice"
DEEP_LINKING_SETTINGS = "https://purl.imsglobal.org/spec/lti-dl/claim/deep_linking_settings"
DL_CONTENT_ITEMS = "https://purl.imsglobal.org/spec/lti-dl/claim/content_items"
DL_DATA = "https://purl.imsglobal.org/spec/lti-dl/claim/data"

RESOURCE_LINK_REQUEST = "LtiResourceLinkRequest"
DEEP_LINKING_REQUEST = "LtiDeepLinkingRequest"
DEEP_LINKING_RESPONSE = "LtiDeepLinkingResponse"
LTI_VERSION = "1.3.0"

SCOPE_LINEITEM = "https://purl.imsglobal.org/spec/lti-ags/scope/lineitem"
SCOPE_SCORE = "https://purl.imsglobal.org/spec/lti-ags/scope/score"
SCOPE_MEMBERSHIP = "https://purl.imsglobal.org/spec/lti-nrps/scope/contextmembership.readonly"

_MEMBERSHIP = "http://purl.imsglobal.org/vocab/lis/v2/membership"
# Who gets the instructor pages: course instructors (teaching assistants included), designers, admins.
_TEACHING = {f"{_MEMBERSHIP}#Instructor", f"{_MEMBERSHIP}#ContentDeveloper", f"{_MEMBERSHIP}#Administrator",
             "http://purl.imsglobal.org/vocab/lis/v2/institution/person#Administrator",
             "http://purl.imsglobal.org/vocab/lis/v2/system/person#Administrator",
             "Instructor", "ContentDeveloper", "Administrator"}


def teaches(roles: list[str]) -> bool:
    """Whether these LTI roles are a teacher's (instructor, TA, content developer, administrator)."""
    return any(r in _TEACHING or r.startswith(f"{_MEMBERSHIP}/Instructor#") for r in roles)


@dataclass(frozen=True)
class Launch:
    """A verified launch: who, from which deployment, for what."""

    platform_id: int
    message_type: str
    deployment_id: str
    sub: str
    name: str
    email: str
    roles: list[str]
    context_id: str
    resource_link_id: str
    resource_link_title: str
    custom: dict[str, str]
    lineitems_url: str | None
    lineitem_url: str | None
    nrps_url: str | None
    deep_link_return_url: str | None = None
    deep_link_data: str | None = None
    claims: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def teacher(self) -> bool:
        """Whether the user gets the instructor pages."""
        return teaches(self.roles)


def _dict(claims: dict[str, Any], name: str) -> dict[str, Any]:
    value = claims.get(name)
    return value if isinstance(value, dict) else {}


def _text(value: Any) -> str:
    return value if isinstance(value, str) else ""


def read(platform_id: int, claims: dict[str, Any]) -> Launch:
    """The launch message of verified claims (their presence and types are checked by ``launch.verify``)."""
    ags, nrps, dl = _dict(claims, AGS_ENDPOINT), _dict(claims, NRPS), _dict(claims, DEEP_LINKING_SETTINGS)
    name = _text(claims.get("name")) or " ".join(
        p for p in (_text(claims.get("given_name")), _text(claims.get("family_name"))) if p)
    roles = claims.get(ROLES)
    return Launch(
        platform_id=platform_id, message_type=claims[MESSAGE_TYPE], deployment_id=claims[DEPLOYMENT_ID],
        sub=_text(claims.get("sub")), name=name, email=_text(claims.get("email")),
        roles=[r for r in roles if isinstance(r, str)] if isinstance(roles, list) else [],
        context_id=_text(_dict(claims, CONTEXT).get("id")),
        resource_link_id=_text(_dict(claims, RESOURCE_LINK).get("id")),
        resource_link_title=_text(_dict(claims, RESOURCE_LINK).get("title")),
        custom={k: str(v) for k, v in _dict(claims, CUSTOM).items()},
        lineitems_url=_text(ags.get("lineitems")) or None, lineitem_url=_text(ags.get("lineitem")) or None,
        nrps_url=_text(nrps.get("context_memberships_url")) or None,
        deep_link_return_url=_text(dl.get("deep_link_return_url")) or None,
        deep_link_data=_text(dl.get("data")) or None, claims=claims)
