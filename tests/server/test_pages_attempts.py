"""A submission that cannot be graded (not a shader, a compile error) uses no attempt, and the pages say so;
an error after Submit keeps what the student typed.  Against the real app (grading on) on both databases."""

from __future__ import annotations

import datetime as dt
import html
import io
import re
import zipfile
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.main import create_app

from ..conftest import ROOT
from .conftest import wait_graded
from .test_students import browser, instructor_header, student_settings

pytestmark = pytest.mark.timeout(300)

EXAMPLE = ROOT / "examples" / "submission"
SETTINGS = "/api/v1/assignments/exercise4/settings"
PNG = b"\x89PNG\r\n\x1a\n" + b"\0" * 64  # an image handed in by mistake


@pytest.fixture(scope="module")
def app(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    app = create_app(student_settings(database_url, tmp_path_factory.mktemp("data")))
    with TestClient(app):
        yield app


def _student(app: FastAPI, instructor: dict[str, str], student: str) -> TestClient:
    answer = browser(app).post("/api/v1/roster", content=f"id\n{student}\n",
                               headers={**instructor, "Content-Type": "text/csv"})
    assert answer.status_code == 200, answer.text
    return browser(app, answer.json()[0]["link"])


def _csrf(client: TestClient) -> str:
    found = re.search(r'name="csrf" value="([0-9a-f]{64})"', client.get("/").text)
    assert found is not None
    return found.group(1)


def _submitted(answer: Any) -> str:
    location = answer.headers["location"]
    assert answer.status_code == 303 and location.startswith("/a/exercise4/results/"), answer.text
    return str(location.rsplit("/", 1)[-1])


def test_ungradable_submissions_use_no_attempt_and_the_result_says_so(app: FastAPI) -> None:
    instructor = instructor_header(app)
    assert browser(app).put(SETTINGS, json={"attempt_limit": 1}, headers=instructor).status_code == 200
    try:
        client = _student(app, instructor, "erin")
        csrf = _csrf(client)
        broken = (EXAMPLE / "phong.frag").read_text().replace("out vec4 outColor;", "out vec4 outColor\nfloat x = ;")
        compile_error = _submitted(client.post("/submit", data={"csrf": csrf, "source": broken},
                                               follow_redirects=False))
        body = wait_graded(browser(app), instructor, compile_error)
        assert body["status"] == "compile_error"
        assert (body["attempts_used"], body["attempts_remaining"]) == (0, 1)
        page = client.get(f"/results/{compile_error}").text
        assert "did not count against your 1 attempt." in page

        png = _submitted(client.post("/submit", data={"csrf": csrf}, files={"fragment": ("render.png", PNG)},
                                     follow_redirects=False))
        assert wait_graded(browser(app), instructor, png)["status"] == "invalid_submission"
        assert "did not count against your 1 attempt." in client.get(f"/results/{png}").text
        home = client.get("/").text
        assert "1 attempts remaining" in home and home.count("(used no attempt)") == 2

        good = _submitted(client.post("/submit", data={"csrf": csrf, "source": (EXAMPLE / "phong.frag").read_text()},
                                      follow_redirects=False))
        body = wait_graded(browser(app), instructor, good)
        assert body["status"] == "graded" and (body["attempts_used"], body["attempts_remaining"]) == (1, 0)
        assert 'id="attempt-note"' not in client.get(f"/results/{good}").text
        due = dt.datetime.fromisoformat(body["created_at"].replace("Z", "+00:00")) - dt.timedelta(hours=1)
        rules = {"due_at": due.isoformat(), "late_policy": "penalty", "penalty_per_day": 0.1, "attempt_limit": 1}
        assert browser(app).put(SETTINGS, json=rules, headers=instructor).status_code == 200
        late = browser(app).get(f"/api/v1/submissions/{good}", headers=instructor).json()
        score = late["result"]["score"] - late["result"]["bonus_score"]
        expected = f"Score: {score:g} / {late['result']['max_score']:g}"
        if late["result"]["bonus_score"]:
            expected += f" + {late['result']['bonus_score']:g} bonus = {late['result']['score']:g}"
        expected += f"; after the late penalty {late['late']['score_after']:g}</p>"
        assert late["late"]["penalty"] > 0 and expected in client.get(f"/results/{good}").text
        assert browser(app).put(SETTINGS, json={**rules, "due_at": None, "late_policy": "none"},
                                headers=instructor).status_code == 200

        typed = "// my work, <kept>\n" + (EXAMPLE / "phong.frag").read_text()
        refused = client.post("/submit", data={"csrf": csrf, "source": typed, "vertex_source": "// vertex <v>"},
                              files={"fragment": ("blinn.frag", (EXAMPLE / "blinn.frag").read_bytes())})
        assert refused.status_code == 409
        error = re.search(r'<div class="error" id="form-error"([^>]*)>(.*?)</div>', refused.text, re.S)
        assert error is not None and "hidden" not in error.group(1), refused.text
        assert "attempt limit of 1" in error.group(2)
        assert "Choose your files again" in error.group(2) and "<code>blinn.frag</code>" in error.group(2)
        assert refused.text.index('id="form-error"') < refused.text.index('id="submit-heading"')  # at the top
        kept = re.search(r'<textarea id="source"[^>]*>(.*?)</textarea>', refused.text, re.S)
        assert kept is not None and html.unescape(kept.group(1)) == typed
        assert "// vertex &lt;v&gt;</textarea>" in refused.text
    finally:
        browser(app).put(SETTINGS, json={"attempt_limit": None}, headers=instructor)


def test_an_empty_form_is_refused_with_the_error_at_the_top(app: FastAPI) -> None:
    client = _student(app, instructor_header(app), "fern")
    answer = client.post("/submit", data={"csrf": _csrf(client), "source": "   "},
                         files={"zip": ("", b"")})
    assert answer.status_code == 422
    assert "Choose your shader files" in answer.text
    assert 'id="form-error" role="alert" tabindex="-1" autofocus>' in answer.text
    assert answer.text.index('id="form-error"') < answer.text.index("<h2")


def test_the_shaders_of_a_zip_are_shown_with_the_error_line_marked(app: FastAPI) -> None:
    client = _student(app, instructor_header(app), "gus")
    broken = (EXAMPLE / "phong.frag").read_text().replace("out vec4 outColor;", "out vec4 outColor\nfloat x = ;")
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w") as out:
        out.writestr("Lighting/shaders/lit.vert", (EXAMPLE / "phong.vert").read_text())
        out.writestr("Lighting/shaders/lit.frag", broken)
    answer = client.post("/submit", data={"csrf": _csrf(client)}, files={"zip": ("Lighting.zip", archive.getvalue())},
                         follow_redirects=False)
    submission = _submitted(answer)
    body = wait_graded(browser(app), instructor_header(app), submission)
    error = next(m for m in body["result"]["messages"] if m["severity"] == "error" and m.get("line"))
    page = client.get(f"/results/{submission}").text
    shown = re.findall(r'<pre class="source" tabindex="0" aria-label="([^"]+)">', page)
    assert any(name.endswith("lit.frag") for name in shown) and any(name.endswith("lit.vert") for name in shown)
    assert f'<span class="line error-line" data-line="{error["line"]}">' in page
