"""Rate limits on new submissions: token buckets per caller (token or session, however the credentials are
spelled), per student and per practice address, 429 with Retry-After; against the real app, both databases."""

from __future__ import annotations

import re
import uuid
from pathlib import Path
from typing import Any

import pytest
from fastapi import FastAPI, HTTPException
from fastapi.testclient import TestClient
from sqlalchemy import func, select
from starlette.requests import Request

from server.main import create_app
from server.models import Submission
from server.ratelimit import RateLimiter, check_student_rate
from server.students import ensure_student

from .conftest import lms_header, settings_for
from .test_api import example_files


def test_a_bucket_refills_at_its_rate() -> None:
    clock = [100.0]
    limiter = RateLimiter(2, clock=lambda: clock[0])
    assert [limiter.take("a"), limiter.take("a")] == [0.0, 0.0]
    assert limiter.take("a") == pytest.approx(30.0)  # 2 a minute: one token every 30 s
    assert limiter.take("b") == 0.0  # buckets are per key
    clock[0] += 15
    assert limiter.take("a") == pytest.approx(15.0)  # a refused request spends nothing
    clock[0] += 15
    assert limiter.take("a") == 0.0
    assert all(RateLimiter(0).take("a") == 0.0 for _ in range(100))  # 0 is no limit


@pytest.mark.timeout(120)
def test_a_token_over_its_limit_gets_429_with_retry_after(database_url: str, tmp_path: Path) -> None:
    app = create_app(settings_for(database_url, tmp_path).model_copy(update=dict(rate_per_token=2)), grading=False)
    with TestClient(app) as client:
        first, second = lms_header(app), lms_header(app)
        answers = [client.post("/api/v1/submissions", files=example_files(), data={"student": f"r{i}"},
                               headers=first) for i in range(3)]
        assert [a.status_code for a in answers] == [202, 202, 429]
        assert 1 <= int(answers[2].headers["Retry-After"]) <= 30
        assert "too many" in answers[2].json()["detail"]
        assert client.get("/api/v1/submissions", headers=first).status_code == 200  # only new submissions count
        other = client.post("/api/v1/submissions", files=example_files(), data={"student": "r9"}, headers=second)
        assert other.status_code == 202


def test_a_student_over_their_limit_gets_429_with_retry_after(tmp_path: Path) -> None:
    settings = settings_for(f"sqlite:///{tmp_path / 'unused.db'}", tmp_path).model_copy(update=dict(rate_per_student=1))
    app = create_app(settings, grading=False)  # the limiters exist from the start; no lifespan needed
    request = Request({"type": "http", "app": app, "method": "POST", "path": "/api/v1/submissions", "headers": []})
    check_student_rate(request, "alice")
    check_student_rate(request, "bob")
    with pytest.raises(HTTPException) as refused:
        check_student_rate(request, "alice")
    assert refused.value.status_code == 429 and refused.value.headers is not None
    assert 1 <= int(refused.value.headers["Retry-After"]) <= 60


SECRET = "test-secret-key-" + "x" * 32


def limited_app(database_url: str, tmp_path: Path, **changes: Any) -> FastAPI:
    """The real app (no grading) with student sessions and the given limits."""
    settings = settings_for(database_url, tmp_path).model_copy(update=dict(secret_key=SECRET, **changes))
    return create_app(settings, grading=False)


def form_submit(client: TestClient) -> Any:
    """Submit the example through the student's web form, with the form's own CSRF token."""
    page = client.get("/")
    token = re.search(r'name="csrf" value="([^"]+)"', page.text)
    assert token is not None, page.text
    return client.post("/submit", data={"csrf": token[1]}, files=[
        ("fragment" if name.endswith(".frag") else "vertex", (name, data, "text/plain"))
        for _, (name, data, _kind) in example_files()], follow_redirects=False)


def signed_in(app: FastAPI, student: str) -> TestClient:
    """A browser of a new roster entry named after ``student``, signed in through its link."""
    with app.state.shadergrade.sessions() as session:  # the database lives on from test to test
        _, key = ensure_student(session, f"{student}-{uuid.uuid4().hex[:8]}")
    client = browser(app)
    assert client.get(f"/s/{key}", follow_redirects=False).status_code == 303
    return client


def browser(app: FastAPI) -> TestClient:
    """A browser with its own cookies at the service's origin, whose writes say they come from there."""
    origin = app.state.shadergrade.settings.origin
    return TestClient(app, base_url=origin, headers={"Origin": origin})  # not entered: the lifespan runs


@pytest.mark.timeout(120)
def test_a_token_spelled_otherwise_shares_its_bucket(database_url: str, tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, rate_per_token=3, rate_per_student=0)
    with TestClient(app) as client:
        secret = lms_header(app)["Authorization"].removeprefix("Bearer ")
        spellings = [f"Bearer {secret}", f"Bearer     {secret}", f"bEaReR {secret}", f"BEARER \t{secret}  "]
        answers = [client.post("/api/v1/submissions", files=example_files(), data={"student": f"v{i}"},
                               headers={"Authorization": spelling}) for i, spelling in enumerate(spellings)]
        assert [a.status_code for a in answers] == [202, 202, 202, 429]
        assert int(answers[3].headers["Retry-After"]) >= 1


@pytest.mark.timeout(120)
def test_each_student_session_has_its_own_bucket_from_one_address(database_url: str, tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, rate_per_token=2, rate_per_student=0)
    with TestClient(app):
        alice, bob = signed_in(app, "alice"), signed_in(app, "bob")  # one address, as behind a proxy
        assert [form_submit(alice).status_code for _ in range(2)] == [303, 303]
        assert [form_submit(bob).status_code for _ in range(2)] == [303, 303]


@pytest.mark.timeout(120)
def test_the_submit_form_is_limited_per_session(database_url: str, tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, rate_per_token=2, rate_per_student=0)
    with TestClient(app):
        name = f"solo-{uuid.uuid4().hex[:8]}"
        alice = signed_in(app, name)
        answers = [form_submit(alice) for _ in range(3)]
        assert [a.status_code for a in answers] == [303, 303, 429]
        assert int(answers[2].headers["Retry-After"]) >= 1 and "too many submissions" in answers[2].text
        with app.state.shadergrade.sessions() as session:  # the refused one was not stored
            mine = select(func.count()).select_from(Submission).where(Submission.student.startswith(name))
            assert session.scalar(mine) == 2


@pytest.mark.timeout(120)
def test_a_forged_form_spends_none_of_the_students_submissions(database_url: str, tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, rate_per_token=1, rate_per_student=0)
    with TestClient(app):
        alice = signed_in(app, "forged")
        forged = [alice.post("/submit", data={"csrf": "from-another-site"}, files=[
            ("fragment", ("a.frag", b"void main() {}", "text/plain"))]).status_code for _ in range(3)]
        assert forged == [403] * 3
        assert form_submit(alice).status_code == 303


@pytest.mark.timeout(120)
def test_practice_sessions_from_one_address_are_limited(database_url: str, tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, open_practice=True, practice_sessions_per_address=5)
    with TestClient(app) as client:
        answers = [client.post("/api/v1/practice").status_code for _ in range(6)]
        assert answers == [201] * 5 + [429]
        refused = client.post("/api/v1/practice")
        assert refused.status_code == 429 and int(refused.headers["Retry-After"]) >= 1


@pytest.mark.timeout(120)
def test_practice_submissions_from_one_address_are_limited_across_its_sessions(database_url: str,
                                                                               tmp_path: Path) -> None:
    app = limited_app(database_url, tmp_path, open_practice=True, practice_rate_per_address=3)
    with TestClient(app):
        visitors = [browser(app) for _ in range(5)]  # a fresh practice session each, from one address
        for visitor in visitors:
            assert visitor.post("/api/v1/practice").status_code == 201
        answers = [form_submit(visitor) for visitor in visitors[:4]]
        assert [a.status_code for a in answers] == [303, 303, 303, 429]
        assert "practice submissions from this address" in answers[3].text
        csrf = visitors[4].get("/api/v1/me").json()["csrf_token"]
        api = visitors[4].post("/api/v1/submissions", files=example_files(), headers={"X-CSRF-Token": csrf})
        assert api.status_code == 429 and "practice submissions from this address" in api.json()["detail"]
        assert form_submit(signed_in(app, "carol")).status_code == 303  # a roster student is not practice
