"""``shadergrade serve`` and ``shadergrade token`` as an operator runs them."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from ..conftest import ROOT


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    return {**os.environ, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"), **extra}


def _run(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "server.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, env=_env(tmp_path), timeout=60)


def test_token_create_list_revoke(tmp_path: Path) -> None:
    created = _run(tmp_path, "token", "create", "--role", "lms", "--name", "moodle")
    assert created.returncode == 0, created.stderr
    assert created.stdout.startswith("token 1 (lms, moodle): sg_")
    listed = _run(tmp_path, "token", "list")
    assert "lms" in listed.stdout and "active" in listed.stdout and "sg_" not in listed.stdout
    assert _run(tmp_path, "token", "revoke", "1").returncode == 0
    assert "revoked" in _run(tmp_path, "token", "list").stdout
    assert _run(tmp_path, "token", "revoke", "1").returncode == 2


def test_unsafe_settings_refuse_to_start(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "server.cli", "serve", "--host", "0.0.0.0"],
                          capture_output=True, text=True, cwd=ROOT, env=_env(tmp_path), timeout=60)
    assert proc.returncode == 2 and "SHADERGRADE_PUBLIC" in proc.stderr


@pytest.mark.timeout(120)
def test_serve_prints_the_url_and_a_first_start_token_and_answers(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = _env(tmp_path, SHADERGRADE_DEV="1", SHADERGRADE_WORKERS="1")
    with subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "--port", str(port)], cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True) as proc:
        try:
            assert proc.stdout is not None
            first = proc.stdout.readline()
            second = proc.stdout.readline()
            assert "instructor token" in first and "sg_" in first
            assert f"http://127.0.0.1:{port}" in second
            deadline = time.monotonic() + 60
            while True:
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=2) as response:
                        assert b'"status":"ok"' in response.read()
                        break
                except OSError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.3)
        finally:
            proc.terminate()
            proc.wait(timeout=30)


def test_lti_register_list_and_rotate_key(tmp_path: Path) -> None:
    urls = ["--auth-url", "https://lms.example.edu/auth", "--token-url", "https://lms.example.edu/token",
            "--jwks-url", "https://lms.example.edu/jwks"]
    made = _run(tmp_path, "lti", "register", "--name", "moodle", "--issuer", "https://lms.example.edu",
                "--client-id", "abc", *urls, "--deployment", "1")
    assert made.returncode == 0, made.stderr
    assert made.stdout == "platform 1 (moodle): deployments 1\n"
    more = _run(tmp_path, "lti", "register", "--issuer", "https://lms.example.edu", "--client-id", "abc", *urls,
                "--deployment", "2")
    assert more.stdout == "platform 1 (moodle): deployments 1, 2\n", more.stderr
    assert "client abc  deployments 1, 2" in _run(tmp_path, "lti", "list").stdout
    bad = _run(tmp_path, "lti", "register", "--issuer", "lms", "--client-id", "x", *urls, "--deployment", "1")
    assert bad.returncode == 2 and "issuer must be an http(s) URL" in bad.stderr
    assert _run(tmp_path, "lti", "rotate-key").stdout.startswith("new signing key ")
