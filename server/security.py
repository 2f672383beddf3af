"""What every answer carries and every cookie-authenticated write must pass: security headers (CSP with
frame-ancestors, Referrer-Policy, HSTS over https) and the same-origin check of the browser's Origin
(else Referer) against the service's public origin (``Settings.origin``).

The check is the second half of CSRF protection: the first is the session-bound token every form and
every cookie-authenticated API write sends (server/sessions.py).  Bearer-token API calls carry no
cookie authority (the API ignores cookies beside an Authorization header), so they are not checked.
"""

from __future__ import annotations

from urllib.parse import urlsplit

from starlette.datastructures import MutableHeaders
from starlette.requests import Request
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.config import Settings

SAFE_METHODS = ("GET", "HEAD", "OPTIONS")
_COMMON = "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
# The pages load their script and style from /static: no inline code, nothing from another origin.
PAGES_CSP = f"default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self'; {_COMMON}"
# FastAPI's /docs and /redoc load Swagger UI and ReDoc from jsDelivr and start them with an inline script.
DOCS_CSP = ("default-src 'self'; script-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net; "
            "style-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net https://fonts.googleapis.com; "
            "font-src 'self' https://fonts.gstatic.com; img-src 'self' data: https://fastapi.tiangolo.com "
            f"https://cdn.redoc.ly; worker-src 'self' blob:; {_COMMON}")
DOCS = ("/docs", "/docs/oauth2-redirect", "/redoc")
# LTI's login initiation and launch are cross-site form posts from the LMS: the id_token authenticates them
# (server/lti/launch.py), not an origin, and they act on no cookie.
CROSS_SITE_POSTS = ("/lti/login", "/lti/launch")
HSTS = "max-age=31536000"  # a year; no includeSubDomains: other hosts of the domain are not ours to bind


def origin_of(url: str | None) -> str | None:
    """``scheme://host[:port]`` of a URL (default ports dropped, host lower case); None when it has none."""
    if not url:
        return None
    try:
        parts = urlsplit(url.strip())
        port = parts.port
    except ValueError:
        return None
    if parts.scheme not in ("http", "https") or not parts.hostname:
        return None
    host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    default = {"http": 80, "https": 443}[parts.scheme]
    return f"{parts.scheme}://{host}" + (f":{port}" if port is not None and port != default else "")


def cross_origin(request: Request, origin: str) -> str | None:
    """Why this write may not be served as a browser session's (it comes from another origin), or None."""
    if request.method in SAFE_METHODS:
        return None
    sent = request.headers.get("origin")
    sent_origin = origin_of(sent) if sent is not None else origin_of(request.headers.get("referer"))
    if sent_origin == origin:
        return None
    return (f"cross-origin request refused: a browser session's write must come from {origin} (its Origin or "
            "Referer header); behind a proxy set SHADERGRADE_PUBLIC_URL to the address browsers use")


class SecurityMiddleware:
    """Refuses the pages' writes from other origins (403; the API checks its cookie-authenticated writes
    in server/api/deps.py, where it knows a cookie authenticated them) and adds the security headers."""

    def __init__(self, app: ASGIApp, settings: Settings) -> None:
        self.app, self.origin, self.https = app, settings.origin, settings.https
        self.scheme, _, netloc = self.origin.partition("://")
        self.host = netloc.encode("latin-1")

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        # Whatever Host a client sends, the app sees the public origin, so every URL it builds (the
        # trailing-slash redirect, url_for) points there and never to a Host an attacker chose.
        headers = [(k, v) for k, v in scope["headers"] if k != b"host"]
        scope = {**scope, "scheme": self.scheme, "headers": [(b"host", self.host), *headers]}
        request = Request(scope)
        csp = DOCS_CSP if request.url.path in DOCS else PAGES_CSP

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                headers.setdefault("Content-Security-Policy", csp)
                headers.setdefault("X-Frame-Options", "DENY")
                headers.setdefault("X-Content-Type-Options", "nosniff")
                headers.setdefault("Referrer-Policy", "same-origin")  # the Referer fallback stays same-origin
                headers.setdefault("Cross-Origin-Opener-Policy", "same-origin")
                if self.https:
                    headers.setdefault("Strict-Transport-Security", HSTS)
            await send(message)

        # The pages act on cookies alone (even sign-in sets one), so every write of theirs is checked.
        exempt = request.url.path.startswith("/api/") or request.url.path in CROSS_SITE_POSTS
        refusal = None if exempt else cross_origin(request, self.origin)
        if refusal is not None:
            await JSONResponse({"detail": refusal}, status_code=403)(scope, receive, send_with_headers)
            return
        await self.app(scope, receive, send_with_headers)
