"""The third built-in exercise (reference_shaders/exercise6: textures and normal mapping), authored as data.

- Its corpus (``tests/corpus_exercise6/``, a corpus.toml) is graded by ``test_corpus.py`` and
  ``test_hints.py``, its ``mutants.toml`` by ``test_mutants.py``, its catalogue and checks by
  ``test_validate.py``'s validation of every built-in assignment, like every assignment's; here, that every
  catalogued mistake has a corpus case.
- Vertex inputs as data: a shader that reads an input the interface does not supply is told so on its line.
- The command line: ``batch`` grades a class, ``gradescope package`` ships the textures and the mesh file.

Everything is graded for real with the session's grader of exercise 6; no assertion depends on time.
"""

from __future__ import annotations

import csv
import io
import shutil
import tomllib
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from grader.assignment import Variation, load_assignment
from grader.errors import AssignmentError
from grader.grade import Grader
from grader.texture import Texture

from ..conftest import ROOT, Graders
from .conftest import run_cli

FOLDER = ROOT / "reference_shaders" / "exercise6"
CORPUS = ROOT / "tests" / "corpus_exercise6"
EXERCISE = load_assignment(FOLDER)
TASK_IDS = tuple(t.id for t in EXERCISE.tasks)
BASE_TASKS = tuple(t.id for t in EXERCISE.tasks if not t.bonus)
CASES = [pytest.param(d, id=f"{d.parent.name}/{d.name}")
         for kind in ("correct", "mistakes") for d in sorted((CORPUS / kind).iterdir()) if d.is_dir()]


def _expect(case: Path) -> dict[str, Any]:
    return tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def exercise6(graders: Graders) -> Grader:
    return graders("exercise6")


def test_the_exercise_is_data_with_textures_a_mesh_file_and_a_scene_of_two_objects() -> None:
    assert TASK_IDS == ("diffuse_map", "specular_map", "normal_map", "uv_transform")
    assert not list(FOLDER.rglob("*.py"))
    assert {t.id for t in EXERCISE.textures} >= {"albedo", "specular", "bumps", "flat"}
    assert all(t.path.stat().st_size < 8192 for t in EXERCISE.textures), "the committed PNGs stay small"
    scenes = {s.name: s for s in EXERCISE.scenes}
    assert scenes["crate"].mesh_type == "obj" and len(scenes["crate_on_ground"].objects) == 2
    assert {v.id: v.attribute for v in EXERCISE.vertex_inputs}["tangent"] == "tangent"
    handout = (FOLDER / "handout.md").read_text(encoding="utf-8")
    for quantity in EXERCISE.quantities:
        if quantity.role != "matrix":
            assert f"`{quantity.id}`" in handout, f"the handout does not name {quantity.id}"


def test_every_catalogued_mistake_has_a_corpus_case() -> None:
    hinted = {_expect(d.values[0]).get("hint") for d in CASES}  # type: ignore[arg-type]
    assert {m.id for m in EXERCISE.mistakes} <= hinted


def test_an_input_the_interface_does_not_supply_is_named_on_its_line(exercise6: Grader, tmp_path: Path) -> None:
    case = CORPUS / "correct" / "handout_canonical"
    vertex = (case / "textured.vert").read_text(encoding="utf-8").replace(
        "out vec3 v_position;", "layout(location = 6) in vec3 bitangent;\nout vec3 v_position;").replace(
        "vec3 B = cross(N, T) * tangent.w;", "vec3 B = bitangent;")
    (tmp_path / "textured.vert").write_text(vertex, encoding="utf-8")
    shutil.copy(case / "textured.frag", tmp_path / "textured.frag")
    doc = exercise6.grade_paths([tmp_path / "textured.vert", tmp_path / "textured.frag"]).to_json()
    line = vertex.split("\n").index("layout(location = 6) in vec3 bitangent;") + 1
    found = [m for m in doc["messages"] if m["severity"] == "error" and "`bitangent`" in m["text"]]
    assert found and found[0]["file"].endswith("textured.vert") and found[0]["line"] == line, doc["messages"]
    assert "tangent (location 3)" in found[0]["text"]
    assert not next(t for t in doc["tasks"] if t["id"] == "normal_map")["passed"]


@pytest.mark.parametrize(("old", "new", "key"), [
    ('file = "textures/bumps.png"', 'file = "textures/none.png"', "textures.bumps.file"),
    ('file = "textures/bumps.png"', 'file = "handout.md"', "textures.bumps.file"),  # not an image
    ('colorspace = "linear"\nwrap', 'colorspace = "rgb"\nwrap', "textures.albedo.colorspace"),
    ('wrap = "repeat"', 'wrap = "mirror"', "textures.albedo.wrap"),
    ('normal_map = "flat"', 'normal_map = "nope"', "defaults.normal_map"),
    ('normal_map = "flat"', "normal_map = [0.5, 0.5, 1.0]", "defaults.normal_map"),
    ('diffuse_map = { type = "sampler2D", role = "texture"', 'diffuse_map = { type = "sampler2D", role = "color"',
     "interface.uniforms.diffuse_map.role"),
    ("[interface.inputs.tangent]\nlocation = 3", "[interface.inputs.tangent]\nlocation = 2",
     "interface.inputs.uv"),
    ("[interface.inputs.tangent]", "[interface.inputs.bitangent]", "interface.inputs.bitangent.attribute"),
    ('matrix = "matNormal"', 'matrix = "matMV"', "interface.uniforms.matNormal.type"),
    ('scene = "crate"\nuniforms = { light_dir = [0.6, 0.8, 0.3] }',
     'scene = "crate"\nuniforms = { light_dir = [0.6, 0.8, 0.3], diffuse_map = "missing" }',
     "tasks[0].checks[3].uniforms.diffuse_map"),
])
def test_an_invalid_manifest_names_file_and_key(tmp_path: Path, old: str, new: str, key: str) -> None:
    copy = tmp_path / "exercise6"
    shutil.copytree(FOLDER, copy)
    text = (copy / "assignment.toml").read_text(encoding="utf-8")
    assert old in text
    (copy / "assignment.toml").write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(AssignmentError) as info:
        load_assignment(copy)
    assert info.value.key == key and info.value.path.endswith("assignment.toml")


def test_a_scene_without_uvs_is_refused_for_an_interface_that_supplies_them(tmp_path: Path) -> None:
    copy = tmp_path / "exercise6"
    shutil.copytree(FOLDER, copy)
    (copy / "scenes" / "sphere.toml").write_text(
        '[mesh]\ntype = "icosphere"\n[camera]\nposition = [0.0, 0.0, 4.0]\n', encoding="utf-8")
    with pytest.raises(AssignmentError, match="scene 'sphere'.*has no 'uv'"):
        load_assignment(copy)


def test_an_srgb_texture_is_decoded_when_sampled_and_a_linear_one_is_not(exercise6: Grader, tmp_path: Path) -> None:
    levels = np.array([[0, 64, 128, 255]], dtype=np.uint8).repeat(4, axis=0)
    Image.fromarray(np.stack([levels] * 3, axis=-1), "RGB").save(tmp_path / "ramp.png")
    renderer = exercise6.renderer
    program = renderer.program(
        "#version 330 core\nin vec2 p; out vec2 t; void main() { t = p * 0.5 + 0.5; gl_Position = vec4(p, 0, 1); }",
        "#version 330 core\nin vec2 t; uniform sampler2D s; out vec4 c; void main() { c = texture(s, t); }")
    quad = renderer.ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
    vao = renderer.ctx.vertex_array(program, [(quad, "2f", "p")])
    scene = EXERCISE.scenes[0]
    sampled = {}
    for srgb in (True, False):
        texture = Texture(f"ramp-{srgb}", tmp_path / "ramp.png", srgb, "clamp", "nearest", False)
        renderer.bind_texture(0, texture)
        renderer.begin(scene)
        vao.render()
        sampled[srgb] = renderer.read().color[48, [12, 36, 60, 84], 0]  # the centres of the four texel columns
    vao.release()
    quad.release()
    program.release()
    c = levels[0] / 255.0
    decoded = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(sampled[False], c, atol=1e-6)
    np.testing.assert_allclose(sampled[True], decoded, atol=2e-3)  # the driver's sRGB table: 8-bit input


def test_a_texture_varied_as_an_independent_quantity_leaves_the_diffuse_term_alone(exercise6: Grader) -> None:
    task = EXERCISE.tasks[0]
    check = task.checks[0]
    (specular,) = check.independent
    assert specular == Variation("specular_map", "white")
    changed, largest = exercise6.variation_effect("reference", task, check, specular)
    assert changed == 0.0 and largest < 1e-6
    bumps = Variation("normal_map", "bumps")  # the diffuse term does depend on the normal map
    changed, largest = exercise6.variation_effect("reference", task, check, bumps)
    assert changed > 0.1 and largest > 0.05


def test_a_sampler_the_grader_does_not_set_reads_black_not_an_earlier_draws_texture(exercise6: Grader) -> None:
    renderer = exercise6.renderer
    program = renderer.program(
        "#version 330 core\nin vec2 p; void main() { gl_Position = vec4(p, 0, 1); }",
        "#version 330 core\nuniform sampler2D unset; out vec4 c; void main() { c = texture(unset, vec2(0.5)); }")
    quad = renderer.ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
    vao = renderer.ctx.vertex_array(program, [(quad, "2f", "p")])
    seen = []
    for requests in ([(0, EXERCISE.texture("white"), (0.0, 0.0, 0.0, 1.0))], []):
        renderer.bind_textures(requests)  # the second draw binds nothing: unit 0 must not keep white
        renderer.begin(EXERCISE.scenes[0])
        vao.render()
        seen.append(float(renderer.read().color[10, 10, 0]))
    vao.release()
    quad.release()
    program.release()
    assert seen == [1.0, 0.0]
    # And as the grader draws: a program whose sampler has no quantity's name is warned and reads black.
    case = CORPUS / "correct" / "handout_canonical"
    files = [(p.name, p.read_bytes().replace(b"diffuse_map", b"colour_texture"))
             for p in sorted(case.iterdir()) if p.suffix in (".vert", ".frag")]
    doc = exercise6.grade_files(files).to_json()
    assert not doc["tasks"][0]["passed"]
    assert any("`colour_texture` is not part of this exercise's interface" in m["text"] for m in doc["messages"])


def test_an_input_used_but_not_declared_is_told_how_to_declare_it(exercise6: Grader, tmp_path: Path) -> None:
    case = CORPUS / "correct" / "handout_canonical"
    vertex = (case / "textured.vert").read_text(encoding="utf-8").replace("layout(location = 3) in vec4 tangent;\n", "")
    (tmp_path / "textured.vert").write_text(vertex, encoding="utf-8")
    shutil.copy(case / "textured.frag", tmp_path / "textured.frag")
    doc = exercise6.grade_paths([tmp_path / "textured.vert", tmp_path / "textured.frag"]).to_json()
    assert doc["status"] == "compile_error"
    line = next(n for n, text in enumerate(vertex.split("\n"), 1) if "tangent.xyz" in text)
    found = [m for m in doc["messages"] if m.get("line") == line and m["file"].endswith("textured.vert")]
    assert found and "declare `layout(location = 3) in vec4 tangent;`" in found[0]["text"], doc["messages"]


CLASS = {
    "ann": ("correct/handout_canonical", "graded", set(TASK_IDS)),
    "cy": ("mistakes/syntax_error", "compile_error", set()),
}


def test_batch_grades_a_class_and_gradescope_packages_the_textures(tmp_path: Path) -> None:
    for student, (case, _, _) in CLASS.items():
        shutil.copytree(CORPUS / case, tmp_path / "class" / student, ignore=shutil.ignore_patterns("expect.toml"))
    out = tmp_path / "grades"
    proc = run_cli("batch", tmp_path / "class", "--assignment", "reference_shaders/exercise6", "--out", out,
                   "--jobs", "1", "--no-report")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = {r["student"]: r for r in csv.DictReader(io.StringIO((out / "grades.csv").read_text(encoding="utf-8")))}
    for student, (_, status, scoring) in CLASS.items():
        assert rows[student]["status"] == status, rows[student]
        if status == "graded":
            assert {t for t in TASK_IDS if float(rows[student][t]) > 0} == scoring, rows[student]
    proc = run_cli("gradescope", "package", "--assignment", "reference_shaders/exercise6", "--out",
                   tmp_path / "autograder.zip")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with zipfile.ZipFile(tmp_path / "autograder.zip") as archive:
        names = set(archive.namelist())
    assert {"reference_shaders/exercise6/textures/bumps.png", "reference_shaders/exercise6/scenes/crate.obj",
            "reference_shaders/exercise6/reference.vert"} <= names
