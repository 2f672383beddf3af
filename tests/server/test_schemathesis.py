"""A schemathesis run over the service's own OpenAPI schema finds no server error, on SQLite and on PostgreSQL
(which refuses more input: NUL, values longer than their column).  Bounded: grading is real.

All four phases run on both databases: the examples, the coverage phase (every operation's boundary and
wrong-type values, which --max-examples does not bound: where NUL, over-long strings and 64-bit overflows
come from), then at most 20 fuzzed cases per operation and the stateful sequences (at 40, those two phases took
four fifths of a run: on a busy machine 230 of 290 s per database).
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from ..conftest import ROOT
from ..waiting import wait_until

SCHEMATHESIS = Path(sys.executable).parent / "schemathesis"


def _answers(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2):
            return True
    except OSError:
        return False


@pytest.mark.timeout(600)
def test_schemathesis_finds_no_server_error(database_url: str, tmp_path: Path) -> None:
    if not SCHEMATHESIS.exists() and shutil.which("schemathesis") is None:
        pytest.fail("schemathesis is not installed in this environment (it is in the dev extras)")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
           "SHADERGRADE_DEV": "1", "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "5",
           "SHADERGRADE_RATE_PER_TOKEN": "0", "SHADERGRADE_RATE_PER_STUDENT": "0"}
    created = subprocess.run([sys.executable, "-m", "server.cli", "token", "create", "--role", "instructor",
                              "--name", "schemathesis"], capture_output=True, text=True, cwd=ROOT, env=env,
                             timeout=60, check=True)
    secret = created.stdout.strip().rsplit(" ", 1)[1]
    with subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "--port", str(port)], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as server:
        try:
            wait_until(lambda: _answers(f"http://127.0.0.1:{port}/healthz"), "the service answering /healthz",
                       interval=0.3, abort=lambda: None if server.poll() is None else "the service exited")
            run = subprocess.run(
                [str(SCHEMATHESIS), "run", f"http://127.0.0.1:{port}/openapi.json",
                 "--header", f"Authorization: Bearer {secret}", "--checks", "not_a_server_error",
                 "--max-examples", "20", "--seed", "1", "--workers", "1", "--request-timeout", "30"],
                capture_output=True, text=True, cwd=tmp_path, timeout=480)
        finally:
            server.terminate()
            server.wait(timeout=30)
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-2000:]
    assert "passed" in run.stdout.lower(), run.stdout[-3000:]  # it ran operations, not nothing
    print(run.stdout[-1500:])
