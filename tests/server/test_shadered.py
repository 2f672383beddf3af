"""Feedback images in the artifact store, and a failed check downloaded as a SHADERed project."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
import zipfile
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient
from PIL import Image

from grader import glsl
from grader.assignment import Assignment
from grader.results import CheckResult, GradeResult, TaskResult
from grader.shadered import NotReproducible, check_project

from ..conftest import ROOT
from .conftest import wait_graded

EXAMPLE = ROOT / "examples" / "submission"


@pytest.fixture(scope="module")
def phong_only(service: TestClient, token: dict[str, str]) -> Any:
    """A graded submission without the Blinn-Phong program: its blinn_phong checks fail."""
    upload = [("files", (n, (EXAMPLE / n).read_bytes(), "text/plain")) for n in ("phong.frag", "phong.vert")]
    accepted = service.post("/api/v1/submissions", files=upload, data={"student": "sh1"}, headers=token)
    assert accepted.status_code == 202, accepted.text
    return wait_graded(service, token, accepted.json()["id"])


@pytest.mark.timeout(180)
def test_feedback_images_are_listed_and_served(service: TestClient, token: dict[str, str], phong_only: Any) -> None:
    images = phong_only["images"]
    tasks = {t["id"]: t for t in phong_only["result"]["tasks"]}
    assert set(images) == set(tasks)
    for task, rows in images.items():
        assert [r["check"] for r in rows] == [c["name"] for c in tasks[task]["checks"]]
    first = images["diffuse"][0]
    assert first["diff"] == f"/api/v1/submissions/{phong_only['id']}/images/diffuse/01-diff.png"
    response = service.get(first["student"], headers=token)
    assert response.status_code == 200 and response.headers["content-type"] == "image/png"
    picture = np.asarray(Image.open(io.BytesIO(response.content)))
    assert picture.shape[2] == 3 and picture.max() > 0  # the lit object, not an empty frame
    base = f"/api/v1/submissions/{phong_only['id']}/images"
    for bad in ("diffuse/01-secret", "diffuse/99-diff", "..%2F..%2Fx/01-diff", "nope/01-diff"):
        assert service.get(f"{base}/{bad}.png", headers=token).status_code == 404, bad
    assert service.get(first["student"]).status_code == 401
    assert service.get("/api/v1/submissions/nope/images/diffuse/01-diff.png", headers=token).status_code == 404


@pytest.mark.timeout(180)
def test_a_failed_check_downloads_as_a_shadered_project(service: TestClient, token: dict[str, str],
                                                       phong_only: Any) -> None:
    task = next(t for t in phong_only["result"]["tasks"] if t["id"] == "blinn_phong")
    index, check = next((i, c) for i, c in enumerate(task["checks"], 1) if not c["passed"])
    response = service.get(f"/api/v1/submissions/{phong_only['id']}/checks/blinn_phong/{index}.zip", headers=token)
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "application/zip"
    archive = zipfile.ZipFile(io.BytesIO(response.content))
    assert archive.testzip() is None
    sprj_name = f"blinn_phong-{index:02d}.sprj"
    assert sprj_name in archive.namelist()
    project = ET.fromstring(archive.read(sprj_name))
    shaders = {s.get("type"): s.get("path") for s in project.iter("shader")}
    assert shaders == {"vs": "shaders/phong.vert", "ps": "shaders/phong.frag"}
    for path in shaders.values():
        assert path is not None and archive.read(path) == (EXAMPLE / path.split("/")[-1]).read_bytes()
    variables = {v.get("name"): v for v in project.iter("variable")}
    bindings = next(p for p in phong_only["result"]["programs"] if p["name"] == task["program"])["bindings"]
    for name, quantity in bindings.items():
        value = check["uniforms"].get(quantity)
        if value is None:
            continue
        rows = [[float(x.text or "") for x in row.iter("value")] for row in variables[name].iter("row")]
        expected = value if isinstance(value, list) else [value]
        assert rows == [pytest.approx(expected)], name
    camera = [float(x.text or "") for x in variables["camera_pos"].iter("value")]
    assert camera == pytest.approx(check["camera"]["position"])
    matrix = [row for row in variables["matVP"].iter("row")]
    assert variables["matVP"].get("type") == "float4x4" and len(matrix) == 4
    assert variables["ambient_color"].get("type") == "float3"


@pytest.mark.timeout(60)
def test_a_check_that_does_not_exist_answers_404(service: TestClient, token: dict[str, str], phong_only: Any) -> None:
    base = f"/api/v1/submissions/{phong_only['id']}/checks"
    assert service.get(f"{base}/blinn_phong/0.zip", headers=token).status_code == 404
    assert service.get(f"{base}/blinn_phong/99.zip", headers=token).status_code == 404
    assert service.get(f"{base}/nope/1.zip", headers=token).status_code == 404
    assert service.get(f"{base}/blinn_phong/x.zip", headers=token).status_code == 422


# The check's project built from stored files without the service (as the download route does).

# 56 KiB of what froze the old uniform regex (cubic on `uniform uniform ...` without a `;`), dead code.
DEAD_CODE = "#if 0\n" + "uniform " * 7000 + "\n#endif\n"


def with_dead_code(name: str) -> bytes:
    """The example shader with the dead block right after its #version line."""
    version, rest = (EXAMPLE / name).read_text(encoding="utf-8").split("\n", 1)
    return f"{version}\n{DEAD_CODE}{rest}".encode()


@pytest.mark.timeout(180)
def test_downloading_a_check_of_a_shader_full_of_dead_uniform_keywords_scans_linearly(
        service: TestClient, token: dict[str, str]) -> None:
    fragment, vertex = with_dead_code("phong.frag"), (EXAMPLE / "phong.vert").read_bytes()
    upload = [("files", ("phong.frag", fragment, "text/plain")), ("files", ("phong.vert", vertex, "text/plain"))]
    accepted = service.post("/api/v1/submissions", files=upload, data={"student": "sh2"}, headers=token)
    assert accepted.status_code == 202, accepted.text
    graded = wait_graded(service, token, accepted.json()["id"])
    assert graded["status"] == "graded", graded
    task = next(t for t in graded["result"]["tasks"] if t["id"] == "blinn_phong")
    index = next(i for i, c in enumerate(task["checks"], 1) if not c["passed"])
    glsl.clear_caches()
    before = glsl.METER.steps
    response = service.get(f"/api/v1/submissions/{graded['id']}/checks/blinn_phong/{index}.zip", headers=token)
    steps = glsl.METER.steps - before  # the web process's own scanning of the student's text
    assert response.status_code == 200, response.text
    assert zipfile.ZipFile(io.BytesIO(response.content)).read("shaders/phong.frag") == fragment
    assert 0 < steps <= 12 * (len(fragment) + len(vertex))


def _document(assignment: Assignment, program: dict[str, Any]) -> dict[str, Any]:
    task = next(t for t in assignment.tasks if t.id == "diffuse")
    check = task.checks[0]
    uniforms = {qid: list(values) for qid, values in assignment.defaults}
    failed = CheckResult(name=check.name, scene=check.scene.name, passed=False, match=0.5, uniforms=uniforms,
                         camera={"position": [0.0, 0.0, 4.0]})
    graded = TaskResult(id="diffuse", title=task.title, passed=False, score=0.0, points=0.0,
                        max_points=task.points, bonus=False, program=program["name"], checks=(failed,))
    return GradeResult(status="graded", score=0.0, max_score=assignment.max_score, bonus_score=0.0, tasks=(graded,),
                       messages=(), renderer="test", assignment_id=assignment.id,
                       assignment_version=assignment.version, programs=(program,)).to_json()


def _zip(files: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, content in files.items():
            archive.writestr(name, content)
    return buffer.getvalue()


def test_the_check_project_reads_the_recorded_files_with_linear_work(assignment: Assignment) -> None:
    fragment = with_dead_code("phong.frag")
    vertex = (EXAMPLE / "phong.vert").read_bytes()
    files = [("mine.zip", _zip({"shaders/lit.frag": fragment, "shaders/lit.vert": vertex, "notes.txt": b"x"}))]
    program = {"name": "lit", "vertex": "shaders/lit.vert", "fragment": "shaders/lit.frag",
               "starter_vertex": False, "bindings": {"light_dir": "light_dir", "matVP": "matVP"}}
    glsl.clear_caches()
    before = glsl.METER.steps
    project = check_project(files, _document(assignment, program), assignment, "diffuse", 1)
    steps = glsl.METER.steps - before
    assert steps <= 12 * (len(fragment) + len(vertex))  # the linear tokenizer, a few walks over the tokens
    archive = zipfile.ZipFile(io.BytesIO(project.content))
    assert archive.read("shaders/lit.frag") == fragment and archive.read("shaders/lit.vert") == vertex
    variables = {v.get("name"): v.get("type") for v in ET.fromstring(archive.read("diffuse-01.sprj")).iter("variable")}
    assert variables == {"light_dir": "float3", "matVP": "float4x4"}


def test_a_program_on_the_starter_vertex_shader_gets_the_starter(assignment: Assignment) -> None:
    program = {"name": "phong.frag", "vertex": assignment.starter_vertex_name, "fragment": "phong.frag",
               "starter_vertex": True, "bindings": {}}
    files = [("phong.frag", (EXAMPLE / "phong.frag").read_bytes())]
    project = check_project(files, _document(assignment, program), assignment, "diffuse", 1)
    archive = zipfile.ZipFile(io.BytesIO(project.content))
    vertex = f"shaders/{assignment.starter_vertex_name.split('/')[-1]}"
    assert archive.read(vertex).decode() == assignment.starter_vertex_source


def test_a_recorded_file_missing_from_the_stored_files_is_not_reproducible(assignment: Assignment) -> None:
    program = {"name": "lit", "vertex": "lit.vert", "fragment": "lit.frag", "starter_vertex": False,
               "bindings": {}}
    with pytest.raises(NotReproducible, match="not in the stored files"):
        check_project([("lit.frag", b"void main() {}")], _document(assignment, program), assignment, "diffuse", 1)
