"""A course of two assignments (exercise 4 and exercise 5, the built-in folders) over HTTP against the real
app with grading on: the API and the pages submit to each, the student's course home and the instructor's
gradebook (and its CSV) show both.  A folder added while the service runs, and the older-version note after
its update, are in test_assignments_service.py."""

from __future__ import annotations

import csv
import html
import io
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from grader.assignment import builtin_assignments_dir
from server.config import load_settings
from server.course import load_course
from server.main import create_app

from ..conftest import ROOT
from .conftest import lms_header, wait_graded
from .test_students import browser, instructor_header, student_settings

pytestmark = pytest.mark.timeout(600)

EXERCISE4 = ROOT / "examples" / "submission"
EXERCISE5 = ROOT / "tests" / "corpus_exercise5" / "correct" / "handout_canonical"
on_sqlite = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)


@pytest.fixture(scope="module")
def app(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    course = tmp_path_factory.mktemp("course")
    for assignment in ("exercise4", "exercise5"):
        (course / assignment).symlink_to(builtin_assignments_dir() / assignment, target_is_directory=True)
    app = create_app(student_settings(database_url, tmp_path_factory.mktemp("data"), assignments_dir=course))
    with TestClient(app):
        yield app


def _files(folder: Path) -> list[tuple[str, tuple[str, bytes]]]:
    return [("files", (p.name, p.read_bytes())) for p in sorted(folder.iterdir()) if p.suffix in (".vert", ".frag")]


def _instructor(app: FastAPI) -> TestClient:
    """An instructor's browser, signed in."""
    client = browser(app)
    token = instructor_header(app)["Authorization"].removeprefix("Bearer ")
    signed_in = client.post("/instructor/login", data={"token": token}, follow_redirects=False)
    assert signed_in.status_code == 303, signed_in.text
    return client


def _student(app: FastAPI, student: str, name: str | None = None) -> TestClient:
    """A student's browser, signed in through the personal link of a roster import."""
    answer = browser(app).post("/api/v1/roster", json={"students": [{"id": student, "name": name or student}]},
                               headers=instructor_header(app))
    assert answer.status_code == 200, answer.text
    return browser(app, answer.json()[0]["link"])


def _cells(page: str, row: str) -> dict[str, str]:
    """The ``data-assignment`` cells' ``data-value`` of one gradebook row."""
    found = re.search(rf'<tr data-student="{row}">(.*?)</tr>', page, re.S)
    assert found is not None, page
    return dict(re.findall(r'<td class="number" data-assignment="([^"]+)" data-value="([^"]+)"', found.group(1)))


def _csrf(page: str) -> str:
    found = re.search(r'name="csrf" value="([0-9a-f]{64})"', page)
    assert found is not None
    return found.group(1)


def test_make_runs_default_course_is_every_built_in_exercise() -> None:
    settings = load_settings({})  # what `make run` (`shadergrade serve`) reads without SHADERGRADE_ASSIGNMENTS
    assert settings.assignments_dir == builtin_assignments_dir().resolve()
    loaded, skipped = load_course(settings.assignments_dir)
    assert list(loaded) == ["exercise4", "exercise5", "exercise6"] and skipped == []


def test_the_api_submits_to_each_assignment_and_the_gradebook_shows_both(app: FastAPI) -> None:
    client = browser(app)
    lms = lms_header(app)
    assert [a["id"] for a in client.get("/api/v1/assignments", headers=lms).json()] == ["exercise4", "exercise5"]
    fifth = client.get("/api/v1/assignments/exercise5", headers=lms).json()
    assert fifth["handout"] == (builtin_assignments_dir() / "exercise5" / "handout.md").read_text()
    assert client.post("/api/v1/submissions", headers=lms, data={"student": "ann"}, files=_files(EXERCISE4)
                       ).status_code == 422  # several assignments: no silent default
    graded = {}
    for assignment, folder in (("exercise4", EXERCISE4), ("exercise5", EXERCISE5)):
        answer = client.post("/api/v1/submissions", headers=lms, data={"student": "ann", "assignment": assignment},
                             files=_files(folder))
        assert answer.status_code == 202, answer.text
        graded[assignment] = wait_graded(client, lms, answer.json()["id"], timeout=400)
        assert graded[assignment]["status"] == "graded" and graded[assignment]["outdated"] is False
        assert graded[assignment]["result"]["assignment"]["id"] == assignment
    _student(app, "eve", "=HYPERLINK(\"https://evil.example\")")  # on the roster, nothing submitted

    teacher = _instructor(app)
    page = teacher.get("/instructor").text
    assert 'id="gradebook"' in page and 'href="/a/exercise5/class"' in page
    scores = {a: graded[a]["result"]["score"] for a in graded}
    assert _cells(page, "ann") == {a: str(s) for a, s in scores.items()}
    assert _cells(page, "eve") == {"exercise4": "-1", "exercise5": "-1"}
    rows = list(csv.reader(io.StringIO(teacher.get("/instructor/gradebook.csv").text)))
    assert rows[0] == ["student", "name", "exercise4", "exercise5", "total"]
    by_student = {r[0]: r for r in rows[1:]}
    assert by_student["ann"][2:] == [f"{scores['exercise4']:g}", f"{scores['exercise5']:g}",
                                     f"{scores['exercise4'] + scores['exercise5']:g}"]
    assert by_student["eve"][1] == "'=HYPERLINK(\"https://evil.example\")" and by_student["eve"][2:4] == ["", ""]
    student_page = teacher.get("/instructor/students/ann").text
    assert student_page.count('<tr data-submission="') == 2 and 'data-attempts="exercise5">' in student_page
    fifth_class = teacher.get("/a/exercise5/class").text
    assert "Exercise 5: Spotlight" in fifth_class and all(t["title"] in fifth_class for t in fifth["tasks"])
    assert 'data-student="ann"' in fifth_class
    refused = teacher.post("/instructor/regrade", data={"csrf": _csrf(page)})
    assert refused.status_code == 422 and "several assignments" in refused.text  # the old address names none


@on_sqlite
def test_a_student_submits_to_each_assignment_from_the_pages(app: FastAPI) -> None:
    teacher = instructor_header(app)
    client = browser(app)
    put = client.put("/api/v1/assignments/exercise5/settings", headers=teacher,
                     json={"due_at": "2999-01-01T12:00:00Z", "attempt_limit": 3})
    assert put.status_code == 200, put.text
    student = _student(app, "bo", "Bo Diddley")
    home = student.get("/").text
    assert 'id="course"' in home and 'href="/a/exercise4/"' in home and 'href="/a/exercise5/"' in home
    row = re.search(r'<tr data-assignment="exercise5">(.*?)</tr>', home, re.S)
    assert row is not None and "2999-01-01 12:00 UTC" in row.group(1) and "3 of 3" in row.group(1)
    assert "not submitted" in row.group(1)

    fifth = student.get("/a/exercise5/").text
    assert 'id="handout"' in fifth and "<h4>Task 3: toon shading in four bands (1 point)</h4>" in fifth
    assert 'action="/a/exercise5/submit"' in fifth and 'href="/">All assignments' in fifth
    ids = {}
    for assignment, fragment, vertex in (("exercise5", EXERCISE5 / "toon.frag", EXERCISE5 / "toon.vert"),
                                         ("exercise4", EXERCISE4 / "phong.frag", EXERCISE4 / "phong.vert")):
        form = student.get(f"/a/{assignment}/").text
        sent = student.post(f"/a/{assignment}/submit", data={
            "csrf": _csrf(form), "source": fragment.read_text(), "vertex_source": vertex.read_text()},
            follow_redirects=False)
        assert sent.status_code == 303, sent.text
        location = sent.headers["location"]
        assert re.fullmatch(rf"/a/{assignment}/results/[0-9a-f-]{{36}}", location), location
        ids[assignment] = location.rsplit("/", 1)[-1]
        assert wait_graded(client, teacher, ids[assignment], timeout=400)["status"] == "graded"

    result = student.get(f"/a/exercise5/results/{ids['exercise5']}").text
    assert "Exercise 5: Spotlight, attenuation and toon shading" in result and 'id="outdated"' not in result
    moved = student.get(f"/results/{ids['exercise5']}", follow_redirects=False)
    assert moved.status_code == 303 and moved.headers["location"] == f"/a/exercise5/results/{ids['exercise5']}"
    wrong = student.get(f"/a/exercise4/results/{ids['exercise5']}", follow_redirects=False)
    assert wrong.headers["location"] == f"/a/exercise5/results/{ids['exercise5']}"
    assert f'href="/a/exercise5/results/{ids["exercise5"]}"' in student.get("/a/exercise5/results").text

    home = student.get("/").text
    for assignment, document in ((a, client.get(f"/api/v1/submissions/{i}", headers=teacher).json())
                                 for a, i in ids.items()):
        row = re.search(rf'<tr data-assignment="{assignment}">(.*?)</tr>', home, re.S)
        assert row is not None
        best = f"{document['result']['score']:g} / {document['result']['max_score']:g}"
        assert best in html.unescape(row.group(1)), row.group(1)
    assert "2 of 3" in home  # one attempt of exercise 5 used
    old = student.post("/submit", data={"csrf": _csrf(student.get("/a/exercise4/").text), "source": "void main() {}"})
    assert old.status_code == 422 and "several assignments" in old.text
    assert student.get("/a/exercise3/").status_code == 404
    assert client.put("/api/v1/assignments/exercise5/settings", headers=teacher, json={}).status_code == 200
