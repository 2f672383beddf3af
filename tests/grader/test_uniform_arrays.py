"""Uniform arrays, arrays of structs and a count uniform, bound from the manifest.

A small assignment made here (two to four directional lights in ``light_dirs``/``light_colors`` with a
``light_count``) whose reference reads ``uniform Light lights[4]`` and ``uniform int light_count``: a
student's plain arrays earn the task, a loop that ignores the count does not, and an array of the wrong
type is named on its line.  One module-scoped Grader; real renders.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentError
from grader.grade import Grader

from ..conftest import ROOT

MANIFEST = f'''
id = "lights"
title = "Several lights"
version = "1"
scenes = "{ROOT / "scenes"}"
starter_vertex = "starter.vert"
[compare]
size = 48
pixel_tolerance = 0.02
min_match = 0.995
max_cluster = 4
edge_radius = 1
[interface.inputs.pos]
location = 0
[interface.inputs.normal]
location = 1
[interface.uniforms]
matVP = {{ type = "mat4", role = "matrix" }}
matGeo = {{ type = "mat4", role = "matrix" }}
matView = {{ type = "mat4", role = "matrix" }}
matProj = {{ type = "mat4", role = "matrix" }}
matMVP = {{ type = "mat4", role = "matrix" }}
k_d = {{ type = "vec3", role = "color", description = "diffuse reflectivity" }}
light_dirs = {{ type = "vec3", role = "direction", length = 4, aliases = ["lights.direction", "lightDirs"] }}
light_colors = {{ type = "vec3", role = "color", length = 4, aliases = ["lights.color", "lightColors"] }}
light_count = {{ type = "int", role = "count", counts = ["light_dirs", "light_colors"], aliases = ["numLights"] }}
[defaults]
k_d = [0.7, 0.6, 0.5]
light_dirs = [[1.0, 1.0, 1.0], [-1.0, 0.5, 0.5], [0.0, -1.0, 0.3], [0.0, 0.2, 1.0]]
light_colors = [[0.4, 0.3, 0.2], [0.1, 0.2, 0.4], [0.3, 0.3, 0.3], [0.2, 0.1, 0.1]]
light_count = 2
[programs.reference]
vertex = "starter.vert"
fragment = "reference.frag"
[[tasks]]
id = "lights"
title = "Several lights"
points = 1
difference = ["light_colors"]
depends_on = ["light_colors", "light_dirs", "light_count", "k_d"]
references = ["reference"]
[[tasks.checks]]
name = "two lights"
scene = "sphere"
[[tasks.checks]]
name = "three lights"
scene = "sphere"
uniforms = {{ light_count = 3 }}
'''

REFERENCE = """#version 330 core
in vec3 v_normal;
struct Light { vec3 direction; vec3 color; };
uniform Light lights[4];
uniform int light_count;
uniform vec3 k_d;
out vec4 frag_color;
void main() {
    vec3 N = normalize(v_normal);
    vec3 c = vec3(0.0);
    for (int i = 0; i < light_count; i++)
        c += k_d * lights[i].color * max(dot(N, normalize(lights[i].direction)), 0.0);
    frag_color = vec4(c, 1.0);
}
"""

PLAIN = """#version 330 core
in vec3 v_normal;
uniform vec3 lightDirs[4];
uniform vec3 lightColors[4];
uniform int numLights;
uniform vec3 k_d;
out vec4 frag_color;
void main() {
    vec3 N = normalize(v_normal);
    vec3 c = vec3(0.0);
    for (int i = 0; i < LIMIT; i++)
        c += k_d * lightColors[i] * max(dot(N, normalize(lightDirs[i])), 0.0);
    frag_color = vec4(c, 1.0);
}
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    made = tmp_path_factory.mktemp("lights")
    (made / "assignment.toml").write_text(MANIFEST, encoding="utf-8")
    (made / "reference.frag").write_text(REFERENCE, encoding="utf-8")
    (made / "starter.vert").write_bytes((ROOT / "reference_shaders" / "exercise4" / "starter.vert").read_bytes())
    return made


@pytest.fixture(scope="module")
def lights(folder: Path) -> Assignment:
    return load_assignment(folder)


@pytest.fixture(scope="module")
def grader(lights: Assignment) -> Iterator[Grader]:
    made = Grader(lights)
    yield made
    made.close()


def _grade(grader: Grader, fragment: str) -> dict[str, object]:
    return grader.grade_files([("lights.frag", fragment.encode())]).to_json()


def test_an_array_quantity_holds_its_elements_one_after_the_other(lights: Assignment) -> None:
    q = lights.quantity("light_dirs")
    assert q.length == 4 and q.size == 3
    defaults = dict(lights.defaults)
    assert len(defaults["light_dirs"]) == 12 and defaults["light_count"] == (2.0,)
    assert abs(sum(c * c for c in defaults["light_dirs"][:3]) - 1.0) < 1e-5  # each direction normalised


def test_plain_arrays_and_a_count_earn_what_the_reference_array_of_structs_does(grader: Grader) -> None:
    doc = _grade(grader, PLAIN.replace("LIMIT", "numLights"))
    task = doc["tasks"][0]  # type: ignore[index]
    assert doc["status"] == "graded" and task["passed"], task


def test_a_loop_that_ignores_the_count_fails(grader: Grader) -> None:
    doc = _grade(grader, PLAIN.replace("LIMIT", "4"))
    assert not doc["tasks"][0]["passed"]  # type: ignore[index]


def test_an_array_of_the_wrong_type_is_named_on_its_line(grader: Grader) -> None:
    doc = _grade(grader, PLAIN.replace("LIMIT", "numLights").replace("uniform vec3 lightColors[4];",
                                                                     "uniform float lightColors[4];"))
    found = [m for m in doc["messages"] if "`lightColors`" in m["text"]]  # type: ignore[attr-defined]
    assert found and found[0]["severity"] == "error" and found[0]["line"] == 4, doc["messages"]
    assert "an array of 4 vec3" in found[0]["text"]


@pytest.mark.parametrize(("old", "new", "key"), [
    ("light_count = 2", "light_count = 5", "defaults.light_count"),
    ('[[1.0, 1.0, 1.0], [-1.0, 0.5, 0.5], [0.0, -1.0, 0.3], [0.0, 0.2, 1.0]]', "[[1.0, 1.0, 1.0]]",
     "defaults.light_dirs"),
    ('counts = ["light_dirs", "light_colors"]', 'counts = ["k_d"]', "interface.uniforms.light_count.counts"),
])
def test_an_invalid_array_manifest_names_the_key(folder: Path, tmp_path: Path, old: str, new: str, key: str) -> None:
    for f in folder.iterdir():
        (tmp_path / f.name).write_bytes(f.read_bytes())
    text = (tmp_path / "assignment.toml").read_text(encoding="utf-8")
    assert old in text
    (tmp_path / "assignment.toml").write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(AssignmentError) as info:
        load_assignment(tmp_path)
    assert info.value.key == key
