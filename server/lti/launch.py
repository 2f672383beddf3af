"""OIDC login initiation and the launch: the platform's ``id_token`` verified claim by claim.

Login initiation stores a random state with its nonce and sends the browser to the platform's
authorization endpoint; the platform posts back the state and an ``id_token`` signed with its key.  The
launch is accepted only when the state is one of ours and unused (a replay is refused), the signature
verifies against the platform's JWKS (fetched again once when the token names an unknown key: rotation),
and issuer, audience, ``azp``, nonce, expiry, deployment id, message type and version are right.
"""

from __future__ import annotations

import datetime as dt
import logging
import secrets
import threading
import time
from typing import Any
from urllib.parse import urlencode

import httpx2
import jwt
from sqlalchemy import delete, update
from sqlalchemy.orm import Session

from grader import GraderError
from server.lti import messages as m
from server.lti.models import LaunchState, Platform
from server.lti.registration import deployment_ids
from server.models import now

log = logging.getLogger(__name__)

STATE_LIFETIME = dt.timedelta(minutes=10)  # from login initiation to the launch: one sign-in at the platform
LEEWAY = 60  # seconds of clock skew allowed on exp and iat
JWKS_MAX_AGE = 3600.0  # seconds a fetched key set is trusted for a known kid
JWKS_MIN_REFETCH = 5.0  # seconds between refetches for unknown kids (a token naming junk cannot flood the LMS)


class LaunchRejected(GraderError):
    """A launch that is refused; ``title`` heads the page, the message explains."""

    def __init__(self, title: str, message: str) -> None:
        super().__init__(message)
        self.title = title


class PlatformKeys:
    """The platforms' public keys by JWKS URL, cached, and fetched again when a token names an unknown kid."""

    def __init__(self, timeout: float = 10.0) -> None:
        self.timeout = timeout
        self._lock = threading.Lock()
        self._sets: dict[str, tuple[float, dict[str, jwt.PyJWK]]] = {}
        self._tried: set[tuple[str, str]] = set()  # unknown kids already fetched for once

    def _fetch(self, url: str) -> dict[str, jwt.PyJWK]:
        try:
            answer = httpx2.get(url, timeout=self.timeout, follow_redirects=False)
            answer.raise_for_status()
            keys = jwt.PyJWKSet.from_dict(answer.json()).keys
        except (httpx2.HTTPError, ValueError, jwt.PyJWTError) as exc:
            raise LaunchRejected("The LMS's keys could not be read",
                                 f"fetching the platform's key set {url} failed: {exc}") from None
        return {k.key_id: k for k in keys if k.key_id}

    def key(self, url: str, kid: str) -> jwt.PyJWK:
        """The platform key ``kid`` (refetching the set when it is unknown or stale)."""
        with self._lock:
            fetched, keys = self._sets.get(url, (0.0, {}))
            age = time.monotonic() - fetched
            new_kid = kid not in keys and (url, kid) not in self._tried  # the platform rotated its key
            if (kid not in keys and age > JWKS_MIN_REFETCH) or new_kid or age > JWKS_MAX_AGE:
                keys = self._fetch(url)
                self._sets[url] = (time.monotonic(), keys)
                if kid not in keys and len(self._tried) < 10_000:
                    self._tried.add((url, kid))
        if kid not in keys:
            raise LaunchRejected("The launch is not signed by your LMS",
                                 f"the id_token names key {kid!r}, which the platform's key set does not hold")
        return keys[kid]


def login_redirect(db: Session, platform: Platform, login_hint: str, lti_message_hint: str | None,
                   redirect_uri: str) -> str:
    """Store a new state and nonce; the platform authorization URL to send the browser to."""
    state, nonce = secrets.token_urlsafe(32), secrets.token_urlsafe(32)
    # A used or expired state only refuses replays while its id_token could still be valid: a day is ample.
    db.execute(delete(LaunchState).where(LaunchState.created_at < now() - dt.timedelta(days=1)))
    db.add(LaunchState(state=state, nonce=nonce, platform_id=platform.id))
    db.commit()
    query = {"scope": "openid", "response_type": "id_token", "response_mode": "form_post", "prompt": "none",
             "client_id": platform.client_id, "redirect_uri": redirect_uri, "login_hint": login_hint,
             "state": state, "nonce": nonce}
    if lti_message_hint:
        query["lti_message_hint"] = lti_message_hint
    separator = "&" if "?" in platform.auth_url else "?"
    return f"{platform.auth_url}{separator}{urlencode(query)}"


def _state(db: Session, state: str) -> tuple[LaunchState, Platform]:
    row = db.get(LaunchState, state) if state else None
    if row is None:
        raise LaunchRejected("This launch did not start here",
                             "the launch's state is unknown: start from the link in your course again")
    if row.used_at is not None:
        raise LaunchRejected("This launch was already used",
                             "the launch's state and nonce were used once already (a replayed launch); "
                             "start from the link in your course again")
    if row.created_at < now() - STATE_LIFETIME:
        raise LaunchRejected("This launch took too long", "the sign-in at the LMS took over ten minutes; "
                             "start from the link in your course again")
    platform = db.get(Platform, row.platform_id)
    assert platform is not None  # the state cascades away with its platform
    return row, platform


def _claims(keys: PlatformKeys, platform: Platform, id_token: str) -> dict[str, Any]:
    """The id_token's claims, signature, issuer, audience, azp, exp and iat verified."""
    try:
        header = jwt.get_unverified_header(id_token)
    except jwt.PyJWTError as exc:
        raise LaunchRejected("The launch is malformed", f"the id_token is not a JWT: {exc}") from None
    if header.get("alg") != "RS256" or not isinstance(header.get("kid"), str):
        raise LaunchRejected("The launch is malformed", "the id_token must be RS256 and name its key (kid)")
    key = keys.key(platform.jwks_url, header["kid"])
    try:
        claims: dict[str, Any] = jwt.decode(
            id_token, key.key, algorithms=["RS256"], audience=platform.client_id, issuer=platform.issuer,
            leeway=LEEWAY, options={"require": ["iss", "aud", "exp", "iat", "nonce"]})
    except jwt.ExpiredSignatureError:
        raise LaunchRejected("This launch has expired", "the id_token's expiry (exp) has passed: start from "
                             "the link in your course again") from None
    except jwt.InvalidSignatureError:
        raise LaunchRejected("The launch is not signed by your LMS",
                             "the id_token's signature does not verify with the platform's key") from None
    except jwt.InvalidAudienceError:
        raise LaunchRejected("The launch is for another tool",
                             f"the id_token's audience is not this tool's client id {platform.client_id!r}") from None
    except jwt.InvalidIssuerError:
        raise LaunchRejected("The launch is from another LMS", "the id_token's issuer is not the platform "
                             "this launch started with") from None
    except jwt.PyJWTError as exc:
        raise LaunchRejected("The launch is malformed", f"the id_token was refused: {exc}") from None
    audiences = claims["aud"] if isinstance(claims["aud"], list) else [claims["aud"]]
    if (len(audiences) > 1 or "azp" in claims) and claims.get("azp") != platform.client_id:
        raise LaunchRejected("The launch is for another tool", "the id_token's authorized party (azp) is not "
                             f"this tool's client id {platform.client_id!r}")
    return claims


def _check_message(db: Session, platform: Platform, claims: dict[str, Any]) -> None:
    """Deployment, message type, version and the claims each message type needs."""
    missing = [name.rsplit("/", 1)[-1] for name in (m.MESSAGE_TYPE, m.VERSION, m.DEPLOYMENT_ID)
               if not isinstance(claims.get(name), str)]
    if missing:
        raise LaunchRejected("The launch is missing information", f"the id_token lacks {', '.join(missing)}")
    if claims[m.DEPLOYMENT_ID] not in deployment_ids(db, platform):
        raise LaunchRejected("This deployment is not registered",
                             f"deployment {claims[m.DEPLOYMENT_ID]!r} of {platform.name} is not registered "
                             "with this tool (shadergrade lti register --deployment ...)")
    if claims[m.VERSION] != m.LTI_VERSION:
        raise LaunchRejected("Unsupported LTI version", f"LTI {claims[m.VERSION]!r}; this tool speaks 1.3.0")
    kind = claims[m.MESSAGE_TYPE]
    if kind == m.RESOURCE_LINK_REQUEST:
        link = claims.get(m.RESOURCE_LINK)
        if not isinstance(claims.get("sub"), str) or not claims["sub"] \
                or not isinstance(link, dict) or not isinstance(link.get("id"), str):
            raise LaunchRejected("The launch is missing information",
                                 "a resource link launch needs sub and resource_link.id")
    elif kind == m.DEEP_LINKING_REQUEST:
        settings = claims.get(m.DEEP_LINKING_SETTINGS)
        if not isinstance(settings, dict) or not isinstance(settings.get("deep_link_return_url"), str):
            raise LaunchRejected("The launch is missing information",
                                 "a deep linking request needs deep_linking_settings.deep_link_return_url")
    else:
        raise LaunchRejected("Unsupported LTI message", f"message type {kind!r} is not one this tool handles")
    if not isinstance(claims.get(m.ROLES, []), list):
        raise LaunchRejected("The launch is missing information", "the roles claim must be a list")


def verify(db: Session, keys: PlatformKeys, state: str, id_token: str) -> m.Launch:
    """The verified launch of a posted ``state`` and ``id_token``; LaunchRejected says why not.

    The state (and its nonce) is consumed only by a launch that passes every check."""
    row, platform = _state(db, state)
    claims = _claims(keys, platform, id_token)
    if not secrets.compare_digest(str(claims["nonce"]), row.nonce):
        raise LaunchRejected("This launch did not start here", "the id_token's nonce is not the one this "
                             "launch's login initiation sent")
    _check_message(db, platform, claims)
    used = db.execute(update(LaunchState).where(LaunchState.state == row.state, LaunchState.used_at.is_(None))
                      .values(used_at=now()))
    db.commit()
    if getattr(used, "rowcount", 1) != 1:
        raise LaunchRejected("This launch was already used", "the launch's state and nonce were used once "
                             "already (a replayed launch); start from the link in your course again")
    return m.read(platform.id, claims)
