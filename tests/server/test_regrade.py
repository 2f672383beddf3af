"""Regrading one submission or a whole assignment: a new Result each time, the old ones kept."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from server.auth import create_token

from ..conftest import ROOT
from .conftest import wait_graded

EXAMPLE = ROOT / "examples" / "submission"


def example_files() -> list[tuple[str, tuple[str, bytes, str]]]:
    return [("files", (p.name, p.read_bytes(), "text/plain")) for p in sorted(EXAMPLE.iterdir())]


@pytest.fixture(scope="module")
def instructor(service: TestClient) -> dict[str, str]:
    with service.app.state.shadergrade.sessions() as session:  # type: ignore[attr-defined]
        _, secret = create_token(session, "test instructor", "instructor")
    return {"Authorization": f"Bearer {secret}"}


def submit(service: TestClient, token: dict[str, str], student: str) -> str:
    accepted = service.post("/api/v1/submissions", files=example_files(), data={"student": student}, headers=token)
    assert accepted.status_code == 202, accepted.text
    identifier: str = accepted.json()["id"]
    return identifier


@pytest.mark.timeout(180)
def test_a_regrade_queues_again_and_keeps_the_old_result(service: TestClient, token: dict[str, str],
                                                         instructor: dict[str, str]) -> None:
    sid = submit(service, token, "re1")
    first = wait_graded(service, token, sid)
    assert service.post(f"/api/v1/submissions/{sid}/regrade", headers=token).status_code == 403
    answer = service.post(f"/api/v1/submissions/{sid}/regrade", headers=instructor)
    assert answer.status_code == 202, answer.text
    assert answer.json()["queued"] == [{"id": sid, "status": "queued", "status_url": f"/api/v1/submissions/{sid}",
                                        "previous_score": 5.0, "previous_status": "graded"}]
    again = wait_graded(service, token, sid)
    history = again["results_history"]
    assert [(h["score"], h["status"]) for h in history] == [(5.0, "graded"), (5.0, "graded")]
    assert history[0] == first["results_history"][0] and history[1]["id"] > history[0]["id"]
    assert history[1]["assignment_version"] == again["assignment_version"]
    assert again["attempts"] == 1 and again["result"]["score"] == 5.0
    assert service.post("/api/v1/submissions/nope/regrade", headers=instructor).status_code == 404


@pytest.mark.timeout(240)
def test_an_assignment_regrade_queues_every_finished_submission(service: TestClient, token: dict[str, str],
                                                                instructor: dict[str, str]) -> None:
    ids = [submit(service, token, s) for s in ("re2", "re3")]
    for sid in ids:
        wait_graded(service, token, sid)
    assert service.post("/api/v1/assignments/exercise4/regrade", headers=token).status_code == 403
    answer = service.post("/api/v1/assignments/exercise4/regrade", headers=instructor)
    assert answer.status_code == 202, answer.text
    queued = {q["id"]: q for q in answer.json()["queued"]}
    assert set(ids) <= set(queued) and all(queued[sid]["previous_score"] == 5.0 for sid in ids)
    for sid in ids:
        body = wait_graded(service, token, sid)
        assert len(body["results_history"]) >= 2 and body["status"] == "graded"
    assert service.post("/api/v1/assignments/nope/regrade", headers=instructor).status_code == 404
