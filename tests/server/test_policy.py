"""Assignment settings and their enforcement: late refused, late penalised, the attempt limit."""

from __future__ import annotations

import datetime as dt
import threading
import time
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from server import policy
from server.auth import create_token
from server.models import AssignmentSettings
from server.policy import days_late, late
from server.submissions import AttemptLimitReached, new_submission

from ..conftest import ROOT
from .conftest import wait_graded

EXAMPLE = ROOT / "examples" / "submission"
SETTINGS = "/api/v1/assignments/exercise4/settings"
DEFAULTS = {"due_at": None, "late_policy": "none", "penalty_per_day": 0.0, "attempt_limit": None}


def example_files() -> list[tuple[str, tuple[str, bytes, str]]]:
    return [("files", (p.name, p.read_bytes(), "text/plain")) for p in sorted(EXAMPLE.iterdir())]


@pytest.fixture(scope="module")
def instructor(service: TestClient) -> dict[str, str]:
    with service.app.state.shadergrade.sessions() as session:  # type: ignore[attr-defined]
        _, secret = create_token(session, "test instructor", "instructor")
    return {"Authorization": f"Bearer {secret}"}


@pytest.fixture
def rules(service: TestClient, instructor: dict[str, str]) -> Iterator[None]:
    yield
    assert service.put(SETTINGS, json=DEFAULTS, headers=instructor).status_code == 200


def iso(when: dt.datetime) -> str:
    return when.replace(microsecond=0).isoformat()


def test_days_late_counts_started_days() -> None:
    due = dt.datetime(2026, 3, 1, 12, 0)
    assert days_late(due, due) == 0 and days_late(due - dt.timedelta(hours=1), due) == 0
    assert days_late(due + dt.timedelta(minutes=1), due) == 1
    assert days_late(due + dt.timedelta(days=2, seconds=1), due) == 3
    rules = AssignmentSettings(assignment="a", due_at=due, late_policy="penalty", penalty_per_day=0.25)
    charged = late(rules, due + dt.timedelta(days=5), 4.0)
    assert charged is not None and (charged.penalty, charged.score_after) == (4.0, 0.0)  # capped at the score


@pytest.mark.timeout(60)
def test_settings_are_read_by_any_token_and_set_by_an_instructor(
        service: TestClient, token: dict[str, str], instructor: dict[str, str], rules: None) -> None:
    assert service.get(SETTINGS, headers=token).json() == {"assignment": "exercise4", **DEFAULTS}
    body = {"due_at": "2030-01-02T10:00:00+02:00", "late_policy": "penalty", "penalty_per_day": 0.1,
            "attempt_limit": 3}
    assert service.put(SETTINGS, json=body, headers=token).status_code == 403
    saved = service.put(SETTINGS, json=body, headers=instructor)
    assert saved.status_code == 200, saved.text
    shown = service.get(SETTINGS, headers=token).json()
    assert dt.datetime.fromisoformat(shown["due_at"]) == dt.datetime(2030, 1, 2, 8, 0, tzinfo=dt.UTC)
    assert (shown["late_policy"], shown["penalty_per_day"], shown["attempt_limit"]) == ("penalty", 0.1, 3)
    bad = service.put(SETTINGS, json={**body, "late_policy": "sometimes"}, headers=instructor)
    assert bad.status_code == 422
    assert service.put(SETTINGS, json={"late_policy": "penalty"}, headers=instructor).status_code == 422
    assert service.get("/api/v1/assignments/nope/settings", headers=token).status_code == 404


@pytest.mark.timeout(60)
def test_a_late_submission_is_refused_under_refuse(
        service: TestClient, token: dict[str, str], instructor: dict[str, str], rules: None) -> None:
    due = dt.datetime.now(dt.UTC) - dt.timedelta(hours=1)
    service.put(SETTINGS, json={"due_at": iso(due), "late_policy": "refuse"}, headers=instructor)
    refused = service.post("/api/v1/submissions", files=example_files(), data={"student": "late1"}, headers=token)
    assert refused.status_code == 403
    assert "late submissions are refused" in refused.json()["detail"]
    listed = service.get("/api/v1/submissions", params={"student": "late1"}, headers=token).json()
    assert listed == []


@pytest.mark.timeout(180)
def test_a_late_submission_carries_its_penalty_beside_the_unchanged_document(
        service: TestClient, token: dict[str, str], instructor: dict[str, str], rules: None) -> None:
    due = dt.datetime.now(dt.UTC) - dt.timedelta(days=2, hours=12)  # 3 started days late
    service.put(SETTINGS, json={"due_at": iso(due), "late_policy": "penalty", "penalty_per_day": 0.1},
                headers=instructor)
    accepted = service.post("/api/v1/submissions", files=example_files(), data={"student": "late2"}, headers=token)
    assert accepted.status_code == 202, accepted.text
    body = wait_graded(service, token, accepted.json()["id"])
    assert body["result"]["score"] == 5.0 and set(body["result"]) >= {"status", "tasks", "max_score"}
    assert body["late"] == {"days_late": 3, "penalty": 1.5, "score_before": 5.0, "score_after": 3.5}


@pytest.mark.timeout(180)
def test_the_attempt_limit_refuses_the_next_submission_with_the_count(
        service: TestClient, token: dict[str, str], instructor: dict[str, str], rules: None) -> None:
    service.put(SETTINGS, json={"attempt_limit": 2}, headers=instructor)
    remaining = []
    for _ in range(2):
        accepted = service.post("/api/v1/submissions", files=example_files(), data={"student": "lim"}, headers=token)
        assert accepted.status_code == 202, accepted.text
        remaining.append(accepted.json()["attempts_remaining"])
    assert remaining == [1, 0]
    over = service.post("/api/v1/submissions", files=example_files(), data={"student": "lim"}, headers=token)
    assert over.status_code == 409 and "limit of 2" in over.text and "2 made" in over.text
    other = service.post("/api/v1/submissions", files=example_files(), data={"student": "lim2"}, headers=token)
    assert other.status_code == 202  # the limit is per student
    body = wait_graded(service, token, accepted.json()["id"])
    assert (body["attempts_used"], body["attempts_remaining"], body["late"]) == (2, 0, None)


@pytest.mark.timeout(60)
def test_two_simultaneous_submissions_cannot_both_pass_the_attempt_limit(
        service: TestClient, instructor: dict[str, str], rules: None) -> None:
    service.put(SETTINGS, json={"attempt_limit": 1}, headers=instructor)
    state = service.app.state.shadergrade  # type: ignore[attr-defined]
    files = [(p.name, p.read_bytes()) for p in sorted(EXAMPLE.iterdir())]

    def admit(db: Session) -> None:
        limits = policy.rules(db, "exercise4")
        policy.serialise_admissions(db, "exercise4")
        used = policy.attempts_used(db, "exercise4", "racer")
        policy.admit(limits, used, dt.datetime.now(dt.UTC).replace(tzinfo=None))
        db.add(new_submission(state.assignments, "exercise4", "racer", files))

    second_started = threading.Event()
    outcome: list[object] = []

    def second() -> None:
        with state.sessions() as db:
            second_started.set()
            try:
                admit(db)
                db.commit()
                outcome.append("admitted")
            except AttemptLimitReached:
                outcome.append(409)

    with state.sessions() as first:
        admit(first)  # holds the admission lock until its commit
        racer = threading.Thread(target=second)
        racer.start()
        second_started.wait(10)
        time.sleep(0.3)  # let the second admission reach the lock (it waits there, or runs after the commit)
        first.commit()
    racer.join(30)
    assert outcome == [409]
