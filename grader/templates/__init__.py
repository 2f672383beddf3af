"""The package's Jinja2 templates (the batch report, the Gradescope scripts), read as package data."""

from __future__ import annotations

import shlex
from importlib.resources import files
from typing import Any

from jinja2 import Environment, FunctionLoader, StrictUndefined, select_autoescape


def _source(name: str) -> str:
    # importlib.resources, not a path beside this file: the templates are found in a wheel or a zip too.
    return files(__name__).joinpath(*name.split("/")).read_text(encoding="utf-8")


# Autoescape for HTML only: everything a student wrote reaches the report; a shell script is not HTML.
_ENV = Environment(loader=FunctionLoader(_source), autoescape=select_autoescape(["html"]),
                   undefined=StrictUndefined, keep_trailing_newline=True)
_ENV.filters["shell_quote"] = shlex.quote


def render(name: str, **context: Any) -> str:
    """The template ``name`` (e.g. ``report/index.html``) rendered with ``context``."""
    return _ENV.get_template(name).render(**context)
