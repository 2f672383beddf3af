"""The grades export: best or latest per student, CSV and JSON, late penalty applied."""

from __future__ import annotations

import csv
import datetime as dt
import io

import pytest
from fastapi.testclient import TestClient

from server.auth import create_token

from ..conftest import ROOT
from .conftest import wait_graded

EXAMPLE = ROOT / "examples" / "submission"
GRADES = "/api/v1/assignments/exercise4/grades"
TASKS = ["ambient", "diffuse", "specular", "blinn_phong", "point_light"]


def files(*names: str) -> list[tuple[str, tuple[str, bytes, str]]]:
    return [("files", (n, (EXAMPLE / n).read_bytes(), "text/plain")) for n in names]


@pytest.fixture(scope="module")
def instructor(service: TestClient) -> dict[str, str]:
    with service.app.state.shadergrade.sessions() as session:  # type: ignore[attr-defined]
        _, secret = create_token(session, "test instructor", "instructor")
    return {"Authorization": f"Bearer {secret}"}


@pytest.fixture(scope="module")
def graded(service: TestClient, token: dict[str, str]) -> dict[str, float]:
    """gr1 submits everything, then Phong only; gr2 submits once: the scores by submission id."""
    uploads = [("gr1", files("blinn.frag", "phong.frag", "phong.vert")), ("gr1", files("phong.frag", "phong.vert")),
               ("gr2", files("blinn.frag", "phong.frag", "phong.vert"))]
    scores = {}
    for student, upload in uploads:
        accepted = service.post("/api/v1/submissions", files=upload, data={"student": student}, headers=token)
        assert accepted.status_code == 202, accepted.text
        body = wait_graded(service, token, accepted.json()["id"])
        scores[body["id"]] = float(body["result"]["score"])
    return scores


@pytest.mark.timeout(240)
def test_best_and_latest_pick_per_student(service: TestClient, token: dict[str, str], instructor: dict[str, str],
                                          graded: dict[str, float]) -> None:
    first, second, other = graded
    assert graded[first] == 5.0 and graded[second] < 5.0
    assert service.get(GRADES, headers=token).status_code == 403
    best = service.get(GRADES, params={"format": "json", "pick": "best"}, headers=instructor).json()
    assert [(r["student"], r["submission"]) for r in best] == [("gr1", first), ("gr2", other)]
    row = best[0]
    assert list(row["tasks"]) == TASKS and row["tasks"]["blinn_phong"] == 1.0
    assert (row["score"], row["bonus"], row["status"], row["late_penalty"], row["submissions"]) == (5.0, 2.0, "graded",
                                                                                                  0.0, 2)
    latest = service.get(GRADES, params={"pick": "latest"}, headers=instructor).json()
    assert latest[0]["submission"] == second and latest[0]["score"] == graded[second]
    assert service.get(GRADES, params={"pick": "worst"}, headers=instructor).status_code == 422
    assert service.get("/api/v1/assignments/nope/grades", headers=instructor).status_code == 404


@pytest.mark.timeout(240)
def test_csv_has_a_column_per_task_and_the_late_penalty(service: TestClient, instructor: dict[str, str],
                                                       graded: dict[str, float]) -> None:
    settings = "/api/v1/assignments/exercise4/settings"
    due = (dt.datetime.now(dt.UTC) - dt.timedelta(days=1)).isoformat()  # every submission is 1 day late
    saved = service.put(settings, json={"due_at": due, "late_policy": "penalty", "penalty_per_day": 0.2},
                        headers=instructor)
    assert saved.status_code == 200, saved.text
    try:
        response = service.get(GRADES, params={"format": "csv"}, headers=instructor)
    finally:
        service.put(settings, json={}, headers=instructor)
    assert response.status_code == 200 and response.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert list(rows[0]) == ["student", "submission", "submitted_at", "status", *TASKS, "bonus", "score_before",
                             "days_late", "late_penalty", "score", "submissions"]
    gr2 = next(r for r in rows if r["student"] == "gr2")
    assert (gr2["score_before"], gr2["days_late"], gr2["late_penalty"], gr2["score"]) == ("5", "1", "1", "4")
    assert [gr2[t] for t in TASKS] == ["1"] * 5


@pytest.mark.timeout(240)
def test_csv_cells_a_spreadsheet_would_run_are_neutralised(service: TestClient, token: dict[str, str],
                                                           instructor: dict[str, str]) -> None:
    hostile = ["=1+2", " -3+4", "@SUM(A1)", "+5"]  # student ids an lms token may send
    for student in hostile:
        accepted = service.post("/api/v1/submissions", data={"student": student}, headers=token,
                                files=[("files", ("notes.txt", b"no shader here", "text/plain"))])
        assert accepted.status_code == 202, accepted.text
        wait_graded(service, token, accepted.json()["id"])
    response = service.get(GRADES, params={"format": "csv"}, headers=instructor)
    assert response.status_code == 200, response.text
    cells = {row["student"] for row in csv.DictReader(io.StringIO(response.text))}
    assert {"'" + student for student in hostile} <= cells
    assert not cells & set(hostile)
    listed = service.get(GRADES, params={"format": "json"}, headers=instructor).json()
    assert set(hostile) <= {row["student"] for row in listed}  # JSON is data, not a spreadsheet: unchanged
