"""The REST API against the real app, the real grading pool and both databases."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from server.auth import create_token

from ..conftest import ROOT
from .conftest import wait_graded

EXAMPLE = ROOT / "examples" / "submission"


def example_files() -> list[tuple[str, tuple[str, bytes, str]]]:
    return [("files", (p.name, p.read_bytes(), "text/plain")) for p in sorted(EXAMPLE.iterdir())]


@pytest.mark.timeout(180)
def test_without_a_token_the_api_answers_401(service: TestClient) -> None:
    response = service.post("/api/v1/submissions", files=example_files(), data={"student": "s1"})
    assert response.status_code == 401 and response.headers["www-authenticate"] == "Bearer"
    assert service.get("/api/v1/submissions/x", headers={"Authorization": "Bearer sg_nope"}).status_code == 401


@pytest.mark.timeout(180)
def test_a_multipart_submission_is_stored_queued_and_graded(service: TestClient, token: dict[str, str]) -> None:
    response = service.post("/api/v1/submissions", files=example_files(),
                            data={"student": "alice", "assignment": "exercise4"}, headers=token)
    assert response.status_code == 202, response.text
    accepted = response.json()
    assert accepted["status_url"] == f"/api/v1/submissions/{accepted['id']}"
    body = wait_graded(service, token, accepted["id"])
    assert body["status"] == "graded" and body["student"] == "alice" and body["attempts"] == 1
    assert body["files"] == ["blinn.frag", "phong.frag", "phong.vert"]
    result = body["result"]
    assert (result["score"], result["max_score"], result["bonus_score"]) == (5.0, 3.0, 2.0)
    listed = service.get("/api/v1/submissions", params={"student": "alice"}, headers=token).json()
    assert [s["id"] for s in listed] == [accepted["id"]]


@pytest.mark.timeout(180)
def test_a_json_submission_with_a_syntax_error_reports_file_and_line(service: TestClient,
                                                                    token: dict[str, str]) -> None:
    source = "#version 330 core\nout vec4 c;\nvoid main() {\n    c = vec4(1.0)\n}\n"
    response = service.post("/api/v1/submissions", headers=token,
                            json={"student": "bob", "files": [{"name": "phong.frag", "content": source}]})
    assert response.status_code == 202, response.text
    body = wait_graded(service, token, response.json()["id"])
    assert body["status"] == "compile_error"
    error = next(m for m in body["result"]["messages"] if m["severity"] == "error")
    assert (error["file"], error["line"]) == ("phong.frag", 4)


@pytest.mark.parametrize("body", [b"\xff\x63\xe2\x31\x61", b"{not json", b'{"files": []}'])
def test_an_undecodable_or_invalid_json_body_is_a_422_naming_the_problem(service: TestClient, token: dict[str, str],
                                                                         body: bytes) -> None:
    response = service.post("/api/v1/submissions", content=body,
                            headers={**token, "Content-Type": "application/json"})
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["msg"]
    with service.app.state.shadergrade.sessions() as session:  # type: ignore[attr-defined]
        _, secret = create_token(session, "roster importer", "instructor")
    roster = service.post("/api/v1/roster", content=body,
                          headers={"Authorization": f"Bearer {secret}", "Content-Type": "application/json"})
    assert roster.status_code == 422, roster.text


@pytest.mark.timeout(180)
def test_a_retry_with_the_same_idempotency_key_returns_the_first_submission(
        service: TestClient, token: dict[str, str]) -> None:
    headers = {**token, "Idempotency-Key": "retry-1"}
    first = service.post("/api/v1/submissions", files=example_files(), data={"student": "carol"}, headers=headers)
    second = service.post("/api/v1/submissions", files=example_files(), data={"student": "carol"}, headers=headers)
    assert first.status_code == second.status_code == 202
    assert first.json()["id"] == second.json()["id"]
    listed = service.get("/api/v1/submissions", params={"student": "carol"}, headers=token).json()
    assert len(listed) == 1


@pytest.mark.timeout(60)
def test_unknown_submission_404_and_bad_requests(service: TestClient, token: dict[str, str]) -> None:
    assert service.get("/api/v1/submissions/nope", headers=token).status_code == 404
    no_student = service.post("/api/v1/submissions", files=example_files(), headers=token)
    assert no_student.status_code == 422 and "student" in no_student.text
    too_big = service.post("/api/v1/submissions", headers=token, data={"student": "d"},
                           files=[("files", ("big.frag", b"x" * (17 * 2**20), "text/plain"))])
    assert too_big.status_code == 413


@pytest.mark.timeout(60)
def test_assignment_detail_publishes_tasks_and_defaults(service: TestClient) -> None:
    listed = service.get("/api/v1/assignments").json()
    assert [a["id"] for a in listed] == ["exercise4"]
    detail = service.get("/api/v1/assignments/exercise4").json()
    assert [t["id"] for t in detail["tasks"]][:3] == ["ambient", "diffuse", "specular"]
    row = next(r for r in detail["interface"] if r["name"] == "ambient_color")
    assert row["default"] == [0.1, 0.1, 0.1] and "ambientColor" in row["aliases"]
    assert service.get("/api/v1/assignments/nope").status_code == 404
    assert service.get("/healthz").json()["status"] == "ok"
    assert "/api/v1/submissions" in service.get("/openapi.json").json()["paths"]


@pytest.mark.timeout(60)
def test_a_private_range_callback_is_refused_when_the_submission_arrives(service: TestClient,
                                                                          token: dict[str, str]) -> None:
    for url in ("http://10.0.0.1/hook", "http://127.0.0.1:9/hook", "http://169.254.169.254/latest"):
        response = service.post("/api/v1/submissions", files=example_files(), headers=token,
                                data={"student": "erin", "callback_url": url})
        assert response.status_code == 422 and "callback_url refused" in response.text, url
    assert service.get("/api/v1/submissions", params={"student": "erin"}, headers=token).json() == []
