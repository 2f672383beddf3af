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


def test_the_console_script_loads_no_service_stack_for_the_library_commands() -> None:
    # The core install has no server extra: building the parser and running `grade` must not need it.
    code = ("import sys, contextlib, io, server.cli; out = io.StringIO()\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(out): server.cli.main(['--help'])\n"
            f"print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN[:-1]!r})))\n"
            "assert 'serve' in out.getvalue() and 'grade' in out.getvalue()")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_the_public_names_are_the_modules_own_and_load_on_first_use() -> None:
    assert sorted(grader.__all__) == sorted(grader._PUBLIC)  # one list of the public face, kept whole
    code = ("import sys, grader; before = {m for m in sys.modules if m.startswith('grader.')}\n"
            "import importlib\n"
            "for name in grader.__all__:\n"
            "    assert getattr(grader, name) is getattr(importlib.import_module(grader._PUBLIC[name]), name), name\n"
            "print(sorted(before))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"  # `import grader` alone loads none of its modules
    with pytest.raises(AttributeError, match="no attribute 'render_everything'"):
        grader.render_everything  # noqa: B018
