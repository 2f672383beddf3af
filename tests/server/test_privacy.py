"""Data protection: export and deletion of everything stored about a student, and the retention setting."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import func, select, update

from server.main import create_app
from server.models import Result, Student, Submission, SubmissionFile, WebhookDelivery, now
from server.students import apply_retention

from .conftest import lms_header, wait_graded
from .test_api import EXAMPLE, example_files
from .test_students import browser, instructor_header, student_settings


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("data")


@pytest.fixture(scope="module")
def app(database_url: str, data_dir: Path) -> Iterator[FastAPI]:
    app = create_app(student_settings(database_url, data_dir))
    with TestClient(app):
        yield app


def _graded(app: FastAPI, student: str) -> str:
    client, lms = browser(app), lms_header(app)
    sent = client.post("/api/v1/submissions", files=example_files(), data={"student": student}, headers=lms)
    assert sent.status_code == 202, sent.text
    assert wait_graded(client, lms, sent.json()["id"])["status"] == "graded"
    return str(sent.json()["id"])


def _rows(app: FastAPI, submission_ids: list[str]) -> dict[str, int]:
    with app.state.shadergrade.sessions() as session:
        return {table.__name__: session.scalar(select(func.count()).select_from(table).where(
            table.submission_id.in_(submission_ids))) or 0 for table in (SubmissionFile, Result, WebhookDelivery)}


@pytest.mark.timeout(180)
def test_the_export_holds_the_roster_entry_the_files_and_the_results(app: FastAPI) -> None:
    instructor = instructor_header(app)
    client = browser(app)
    client.post("/api/v1/roster", headers=instructor, json={"students": [{"id": "erin", "email": "e@example.org"}]})
    submission = _graded(app, "erin")
    answer = client.get("/api/v1/students/erin/export", headers=instructor)
    assert answer.status_code == 200 and "attachment" in answer.headers["content-disposition"]
    body = answer.json()
    assert body["roster"]["email"] == "e@example.org"
    assert set(body["roster"]) == {"id", "name", "email", "has_link", "created_at"}  # never the link
    [sub] = body["submissions"]
    assert sub["id"] == submission
    assert {f["name"]: f["content"] for f in sub["files"]} == {
        p.name: p.read_text() for p in sorted(EXAMPLE.iterdir())}
    assert [r["score"] for r in sub["results"]] == [5.0] and sub["results"][0]["document"]["score"] == 5.0
    assert client.get("/api/v1/students/nobody/export", headers=instructor).status_code == 404
    assert client.get("/api/v1/students/erin/export", headers=lms_header(app)).status_code == 403


@pytest.mark.timeout(180)
def test_deleting_a_student_removes_the_roster_entry_submissions_files_results_and_deliveries(
        app: FastAPI, data_dir: Path) -> None:
    instructor = instructor_header(app)
    client = browser(app)
    link = client.post("/api/v1/roster", headers=instructor, json={"students": [{"id": "gus"}]}).json()[0]["link"]
    gus = browser(app, link)
    ids = [_graded(app, "gus"), _graded(app, "gus")]
    kept = _graded(app, "hana")
    with app.state.shadergrade.sessions() as session:
        session.add_all([WebhookDelivery(submission_id=i, url="https://lms.example.org/hook") for i in [*ids, kept]])
        session.commit()
    (data_dir / "artifacts" / ids[0]).mkdir(parents=True, exist_ok=True)
    assert _rows(app, ids) == {"SubmissionFile": 6, "Result": 2, "WebhookDelivery": 2}
    assert client.delete("/api/v1/students/gus", headers=instructor).status_code == 204
    reader = instructor_header(app)  # reads every submission: a 404 means it is gone
    assert [client.get(f"/api/v1/submissions/{i}", headers=reader).status_code for i in ids] == [404, 404]
    assert gus.get("/api/v1/me").status_code == 401  # the session ends with the roster entry
    assert _rows(app, ids) == {"SubmissionFile": 0, "Result": 0, "WebhookDelivery": 0}
    with app.state.shadergrade.sessions() as session:
        assert session.get(Student, "gus") is None
        assert session.scalars(select(Submission.id).where(Submission.student == "gus")).all() == []
    assert not (data_dir / "artifacts" / ids[0]).exists()
    assert _rows(app, [kept]) == {"SubmissionFile": 3, "Result": 1, "WebhookDelivery": 1}
    assert client.delete("/api/v1/students/gus", headers=instructor).status_code == 404
    assert client.get("/api/v1/students/gus/export", headers=instructor).status_code == 404


@pytest.mark.timeout(180)
def test_retention_deletes_submissions_older_than_the_setting_also_at_start_up(
        app: FastAPI, database_url: str, tmp_path: Path) -> None:
    old, recent, older = _graded(app, "ivy"), _graded(app, "ivy"), _graded(app, "jon")
    sessions = app.state.shadergrade.sessions
    with sessions() as session:
        session.execute(update(Submission).where(Submission.id == old)
                        .values(created_at=now() - dt.timedelta(days=31)))
        session.execute(update(Submission).where(Submission.id == older)
                        .values(created_at=now() - dt.timedelta(days=400)))
        session.commit()
    assert apply_retention(sessions, 0) == 0  # 0 keeps everything
    assert apply_retention(sessions, 365) == 1
    reader = instructor_header(app)  # reads every submission: a 404 means it is gone
    assert browser(app).get(f"/api/v1/submissions/{older}", headers=reader).status_code == 404
    assert _rows(app, [older]) == {"SubmissionFile": 0, "Result": 0, "WebhookDelivery": 0}
    # The start-up sweep of a service configured to keep 30 days (grading off: nothing else runs).
    restarted = create_app(student_settings(database_url, tmp_path, retention_days=30), grading=False)
    with TestClient(restarted) as client:
        assert client.get(f"/api/v1/submissions/{old}", headers=reader).status_code == 404
        assert client.get(f"/api/v1/submissions/{recent}", headers=reader).json()["status"] == "graded"
