"""What the web pages share: the Jinja2 environment (autoescaping on), rendering, and form tokens.

Everything a student or an instructor typed reaches a page only through autoescaped template variables.
Every form that changes something carries a token bound to the browser's session cookie (CSRF, the same
token the API takes in ``X-CSRF-Token``: server/sessions.py); server/security.py checks the origin.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from importlib.resources import files
from pathlib import Path
from typing import Any

from fastapi import HTTPException
from fastapi.responses import HTMLResponse
from jinja2 import Environment, PackageLoader
from markupsafe import Markup, escape

from grader.assignment import Assignment
from server.sessions import csrf_matches as token_matches
from server.sessions import csrf_token as form_token
from server.submissions import PENDING

__all__ = ["PENDING", "STATIC", "form_token", "message", "only_assignment", "render", "token_matches", "when"]


STATIC = Path(str(files("server.web") / "static"))  # the pages' script and style (the CSP allows no inline code)
_templates = Environment(loader=PackageLoader("server.web"), autoescape=True,
                         trim_blocks=True, lstrip_blocks=True)


def only_assignment(assignments: Mapping[str, Assignment]) -> str | None:
    """The assignment of a course of one (its pages keep the addresses of a one-assignment service: ``/``,
    ``/submit``, ``/instructor``), None with several; 503 while none is loaded."""
    if not assignments:
        raise HTTPException(503, "no assignment is loaded: see the service's log")
    return next(iter(assignments)) if len(assignments) == 1 else None


def when(moment: dt.datetime | None, seconds: bool = False) -> Markup:
    """A stored (naive UTC) time as a ``<time>`` element: UTC text and title, which pages.js rewrites in the
    reader's own time zone (without JavaScript the UTC text stays)."""
    if moment is None:
        return Markup("")
    moment = moment.replace(tzinfo=None)
    utc = moment.strftime("%Y-%m-%d %H:%M:%S" if seconds else "%Y-%m-%d %H:%M") + " UTC"
    stamp = moment.strftime("%Y-%m-%dT%H:%M:%SZ")
    return Markup('<time datetime="{}" title="{}" data-local="{}">{}</time>').format(
        stamp, utc, "seconds" if seconds else "minutes", escape(utc))


_templates.globals["when"] = when


def render(name: str, status_code: int = 200, **context: Any) -> HTMLResponse:
    """A template as an uncached HTML answer."""
    response = HTMLResponse(_templates.get_template(name).render(**context), status_code=status_code)
    response.headers["Cache-Control"] = "no-store"
    return response


def message(title: str, text: str, status_code: int, back: str | None = None) -> HTMLResponse:
    """A page that only says something (an error, a 404)."""
    return render("message.html", status_code, title=title, text=text, back=back)
