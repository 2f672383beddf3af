"""The tool's RSA signing keys: created on first use, rotated on demand, published as a JWKS."""

from __future__ import annotations

import datetime as dt
import json
import secrets
import time
from typing import Any

import jwt
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric import rsa
from sqlalchemy import select
from sqlalchemy.orm import Session

from server.lti.models import ToolKey
from server.models import now

RETIRED_PUBLISHED = dt.timedelta(days=7)  # a retired key stays in the JWKS while tokens it signed may live


def _new_key() -> ToolKey:
    private = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    pem = private.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                serialization.NoEncryption()).decode()
    return ToolKey(kid=secrets.token_hex(8), private_pem=pem)


def signing_key(db: Session) -> ToolKey:
    """The newest unretired key (one is created when there is none)."""
    key = db.scalars(select(ToolKey).where(ToolKey.retired_at.is_(None))
                     .order_by(ToolKey.created_at.desc(), ToolKey.kid).limit(1)).first()
    if key is None:
        key = _new_key()
        db.add(key)
        db.commit()
    return key


def rotate(db: Session) -> ToolKey:
    """Retire the signing key(s) and make a new one; the new key."""
    for key in db.scalars(select(ToolKey).where(ToolKey.retired_at.is_(None))):
        key.retired_at = now()
    key = _new_key()
    db.add(key)
    db.commit()
    return key


def jwks(db: Session) -> dict[str, Any]:
    """The public key set: the signing key and the keys retired less than a week ago."""
    signing_key(db)
    keys = db.scalars(select(ToolKey).where((ToolKey.retired_at.is_(None))
                                            | (ToolKey.retired_at > now() - RETIRED_PUBLISHED))
                      .order_by(ToolKey.created_at, ToolKey.kid))
    published = []
    for key in keys:
        private = serialization.load_pem_private_key(key.private_pem.encode(), password=None)
        assert isinstance(private, rsa.RSAPrivateKey)
        public: dict[str, Any] = json.loads(jwt.algorithms.RSAAlgorithm.to_jwk(private.public_key()))
        published.append({**public, "kid": key.kid, "alg": "RS256", "use": "sig"})
    return {"keys": published}


def sign(db: Session, claims: dict[str, Any], lifetime: int = 300) -> str:
    """``claims`` with iat, exp and a jti, signed RS256 by the tool's signing key."""
    key = signing_key(db)
    issued = int(time.time())
    body = {"iat": issued, "exp": issued + lifetime, "jti": secrets.token_urlsafe(16), **claims}
    return jwt.encode(body, key.private_pem, algorithm="RS256", headers={"kid": key.kid})
