"""The instructor's pages over HTTP (sign-in, the session cookie, CSRF, the rules form, the class table) and
the starter downloads, against the real app on both databases, without grading."""

from __future__ import annotations

import io
import re
import zipfile
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.auth import create_token
from server.main import create_app
from server.sessions import INSTRUCTOR_COOKIE

from .test_students import ROSTER, browser, instructor_header, student_settings

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def app(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    app = create_app(student_settings(database_url, tmp_path_factory.mktemp("data")), grading=False)
    with TestClient(app):
        yield app


def _token(app: FastAPI, role: str = "instructor") -> tuple[int, str]:
    with app.state.shadergrade.sessions() as session:
        token, secret = create_token(session, f"pages {role}", role)
        return token.id, secret


def _signed_in(app: FastAPI) -> tuple[TestClient, int]:
    token_id, secret = _token(app)
    client = browser(app)
    answer = client.post("/instructor/login", data={"token": secret, "next": "/instructor"}, follow_redirects=False)
    assert answer.status_code == 303 and answer.headers["location"] == "/instructor", answer.text
    return client, token_id


def _csrf(client: TestClient, path: str = "/instructor") -> str:
    page = client.get(path)
    assert page.status_code == 200, page.text
    found = re.search(r'name="csrf" value="([0-9a-f]{64})"', page.text)
    assert found is not None
    return found.group(1)


def test_only_an_instructor_token_signs_in_and_the_cookie_is_http_only_and_strict(app: FastAPI) -> None:
    client = browser(app)
    assert client.get("/instructor", follow_redirects=False).headers["location"].startswith("/instructor/login")
    _, lms = _token(app, "lms")
    refused = client.post("/instructor/login", data={"token": lms})
    assert refused.status_code == 401 and "LMS token" in refused.text
    assert client.post("/instructor/login", data={"token": "sg_wrong"}).status_code == 401
    _, secret = _token(app)
    answer = client.post("/instructor/login", data={"token": secret}, follow_redirects=False)
    cookie = answer.headers["set-cookie"]
    assert cookie.startswith(INSTRUCTOR_COOKIE) and "HttpOnly" in cookie and "SameSite=strict" in cookie
    assert client.get("/instructor").status_code == 200
    redirected = client.post("/instructor/login", data={"token": secret, "next": "https://evil.example/"},
                             follow_redirects=False)
    assert redirected.headers["location"] == "/instructor"  # never off-site


def test_the_session_reads_the_api_but_changes_nothing_through_it(app: FastAPI) -> None:
    client, _ = _signed_in(app)
    assert client.get("/api/v1/assignments/exercise4/grades?format=csv").status_code == 200
    assert client.get("/api/v1/me").json()["role"] == "instructor"
    assert client.post("/api/v1/assignments/exercise4/regrade").status_code == 401


def test_revoking_the_token_ends_its_sessions(app: FastAPI) -> None:
    client, token_id = _signed_in(app)
    csrf = _csrf(client, "/instructor/tokens")
    revoked = client.post(f"/instructor/tokens/{token_id}/revoke", data={"csrf": csrf}, follow_redirects=False)
    assert revoked.status_code == 303
    assert client.get("/instructor", follow_redirects=False).status_code == 303
    assert client.get("/api/v1/me").status_code == 401


def test_forms_need_the_sessions_csrf_token(app: FastAPI) -> None:
    client, _ = _signed_in(app)
    other, _ = _signed_in(app)
    assert client.post("/instructor/regrade", data={}).status_code == 403
    assert client.post("/instructor/regrade", data={"csrf": _csrf(other)}).status_code == 403  # another session's
    assert client.post("/instructor/regrade", data={"csrf": _csrf(client)}).status_code == 200


def test_the_rules_form_sets_the_assignment_settings_and_explains_a_bad_value(app: FastAPI) -> None:
    client, _ = _signed_in(app)
    form = {"csrf": _csrf(client), "due_at": "2031-05-01T12:30", "late_policy": "penalty",
            "penalty_per_day": "25", "attempt_limit": "3"}
    assert client.post("/instructor/settings", data=form).status_code == 200
    settings = client.get("/api/v1/assignments/exercise4/settings").json()
    assert settings == {"assignment": "exercise4", "due_at": "2031-05-01T12:30:00Z", "late_policy": "penalty",
                        "penalty_per_day": 0.25, "attempt_limit": 3}
    bad = client.post("/instructor/settings", data={**form, "due_at": "next tuesday"})
    assert bad.status_code == 422 and "next tuesday" in bad.text
    no_due = client.post("/instructor/settings", data={**form, "due_at": ""})
    assert no_due.status_code == 422 and "due date" in no_due.text
    reset = {"csrf": form["csrf"], "due_at": "", "late_policy": "none", "penalty_per_day": "0", "attempt_limit": ""}
    assert client.post("/instructor/settings", data=reset).status_code == 200


def test_the_class_table_lists_the_roster_and_pending_submissions(app: FastAPI) -> None:
    header = instructor_header(app)
    browser(app).post("/api/v1/roster", content=ROSTER, headers={**header, "Content-Type": "text/csv"})
    files = {"files": ("x.frag", b"#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n")}
    assert browser(app).post("/api/v1/submissions", data={"student": "alice"}, files=files,
                             headers=header).status_code == 202
    client, _ = _signed_in(app)
    page = client.get("/instructor").text
    alice = re.search(r'<tr data-student="alice"[^>]*>(.*?)</tr>', page, re.S)
    bob = re.search(r'<tr data-student="bob"[^>]*>(.*?)</tr>', page, re.S)
    assert alice is not None and bob is not None
    assert "1 pending" in alice.group(1) and "Alice Liddell" in alice.group(1)
    assert "Bob Stone" in bob.group(1) and "pending" not in bob.group(1)


def test_a_student_session_does_not_open_the_instructor_pages(app: FastAPI) -> None:
    header = instructor_header(app)
    answer = browser(app).post("/api/v1/roster", content="id\ndave\n", headers={**header, "Content-Type": "text/csv"})
    student = browser(app, answer.json()[0]["link"])
    assert student.get("/instructor", follow_redirects=False).headers["location"].startswith("/instructor/login")


@pytest.mark.parametrize("kind, expected", [("vertex", "uniform mat4 matGeo;"),
                                            ("fragment", "uniform float shininess;")])
def test_the_starter_templates_download(app: FastAPI, kind: str, expected: str) -> None:
    answer = browser(app).get(f"/api/v1/assignments/exercise4/starter/{kind}")
    assert answer.status_code == 200 and expected in answer.text
    assert "attachment" in answer.headers["content-disposition"]


def test_the_shadered_preset_holds_both_templates_and_the_defaults(app: FastAPI) -> None:
    client = browser(app)
    detail: dict[str, Any] = client.get("/api/v1/assignments/exercise4").json()
    assert set(detail["starter_files"]) == {"vertex", "fragment", "shadered"}
    answer = client.get(detail["starter_files"]["shadered"])
    with zipfile.ZipFile(io.BytesIO(answer.content)) as archive:
        sprj = archive.read("exercise4.sprj").decode()
        assert archive.read("shaders/starter.frag").decode() == detail["starter_fragment"]
    assert 'name="shininess"' in sprj and "<value>32</value>" in sprj
    assert 'system="GeometryTransform"' in sprj
    assert client.get("/api/v1/assignments/exercise4/starter/pixel").status_code == 422


def test_notices_are_picked_from_a_fixed_set_never_taken_from_the_address(app: FastAPI) -> None:
    client, _ = _signed_in(app)
    forged = client.get("/instructor", params={"notice": "<b>Grades are final</b>: mail evil@example.org"}).text
    assert 'id="notice"' not in forged and "evil@example.org" not in forged
    saved = client.get("/instructor", params={"notice": "regrade-queued", "count": "7<script>"}).text
    assert '<p class="notice" role="status" id="notice">0 submission(s) queued for regrading.</p>' in saved
    counted = client.get("/instructor", params={"notice": "regrade-queued", "count": "7"}).text
    assert "7 submission(s) queued for regrading." in counted


def test_the_waiting_count_and_the_student_page_need_a_signed_in_instructor(app: FastAPI) -> None:
    assert browser(app).get("/instructor/pending").status_code == 401
    assert browser(app).get("/instructor/students/alice", follow_redirects=False).status_code == 303
    client, _ = _signed_in(app)
    assert set(client.get("/instructor/pending").json()) == {"pending"}
    assert client.get("/instructor/students/nobody-at-all").status_code == 404
    csrf = _csrf(client)
    assert client.post("/instructor/webhooks/999999/retry", data={"csrf": csrf}).status_code == 409
    assert client.post("/instructor/students/nobody-at-all/delete", data={"csrf": csrf}).status_code == 404
    assert client.post("/instructor/students/alice/delete", data={}).status_code == 403  # no CSRF token
