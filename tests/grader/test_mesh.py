"""Meshes, their vertex attributes and scenes of several objects (no GL).

The built-in generators' analytic UVs and tangents are checked against the tangents computed from the
UV derivatives of their own triangles (the OBJ path), the OBJ loader against the crate whose faces are
known, and the scene loader's two forms and its errors.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from grader.errors import AssignmentError
from grader.mesh import ATTRIBUTES, computed_tangents, load_mesh_file, plane, torus, uv_sphere
from grader.scene import load_scene

from ..conftest import ROOT

EXERCISE6 = ROOT / "reference_shaders" / "exercise6"


@pytest.mark.parametrize("make", [uv_sphere, torus, plane], ids=["uv_sphere", "torus", "plane"])
def test_generated_tangents_are_the_uv_derivatives_orthonormal_to_the_normal(make: object) -> None:
    mesh = make()  # type: ignore[operator]
    a = {k: v.astype(np.float64) for k, v in mesh.attributes.items()}
    assert set(a) == set(ATTRIBUTES) and all(a[k].shape[1] == n for k, n in ATTRIBUTES.items())
    t, w = a["tangent"][:, :3], a["tangent"][:, 3]
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t, a["normal"]), 0.0, atol=1e-6)
    assert set(np.unique(w)) <= {-1.0, 1.0}
    computed = computed_tangents(a["position"], a["normal"], a["uv"], mesh.indices.astype(np.int64))
    # Away from the poles (where the sphere's u is undefined) the two agree in direction and handedness.
    inner = np.abs(a["normal"][:, 1]) < 0.95 if make is uv_sphere else np.ones(len(t), dtype=bool)
    cosine = np.einsum("ij,ij->i", t[inner], computed[inner, :3])
    assert cosine.min() > 0.99
    assert (computed[inner, 3] == w[inner]).all()


def test_a_texture_reads_upright_and_unmirrored_from_outside() -> None:
    sphere = uv_sphere()
    a = sphere.attributes
    front = int(np.argmax(a["position"][:, 2]))  # the point facing +Z, the default camera
    # From outside at +Z: u grows to the right (+X), v upwards (+Y); so cross(N, T) * w is +Y.
    t, w = a["tangent"][front, :3], a["tangent"][front, 3]
    np.testing.assert_allclose(t, [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(np.cross(a["normal"][front], t) * w, [0.0, 1.0, 0.0], atol=1e-6)
    ground = plane(size=2.0, divisions=1).attributes
    corner = int(np.argmin(ground["position"][:, 0] - ground["position"][:, 2]))  # x = -1, z = +1: near left
    np.testing.assert_allclose(ground["uv"][corner], [0.0, 0.0])


def test_the_obj_crate_has_a_vertex_per_face_corner_and_a_mirrored_front_face() -> None:
    mesh = load_mesh_file(EXERCISE6 / "scenes" / "crate.obj")
    a = mesh.attributes
    assert a["position"].shape == (24, 3) and mesh.indices.shape == (12, 3)
    front = a["normal"][:, 2] > 0.5
    assert front.sum() == 4
    np.testing.assert_allclose(a["tangent"][front], np.tile([-1.0, 0.0, 0.0, -1.0], (4, 1)), atol=1e-6)
    right = a["normal"][:, 0] > 0.5
    np.testing.assert_allclose(a["tangent"][right], np.tile([0.0, 0.0, -1.0, 1.0], (4, 1)), atol=1e-6)
    # Every triangle is counter-clockwise seen from outside.
    p = a["position"][mesh.indices]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.einsum("ij,ij->i", face, a["normal"][mesh.indices[:, 0]]) > 0).all()


def test_an_obj_without_uvs_has_no_uv_and_no_tangent(tmp_path: Path) -> None:
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", encoding="utf-8")
    mesh = load_mesh_file(tmp_path / "tri.obj")
    assert set(mesh.attributes) == {"position", "normal", "color"}
    np.testing.assert_allclose(mesh.attributes["normal"], np.tile([0.0, 0.0, 1.0], (3, 1)), atol=1e-6)


def test_a_gltf_file_reads_as_the_same_mesh(tmp_path: Path) -> None:
    import trimesh

    crate = EXERCISE6 / "scenes" / "crate.obj"
    (tmp_path / "crate.glb").write_bytes(trimesh.load(str(crate), force="mesh", process=False).export(file_type="glb"))
    obj, glb = load_mesh_file(crate), load_mesh_file(tmp_path / "crate.glb")
    order = [np.lexsort(m.attributes["position"].T.tolist() + m.attributes["uv"].T.tolist()) for m in (obj, glb)]
    for name in ("position", "normal", "uv", "tangent"):
        np.testing.assert_allclose(obj.attributes[name][order[0]], glb.attributes[name][order[1]], atol=1e-6)
    scene = '[mesh]\ntype = "gltf"\nfile = "crate.glb"\n[camera]\nposition = [0.0, 0.0, 4.0]\n'
    (tmp_path / "s.toml").write_text(scene, encoding="utf-8")
    assert load_scene(tmp_path / "s.toml").attributes() >= {"uv", "tangent"}


def test_a_scene_of_one_mesh_and_a_scene_of_two_objects_load_alike() -> None:
    old = load_scene(ROOT / "scenes" / "sphere.toml")
    assert len(old.objects) == 1 and old.mesh_type == "uv_sphere" and old.model.rotation_degrees == 40.0
    two = load_scene(EXERCISE6 / "scenes" / "crate_on_ground.toml")
    assert [o.mesh.type for o in two.objects] == ["plane", "obj"]
    assert two.objects[1].model.scale == 0.7 and two.files() == [(EXERCISE6 / "scenes" / "crate.obj").resolve()]
    assert two.attributes() >= {"position", "normal", "uv", "tangent"}


@pytest.mark.parametrize(("text", "key"), [
    ('[mesh]\ntype = "plane"\n[[objects]]\nmesh = { type = "plane" }\n', "objects"),
    ('[mesh]\ntype = "obj"\nfile = "missing.obj"\n', "mesh.file"),
    ('[mesh]\ntype = "obj"\nfile = "bad.obj"\n', "mesh.file"),
    ('[[objects]]\nmesh = { type = "cube" }\n', "objects[0].mesh.type"),
])
def test_a_bad_scene_names_its_file_and_key(tmp_path: Path, text: str, key: str) -> None:
    (tmp_path / "bad.obj").write_text("this is not a mesh\n", encoding="utf-8")
    path = tmp_path / "s.toml"
    path.write_text(text + '[camera]\nposition = [0.0, 0.0, 4.0]\n', encoding="utf-8")
    with pytest.raises(AssignmentError) as caught:
        load_scene(path)
    assert str(path) in str(caught.value) and key in str(caught.value)


def test_a_scene_is_plain_data_for_a_browser_preview() -> None:
    doc = json.loads(json.dumps(load_scene(EXERCISE6 / "scenes" / "crate_on_ground.toml").to_json()))
    assert [o["mesh"] for o in doc["objects"]] == [{"type": "plane", "divisions": 4, "size": 4.0},
                                                   {"type": "obj", "file": "crate.obj"}]
    assert doc["objects"][1]["model"]["translation"] == [0.2, -0.24, 0.0] and doc["camera"]["position"]
