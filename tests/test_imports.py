"""``grader`` is a pure library: importing any of its modules pulls in no web, database or queue stack."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

import grader

FORBIDDEN = ("fastapi", "starlette", "sqlalchemy", "alembic", "celery", "kombu", "redis", "psycopg", "uvicorn",
             "server")
# Every module of the package, found by walking it (not a list to keep up to date by hand).
MODULES = sorted(m.name for m in pkgutil.walk_packages(grader.__path__, "grader."))


def test_the_walk_finds_the_whole_package() -> None:
    assert {"grader.grade", "grader.cli", "grader.batch", "grader.pool", "grader.report", "grader.lms",
            "grader.worker", "grader.templates"} <= set(MODULES)


@pytest.mark.parametrize("module", MODULES)
def test_a_grader_module_imports_no_front_end_packages(module: str) -> None:
    # A fresh interpreter each: in this one, the server's tests may already have imported the stack.
    code = (f"import sys, importlib; importlib.import_module({module!r}); "
            f"print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
