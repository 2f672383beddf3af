"""A course of assignments: every folder of SHADERGRADE_ASSIGNMENTS is served and graded, a broken one is
skipped by name, and a folder made here (a copy of exercise 5 under another id) needs no code change; an
update of it marks the results graded with the older version on the student's pages and the class page."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from grader.assignment import builtin_assignments_dir
from server.auth import create_token
from server.config import load_settings
from server.main import create_app

from ..conftest import ROOT
from .conftest import lms_header, wait_graded
from .test_students import SECRET, browser

FIFTH_CORRECT = ROOT / "tests" / "corpus_exercise5" / "correct" / "handout_canonical"
THIRD_TITLE = "Exercise 6: a spotlight course made in a test"


def third_assignment(parent: Path, new_id: str = "exercise6") -> Path:
    """Exercise 5 copied under the id ``new_id`` with its own title and its own copy of the scenes."""
    folder = parent / new_id
    shutil.copytree(builtin_assignments_dir() / "exercise5", folder)
    shutil.copytree(ROOT / "scenes", folder / "scenes")
    manifest = folder / "assignment.toml"
    text = manifest.read_text()
    for old, new in (('id = "exercise5"', f'id = "{new_id}"'),
                     ('title = "Exercise 5: Spotlight, attenuation and toon shading"', f'title = "{THIRD_TITLE}"'),
                     ('scenes = "../../scenes"', 'scenes = "scenes"')):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    manifest.write_text(text)
    return folder


@pytest.fixture
def course(tmp_path: Path) -> Path:
    """exercise4 (the built-in folder), exercise6 (made here) and a broken folder beside them."""
    course = tmp_path / "assignments"
    course.mkdir()
    (course / "exercise4").symlink_to(builtin_assignments_dir() / "exercise4", target_is_directory=True)
    third_assignment(course)
    broken = course / "broken_spot"
    shutil.copytree(builtin_assignments_dir() / "exercise5", broken)
    (broken / "reference.frag").unlink()  # every program names it
    return course


def _files(folder: Path) -> list[tuple[str, tuple[str, bytes]]]:
    return [("files", (p.name, p.read_bytes())) for p in sorted(folder.iterdir()) if p.suffix in (".vert", ".frag")]


@pytest.mark.timeout(600)
def test_a_folder_made_here_is_served_graded_and_a_broken_one_skipped_by_name(
        course: Path, database_url: str, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    settings = load_settings({"SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
                              "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "20",
                              "SHADERGRADE_ASSIGNMENTS": str(course)})
    with TestClient(create_app(settings)) as client:
        headers = lms_header(client.app)  # type: ignore[arg-type]
        listed = client.get("/api/v1/assignments", headers=headers).json()
        assert [(a["id"], a["title"]) for a in listed] == [
            ("exercise4", "Exercise 4: Lighting and Shading"), ("exercise6", THIRD_TITLE)]
        unnamed = client.post("/api/v1/submissions", headers=headers, data={"student": "s1"},
                              files=_files(FIFTH_CORRECT))
        assert unnamed.status_code == 422
        assert "exercise4, exercise6" in unnamed.text  # the choices, never a silent default
        answer = client.post("/api/v1/submissions", headers=headers, data={"student": "s1", "assignment": "exercise6"},
                             files=_files(FIFTH_CORRECT))
        assert answer.status_code == 202, answer.text
        body = wait_graded(client, headers, answer.json()["id"], timeout=400)
    third = next(a for a in listed if a["id"] == "exercise6")
    result = body["result"]
    assert body["status"] == "graded" and body["assignment"] == "exercise6"
    assert result["assignment"] == {"id": "exercise6", "version": third["version"]}
    assert [t["id"] for t in result["tasks"]] == ["spot", "attenuation", "toon", "rim"]
    assert all(t["passed"] for t in result["tasks"]) and result["score"] >= third["max_score"]  # bonus on top
    skipped = [r.getMessage() for r in caplog.records if r.name == "server.course"]
    assert len(skipped) == 1 and "'broken_spot' skipped" in skipped[0] and "reference.frag" in skipped[0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.timeout(300)
def test_serve_names_the_broken_folder_and_serves_the_others(course: Path, tmp_path: Path) -> None:
    env = {**os.environ, "SHADERGRADE_DEV": "1", "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PORT": str(_free_port()),
           "SHADERGRADE_HOST": "127.0.0.1", "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
           "SHADERGRADE_ASSIGNMENTS": str(course)}
    env.pop("SHADERGRADE_DATABASE_URL", None)
    process = subprocess.Popen([sys.executable, "-m", "server.cli", "serve"], cwd=ROOT, env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    lines: list[str] = []
    try:
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line.rstrip())
            if "assignments from" in line:
                break
    finally:
        process.kill()
        process.wait(30)
        if process.stdout is not None:
            process.stdout.close()
    out = "\n".join(lines)
    assert "shadergrade: assignment folder 'broken_spot' skipped: " in out and "reference.frag" in out, out
    assert "assignments from " in out and out.split("assignments from ")[1].split("\n")[0].endswith(
        ": exercise4, exercise6"), out


def _zipped(folder: Path, target: Path) -> Path:
    """The folder as an instructor zips it: one top folder with everything inside."""
    with zipfile.ZipFile(target, "w") as archive:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                archive.write(path, f"{folder.name}/{path.relative_to(folder).as_posix()}")
    return target


def test_assignment_add_refuses_a_broken_folder_with_the_validators_problems(tmp_path: Path) -> None:
    course = tmp_path / "assignments"
    course.mkdir()
    broken = third_assignment(tmp_path)
    (broken / "reference.frag").unlink()
    done = subprocess.run([sys.executable, "-m", "server.cli", "assignment", "add", str(broken), "--to", str(course)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 3, done.stderr
    assert "problem: assignment.toml: programs." in done.stdout and "'reference.frag' not found" in done.stdout
    assert list(course.iterdir()) == []  # nothing half-written


@pytest.mark.timeout(900)
def test_an_uploaded_assignment_is_graded_at_once_and_an_update_regrades_the_outdated(
        database_url: str, tmp_path: Path) -> None:
    course = tmp_path / "assignments"
    course.mkdir()
    (course / "exercise4").symlink_to(builtin_assignments_dir() / "exercise4", target_is_directory=True)
    source = third_assignment(tmp_path / "authoring", "exercise7")  # the module shares its database
    settings = load_settings({"SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(tmp_path / "data"),
                              "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "20",
                              "SHADERGRADE_ASSIGNMENTS": str(course), "SHADERGRADE_SECRET_KEY": SECRET})
    with TestClient(create_app(settings)) as client:
        lms = lms_header(client.app)  # type: ignore[arg-type]
        with client.app.state.shadergrade.sessions() as session:  # type: ignore[attr-defined]
            _, secret = create_token(session, "test instructor", "instructor")
        teacher = {"Authorization": f"Bearer {secret}"}
        app: Any = client.app
        link = client.post("/api/v1/roster", headers=teacher, json={"students": [{"id": "s1"}]}).json()[0]["link"]
        student = browser(app, link)
        instructor = browser(app)
        assert instructor.post("/instructor/login", data={"token": secret}).status_code == 200

        def upload(name: str) -> Any:
            zipped = _zipped(source, tmp_path / name)
            return client.post("/api/v1/assignments", headers=teacher,
                               files={"file": (name, zipped.read_bytes(), "application/zip")})

        assert client.post("/api/v1/assignments", headers=lms, files={"file": ("a.zip", b"PK", "application/zip")}
                           ).status_code == 403
        added = upload("first.zip")
        assert added.status_code == 201, added.text
        first = added.json()["version"]
        assert (course / "exercise7" / "assignment.toml").is_file()
        answer = client.post("/api/v1/submissions", headers=lms, data={"student": "s1", "assignment": "exercise7"},
                             files=_files(FIFTH_CORRECT))
        assert answer.status_code == 202, answer.text
        graded = wait_graded(client, lms, answer.json()["id"], timeout=400)
        assert graded["status"] == "graded" and graded["result"]["assignment"]["version"] == first
        assert client.get("/api/v1/assignments/exercise7/outdated", headers=teacher).json() == []
        assert 'href="/a/exercise7/"' in student.get("/").text  # the course home lists the added assignment
        assert 'id="outdated"' not in student.get(f"/a/exercise7/results/{graded['id']}").text

        reference = source / "reference.frag"
        reference.write_text(reference.read_text() + "\n// reworded comment: a new version\n")
        updated = upload("second.zip")
        assert updated.status_code == 201, updated.text
        second = updated.json()["version"]
        assert second != first
        [outdated] = client.get("/api/v1/assignments/exercise7/outdated", headers=teacher).json()
        assert (outdated["id"], outdated["graded_version"], outdated["current_version"]) == (
            graded["id"], first, second)
        # The student's result and list say the result is from an older version; the class page counts it.
        note = student.get(f"/a/exercise7/results/{graded['id']}").text
        assert 'id="outdated"' in note and f"<code>{first}</code>" in note and f"<code>{second}</code>" in note
        assert "(graded with an older version of the assignment)" in student.get("/a/exercise7/results").text
        assert '<span id="outdated-count">1</span>' in instructor.get("/a/exercise7/class").text
        regrade = client.post("/api/v1/assignments/exercise7/regrade?outdated=1", headers=teacher)
        assert regrade.status_code == 202 and [q["id"] for q in regrade.json()["queued"]] == [graded["id"]]
        again = wait_graded(client, lms, graded["id"], timeout=400)
        assert [r["assignment_version"] for r in again["results_history"]] == [first, second]
        assert again["result"]["score"] == graded["result"]["score"] and again["outdated"] is False
        assert 'id="outdated"' not in student.get(f"/a/exercise7/results/{graded['id']}").text
        assert client.get("/api/v1/assignments/exercise7/outdated", headers=teacher).json() == []

        (source / "reference.frag").unlink()
        refused = upload("broken.zip")
        assert refused.status_code == 422
        assert any(p.startswith("assignment.toml: programs.") and "reference.frag" in p
                   for p in refused.json()["detail"]), refused.text
        assert client.get("/api/v1/assignments/exercise7", headers=lms).json()["version"] == second  # kept
