"""The live preview's routes against the real app (SQLite, no grading pool): the scene data is the grader's
own situation, the page needs a student's session, starts from the last submission, posts the normal submit
form, and says so when its script was not built.  The browser side: test_preview_browser.py."""

from __future__ import annotations

import base64
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from grader.assignment import Assignment, find_assignment, load_assignment
from grader.render import scene_matrices
from server.auth import create_token
from server.main import create_app
from server.web import preview
from server.web.pages import render
from server.web.preview import preview_data, undrawn_quantities

from ..conftest import ROOT
from .test_students import browser, instructor_header, student_settings


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    data = tmp_path_factory.mktemp("data")
    app = create_app(student_settings(f"sqlite:///{data / 'shadergrade.db'}", data), grading=False)
    with TestClient(app):
        yield app


@pytest.fixture(scope="module")
def link(app: FastAPI) -> str:
    answer = browser(app).post("/api/v1/roster", content="Student ID;Full Name\nrosa;Rosa\n",
                               headers={**instructor_header(app), "Content-Type": "text/csv"})
    assert answer.status_code == 200, answer.text
    return str(answer.json()[0]["link"])


def _array(data: str, kind: Any, width: int) -> Any:
    return np.frombuffer(base64.b64decode(data), dtype=kind).reshape(-1, width)


def test_the_data_is_each_check_situation_as_the_grader_renders_it(app: FastAPI, assignment: Assignment) -> None:
    data = browser(app).get("/api/v1/assignments/exercise4/preview").json()
    assert (data["size"], data["tolerance"]) == (assignment.compare.size, assignment.compare.pixel_tolerance)
    assert [q["names"] for q in data["quantities"]] == [[q.id, *q.aliases] for q in assignment.quantities]
    for scene in assignment.scenes:
        mesh, built = data["scenes"][scene.name]["mesh"], scene.build_mesh()
        assert np.array_equal(_array(mesh["attributes"]["pos"]["data"], "<f4", 3), built.vertices[:, :3])
        assert np.array_equal(_array(mesh["attributes"]["normal"]["data"], "<f4", 3), built.vertices[:, 3:])
        assert np.array_equal(_array(mesh["indices"], "<u4", 3), built.indices) and mesh["count"] == built.indices.size
    assert [t["id"] for t in data["tasks"]] == [t.id for t in assignment.tasks]
    for task, shown in zip(assignment.tasks, data["tasks"], strict=True):
        for check, situation in zip(task.checks, shown["checks"], strict=True):
            uniforms = situation["uniforms"]
            for qid, value in check.uniform_map().items():
                assert uniforms[qid] == list(value), (task.id, check.name, qid)
            matrices = scene_matrices(check.scene)
            # Column-major, as GL takes them (the grader writes the transposed row-major matrix).
            assert np.array_equal(np.asarray(uniforms["matVP"], dtype=np.float32).reshape(4, 4).T, matrices["matVP"])
            assert uniforms["camera_pos"] == list(check.scene.camera.position)
            assert situation["scene"] == check.scene.name and situation["reference"].endswith(
                f"/preview/{task.id}/{situation['index']}.png?v={assignment.version}")


def test_an_unknown_assignment_or_check_is_a_404(app: FastAPI, link: str) -> None:
    client = browser(app, link)
    assert client.get("/a/nothing/preview").status_code == 404
    assert client.get("/api/v1/assignments/nothing/preview").status_code == 404
    assert client.get("/api/v1/assignments/exercise4/preview/ambient/99.png").status_code == 404
    assert client.get("/api/v1/assignments/exercise4/preview/nothing/1.png").status_code == 404


def _textarea(page: str, name: str) -> str:
    found = re.search(rf'<textarea [^>]*name="{name}"[^>]*>(.*?)</textarea>', page, re.S)
    assert found is not None, page
    return found.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&#34;", '"').replace("&#39;", "'") \
        .replace("&amp;", "&")


def test_the_page_needs_a_session_starts_from_the_last_submission_and_posts_the_submit_form(
        app: FastAPI, link: str, assignment: Assignment) -> None:
    assert browser(app).get("/a/exercise4/preview").status_code == 401
    client = browser(app, link)
    page = client.get("/a/exercise4/preview").text
    assert _textarea(page, "source") == assignment.starter_fragment_source
    assert _textarea(page, "vertex_source") == assignment.starter_vertex_source
    assert "Filled in from the starter files." in page and 'action="/a/exercise4/submit"' in page
    token = re.search(r'name="csrf" value="([^"]+)"', page)
    assert token is not None
    fragment = (assignment.starter_fragment_source or "").replace("vec3 color = vec3(0.0);",
                                                                   "vec3 color = k_a * ambient_color;")
    sent = client.post("/a/exercise4/submit", data={"csrf": token.group(1), "source": fragment,
                                        "vertex_source": assignment.starter_vertex_source},
                       files={"zip": ("", b"")}, follow_redirects=False)
    assert sent.status_code == 303 and sent.headers["location"].startswith("/a/exercise4/results/"), sent.text
    again = client.get("/a/exercise4/preview").text
    assert _textarea(again, "source") == fragment and "Filled in from your last submission." in again
    assert 'id="several-programs"' not in again


def test_without_the_built_script_the_page_says_so_and_keeps_the_form(
        app: FastAPI, link: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(preview, "BUNDLE", tmp_path / "preview.js")
    page = browser(app, link).get("/a/exercise4/preview").text
    assert 'id="preview-missing"' in page and "npm run build" in page
    assert "/static/preview/preview.js" not in page and 'id="preview-form"' in page


def test_an_instructor_previews_the_starter_files_without_a_submit_button(app: FastAPI, assignment: Assignment) -> None:
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, "preview instructor", "instructor")
    client = browser(app)
    signed = client.post("/instructor/login", data={"token": secret, "next": "/instructor"}, follow_redirects=False)
    assert signed.status_code == 303, signed.text
    page = client.get("/a/exercise4/preview").text
    assert _textarea(page, "source") == assignment.starter_fragment_source
    assert 'id="submit-this"' not in page and 'id="submit-elsewhere"' in page and "Sign out" in page


def test_a_last_submission_of_several_programs_shows_the_first_and_warns_that_submit_sends_one(
        app: FastAPI, assignment: Assignment) -> None:
    answer = browser(app).post("/api/v1/roster", content="Student ID;Full Name\nsam;Sam\n",
                               headers={**instructor_header(app), "Content-Type": "text/csv"})
    client = browser(app, str(answer.json()[0]["link"]))
    example = ROOT / "examples" / "submission"
    files = [("vertex", (p.name, p.read_bytes())) for p in sorted(example.glob("*.vert"))] + \
        [("fragment", (p.name, p.read_bytes())) for p in sorted(example.glob("*.frag"))]
    token = re.search(r'name="csrf" value="([^"]+)"', client.get("/a/exercise4/preview").text)
    assert token is not None and len(files) >= 3
    sent = client.post("/a/exercise4/submit", data={"csrf": token.group(1)}, files=files, follow_redirects=False)
    assert sent.status_code == 303, sent.text
    page = client.get("/a/exercise4/preview").text
    warning = re.search(r'<p class="notice" id="several-programs">(.*?)</p>', page, re.S)
    assert warning is not None and "sends only the two shaders below" in warning.group(1)
    assert all(f"<code>{p.name}</code>" in warning.group(1) for p in example.glob("*.frag"))


def test_an_assignment_with_textures_is_described_without_them_and_the_page_says_so() -> None:
    textured = load_assignment(find_assignment("exercise6"))
    data = preview_data(textured)
    undrawn = undrawn_quantities(textured)
    assert undrawn and all(textured.quantity(q).role == "texture" for q in undrawn)
    for task in data["tasks"]:
        for check in task["checks"]:
            assert not set(undrawn) & set(check["uniforms"]) and check["uniforms"]
    page = render("preview.html", assignment=textured, bundle=True, undrawn=undrawn, data="", vertex="",
                  fragment="", from_last=False, programs=[], csrf="x", submit="/a/exercise6/submit",
                  instructor=False, back="/")
    text = bytes(page.body).decode()
    assert 'id="preview-undrawn"' in text and all(f"<code>{q}</code>" in text for q in undrawn)
