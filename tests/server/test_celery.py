"""The Celery grading queue with real Redis, real PostgreSQL and real ``shadergrade worker`` processes.

Each test gets its own Celery queue name on the Redis at 127.0.0.1:6379, so parallel runs never share
messages; the workers are subprocesses, killed at the end of the test.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import redis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import func, select, update

from grader.assignment import builtin_assignments_dir
from server.config import ConfigError, Settings, load_settings
from server.grading import CRASHED_TEXT
from server.main import create_app
from server.models import Result, Submission
from server.queue import TASK, celery_app

from ..conftest import ROOT
from ..waiting import wait_until
from .conftest import lms_header, wait_graded
from .test_api import example_files

REDIS = "redis://127.0.0.1:6379/0"
TOON = ROOT / "tests" / "corpus_exercise5" / "correct" / "handout_canonical"
on_postgresql = pytest.mark.parametrize("database_url", ["postgresql"], indirect=True)


@pytest.fixture
def env(database_url: str, tmp_path: Path) -> Iterator[dict[str, str]]:
    """The settings of a web service in celery mode and its workers, with a queue of this test's own."""
    client = redis.Redis.from_url(REDIS, socket_timeout=3)
    try:
        client.ping()
    except redis.RedisError as exc:
        pytest.fail(f"Redis is not reachable at 127.0.0.1:6379 (the Celery tests need a real broker): {exc}")
    queue = f"shadergrade-test-{uuid.uuid4().hex[:12]}"
    yield {"SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
           "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "10", "SHADERGRADE_QUEUE": "celery",
           "SHADERGRADE_BROKER_URL": REDIS, "SHADERGRADE_CELERY_QUEUE": queue,
           "SHADERGRADE_ASSIGNMENTS": os.environ["SHADERGRADE_ASSIGNMENTS"]}
    client.delete(queue, f"_kombu.binding.{queue}", *client.keys(f"{queue}:*"))
    client.close()


@pytest.fixture
def start_worker(env: dict[str, str], tmp_path: Path) -> Iterator[Callable[[], subprocess.Popen[bytes]]]:
    """Starts a ``shadergrade worker --concurrency 1`` (its own process group; output in tmp_path)."""
    started: list[subprocess.Popen[bytes]] = []

    def start() -> subprocess.Popen[bytes]:
        with open(tmp_path / f"worker-{len(started)}.log", "wb") as log:
            worker = subprocess.Popen([sys.executable, "-m", "server.cli", "worker", "--concurrency", "1"],
                                      env={**os.environ, **env}, stdout=log, stderr=subprocess.STDOUT,
                                      start_new_session=True)
        started.append(worker)
        return worker

    yield start
    for worker in started:
        if worker.poll() is None:
            os.killpg(worker.pid, signal.SIGTERM)  # a warm shutdown, as an operator stops a worker
            try:
                worker.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(worker.pid, signal.SIGKILL)
                worker.wait()


def submit(client: TestClient, token: dict[str, str], student: str, assignment: str | None = None) -> str:
    data = {"student": student, **({"assignment": assignment} if assignment is not None else {})}
    response = client.post("/api/v1/submissions", files=example_files(), data=data, headers=token)
    assert response.status_code == 202, response.text
    return str(response.json()["id"])


def results_of(app: FastAPI, submission_id: str) -> int:
    with app.state.shadergrade.sessions() as session:
        count = session.scalar(select(func.count()).select_from(Result).where(Result.submission_id == submission_id))
        return int(count or 0)


def status_of(app: FastAPI, submission_id: str) -> str:
    with app.state.shadergrade.sessions() as session:
        return str(session.scalar(select(Submission.status).where(Submission.id == submission_id)))


def wait_for(condition: Callable[[], bool], what: str, timeout: float = 60) -> None:
    wait_until(condition, what, timeout=timeout, interval=0.02)


def assert_example_graded(body: dict[str, object], attempts: int) -> None:
    assert (body["status"], body["attempts"]) == ("graded", attempts)
    result = body["result"]
    assert isinstance(result, dict)
    assert (result["score"], result["max_score"], result["bonus_score"]) == (5.0, 3.0, 2.0)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.timeout(30)
def test_queue_settings_are_validated_with_the_variable_named() -> None:
    settings = load_settings({"SHADERGRADE_QUEUE": "celery", "SHADERGRADE_CELERY_QUEUE": "course-a"})
    assert (settings.queue, settings.broker_url, settings.celery_queue) == \
        ("celery", "redis://127.0.0.1:6379/0", "course-a")
    assert load_settings({}).queue == "local"
    for env, name in [({"SHADERGRADE_QUEUE": "rabbit"}, "SHADERGRADE_QUEUE"),
                      ({"SHADERGRADE_BROKER_URL": "amqp://localhost"}, "SHADERGRADE_BROKER_URL"),
                      ({"SHADERGRADE_CELERY_QUEUE": "a b"}, "SHADERGRADE_CELERY_QUEUE")]:
        with pytest.raises(ConfigError, match=name):
            load_settings(env)


@pytest.mark.timeout(120)  # on SQLite too: web service and worker on one machine share the file
def test_a_worker_grades_two_assignments_and_a_duplicate_task_changes_nothing(
        env: dict[str, str], start_worker: Callable[[], subprocess.Popen[bytes]], tmp_path: Path) -> None:
    course = tmp_path / "course"
    course.mkdir()
    for assignment in ("exercise4", "exercise5"):
        (course / assignment).symlink_to(builtin_assignments_dir() / assignment, target_is_directory=True)
    env["SHADERGRADE_ASSIGNMENTS"] = str(course)  # the web service and the worker read the same course
    settings = load_settings(env)
    app = create_app(settings)
    with TestClient(app) as client:
        token = lms_header(app)
        versions = {a["id"]: a["version"] for a in client.get("/api/v1/assignments", headers=token).json()}
        start_worker()
        first = submit(client, token, "alice", "exercise4")
        assert_example_graded(wait_graded(client, token, first), attempts=1)
        celery_app(settings).send_task(TASK, args=[first], queue=settings.celery_queue)
        # One worker thread takes the messages in order: once the next submission is graded, so was the duplicate.
        toon = [("files", (p.name, p.read_bytes(), "text/plain")) for p in sorted(TOON.glob("toon.*"))]
        fifth = client.post("/api/v1/submissions", files=toon, headers=token,
                            data={"student": "bob", "assignment": "exercise5"})
        assert fifth.status_code == 202, fifth.text
        body = wait_graded(client, token, fifth.json()["id"])
        assert body["status"] == "graded" and all(t["passed"] for t in body["result"]["tasks"]), body
        assert body["result"]["assignment"] == {"id": "exercise5", "version": versions["exercise5"]}
        graded = client.get(f"/api/v1/submissions/{first}", headers=token).json()
        assert_example_graded(graded, attempts=1)
        assert graded["result"]["assignment"] == {"id": "exercise4", "version": versions["exercise4"]}
        assert results_of(app, first) == 1
        health = client.get("/healthz").json()
        assert (health["grading"], health["queue_depth"]) == (True, 0)


@on_postgresql
@pytest.mark.timeout(120)
def test_submissions_accepted_while_redis_or_the_workers_are_away_are_graded_once_a_worker_starts(
        env: dict[str, str], start_worker: Callable[[], subprocess.Popen[bytes]]) -> None:
    settings = load_settings(env)
    broker_down = create_app(settings.model_copy(update=dict(broker_url=f"redis://127.0.0.1:{free_port()}/0")))
    with TestClient(broker_down) as client:
        token = lms_header(broker_down)
        early = submit(client, token, "s1")
        sender = broker_down.state.shadergrade.dispatcher
        wait_for(lambda: sender.failing, "a failed send")
        assert status_of(broker_down, early) == "queued"
        # Started twice by workers that never answered (killed, say), and no lease left: it ends crashed.
        exhausted = submit(client, token, "s2")
        with broker_down.state.shadergrade.sessions() as session:
            session.execute(update(Submission).where(Submission.id == exhausted).values(status="running", attempts=2))
            session.commit()
    app = create_app(settings)
    with TestClient(app) as client:
        late = submit(client, token, "s3")
        sender = app.state.shadergrade.dispatcher
        wait_for(lambda: {early, exhausted, late} <= set(sender.due), "sending the three submissions")
        assert [status_of(app, i) for i in (early, late)] == ["queued", "queued"]
        start_worker()
        assert_example_graded(wait_graded(client, token, early), attempts=1)
        assert_example_graded(wait_graded(client, token, late), attempts=1)
        crashed = wait_graded(client, token, exhausted)
        assert (crashed["status"], crashed["attempts"]) == ("crashed", 3)
        assert crashed["result"]["messages"] == [{"severity": "error", "text": CRASHED_TEXT}]
        assert [results_of(app, i) for i in (early, exhausted, late)] == [1, 1, 1]


@on_postgresql
@pytest.mark.timeout(120)
def test_a_worker_killed_mid_grading_loses_nothing(
        env: dict[str, str], start_worker: Callable[[], subprocess.Popen[bytes]]) -> None:
    settings: Settings = load_settings(env)
    app = create_app(settings)
    with TestClient(app) as client:
        token = lms_header(app)
        doomed = start_worker()
        submission = submit(client, token, "alice")
        wait_for(lambda: status_of(app, submission) == "running", "the worker's claim")
        os.killpg(doomed.pid, signal.SIGSTOP)  # frozen first, so the check below knows it had not answered
        assert status_of(app, submission) == "running" and results_of(app, submission) == 0, \
            "the worker answered before it could be stopped mid-grading"
        os.killpg(doomed.pid, signal.SIGKILL)
        doomed.wait()
        start_worker()
        assert_example_graded(wait_graded(client, token, submission), attempts=2)
        assert results_of(app, submission) == 1
