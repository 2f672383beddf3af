"""The roster, personal links and student sessions, and open practice, against the real app and both databases."""

from __future__ import annotations

import csv
import io
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.auth import create_token
from server.main import create_app
from server.sessions import COOKIE

from ..conftest import ROOT
from .conftest import lms_header, settings_for, wait_graded
from .test_api import example_files

SECRET = "test-secret-key-" + "x" * 32
ROSTER = "Student ID;Full Name;E-Mail\nalice;Alice Liddell;alice@example.org\nbob;Bob Stone;bob@example.org\n"


def student_settings(database_url: str, data_dir: Path, **changes: Any) -> Any:
    """The test settings with a session-signing key (and any other changes)."""
    return settings_for(database_url, data_dir).model_copy(update=dict(secret_key=SECRET, **changes))


def instructor_header(app: FastAPI) -> dict[str, str]:
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, "test instructor", "instructor")
    return {"Authorization": f"Bearer {secret}"}


def browser(app: FastAPI, link: str | None = None) -> TestClient:
    """A client of the running app with its own cookie jar, at the service's public origin and sending it
    as Origin (as a browser does), signed in through ``link`` when given."""
    origin = app.state.shadergrade.settings.origin
    # Not entered: the app's lifespan already runs under the `app` fixture's client.
    client = TestClient(app, base_url=origin, headers={"Origin": origin})
    if link is not None:
        opened = client.get(urlsplit(link).path, follow_redirects=False)
        assert opened.status_code == 303 and opened.headers["location"] == "/", opened.text
    return client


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


@pytest.mark.timeout(120)
def test_a_roster_import_answers_each_new_link_once_and_the_listing_never_shows_keys(
        app: FastAPI, instructor: dict[str, str], links: dict[str, str]) -> None:
    assert set(links) == {"alice", "bob"} and all("/s/" in link for link in links.values())
    client = browser(app)
    listed = client.get("/api/v1/roster", headers=instructor).json()
    assert [(s["id"], s["name"], s["email"], s["has_link"]) for s in listed] == [
        ("alice", "Alice Liddell", "alice@example.org", True), ("bob", "Bob Stone", "bob@example.org", True)]
    assert "/s/" not in str(listed) and urlsplit(links["alice"]).path.split("/")[-1] not in str(listed)
    again = client.post("/api/v1/roster", headers=instructor,
                        json={"students": [{"id": "bob", "name": "Robert Stone"}, {"id": "carol"}]})
    assert [(s["id"], s["added"], s["link"] is None) for s in again.json()] == [
        ("bob", False, True), ("carol", True, False)]
    assert client.get("/api/v1/roster", headers=instructor).json()[1]["name"] == "Robert Stone"
    assert client.post("/api/v1/roster", content="name,email\nx,y\n", headers={
        **instructor, "Content-Type": "text/csv"}).status_code == 422
    assert client.post("/api/v1/roster", content=ROSTER, headers=lms_header(app)).status_code == 403


@pytest.mark.timeout(120)
def test_a_multipart_roster_with_regenerate_replaces_links_and_ends_old_sessions(
        app: FastAPI, instructor: dict[str, str]) -> None:
    client = browser(app)
    first = client.post("/api/v1/roster", headers=instructor,
                        files={"file": ("class.csv", b"student_id,name\ndave,Dave\n", "text/csv")}).json()
    dave = browser(app, first[0]["link"])
    assert dave.get("/api/v1/me").json()["student"] == "dave"
    second = client.post("/api/v1/roster", params={"regenerate": "1"}, headers=instructor,
                         files={"file": ("class.csv", b"student_id,name\ndave,Dave\n", "text/csv")}).json()
    assert second[0]["link"] not in (None, first[0]["link"])
    assert dave.get("/api/v1/me").status_code == 401
    assert browser(app).get(urlsplit(first[0]["link"]).path).status_code == 404
    browser(app, second[0]["link"])


@pytest.mark.timeout(60)
def test_a_link_opens_an_http_only_session_and_me_answers(app: FastAPI, links: dict[str, str]) -> None:
    client = TestClient(app)
    opened = client.get(urlsplit(links["alice"]).path, follow_redirects=False)
    assert opened.status_code == 303 and opened.headers["location"] == "/"
    cookie = opened.headers["set-cookie"]
    assert cookie.startswith(f"{COOKIE}=") and "HttpOnly" in cookie and "SameSite=lax" in cookie
    assert "Max-Age=1209600" in cookie  # 14 days
    me = client.get("/api/v1/me").json()
    assert {k: me[k] for k in ("role", "student", "name")} == {"role": "student", "student": "alice",
                                                               "name": "Alice Liddell"}


@pytest.mark.timeout(60)
def test_a_bad_link_answers_404_and_a_forged_cookie_401(app: FastAPI, links: dict[str, str]) -> None:
    client = browser(app)
    assert client.get("/s/not-a-key", follow_redirects=False).status_code == 404
    assert COOKIE not in client.cookies
    genuine = browser(app, links["bob"]).cookies[COOKIE]
    payload, _, mac = genuine.partition(".")
    forged = TestClient(app, cookies={COOKIE: f"{payload[:-2]}AA.{mac}"})
    assert forged.get("/api/v1/me").status_code == 401
    wrong_token = TestClient(app, cookies={COOKIE: genuine})
    assert wrong_token.get("/api/v1/me", headers={"Authorization": "Bearer sg_nope"}).status_code == 401


@pytest.mark.timeout(180)
def test_a_student_submits_reads_their_result_and_never_sees_another_students(
        app: FastAPI, links: dict[str, str]) -> None:
    alice, bob = browser(app, links["alice"]), browser(app, links["bob"])
    # The student field is ignored for a session: a submission is always the session's own.
    csrf = {"X-CSRF-Token": alice.get("/api/v1/me").json()["csrf_token"]}
    sent = alice.post("/api/v1/submissions", files=example_files(), data={"student": "bob"}, headers=csrf)
    assert sent.status_code == 202, sent.text
    body = wait_graded(alice, {}, sent.json()["id"])
    assert body["student"] == "alice" and body["status"] == "graded" and body["result"]["score"] == 5.0
    assert [s["id"] for s in alice.get("/api/v1/submissions").json()] == [body["id"]]
    assert bob.get(f"/api/v1/submissions/{body['id']}").status_code == 404
    assert bob.get("/api/v1/submissions", params={"student": "alice"}).json() == []
    assert bob.get("/api/v1/roster").status_code == 403
    assert bob.get("/api/v1/students/alice/export").status_code == 403


@pytest.mark.timeout(60)
def test_open_practice_is_off_by_default_and_opens_a_session_when_on(app: FastAPI) -> None:
    refused = browser(app).post("/api/v1/practice")
    assert refused.status_code == 403 and "SHADERGRADE_OPEN_PRACTICE" in refused.json()["detail"]
    state = app.state.shadergrade
    state.settings = state.settings.model_copy(update=dict(open_practice=True))
    try:
        visitor = browser(app)
        answer = visitor.post("/api/v1/practice")
        assert answer.status_code == 201, answer.text
        student = answer.json()["student"]
        assert student.startswith("practice-") and visitor.get("/api/v1/me").json()["student"] == student
        assert browser(app, answer.json()["link"]).get("/api/v1/me").json()["student"] == student
        assert browser(app).post("/api/v1/practice").json()["student"] != student
    finally:
        state.settings = state.settings.model_copy(update=dict(open_practice=False))


def _cli(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, **env}, timeout=60)


@pytest.mark.timeout(120)
def test_the_cli_roster_import_prints_links_that_open_sessions(app: FastAPI, database_url: str,
                                                               tmp_path: Path) -> None:
    roster = tmp_path / "class.csv"
    roster.write_text("id,name,email\nerin,Erin Wu,erin@example.org\nfrank,Frank Ode,\n", encoding="utf-8")
    env = {"SHADERGRADE_DATA_DIR": str(tmp_path / "data"), "SHADERGRADE_DATABASE_URL": database_url}
    done = _cli(env, "roster", "import", str(roster), "--print-links")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "id,name,email,link" and len(lines) == 3
    erin = lines[1].split(",")
    assert erin[:3] == ["erin", "Erin Wu", "erin@example.org"] and erin[3].startswith("http://127.0.0.1:8000/s/")
    assert browser(app, erin[3]).get("/api/v1/me").json()["name"] == "Erin Wu"
    again = _cli(env, "roster", "import", str(roster))
    assert again.returncode == 0 and "(link kept)" in again.stdout and "/s/" not in again.stdout
    bad = tmp_path / "bad.csv"
    bad.write_text("name\nnobody\n", encoding="utf-8")
    refused = _cli(env, "roster", "import", str(bad))
    assert refused.returncode == 2 and "student id" in refused.stderr


@pytest.mark.timeout(60)
def test_serve_outside_development_mode_needs_a_secret_key(tmp_path: Path) -> None:
    proc = _cli({"SHADERGRADE_DATA_DIR": str(tmp_path / "data"), "SHADERGRADE_DEV": "0"}, "serve")
    assert proc.returncode == 2 and "SHADERGRADE_SECRET_KEY" in proc.stderr


@pytest.mark.timeout(120)
def test_serve_in_development_mode_prints_a_demo_students_link(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"), "SHADERGRADE_DEV": "1",
           "SHADERGRADE_WORKERS": "1"}
    with subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "--port", str(port)], cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True) as proc:
        try:
            assert proc.stdout is not None
            lines = [proc.stdout.readline() for _ in range(3)]
            assert "demo student link" in lines[2], lines
            link = lines[2].split()[-1]
            assert link.startswith(f"http://127.0.0.1:{port}/s/")
            assert (tmp_path / "data" / "secret_key").stat().st_mode & 0o077 == 0
            opener = urllib.request.build_opener(_NoRedirect)
            deadline = time.monotonic() + 60
            while True:
                try:
                    opener.open(link, timeout=2)
                except urllib.error.HTTPError as answer:
                    assert answer.code == 303 and COOKIE in answer.headers["set-cookie"]
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.3)
        finally:
            proc.terminate()
            proc.wait(timeout=30)


class _NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *args: Any, **kwargs: Any) -> None:
        return None


@pytest.mark.timeout(120)
def test_the_cli_mail_merge_csv_neutralises_cells_a_spreadsheet_would_run(database_url: str, tmp_path: Path) -> None:
    roster = tmp_path / "class.csv"
    roster.write_text('id,name,email\n=1+2,"@SUM(A1)", -3+4@example.org\n', encoding="utf-8")
    env = {"SHADERGRADE_DATA_DIR": str(tmp_path / "data"), "SHADERGRADE_DATABASE_URL": database_url}
    done = _cli(env, "roster", "import", str(roster), "--print-links")
    assert done.returncode == 0, done.stderr
    row = next(csv.DictReader(io.StringIO(done.stdout)))
    assert (row["id"], row["name"], row["email"]) == ("'=1+2", "'@SUM(A1)", "'-3+4@example.org")
