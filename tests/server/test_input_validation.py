"""Input the database would refuse (NUL, values longer than their column) answers 422 at the boundary, never
500, on both databases; a student session may not set ``callback_url``.  Against the real app, without grading."""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any
from urllib.parse import quote

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.auth import create_token
from server.main import create_app
from server.models import Student, Submission, SubmissionFile, Token

from .test_students import browser, instructor_header, student_settings

pytestmark = pytest.mark.timeout(120)

SHADER = b"#version 330 core\nvoid main() {}\n"
NUL = "a\x00b"


@pytest.fixture(scope="module")
def app(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    settings = student_settings(database_url, tmp_path_factory.mktemp("data")).model_copy(
        update=dict(allow_private_callbacks=True, rate_per_token=0, rate_per_student=0))
    app = create_app(settings, grading=False)
    with TestClient(app):
        yield app


@pytest.fixture(scope="module")
def client(app: FastAPI) -> TestClient:
    return TestClient(app, raise_server_exceptions=False)  # a server error must show as a 500, not a raise


@pytest.fixture(scope="module")
def instructor(app: FastAPI) -> dict[str, str]:
    return instructor_header(app)


def _stored(app: FastAPI, table: Any) -> int:
    with app.state.shadergrade.sessions() as session:
        return session.query(table).count()


def _json_body(**changes: Any) -> dict[str, Any]:
    body: dict[str, Any] = {"student": "s1", "files": [{"name": "phong.frag", "content": SHADER.decode()}]}
    for key, value in changes.items():
        if key == "file_name":
            body["files"][0]["name"] = value
        else:
            body[key] = value
    return body


JSON_ATTACKS = {
    "NUL in a file name": {"file_name": NUL},
    "a file name over 500 characters": {"file_name": "f" * 501},
    "NUL in the student id": {"student": NUL},
    "a student id over 200 characters": {"student": "s" * 201},
    "a '/' in the student id": {"student": "a/b"},
    "NUL in the callback": {"callback_url": "http://127.0.0.1/\x00"},
    "a callback over 2000 characters": {"callback_url": "http://127.0.0.1/" + "c" * 2000},
    "NUL in the assignment": {"assignment": NUL},
}


@pytest.mark.parametrize("attack", JSON_ATTACKS)
def test_a_json_submission_with_a_field_the_database_refuses_answers_422(
        app: FastAPI, client: TestClient, instructor: dict[str, str], attack: str) -> None:
    before = _stored(app, Submission)
    answer = client.post("/api/v1/submissions", headers=instructor, json=_json_body(**JSON_ATTACKS[attack]))
    assert answer.status_code == 422, answer.text
    assert _stored(app, Submission) == before


MULTIPART_ATTACKS = {
    "NUL in a file name": ({}, NUL),
    "a file name over 500 characters": ({}, "f" * 501),
    "NUL in the student id": ({"student": NUL}, "phong.frag"),
    "a student id over 200 characters": ({"student": "s" * 201}, "phong.frag"),
    "NUL in the callback": ({"callback_url": "http://127.0.0.1/\x00"}, "phong.frag"),
    "a callback over 2000 characters": ({"callback_url": "http://127.0.0.1/" + "c" * 2000}, "phong.frag"),
}


@pytest.mark.parametrize("attack", MULTIPART_ATTACKS)
def test_a_multipart_submission_with_a_field_the_database_refuses_answers_422(
        app: FastAPI, client: TestClient, instructor: dict[str, str], attack: str) -> None:
    fields, file_name = MULTIPART_ATTACKS[attack]
    before = _stored(app, Submission)
    body, kind = multipart({"student": "s1", **fields}, [("files", file_name)])
    answer = client.post("/api/v1/submissions", headers={**instructor, "Content-Type": kind}, content=body)
    assert answer.status_code == 422, answer.text
    assert _stored(app, Submission) == before


def multipart(fields: dict[str, str], files: list[tuple[str, str]]) -> tuple[bytes, str]:
    """A multipart body written byte by byte, as an attacker would (a client library may escape a NUL)."""
    boundary = "sg-boundary-7f3a"
    parts = [f'--{boundary}\r\nContent-Disposition: form-data; name="{k}"\r\n\r\n{v}\r\n'.encode()
             for k, v in fields.items()]
    parts += [f'--{boundary}\r\nContent-Disposition: form-data; name="{field}"; filename="{name}"\r\n'
              'Content-Type: text/plain\r\n\r\n'.encode() + SHADER + b"\r\n" for field, name in files]
    return b"".join(parts) + f"--{boundary}--\r\n".encode(), f"multipart/form-data; boundary={boundary}"


def test_values_at_the_column_limits_are_accepted_and_stored_whole(
        app: FastAPI, client: TestClient, instructor: dict[str, str]) -> None:
    student, name, callback = "s" * 200, "f" * 495 + ".frag", "http://127.0.0.1/" + "c" * (2000 - 17)
    answer = client.post("/api/v1/submissions", headers=instructor,
                         json=_json_body(student=student, file_name=name, callback_url=callback))
    assert answer.status_code == 202, answer.text
    with app.state.shadergrade.sessions() as session:
        sub = session.get(Submission, answer.json()["id"])
        assert sub is not None
        assert (sub.student, sub.files[0].name, sub.callback_url) == (student, name, callback)


QUERY_ATTACKS = [
    ("/api/v1/submissions", {"student": NUL}),
    ("/api/v1/submissions", {"assignment": NUL}),
    ("/api/v1/submissions", {"status": NUL}),
    ("/api/v1/submissions", {"student": "s" * 201}),
    ("/api/v1/assignments/exercise4/grades", {"format": NUL}),
    ("/api/v1/assignments/exercise4/grades", {"pick": NUL}),
    ("/api/v1/webhooks/deliveries", {"failed": NUL}),
]


@pytest.mark.parametrize(("path", "params"), QUERY_ATTACKS)
def test_a_query_parameter_the_database_refuses_answers_422(
        client: TestClient, instructor: dict[str, str], path: str, params: dict[str, str]) -> None:
    answer = client.get(path, params=params, headers=instructor)
    assert answer.status_code == 422, answer.text


PATH_ATTACKS = [
    ("GET", "/api/v1/submissions/{}"),
    ("GET", "/api/v1/submissions/{}/deliveries"),
    ("GET", "/api/v1/submissions/{}/images/t1/01-student.png"),
    ("GET", "/api/v1/submissions/{}/checks/t1/1.zip"),
    ("POST", "/api/v1/submissions/{}/regrade"),
    ("POST", "/api/v1/assignments/{}/regrade"),
    ("GET", "/api/v1/assignments/{}/settings"),
    ("GET", "/api/v1/assignments/{}/grades"),
    ("GET", "/api/v1/students/{}/export"),
    ("DELETE", "/api/v1/students/{}"),
]


@pytest.mark.parametrize("value", [NUL, "x" * 201], ids=["NUL", "too long"])
@pytest.mark.parametrize(("method", "path"), PATH_ATTACKS)
def test_a_path_parameter_the_database_refuses_answers_422(
        client: TestClient, instructor: dict[str, str], method: str, path: str, value: str) -> None:
    answer = client.request(method, path.format(quote(value, safe="")), headers=instructor)
    assert answer.status_code == 422, answer.text


ROSTER_ATTACKS = {
    "NUL in an id": {"id": NUL},
    "NUL in a name": {"id": "r1", "name": NUL},
    "NUL in an e-mail address": {"id": "r1", "email": NUL},
    "an id over 200 characters": {"id": "r" * 201},
    "a name over 300 characters": {"id": "r1", "name": "n" * 301},
}


@pytest.mark.parametrize("attack", ROSTER_ATTACKS)
def test_a_json_roster_with_a_field_the_database_refuses_answers_422(
        app: FastAPI, client: TestClient, instructor: dict[str, str], attack: str) -> None:
    before = _stored(app, Student)
    answer = client.post("/api/v1/roster", headers=instructor, json={"students": [ROSTER_ATTACKS[attack]]})
    assert answer.status_code == 422, answer.text
    assert _stored(app, Student) == before


@pytest.mark.parametrize("row", ["r\x00x,Rex", "rex,Re\x00x", "rex,Rex,r\x00x@example.org", "r" * 201 + ",Rex",
                                 "rex," + "n" * 301],
                         ids=["NUL in an id", "NUL in a name", "NUL in an e-mail address", "an id too long",
                              "a name too long"])
@pytest.mark.parametrize("kind", ["text/csv", "multipart"])
def test_a_csv_roster_with_a_field_the_database_refuses_answers_422_naming_the_line(
        app: FastAPI, client: TestClient, instructor: dict[str, str], row: str, kind: str) -> None:
    before = _stored(app, Student)
    csv = f"id,name,email\nok,Fine\n{row}\n".encode()
    if kind == "multipart":
        answer = client.post("/api/v1/roster", headers=instructor, files={"file": ("class.csv", csv, "text/csv")})
    else:
        answer = client.post("/api/v1/roster", headers={**instructor, "Content-Type": "text/csv"}, content=csv)
    assert answer.status_code == 422, answer.text
    assert "line 3" in answer.json()["detail"]
    assert _stored(app, Student) == before


def _student_session(app: FastAPI, instructor: dict[str, str], student: str) -> TestClient:
    imported = TestClient(app).post("/api/v1/roster", headers=instructor, json={"students": [{"id": student}]})
    assert imported.status_code == 200, imported.text
    return browser(app, imported.json()[0]["link"])


def test_a_student_session_may_not_set_a_callback_but_a_token_may(
        app: FastAPI, client: TestClient, instructor: dict[str, str]) -> None:
    student = _student_session(app, instructor, "cb-student")
    csrf = {"X-CSRF-Token": student.get("/api/v1/me").json()["csrf_token"]}  # a same-origin write, as the page's
    before = _stored(app, Submission)
    for send in ({"json": _json_body(callback_url="http://127.0.0.1:9/hook")},
                 {"data": {"callback_url": "http://127.0.0.1:9/hook"},
                  "files": [("files", ("phong.frag", SHADER, "text/plain"))]}):
        refused = student.post("/api/v1/submissions", headers=csrf, **send)
        assert refused.status_code == 422, refused.text
        assert "callback_url is set by the LMS" in refused.text
    assert _stored(app, Submission) == before
    accepted = student.post("/api/v1/submissions", headers=csrf, json=_json_body())
    assert accepted.status_code == 202, accepted.text
    by_token = client.post("/api/v1/submissions", headers=instructor,
                           json=_json_body(callback_url="http://127.0.0.1:9/hook"))
    assert by_token.status_code == 202, by_token.text


def test_the_student_web_form_refuses_a_file_name_with_nul_and_a_bad_result_address(
        app: FastAPI, instructor: dict[str, str]) -> None:
    student = _student_session(app, instructor, "web-student")
    page = student.get("/")
    csrf = re.search(r'name="csrf" value="([^"]+)"', page.text)
    assert csrf is not None, page.text
    before = _stored(app, SubmissionFile)
    body, kind = multipart({"csrf": csrf.group(1)}, [("fragment", "ph\x00ong.frag")])
    answer = student.post("/submit", headers={"Content-Type": kind}, content=body, follow_redirects=False)
    assert answer.status_code == 422, answer.text
    assert _stored(app, SubmissionFile) == before
    assert student.get("/results/" + quote(NUL)).status_code == 422


def test_the_instructor_token_form_refuses_a_name_with_nul(app: FastAPI) -> None:
    web, csrf = _instructor_pages(app, "/instructor/tokens")
    before = _stored(app, Token)
    for name in (NUL, "t" * 201):
        answer = web.post("/instructor/tokens", data={"csrf": csrf, "name": name, "role": "lms"})
        assert answer.status_code == 422, answer.text
    assert _stored(app, Token) == before


@pytest.mark.parametrize("body", [{"due_at": "9999-12-31T23:59:59-23:59"}, {"due_at": "0001-01-01T00:00:00+23:59"},
                                  {"attempt_limit": 2**31}, {"penalty_per_day": "NaN"}],
                         ids=["after the calendar in UTC", "before it", "an int4 overflow", "NaN"])
def test_settings_the_database_or_the_calendar_refuses_answer_422(
        client: TestClient, instructor: dict[str, str], body: dict[str, Any]) -> None:
    answer = client.put("/api/v1/assignments/exercise4/settings", headers=instructor, json=body)
    assert answer.status_code == 422, answer.text
    assert client.get("/api/v1/assignments/exercise4/settings", headers=instructor).json()["due_at"] is None


def _instructor_pages(app: FastAPI, path: str) -> tuple[TestClient, str]:
    """A signed-in instructor's browser and the CSRF token of the page at ``path``."""
    web = browser(app)
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, "validation instructor", "instructor")
    signed = web.post("/instructor/login", data={"token": secret, "next": "/instructor"}, follow_redirects=False)
    assert signed.status_code == 303, signed.text
    csrf = re.search(r'name="csrf" value="([^"]+)"', web.get(path).text)
    assert csrf is not None
    return web, csrf.group(1)


@pytest.mark.parametrize("fields", [{"due_at": "9999-12-31T23:59-23:59"}, {"attempt_limit": str(2**31)}],
                         ids=["a due date out of range in UTC", "an int4 overflow"])
def test_the_rules_form_refuses_what_the_database_or_the_calendar_refuses(
        app: FastAPI, client: TestClient, instructor: dict[str, str], fields: dict[str, str]) -> None:
    web, csrf = _instructor_pages(app, "/instructor")
    answer = web.post("/instructor/settings", data={"csrf": csrf, "late_policy": "none", **fields})
    assert answer.status_code == 422, answer.text
    assert client.get("/api/v1/assignments/exercise4/settings", headers=instructor).json()["attempt_limit"] is None
