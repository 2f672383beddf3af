"""The fair rule of the grading queue: one submission in flight per student, students in turn, and each
student's place in their own line; in the database (both), for the local pool and the Celery sender."""

from __future__ import annotations

import dataclasses
import json
import os
import time
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest
import redis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select, text

from server.config import load_settings
from server.grading import Claim, Results, queue_position, runnable, take
from server.main import create_app
from server.models import Result, Submission
from server.students import ensure_student

from .conftest import lms_header, settings_for, wait_graded
from .test_api import example_files

REDIS = "redis://127.0.0.1:6379/0"
SECRET = "test-secret-key-" + "x" * 32


def submit(client: TestClient, token: dict[str, str], student: str, tag: str = "") -> str:
    """Post the example (made unique by ``tag``) for ``student``; its id."""
    files = [(field, (name, data + f"\n// {tag or uuid.uuid4().hex}\n".encode(), kind))
             for field, (name, data, kind) in example_files()]
    answer = client.post("/api/v1/submissions", files=files, data={"student": student}, headers=token)
    assert answer.status_code == 202, answer.text
    return str(answer.json()["id"])


def positions(app: FastAPI, ids: list[str]) -> list[int | None]:
    with app.state.shadergrade.sessions() as session:
        return [queue_position(session, session.get(Submission, i)) for i in ids]


def next_ones(app: FastAPI) -> list[str]:
    with app.state.shadergrade.sessions() as session:
        return runnable(session)


# Each test runs its own app on the module's database, its queue stopped at the test's end, so no other test's
# dispatcher claims its submissions; each test leaves nothing queued.


@pytest.mark.timeout(120)
def test_students_take_turns_and_each_sees_their_place_in_their_own_line(database_url: str, tmp_path: Path) -> None:
    app = create_app(dataclasses.replace(settings_for(database_url, tmp_path), secret_key=SECRET),
                     grading=False)  # the test plays the grader
    with TestClient(app) as idle:
        take_turns(app, idle)
        with app.state.shadergrade.sessions() as session:
            for sub in session.scalars(select(Submission).where(Submission.status.in_(("queued", "running")))):
                session.delete(sub)
            session.commit()


def take_turns(app: FastAPI, idle: TestClient) -> None:
    token = lms_header(app)
    tag = uuid.uuid4().hex[:6]
    a = [submit(idle, token, f"a-{tag}") for _ in range(4)]  # one student's backlog
    b = [submit(idle, token, f"b-{tag}")]
    c = [submit(idle, token, f"c-{tag}") for _ in range(2)]
    # Round by round, one of each student's: a1 b1 c1, a2 c2, a3, a4 (strict FIFO had b1 fifth).
    assert next_ones(app) == [a[0], b[0], c[0]]
    assert positions(app, a + b + c) == [1, 4, 6, 7, 2, 3, 5]
    assert idle.get(f"/api/v1/submissions/{b[0]}", headers=token).json()["queue_position"] == 2
    with app.state.shadergrade.sessions() as session:  # b, signed in, reads the same place on the result page
        _, key = ensure_student(session, f"b-{tag}")
    browser = TestClient(app)  # not entered: the app's lifespan already runs
    assert browser.get(f"/s/{key}", follow_redirects=False).status_code == 303
    page = browser.get(f"/results/{b[0]}").text
    assert 'data-position="2"' in page and "1 submission will be graded before it" in page

    results = Results(app.state.shadergrade.sessions, app.state.shadergrade.assignments)
    running_a = results.claim(a[0])
    assert running_a is not None
    assert results.claim(a[1]) is None  # one in flight per student, whoever asks
    # a's next one waits for the one running, so the others go first in every round.
    assert next_ones(app) == [b[0], c[0]]
    assert positions(app, a[1:] + b + c) == [3, 5, 6, 1, 2, 4]

    with app.state.shadergrade.sessions() as session:
        stale = session.get(Submission, b[0])  # read as queued, then claimed by a grader
        running_b = results.claim(b[0])
        assert running_b is not None and stale is not None and stale.status == "queued"
        assert queue_position(session, stale) is None
    store(results, running_a)  # a was just served, c never was, b's one is running
    assert next_ones(app) == [c[0], a[1]]
    assert positions(app, a[1:] + c) == [2, 4, 5, 1, 3]
    assert idle.get(f"/api/v1/submissions/{b[0]}", headers=token).json()["queue_position"] is None


@pytest.mark.timeout(120)
@pytest.mark.parametrize("database_url", ["postgresql"], indirect=True)  # SQLite has one writer at a time
def test_two_graders_claiming_one_students_submissions_at_once_start_one(database_url: str, tmp_path: Path) -> None:
    """Two dispatchers (two web processes) claim two of one student's submissions at the same moment: the
    second claim waits for the first's transaction and then finds the student busy."""
    app = create_app(dataclasses.replace(settings_for(database_url, tmp_path), secret_key=SECRET), grading=False)
    with TestClient(app) as idle:
        token = lms_header(app)
        student = f"racer-{uuid.uuid4().hex[:6]}"
        first, second = submit(idle, token, student), submit(idle, token, student)
        sessions = app.state.shadergrade.sessions
        results = Results(sessions, app.state.shadergrade.assignments)
        with sessions() as held, ThreadPoolExecutor(1) as other:
            assert take(held, first)  # running, not yet committed: another grader cannot see it
            racing = other.submit(results.claim, second)
            wait_for(lambda: racing.done() or waiting_on_a_lock(sessions), "the second claim to run")
            held.commit()
            assert racing.result(timeout=60) is None
        with sessions() as session:
            assert [session.get(Submission, i).status for i in (first, second)] == ["running", "queued"]
            for sub in session.scalars(select(Submission).where(Submission.student == student)):
                session.delete(sub)
            session.commit()


def waiting_on_a_lock(sessions: Any) -> bool:
    """Whether some PostgreSQL session waits for an advisory lock."""
    with sessions() as session:
        return bool(session.scalar(text("SELECT count(*) FROM pg_locks WHERE locktype = 'advisory' AND NOT granted")))


def wait_for(condition: Callable[[], bool], what: str, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"waited {timeout} s for {what}")
        time.sleep(0.02)


def store(results: Results, claim: Claim) -> None:
    assert results.store(claim, results.crashed(claim, "test renderer"))


@pytest.mark.timeout(600)
def test_one_students_backlog_does_not_delay_another_students_submission(database_url: str, tmp_path: Path) -> None:
    app = create_app(settings_for(database_url, tmp_path))  # the real grading pool, one worker
    with TestClient(app) as service:
        backlog_first(app, service)


def backlog_first(app: FastAPI, service: TestClient) -> None:
    token = lms_header(app)
    tag = uuid.uuid4().hex[:6]
    backlog = [submit(service, token, f"busy-{tag}") for _ in range(4)]
    mine = submit(service, token, f"other-{tag}")
    waiting = service.get(f"/api/v1/submissions/{mine}", headers=token).json()
    assert waiting["status"] == "running" or waiting["queue_position"] in (1, 2), waiting
    for submission_id in [*backlog, mine]:
        assert wait_graded(service, token, submission_id, timeout=300)["status"] == "graded"
    with app.state.shadergrade.sessions() as session:  # one pool worker: results are stored in claim order
        order = list(session.scalars(select(Submission.id).join(Result, Result.submission_id == Submission.id)
                                     .where(Submission.id.in_([*backlog, mine])).order_by(Result.id)))
    assert order.index(mine) == 1, order  # right after the backlog's first (strict FIFO: last)
    assert [i for i in order if i != mine] == backlog  # a student's own submissions keep their order


@pytest.fixture
def celery_env(database_url: str, tmp_path: Path) -> Iterator[tuple[dict[str, str], redis.Redis]]:
    """Settings of a web service in celery mode with a broker queue of this test's own (no workers)."""
    client = redis.Redis.from_url(REDIS, socket_timeout=3)
    try:
        client.ping()
    except redis.RedisError as exc:
        pytest.fail(f"Redis is not reachable at 127.0.0.1:6379 (the Celery tests need a real broker): {exc}")
    queue = f"shadergrade-test-{uuid.uuid4().hex[:12]}"
    yield ({"SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
            "SHADERGRADE_QUEUE": "celery", "SHADERGRADE_BROKER_URL": REDIS, "SHADERGRADE_CELERY_QUEUE": queue,
            "SHADERGRADE_ASSIGNMENTS": os.environ["SHADERGRADE_ASSIGNMENTS"]},
           client)
    client.delete(queue, f"_kombu.binding.{queue}", *client.keys(f"{queue}:*"))
    client.close()


def sent(client: redis.Redis, queue: str) -> list[str]:
    """The submission ids of the task messages waiting in the broker queue, oldest first."""
    messages = [json.loads(raw) for raw in reversed(client.lrange(queue, 0, -1))]  # kombu pushes on the left
    return [str(json.loads(m["headers"]["argsrepr"].replace("'", '"'))[0]) for m in messages]


@pytest.mark.timeout(120)
def test_the_celery_sender_sends_only_what_may_run(celery_env: tuple[dict[str, str], redis.Redis]) -> None:
    env, broker = celery_env
    settings = dataclasses.replace(load_settings(env), rate_per_token=0, rate_per_student=0)
    app = create_app(settings)
    with TestClient(app) as client:
        token = lms_header(app)
        backlog = [submit(client, token, "busy") for _ in range(3)]
        other = submit(client, token, "other")
        deadline = time.monotonic() + 60
        while other not in sent(broker, settings.celery_queue):  # a sweep sends every runnable one at once
            assert time.monotonic() < deadline, "the sender sent nothing within 60 s"
            time.sleep(0.05)
        messages = sent(broker, settings.celery_queue)
        assert set(messages) == {backlog[0], other}, messages  # (a send repeated after 10 s is harmless)
        assert messages.index(backlog[0]) < messages.index(other)
