"""Platform registrations: issuer, client id, the platform's URLs and its deployment ids."""

from __future__ import annotations

from dataclasses import dataclass
from urllib.parse import urlsplit

from sqlalchemy import select
from sqlalchemy.orm import Session

from grader import GraderError
from server.lti.models import Deployment, Platform


class RegistrationError(GraderError):
    """A registration that cannot be stored; the message names the field."""


@dataclass(frozen=True)
class PlatformConfig:
    """What an administrator types in to register a platform."""

    name: str
    issuer: str
    client_id: str
    auth_url: str
    token_url: str
    jwks_url: str
    deployment_ids: tuple[str, ...]


def _url(field: str, value: str) -> str:
    parts = urlsplit(value.strip())
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise RegistrationError(f"{field} must be an http(s) URL, not {value!r}")
    return value.strip()


def register(db: Session, config: PlatformConfig) -> Platform:
    """Store (or update, by issuer and client id) a platform and add its deployment ids."""
    if not config.client_id.strip():
        raise RegistrationError("client_id must not be empty")
    if not config.deployment_ids or not all(d.strip() for d in config.deployment_ids):
        raise RegistrationError("at least one non-empty deployment id is needed")
    issuer = _url("issuer", config.issuer)
    platform = db.scalars(select(Platform).where(Platform.issuer == issuer,
                                                 Platform.client_id == config.client_id)).first()
    if platform is None:
        platform = Platform(issuer=issuer, client_id=config.client_id.strip())
        db.add(platform)
    platform.name = config.name.strip() or platform.name or issuer  # re-registering keeps the name
    platform.auth_url = _url("auth_url", config.auth_url)
    platform.token_url = _url("token_url", config.token_url)
    platform.jwks_url = _url("jwks_url", config.jwks_url)
    db.flush()
    known = set(deployment_ids(db, platform))
    for deployment in config.deployment_ids:
        if deployment.strip() not in known:
            db.add(Deployment(platform_id=platform.id, deployment_id=deployment.strip()))
            known.add(deployment.strip())
    db.commit()
    return platform


def deployment_ids(db: Session, platform: Platform) -> list[str]:
    """The platform's registered deployment ids."""
    return list(db.scalars(select(Deployment.deployment_id).where(Deployment.platform_id == platform.id)
                           .order_by(Deployment.id)))


def find(db: Session, issuer: str, client_id: str | None) -> Platform | None:
    """The platform of this issuer (and client id, when the platform sent one; else the only one)."""
    query = select(Platform).where(Platform.issuer == issuer)
    if client_id:
        return db.scalars(query.where(Platform.client_id == client_id)).first()
    found = list(db.scalars(query.limit(2)))
    return found[0] if len(found) == 1 else None
