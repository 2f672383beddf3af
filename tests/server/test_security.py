"""The attacks of the hardening run, made against the real app on both databases: cross-site writes with a
student's or an instructor's cookie, links built from a forged Host header, security headers, an
Idempotency-Key reused for another student or another body, and one lms token reading another's work."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.auth import create_token, lookup
from server.config import ConfigError, load_settings
from server.main import create_app
from server.security import DOCS_CSP, PAGES_CSP

from ..conftest import ROOT
from .conftest import wait_graded
from .test_api import example_files
from .test_students import ROSTER, browser, instructor_header, student_settings

pytestmark = pytest.mark.timeout(180)

EVIL = "http://evil.example"
SIBLING = "http://127.0.0.1:8001"  # another port of the same host is another origin


@pytest.fixture(scope="module")
def app(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    app = create_app(student_settings(database_url, tmp_path_factory.mktemp("data")))
    with TestClient(app):
        yield app


@pytest.fixture(scope="module")
def instructor(app: FastAPI) -> dict[str, str]:
    return instructor_header(app)


@pytest.fixture(scope="module")
def links(app: FastAPI, instructor: dict[str, str]) -> dict[str, str]:
    answer = browser(app).post("/api/v1/roster", content=ROSTER, headers={**instructor, "Content-Type": "text/csv"})
    assert answer.status_code == 200, answer.text
    return {s["id"]: s["link"] for s in answer.json()}


def _token(app: FastAPI, role: str = "lms", scope: str | None = None) -> dict[str, str]:
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, f"security {role} {scope}", role, scope)
    return {"Authorization": f"Bearer {secret}"}


def _count(app: FastAPI, instructor: dict[str, str], student: str) -> int:
    return len(browser(app).get("/api/v1/submissions", params={"student": student}, headers=instructor).json())


def _csrf(client: TestClient, path: str) -> str:
    found = re.search(r'name="csrf" value="([0-9a-f]{64})"', client.get(path).text)
    assert found is not None
    return found.group(1)


# --- CSRF: the token and the same-origin check -------------------------------------------------------

def test_a_cross_site_post_with_the_students_cookie_spends_no_attempt(
        app: FastAPI, instructor: dict[str, str], links: dict[str, str]) -> None:
    alice = browser(app, links["alice"])
    csrf = alice.get("/api/v1/me").json()["csrf_token"]
    before = _count(app, instructor, "alice")
    for origin in (EVIL, SIBLING, "null"):  # what a page elsewhere (or a sandboxed frame) sends
        forged = alice.post("/api/v1/submissions", files=example_files(), headers={"Origin": origin})
        assert forged.status_code == 403 and "cross-origin" in forged.text, origin
        with_token = alice.post("/api/v1/submissions", files=example_files(),
                                headers={"Origin": origin, "X-CSRF-Token": csrf})
        assert with_token.status_code == 403, origin  # a leaked token alone is not enough either
    bare = TestClient(app, base_url=app.state.shadergrade.settings.origin, cookies=dict(alice.cookies))
    assert bare.post("/api/v1/submissions", files=example_files(), headers={"X-CSRF-Token": csrf}).status_code == 403
    no_token = alice.post("/api/v1/submissions", files=example_files())  # same origin, no CSRF token
    assert no_token.status_code == 403 and "X-CSRF-Token" in no_token.text
    wrong = alice.post("/api/v1/submissions", files=example_files(), headers={"X-CSRF-Token": "0" * 64})
    assert wrong.status_code == 403
    assert _count(app, instructor, "alice") == before
    sent = alice.post("/api/v1/submissions", files=example_files(), headers={"X-CSRF-Token": csrf})
    assert sent.status_code == 202, sent.text
    origin = app.state.shadergrade.settings.origin
    by_referer = bare.post("/api/v1/submissions", files=example_files(),
                           headers={"X-CSRF-Token": csrf, "Referer": f"{origin}/results/x"})
    assert by_referer.status_code == 202, by_referer.text  # no Origin: the Referer's origin is checked
    assert bare.post("/api/v1/submissions", files=example_files(), headers={
        "X-CSRF-Token": csrf, "Referer": f"{EVIL}/{origin}/"}).status_code == 403
    assert _count(app, instructor, "alice") == before + 2


def test_bearer_token_calls_are_not_checked_for_origin(app: FastAPI, instructor: dict[str, str]) -> None:
    lms = _token(app)
    client = TestClient(app)  # no Origin, another Host: a server-to-server call
    sent = client.post("/api/v1/submissions", files=example_files(), data={"student": "zoe"},
                       headers={**lms, "Origin": EVIL})
    assert sent.status_code == 202, sent.text


def test_the_submit_form_and_the_instructor_forms_refuse_other_origins(
        app: FastAPI, instructor: dict[str, str], links: dict[str, str]) -> None:
    bob = browser(app, links["bob"])
    form = {"csrf": _csrf(bob, "/"), "source": "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"}
    before = _count(app, instructor, "bob")
    assert bob.post("/submit", data=form, headers={"Origin": SIBLING}).status_code == 403
    assert _count(app, instructor, "bob") == before
    assert bob.post("/submit", data=form, follow_redirects=False).status_code == 303
    assert _count(app, instructor, "bob") == before + 1
    teacher = browser(app)
    _, secret = instructor["Authorization"].split()
    teacher.post("/instructor/login", data={"token": secret})
    csrf = _csrf(teacher, "/instructor/tokens")
    refused = teacher.post("/instructor/tokens", data={"csrf": csrf, "name": "stolen", "role": "instructor"},
                           headers={"Origin": EVIL})
    assert refused.status_code == 403 and "stolen" not in teacher.get("/instructor/tokens").text
    assert browser(app).post("/instructor/login", data={"token": secret}, headers={"Origin": EVIL}).status_code == 403


# --- revocable sessions -------------------------------------------------------------------------------

def test_after_sign_out_a_captured_instructor_cookie_opens_nothing(app: FastAPI) -> None:
    _, secret = _token(app, "instructor")["Authorization"].split()
    teacher = browser(app)
    teacher.post("/instructor/login", data={"token": secret})
    csrf = _csrf(teacher, "/instructor/tokens")
    captured = browser(app)
    captured.cookies.update(dict(teacher.cookies))
    assert captured.get("/api/v1/me").json()["role"] == "instructor"
    assert teacher.post("/instructor/logout", data={"csrf": csrf}, follow_redirects=False).status_code == 303
    assert captured.get("/api/v1/me").status_code == 401
    assert captured.get("/instructor", follow_redirects=False).headers["location"].startswith("/instructor/login")
    made = captured.post("/instructor/tokens", data={"csrf": csrf, "name": "after sign-out", "role": "instructor"},
                         follow_redirects=False)
    assert made.status_code == 303 and made.headers["location"].startswith("/instructor/login")
    again = browser(app)
    again.post("/instructor/login", data={"token": secret})
    assert "after sign-out" not in again.get("/instructor/tokens").text


def test_revoking_a_token_ends_every_session_opened_with_it(app: FastAPI) -> None:
    with app.state.shadergrade.sessions() as session:
        token, secret = create_token(session, "two browsers", "instructor")
    first, second = browser(app), browser(app)
    for client in (first, second):
        client.post("/instructor/login", data={"token": secret})
        assert client.get("/api/v1/me").json()["role"] == "instructor"
    revoked = first.post(f"/instructor/tokens/{token.id}/revoke", data={"csrf": _csrf(first, "/instructor/tokens")},
                         follow_redirects=False)
    assert revoked.status_code == 303
    assert first.get("/api/v1/me").status_code == second.get("/api/v1/me").status_code == 401


def test_a_regenerated_link_ends_the_students_old_sessions(app: FastAPI, instructor: dict[str, str]) -> None:
    answer = browser(app).post("/api/v1/roster", headers=instructor, json={"students": [{"id": "ruth"}]})
    ruth = browser(app, answer.json()[0]["link"])
    assert ruth.get("/api/v1/me").json()["student"] == "ruth"
    browser(app).post("/api/v1/roster", headers=instructor, json={"students": [{"id": "ruth"}], "regenerate": True})
    assert ruth.get("/api/v1/me").status_code == 401


# --- links and headers --------------------------------------------------------------------------------

def test_links_use_the_public_url_whatever_the_host_header_says(database_url: str, tmp_path: Path) -> None:
    settings = student_settings(database_url, tmp_path).model_copy(update=dict(public_url="https://grading.example.edu"))
    app = create_app(settings, grading=False)
    with TestClient(app, base_url="https://grading.example.edu") as client:
        header = instructor_header(app)
        answer = client.post("/api/v1/roster", content="id\nhank\n",
                             headers={**header, "Content-Type": "text/csv", "Host": "evil.example"})
        [hank] = answer.json()
        assert hank["link"].startswith("https://grading.example.edu/s/"), hank
        opened = client.get(hank["link"].removeprefix("https://grading.example.edu"), follow_redirects=False)
        cookie = opened.headers["set-cookie"]
        assert "Secure" in cookie and "HttpOnly" in cookie
        assert opened.headers["strict-transport-security"] == "max-age=31536000"
        assert opened.headers["referrer-policy"] == "no-referrer"  # the key is in that URL
        _, secret = header["Authorization"].split()
        login = client.post("/instructor/login", data={"token": secret}, follow_redirects=False,
                            headers={"Origin": "https://grading.example.edu", "Host": "evil.example"})
        assert "Secure" in login.headers["set-cookie"]
        page = client.get("/instructor/roster", headers={"Host": "evil.example"})
        assert page.status_code == 200 and "evil.example" not in page.text
        slash = client.get("/api/v1/assignments/", headers={"Host": "evil.example"}, follow_redirects=False)
        assert slash.status_code == 307 and slash.headers["location"].startswith("https://grading.example.edu/")


def test_every_page_sends_the_security_headers_and_holds_no_inline_code(
        app: FastAPI, links: dict[str, str]) -> None:
    alice = browser(app, links["alice"])
    csrf = alice.get("/api/v1/me").json()["csrf_token"]
    sub = alice.post("/api/v1/submissions", files=example_files(), headers={"X-CSRF-Token": csrf}).json()
    pages = ["/", "/instructor/login", "/api/v1/assignments", f"/results/{sub['id']}"]
    for path in pages:
        answer = alice.get(path)
        assert answer.status_code == 200, path
        assert answer.headers["content-security-policy"] == PAGES_CSP, path
        assert "frame-ancestors 'none'" in PAGES_CSP and "'unsafe-inline'" not in PAGES_CSP
        assert answer.headers["x-frame-options"] == "DENY" and answer.headers["x-content-type-options"] == "nosniff"
        assert answer.headers["referrer-policy"] == "same-origin"
        assert "strict-transport-security" not in answer.headers  # plain http: HSTS would be ignored or wrong
        assert not re.search(r"<script(?![^>]*\bsrc=)|<style|\son[a-z]+=|style=", answer.text), path
    assert alice.get("/static/result.js").status_code == alice.get("/static/shadergrade.css").status_code == 200
    docs = alice.get("/docs").headers["content-security-policy"]  # Swagger UI's own CDN script, framed by no one
    assert docs == DOCS_CSP and "frame-ancestors 'none'" in docs
    assert 'href="/static/shadergrade.css"' in alice.get("/").text


@pytest.mark.parametrize("value, expected", [
    ("https://Grading.Example.edu/", "https://grading.example.edu"), ("https://g.example:443", "https://g.example"),
    ("http://10.0.0.5:8080", "http://10.0.0.5:8080"), ("http://[::1]:9000", "http://[::1]:9000")])
def test_the_public_url_is_normalised(value: str, expected: str) -> None:
    assert load_settings({"SHADERGRADE_PUBLIC_URL": value}).origin == expected


@pytest.mark.parametrize("value", ["grading.example.edu", "ftp://g.example", "https://g.example/grader",
                                   "https://user@g.example", "https://g.example?x=1", "https://g.example:99999"])
def test_a_public_url_that_is_not_an_origin_refuses_to_start(value: str) -> None:
    with pytest.raises(ConfigError, match="SHADERGRADE_PUBLIC_URL"):
        load_settings({"SHADERGRADE_PUBLIC_URL": value})


def test_listening_beyond_this_machine_needs_the_public_url() -> None:
    with pytest.raises(ConfigError, match="SHADERGRADE_PUBLIC_URL"):
        load_settings({"SHADERGRADE_HOST": "0.0.0.0", "SHADERGRADE_PUBLIC": "1"})
    assert load_settings({"SHADERGRADE_HOST": "0.0.0.0", "SHADERGRADE_PUBLIC": "1",
                          "SHADERGRADE_PUBLIC_URL": "https://g.example"}).https
    assert load_settings({"SHADERGRADE_DEV": "1", "SHADERGRADE_PORT": "9001"}).origin == "http://127.0.0.1:9001"


# --- Idempotency-Key ----------------------------------------------------------------------------------

def _submit(client: TestClient, headers: dict[str, str], key: str, student: str | None = None,
            files: Any = None) -> Any:
    data = {"student": student} if student else {}
    return client.post("/api/v1/submissions", files=files or example_files(), data=data,
                       headers={**headers, "Idempotency-Key": key})


def test_a_key_reused_for_another_student_never_answers_with_the_first_students_submission(
        app: FastAPI, instructor: dict[str, str]) -> None:
    lms, client = _token(app), browser(app)
    first = _submit(client, lms, "k-1", "ida")
    assert first.status_code == 202, first.text
    other = _submit(client, lms, "k-1", "jack")
    assert other.status_code == 202 and other.json()["id"] != first.json()["id"]
    assert client.get(f"/api/v1/submissions/{other.json()['id']}", headers=lms).json()["student"] == "jack"
    assert _submit(client, lms, "k-1", "ida").json()["id"] == first.json()["id"]  # a true retry
    changed = _submit(client, lms, "k-1", "ida", files=[("files", ("x.frag", b"void main() {}\n", "text/plain"))])
    assert changed.status_code == 422 and "different request" in changed.text
    assert _count(app, instructor, "ida") == _count(app, instructor, "jack") == 1
    another_token = _submit(client, _token(app), "k-1", "ida")  # keys belong to their caller
    assert another_token.status_code == 202 and another_token.json()["id"] != first.json()["id"]


def test_a_students_key_is_their_own(app: FastAPI, links: dict[str, str]) -> None:
    alice, bob = browser(app, links["alice"]), browser(app, links["bob"])
    mine = _submit(alice, {"X-CSRF-Token": alice.get("/api/v1/me").json()["csrf_token"]}, "shared")
    theirs = _submit(bob, {"X-CSRF-Token": bob.get("/api/v1/me").json()["csrf_token"]}, "shared")
    assert mine.status_code == theirs.status_code == 202
    assert mine.json()["id"] != theirs.json()["id"]
    assert bob.get(f"/api/v1/submissions/{theirs.json()['id']}").json()["student"] == "bob"


# --- token scopes -------------------------------------------------------------------------------------

def test_an_lms_token_reads_only_what_its_scope_covers(app: FastAPI, instructor: dict[str, str]) -> None:
    a, b = _token(app), _token(app)
    course, elsewhere = _token(app, scope="assignments:exercise4"), _token(app, scope="assignments:other")
    client = browser(app)
    sent = client.post("/api/v1/submissions", files=example_files(), data={"student": "kim"}, headers=a)
    assert sent.status_code == 202, sent.text
    sid = sent.json()["id"]
    body = wait_graded(client, a, sid)
    zip_path = f"/api/v1/submissions/{sid}/checks/{body['result']['tasks'][0]['id']}/1.zip"
    paths = [f"/api/v1/submissions/{sid}", f"/api/v1/submissions/{sid}/deliveries", zip_path]
    for headers, code in ((a, 200), (b, 404), (course, 200), (elsewhere, 404), (instructor, 200)):
        assert [client.get(p, headers=headers).status_code for p in paths] == [code] * 3
    assert [s["id"] for s in client.get("/api/v1/submissions", params={"student": "kim"}, headers=a).json()] == [sid]
    assert client.get("/api/v1/submissions", params={"student": "kim"}, headers=b).json() == []
    assert client.get("/api/v1/submissions", headers=elsewhere).json() == []
    assert sid in [s["id"] for s in client.get("/api/v1/submissions", headers=course).json()]
    refused = client.post("/api/v1/submissions", files=example_files(), data={"student": "kim"}, headers=elsewhere)
    assert refused.status_code == 403 and "scope" in refused.text


def test_the_tokens_page_creates_a_scoped_token_and_refuses_a_bad_scope(app: FastAPI,
                                                                       instructor: dict[str, str]) -> None:
    teacher = browser(app)
    teacher.post("/instructor/login", data={"token": instructor["Authorization"].split()[1]})
    csrf = _csrf(teacher, "/instructor/tokens")
    made = teacher.post("/instructor/tokens", data={"csrf": csrf, "name": "canvas", "role": "lms",
                                                    "scope": "assignments:exercise4"})
    assert made.status_code == 200 and "assignments:exercise4" in made.text
    secret = re.search(r'id="token-secret">(sg_[^<]+)<', made.text)
    assert secret is not None
    with app.state.shadergrade.sessions() as session:
        token = lookup(session, secret.group(1))
        assert token is not None and token.scope == "assignments:exercise4"
    bad = teacher.post("/instructor/tokens", data={"csrf": csrf, "name": "x", "role": "lms", "scope": "everything"})
    assert bad.status_code == 422 and "scope" in bad.text
    default = teacher.post("/instructor/tokens", data={"csrf": csrf, "name": "moodle", "role": "lms"})
    assert default.status_code == 200 and "<td>own</td>" in default.text


def test_the_cli_creates_scoped_tokens_and_lists_their_scopes(app: FastAPI, database_url: str,
                                                             tmp_path: Path) -> None:
    env = {**os.environ, "SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path)}

    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "server.cli", "token", *args], capture_output=True, text=True,
                              cwd=ROOT, env=env, timeout=60)

    made = cli("create", "--role", "lms", "--name", "canvas", "--scope", "assignments:exercise4")
    assert made.returncode == 0 and "scope assignments:exercise4" in made.stderr, made.stderr
    plain = cli("create", "--role", "lms", "--name", "moodle")
    assert plain.returncode == 0 and "scope own" in plain.stderr
    listed = cli("list").stdout
    assert re.search(r"assignments:exercise4\s+canvas", listed) and re.search(r"own\s+moodle", listed), listed
    assert cli("create", "--role", "lms", "--name", "x", "--scope", "everything").returncode == 2
    assert cli("create", "--role", "instructor", "--name", "x", "--scope", "own").returncode == 2
    secret = made.stdout.rsplit(" ", 1)[-1].strip()
    assert browser(app).get("/api/v1/submissions", headers={"Authorization": f"Bearer {secret}"}).status_code == 200
