"""Webhooks: when grading ends, a submission's ``callback_url`` gets the result, signed and retried.

The receiver sees ``POST <callback_url>`` with a JSON body ``{"submission_id", "student", "assignment",
"status", "result"}`` and two headers:

- ``X-Shadergrade-Signature: sha256=<hex>``: HMAC-SHA256 of the exact body bytes under the webhook secret
  (``SHADERGRADE_WEBHOOK_SECRET``; in development mode one is generated into ``<data dir>/webhook_secret``);
- ``X-Shadergrade-Delivery: <id>``: the attempt's id in the delivery log
  (``GET /api/v1/submissions/{id}/deliveries``).

A 2xx answer delivers; anything else (or no answer) is retried after 1, 2, 4 ... times
``SHADERGRADE_WEBHOOK_BACKOFF`` seconds, up to ``SHADERGRADE_WEBHOOK_ATTEMPTS`` attempts.  Every attempt is
a ``WebhookDelivery`` row; a pending one has ``next_attempt_at`` and no outcome yet, so what was due when
the service stopped is sent after it starts again.  Delivery is at least once: deduplicate on
``submission_id``.  Targets in private, loopback and link-local ranges are refused (again at each attempt,
since DNS may have changed), and the connection goes to the address that was checked.  Every address a
host resolves to is checked, and an IPv6 address that embeds an IPv4 one (mapped, compatible, 6to4,
Teredo, NAT64) is judged by that one too; numeric IPv4 spellings (``2130706433``, ``0x7f.1``) are judged
by what the resolver makes of them.  Only lms and instructor tokens may set a callback.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import http.client
import ipaddress
import json
import logging
import socket
import ssl
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from server.background import BackgroundLoop
from server.config import Settings, generated_secret
from server.models import Submission, WebhookDelivery, now

log = logging.getLogger(__name__)

SIGNATURE_HEADER = "X-Shadergrade-Signature"
DELIVERY_HEADER = "X-Shadergrade-Delivery"
REFUSED = "refused: "  # the error text of an attempt refused before connecting; it is not retried
POLL_SECONDS = 0.5
MAX_ANSWER_BYTES = 64 * 1024  # read (and drop) at most this much of a receiver's answer
EXCERPT_CHARS = 300  # of the answer's body, kept beside the status code


class CallbackRefused(Exception):
    """A callback URL that must not be contacted; the message says why."""


@dataclass(frozen=True)
class Target:
    """A checked callback URL and the address it resolved to."""

    scheme: str
    host: str
    port: int
    path: str
    address: str


def sign(secret: bytes, body: bytes) -> str:
    """The value of the signature header for ``body``."""
    return "sha256=" + hmac.new(secret, body, hashlib.sha256).hexdigest()


def webhook_secret(settings: Settings) -> bytes | None:
    """The configured secret or, in development mode, one generated once into the data directory."""
    if settings.webhook_secret:
        return settings.webhook_secret.encode()
    if not settings.dev:
        return None
    return generated_secret(settings.data_dir / "webhook_secret").encode()


# RFC 6052's well-known NAT64 prefix and RFC 8215's local-use one (not global, though Python 3.11 says so).
_NAT64 = ipaddress.IPv6Network("64:ff9b::/96")
_NAT64_LOCAL = ipaddress.IPv6Network("64:ff9b:1::/48")


def embedded_ipv4(address: ipaddress.IPv6Address) -> ipaddress.IPv4Address | None:
    """The IPv4 address an IPv6 address leads to, if it embeds one: IPv4-mapped (``::ffff:a.b.c.d``),
    IPv4-compatible (``::a.b.c.d``), 6to4 (``2002:AABB:CCDD::``), Teredo's client, or NAT64 (``64:ff9b::a.b.c.d``)."""
    if address.ipv4_mapped is not None:
        return address.ipv4_mapped
    if address.sixtofour is not None:
        return address.sixtofour
    if address.teredo is not None:
        return address.teredo[1]
    value = int(address)
    if address in _NAT64 or address in _NAT64_LOCAL or value >> 32 == 0:
        return ipaddress.IPv4Address(value & 0xFFFF_FFFF)
    return None


def _public(address: ipaddress.IPv4Address | ipaddress.IPv6Address) -> bool:
    """Whether a callback may go to this address: globally reachable and unicast."""
    return address.is_global and not address.is_multicast and address not in _NAT64_LOCAL


def resolve(url: str, allow_private: bool) -> Target:
    """The target of a callback URL; CallbackRefused when it is malformed or resolves to a private address."""
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https"):
        raise CallbackRefused("callback_url must be an http:// or https:// URL")
    if not parts.hostname:
        raise CallbackRefused("callback_url has no host")
    if parts.username is not None or parts.password is not None:
        raise CallbackRefused("callback_url must not carry credentials; the signature authenticates the sender")
    try:
        port = parts.port or (443 if parts.scheme == "https" else 80)
    except ValueError:
        raise CallbackRefused("callback_url has an invalid port") from None
    host = parts.hostname
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError) as exc:
        raise CallbackRefused(f"callback_url host {host!r} does not resolve ({exc})") from None
    addresses = [str(info[4][0]) for info in infos]
    if not allow_private:
        for text in addresses:  # every address: the connection may go to any of them
            address = ipaddress.ip_address(text.split("%", 1)[0])  # drop an IPv6 zone (fe80::1%eth0)
            inner = embedded_ipv4(address) if isinstance(address, ipaddress.IPv6Address) else None
            if not _public(address) or (inner is not None and not _public(inner)):
                carried = f" (which carries {inner})" if inner is not None else ""
                raise CallbackRefused(
                    f"callback_url host {host!r} resolves to {address}{carried}, a private, loopback or "
                    "link-local address (SHADERGRADE_ALLOW_PRIVATE_CALLBACKS=1 allows it)")
    path = (parts.path or "/") + (f"?{parts.query}" if parts.query else "")
    return Target(parts.scheme, host, port, path, addresses[0])


def check_callback_url(url: str, allow_private: bool) -> str | None:
    """Why this callback URL is refused, or None when it may be used (resolves the host: blocking)."""
    try:
        resolve(url, allow_private)
    except CallbackRefused as exc:
        return str(exc)
    return None


def payload(sub: Submission) -> bytes:
    """The body sent for a submission's latest result (the same bytes on every retry of that result)."""
    result = sub.results[-1]
    body = {"submission_id": sub.id, "student": sub.student, "assignment": sub.assignment,
            "status": result.status, "result": result.document}
    return json.dumps(body, sort_keys=True, separators=(",", ":")).encode()


class _PinnedHTTP(http.client.HTTPConnection):
    """HTTP to an address already checked, so a second DNS answer cannot redirect the request."""

    def __init__(self, target: Target, timeout: float) -> None:
        super().__init__(target.host, target.port, timeout=timeout)
        self.address = target.address

    def connect(self) -> None:
        self.sock = socket.create_connection((self.address, self.port), self.timeout)


class _PinnedHTTPS(http.client.HTTPSConnection):
    """HTTPS to an address already checked; the certificate is verified against the URL's host name."""

    def __init__(self, target: Target, timeout: float) -> None:
        super().__init__(target.host, target.port, timeout=timeout)
        self.address = target.address
        self.tls = ssl.create_default_context()

    def connect(self) -> None:
        raw = socket.create_connection((self.address, self.port), self.timeout)
        self.sock = self.tls.wrap_socket(raw, server_hostname=self.host)


def post(target: Target, body: bytes, headers: dict[str, str], timeout: float) -> int:
    """POST ``body`` to the target (redirects are not followed); the answer's status code."""
    return post_answered(target, body, headers, timeout)[0]


def post_answered(target: Target, body: bytes, headers: dict[str, str], timeout: float) -> tuple[int, str]:
    """``post``, also giving the start of the answer's body (for the instructor's delivery log)."""
    connection = (_PinnedHTTPS if target.scheme == "https" else _PinnedHTTP)(target, timeout)
    try:
        connection.request("POST", target.path, body=body, headers=headers)
        answer = connection.getresponse()
        data = answer.read(MAX_ANSWER_BYTES)
        return answer.status, excerpt(data)
    finally:
        connection.close()


def excerpt(data: bytes) -> str:
    """The first ``EXCERPT_CHARS`` characters of an answer's body as storable text (no NUL: PostgreSQL
    text holds none)."""
    return data[:EXCERPT_CHARS * 4].decode("utf-8", errors="replace")[:EXCERPT_CHARS].replace("\0", "\ufffd")


class Deliverer:
    """The background thread that makes due delivery attempts and schedules the retries."""

    def __init__(self, sessions: sessionmaker[Session], settings: Settings) -> None:
        self.sessions = sessions
        self.settings = settings
        self.secret = webhook_secret(settings)
        self.loop = BackgroundLoop("shadergrade-webhooks", self._deliver_due, POLL_SECONDS)

    def start(self) -> None:
        """Start sending (pending attempts left by an earlier run included)."""
        self.loop.start()

    def stop(self) -> None:
        """Stop after the attempt in flight; what is pending stays stored for the next start."""
        self.loop.stop(self.settings.webhook_timeout + 5)

    def schedule(self, session: Session, sub: Submission, document: dict[str, Any], seconds: float | None) -> None:
        """Dispatcher hook: a result is being stored; queue its first attempt in the same transaction."""
        if sub.callback_url:
            session.add(WebhookDelivery(submission_id=sub.id, url=sub.callback_url, attempt=1,
                                        next_attempt_at=now()))
            self.loop.wake()

    def _deliver_due(self) -> None:
        while not self.loop.stopping and (delivery_id := self._claim()) is not None:
            try:
                self._attempt(delivery_id)
            except Exception:  # a database hiccup: the lease expires and the attempt is made again
                log.exception("webhook delivery %s failed unexpectedly", delivery_id)

    def _claim(self) -> int | None:
        """Lease the earliest due attempt (so a second service on the database leaves it alone); its id."""
        lease = dt.timedelta(seconds=self.settings.webhook_timeout + 30)
        for _ in range(10):
            with self.sessions() as session:
                current = now()
                row = session.scalars(select(WebhookDelivery).where(
                    WebhookDelivery.next_attempt_at <= current, WebhookDelivery.status_code.is_(None),
                    WebhookDelivery.error.is_(None), WebhookDelivery.delivered.is_(False))
                    .order_by(WebhookDelivery.next_attempt_at, WebhookDelivery.id).limit(1)).first()
                if row is None:
                    return None
                claimed = session.execute(update(WebhookDelivery).where(
                    WebhookDelivery.id == row.id, WebhookDelivery.next_attempt_at == row.next_attempt_at)
                    .values(next_attempt_at=current + lease))
                session.commit()
                if getattr(claimed, "rowcount", 1) == 1:
                    return row.id
        return None

    def _attempt(self, delivery_id: int) -> None:
        with self.sessions() as session:
            row = session.get(WebhookDelivery, delivery_id)
            sub = session.get(Submission, row.submission_id) if row is not None else None
            if row is None or sub is None or not sub.results:
                return
            url, body = row.url, payload(sub)
        status, error, answer = self._send(delivery_id, url, body)
        self._record(delivery_id, status, error, answer)

    def _send(self, delivery_id: int, url: str, body: bytes) -> tuple[int | None, str | None, str | None]:
        """One POST: (status code, None, the answer's excerpt), or (None, why it was not answered, None)."""
        if self.secret is None:
            return None, "not sent: SHADERGRADE_WEBHOOK_SECRET is not set", None
        try:
            target = resolve(url, self.settings.allow_private_callbacks)
        except CallbackRefused as exc:
            log.warning("webhook delivery %s to %s refused: %s", delivery_id, url, exc)
            return None, REFUSED + str(exc), None
        headers = {"Content-Type": "application/json", "User-Agent": "shadergrade-webhook",
                   SIGNATURE_HEADER: sign(self.secret, body), DELIVERY_HEADER: str(delivery_id)}
        try:
            status, answer = post_answered(target, body, headers, self.settings.webhook_timeout)
        except (OSError, http.client.HTTPException) as exc:
            return None, f"{type(exc).__name__}: {exc}"[:2000], None
        return status, None, answer

    def _record(self, delivery_id: int, status: int | None, error: str | None, answer: str | None = None) -> None:
        """Store the attempt's outcome and, when it failed and may be retried, the next attempt."""
        with self.sessions() as session:
            row = session.get(WebhookDelivery, delivery_id)
            if row is None:
                return  # the submission was deleted meanwhile
            row.status_code, row.error, row.response_excerpt = status, error, answer
            row.delivered = status is not None and 200 <= status < 300
            row.created_at, row.next_attempt_at = now(), None  # a pending row's time becomes the attempt's
            refused = error is not None and error.startswith(REFUSED)
            if not row.delivered and not refused and row.attempt < self.settings.webhook_attempts:
                delay = self.settings.webhook_backoff * 2 ** (row.attempt - 1)
                session.add(WebhookDelivery(submission_id=row.submission_id, url=row.url, attempt=row.attempt + 1,
                                            next_attempt_at=now() + dt.timedelta(seconds=delay)))
            session.commit()
        if status is None or not 200 <= status < 300:
            log.warning("webhook delivery %s: %s", delivery_id, error or f"answered {status}")
