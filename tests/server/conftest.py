"""Fixtures of the service tests.

- ``database_url`` (module, parametrized): a fresh SQLite file, or a fresh schema on the PostgreSQL
  server at 127.0.0.1:5432 (database ``test``); fails with a clear message when PostgreSQL is not there.
- ``service`` (module): the real app (real database, real grading pool with one worker) and a client.
- ``token`` (module): an ``lms`` bearer token's Authorization header for that app.
- ``one_assignment`` (session, autouse): ``SHADERGRADE_ASSIGNMENTS`` set to a folder holding exercise 4
  alone, so a submission may leave out its assignment; test_assignments_service.py loads several.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import sqlalchemy as sa
from fastapi import FastAPI
from fastapi.testclient import TestClient

from grader.assignment import builtin_assignments_dir
from server.auth import create_token
from server.config import load_settings
from server.main import create_app

from ..waiting import wait_until

POSTGRES = "postgresql://postgres@127.0.0.1:5432/test"


def settings_for(url: str, data_dir: Path) -> Any:
    return load_settings({"SHADERGRADE_DATABASE_URL": url, "SHADERGRADE_DATA_DIR": str(data_dir),
                          "SHADERGRADE_ASSIGNMENTS": os.environ["SHADERGRADE_ASSIGNMENTS"],
                          "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "10"})


@pytest.fixture(scope="session", autouse=True)
def one_assignment(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    folder = tmp_path_factory.mktemp("assignments")
    (folder / "exercise4").symlink_to(builtin_assignments_dir() / "exercise4", target_is_directory=True)
    with pytest.MonkeyPatch.context() as patch:  # subprocesses started with os.environ see it too
        patch.setenv("SHADERGRADE_ASSIGNMENTS", str(folder))
        yield folder


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path_factory.mktemp('db') / 'shadergrade.db'}"
        return
    schema = f"sg_{uuid.uuid4().hex[:12]}"
    admin = sa.create_engine(POSTGRES.replace("postgresql://", "postgresql+psycopg://"))
    try:
        with admin.begin() as c:
            c.execute(sa.text(f"CREATE SCHEMA {schema}"))
    except sa.exc.OperationalError as exc:
        pytest.fail(f"PostgreSQL is not reachable at 127.0.0.1:5432 (database `test`, trust auth): {exc}")
    yield f"{POSTGRES}?options=-csearch_path%3D{schema}"
    with admin.begin() as c:
        c.execute(sa.text(f"DROP SCHEMA {schema} CASCADE"))
    admin.dispose()


def lms_header(app: FastAPI) -> dict[str, str]:
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, "test lms", "lms")
    return {"Authorization": f"Bearer {secret}"}


@pytest.fixture(scope="module")
def service(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    app = create_app(settings_for(database_url, tmp_path_factory.mktemp("data")))
    with TestClient(app) as client:
        yield client


@pytest.fixture(scope="module")
def token(service: TestClient) -> dict[str, str]:
    return lms_header(service.app)  # type: ignore[arg-type]


def wait_graded(client: TestClient, headers: dict[str, str], submission_id: str, timeout: float = 120) -> Any:
    def graded() -> Any:
        body = client.get(f"/api/v1/submissions/{submission_id}", headers=headers).json()
        return None if body["status"] in ("queued", "running") else body

    return wait_until(graded, f"submission {submission_id} being graded", timeout=timeout, interval=0.1)
