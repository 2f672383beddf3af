"""Rate limits on new submissions: token buckets per token and per student, 429 with Retry-After."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from fastapi import HTTPException
from fastapi.testclient import TestClient
from starlette.requests import Request

from server.main import create_app
from server.ratelimit import PRACTICE_PER_MINUTE, RateLimiter, check_student_rate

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
    app = create_app(replace(settings_for(database_url, tmp_path), rate_per_token=2), grading=False)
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
    settings = replace(settings_for(f"sqlite:///{tmp_path / 'unused.db'}", tmp_path), rate_per_student=1)
    app = create_app(settings, grading=False)  # the limiters exist from the start; no lifespan needed
    request = Request({"type": "http", "app": app, "method": "POST", "path": "/api/v1/submissions", "headers": []})
    check_student_rate(request, "alice")
    check_student_rate(request, "bob")
    with pytest.raises(HTTPException) as refused:
        check_student_rate(request, "alice")
    assert refused.value.status_code == 429 and refused.value.headers is not None
    assert 1 <= int(refused.value.headers["Retry-After"]) <= 60


@pytest.mark.timeout(120)
def test_practice_sessions_from_one_address_are_limited(tmp_path: Path) -> None:
    settings = replace(settings_for(f"sqlite:///{tmp_path / 'db.sqlite'}", tmp_path), open_practice=True,
                       secret_key="test-secret-key-" + "x" * 32)
    app = create_app(settings, grading=False)
    with TestClient(app) as client:
        answers = [client.post("/api/v1/practice").status_code for _ in range(PRACTICE_PER_MINUTE + 1)]
        assert answers == [201] * PRACTICE_PER_MINUTE + [429]
        refused = client.post("/api/v1/practice")
        assert refused.status_code == 429 and int(refused.headers["Retry-After"]) >= 1
