"""``grader`` is a pure library: importing it pulls in no web, database or queue stack."""

from __future__ import annotations

import subprocess
import sys

FORBIDDEN = ("fastapi", "starlette", "sqlalchemy", "celery", "redis", "server", "uvicorn")


def test_grader_imports_no_front_end_packages() -> None:
    code = ("import sys, grader.grade, grader.cli; "
            f"print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
