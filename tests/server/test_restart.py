"""Nothing is lost across restarts: accepted submissions wait in the database until a grader runs."""

from __future__ import annotations

from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import update

from server.grading import CRASHED_TEXT
from server.main import create_app
from server.models import Submission

from .conftest import lms_header, settings_for, wait_graded
from .test_api import example_files


@pytest.mark.timeout(240)
def test_submissions_accepted_while_grading_is_stopped_are_graded_after_the_restart(
        database_url: str, tmp_path: Path) -> None:
    settings = settings_for(database_url, tmp_path)
    stopped = create_app(settings, grading=False)
    with TestClient(stopped) as client:
        token = lms_header(stopped)
        ids = []
        for student in ("s1", "s2", "s3"):
            response = client.post("/api/v1/submissions", files=example_files(), data={"student": student},
                                   headers=token)
            assert response.status_code == 202
            ids.append(response.json()["id"])
        bodies = [client.get(f"/api/v1/submissions/{i}", headers=token).json() for i in ids]
        assert [b["status"] for b in bodies] == ["queued"] * 3
        assert [b["queue_position"] for b in bodies] == [1, 2, 3]
        # The third was started twice by earlier runs that never answered (say, the host went down).
        with stopped.state.shadergrade.sessions() as session:
            session.execute(update(Submission).where(Submission.id == ids[2])
                            .values(status="running", attempts=2))
            session.commit()
    restarted = create_app(settings)
    with TestClient(restarted) as client:
        done = [wait_graded(client, token, i) for i in ids]
    assert [d["status"] for d in done] == ["graded", "graded", "crashed"]
    assert [d["result"]["score"] for d in done[:2]] == [5.0, 5.0]
    assert done[2]["result"]["messages"] == [{"severity": "error", "text": CRASHED_TEXT}]
    assert [d["attempts"] for d in done] == [1, 1, 3]
