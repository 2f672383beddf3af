"""Exercise 6's textures as the service publishes them: on the assignment's API data (with download URLs),
in the student page's interface table, inside the starter SHADERed project (texture objects bound to the
pass's slots, the images beside the project), a failed check's project, and the texture images served by a
service of exercise 6 alone (SQLite, no grading).  The rest calls the functions directly, with one grading
(a Grader of its own) for the check's project."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from grader.assignment import builtin_assignments_dir, find_assignment, load_assignment
from grader.grade import Grader
from grader.shadered import check_project, starter_project
from server.api.assignments import public
from server.main import create_app
from server.web.student import interface_rows

from ..conftest import ROOT
from .conftest import settings_for

EXERCISE = load_assignment(find_assignment("exercise6"))


def test_the_api_lists_the_textures_and_the_samplers_defaults() -> None:
    doc = public(EXERCISE)
    assert doc.textures["albedo"] == {"file": "albedo.png", "colorspace": "linear", "wrap": "repeat",
                                      "filter": "linear", "mipmaps": True,
                                      "url": "/api/v1/assignments/exercise6/textures/albedo"}
    rows = {u.name: u for u in doc.interface}
    assert rows["diffuse_map"].type == "sampler2D" and rows["diffuse_map"].default == "albedo"
    assert rows["matNormal"].type == "mat3"


def test_the_starter_project_binds_each_sampler_to_its_default_texture_and_ships_the_images() -> None:
    project = starter_project(EXERCISE)
    with zipfile.ZipFile(io.BytesIO(project.content)) as archive:
        names = set(archive.namelist())
        root = ET.fromstring(archive.read("exercise6.sprj"))
        albedo = archive.read("textures/albedo.png")
    assert {"textures/albedo.png", "textures/specular.png", "textures/flat.png"} <= names
    assert albedo == (EXERCISE.root / "textures" / "albedo.png").read_bytes()
    objects = {o.get("path"): o for o in root.iter("object")}
    # The starter declares diffuse_map, specular_map, normal_map in that order: slots 0, 1, 2.
    slots = {path: [int(b.get("slot", "-1")) for b in o.iter("bind")] for path, o in objects.items()}
    assert slots == {"textures/albedo.png": [0], "textures/specular.png": [1], "textures/flat.png": [2]}
    albedo_object = objects["textures/albedo.png"]
    assert albedo_object.get("min_filter") == "Linear_MipmapLinear" and albedo_object.get("wrap_s") == "Repeat"
    assert not [v for v in root.iter("variable") if v.get("name") == "diffuse_map"], "a sampler is no variable"


def test_the_interface_table_shows_samplers_with_their_texture_and_the_normal_matrix() -> None:
    rows = {r["id"]: r for r in interface_rows(EXERCISE)}
    assert rows["diffuse_map"]["type"] == "sampler2D"
    assert rows["diffuse_map"]["default"] == "texture albedo (albedo.png, linear)"
    assert rows["uv_scale"]["default"] == "1, 1" and rows["matNormal"]["default"] == "set by the grader"


def test_a_failed_check_of_a_textured_program_downloads_with_its_textures() -> None:
    case = ROOT / "tests" / "corpus_exercise6" / "mistakes" / "v_flipped"
    files = [(p.name, p.read_bytes()) for p in sorted(case.iterdir()) if p.suffix in (".vert", ".frag")]
    grader = Grader(EXERCISE)
    try:
        document = grader.grade_files(files).to_json()
    finally:
        grader.close()
    task = next(t for t in document["tasks"] if t["id"] == "diffuse_map")
    index = next(i for i, c in enumerate(task["checks"], 1) if not c["passed"] and c["scene"] == "torus")
    project = check_project(files, document, EXERCISE, "diffuse_map", index)
    with zipfile.ZipFile(io.BytesIO(project.content)) as archive:
        root = ET.fromstring(archive.read(f"diffuse_map-{index:02d}.sprj"))
        names = set(archive.namelist())
    # The torus check binds the "tiles" colour map; the normal map is the flat one (the defaults').
    paths = {o.get("path") for o in root.iter("object")}
    assert {"textures/tiles.png", "textures/specular.png", "textures/flat.png"} == paths <= names
    assert Path(project.filename).suffix == ".zip"


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    folder = tmp_path_factory.mktemp("assignments")
    (folder / "exercise6").symlink_to(builtin_assignments_dir() / "exercise6", target_is_directory=True)
    data = tmp_path_factory.mktemp("data")
    settings = settings_for(f"sqlite:///{data / 'db.sqlite'}", data).model_copy(
        update=dict(assignments_dir=folder.resolve()))
    with TestClient(create_app(settings, grading=False)) as client:
        yield client


def test_the_service_serves_exercise6_and_its_texture_images(service: TestClient) -> None:
    detail = service.get("/api/v1/assignments/exercise6").json()
    url = detail["textures"]["bumps"]["url"]
    image = service.get(url)
    assert image.status_code == 200 and image.headers["content-type"] == "image/png"
    assert image.content == (EXERCISE.root / "textures" / "bumps.png").read_bytes()
    assert service.get("/api/v1/assignments/exercise6/textures/nope").status_code == 404
