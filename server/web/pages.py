"""What the web pages share: the Jinja2 environment (autoescaping on), rendering, and form tokens.

Everything a student or an instructor typed reaches a page only through autoescaped template variables.
Every form that changes something carries a token bound to the browser's session cookie (CSRF).
"""

from __future__ import annotations

import hashlib
import hmac
from pathlib import Path
from typing import Any

from fastapi.responses import HTMLResponse
from jinja2 import Environment, FileSystemLoader

ASSIGNMENT = "exercise4"
PENDING = ("queued", "running")

_templates = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True,
                         trim_blocks=True, lstrip_blocks=True)


def render(name: str, status_code: int = 200, **context: Any) -> HTMLResponse:
    """A template as an uncached HTML answer."""
    response = HTMLResponse(_templates.get_template(name).render(**context), status_code=status_code)
    response.headers["Cache-Control"] = "no-store"
    return response


def message(title: str, text: str, status_code: int, back: str | None = None) -> HTMLResponse:
    """A page that only says something (an error, a 404)."""
    return render("message.html", status_code, title=title, text=text, back=back)


def form_token(secret: str, cookie: str, purpose: str) -> str:
    """The CSRF token of forms in the browser session holding ``cookie``."""
    return hmac.new(secret.encode(), f"shadergrade-csrf-{purpose}\0{cookie}".encode(), hashlib.sha256).hexdigest()


def token_matches(sent: object, expected: str) -> bool:
    """Whether a form's CSRF field is this session's token."""
    return isinstance(sent, str) and hmac.compare_digest(sent, expected)
