"""Scenes as data: camera, background and one or more objects (a mesh and its model transform), loaded
from ``scenes/*.toml``.

A scene file either has one ``[mesh]`` and ``[model]`` (the first form, still valid) or a list of
``[[objects]]``, each with its own ``mesh`` and ``model`` tables.  A mesh is a built-in generator with its
parameters, or ``type = "obj"`` (Wavefront) or ``"gltf"`` (.gltf or .glb) with ``file`` relative to the
scene file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from grader import mesh as meshes
from grader.data import Reader, read_toml

Mat4 = npt.NDArray[np.float64]

_MESH_PARAMS: dict[str, dict[str, type]] = {
    "uv_sphere": {"radius": float, "stacks": int, "slices": int},
    "torus": {"major": float, "minor": float, "rings": int, "sides": int},
    "icosphere": {"radius": float, "subdivisions": int},
    "plane": {"size": float, "divisions": int},
    "obj": {"file": str},
    "gltf": {"file": str},
}
MeshParam = float | int | str
_FILE_MESHES = ("obj", "gltf")  # read from a file beside the scene (a glTF as .gltf or .glb)

# The matrices the grader can pass (an interface quantity of role "matrix" names one, by id or `matrix`).
MATRIX_SIZES = {"matVP": 4, "matGeo": 4, "matView": 4, "matProj": 4, "matMVP": 4, "matMV": 4, "matNormal": 3,
                "matNormalView": 3}


@dataclass(frozen=True)
class Camera:
    """A perspective look-at camera."""

    position: tuple[float, float, float]
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_degrees: float = 45.0
    near: float = 0.1
    far: float = 100.0

    def view(self) -> Mat4:
        """The world-to-view matrix (right-handed, looking down −Z)."""
        eye, target, up = (np.array(v, dtype=np.float64) for v in (self.position, self.target, self.up))
        f = target - eye
        f /= np.linalg.norm(f)
        s = np.cross(f, up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.identity(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection(self, aspect: float = 1.0) -> Mat4:
        """The OpenGL perspective projection."""
        f = 1.0 / math.tan(math.radians(self.fov_degrees) / 2.0)
        n, fa = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = f / aspect, f
        m[2, 2], m[2, 3] = (fa + n) / (n - fa), 2.0 * fa * n / (n - fa)
        m[3, 2] = -1.0
        return m

    def to_json(self) -> dict[str, Any]:
        """The camera as reported to the student (enough to reproduce it in SHADERed)."""
        return {"position": list(self.position), "target": list(self.target), "up": list(self.up),
                "fov_degrees": self.fov_degrees}


@dataclass(frozen=True)
class Model:
    """Rotation about an axis, uniform scale, translation: normals transform with mat3(model)."""

    rotation_axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    rotation_degrees: float = 0.0
    scale: float = 1.0
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self) -> Mat4:
        """translate · rotate · scale."""
        axis = np.array(self.rotation_axis, dtype=np.float64)
        axis /= np.linalg.norm(axis)
        a = math.radians(self.rotation_degrees)
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rot = np.identity(3) + math.sin(a) * k + (1 - math.cos(a)) * (k @ k)
        m = np.identity(4)
        m[:3, :3] = rot * self.scale
        m[:3, 3] = self.translation
        return m


@dataclass(frozen=True)
class MeshSpec:
    """Which mesh: a generator and its parameters, or ``obj`` with the file's resolved path."""

    type: str
    params: tuple[tuple[str, MeshParam], ...] = ()

    def build(self) -> meshes.Mesh:
        """Generate or load the mesh."""
        if self.type in _FILE_MESHES:
            return meshes.load_mesh_file(Path(str(dict(self.params)["file"])))
        generator: Any = meshes.GENERATORS[self.type]
        mesh: meshes.Mesh = generator(**dict(self.params))
        return mesh


@lru_cache(maxsize=64)
def mesh_of(spec: MeshSpec) -> meshes.Mesh:
    """The mesh of a spec, built once per process (meshes are read-only)."""
    return spec.build()


@dataclass(frozen=True)
class SceneObject:
    """One object of a scene: a mesh placed by its model transform."""

    mesh: MeshSpec
    model: Model = Model()


@dataclass(frozen=True)
class Scene:
    """One scene file."""

    name: str
    description: str
    objects: tuple[SceneObject, ...]
    camera: Camera
    background: tuple[float, float, float]

    @property
    def mesh_type(self) -> str:
        """The first object's mesh type (a scene of one object is the common case)."""
        return self.objects[0].mesh.type

    @property
    def mesh_params(self) -> tuple[tuple[str, MeshParam], ...]:
        """The first object's mesh parameters."""
        return self.objects[0].mesh.params

    @property
    def model(self) -> Model:
        """The first object's model transform."""
        return self.objects[0].model

    def build_mesh(self) -> meshes.Mesh:
        """The first object's mesh."""
        return mesh_of(self.objects[0].mesh)

    def attributes(self) -> set[str]:
        """The vertex attributes every object's mesh carries."""
        return set.intersection(*(set(mesh_of(o.mesh).attributes) for o in self.objects))

    def with_camera(self, overrides: dict[str, Any]) -> Scene:
        """The scene seen from a camera with some fields replaced."""
        return replace(self, camera=replace(self.camera, **overrides)) if overrides else self

    def with_model(self, model: Model) -> Scene:
        """The scene with its first object placed by another model transform."""
        return replace(self, objects=(replace(self.objects[0], model=model), *self.objects[1:]))

    def to_json(self) -> dict[str, Any]:
        """The scene as plain data (for a browser preview): each object's mesh (a mesh file by its name)
        and model transform, the camera and the background."""
        def mesh(spec: MeshSpec) -> dict[str, Any]:
            params = {k: Path(str(v)).name if k == "file" else v for k, v in spec.params}
            return {"type": spec.type, **params}

        objects = [{"mesh": mesh(o.mesh), "model": {"rotation_axis": list(o.model.rotation_axis),
                                                   "rotation_degrees": o.model.rotation_degrees,
                                                   "scale": o.model.scale,
                                                   "translation": list(o.model.translation)}}
                   for o in self.objects]
        return {"name": self.name, "description": self.description, "objects": objects,
                "camera": self.camera.to_json(), "background": list(self.background)}

    def files(self) -> list[Path]:
        """The mesh files the scene reads."""
        return [Path(str(dict(o.mesh.params)["file"])) for o in self.objects if o.mesh.type in _FILE_MESHES]


def read_camera(reader: Reader) -> Camera:
    """A camera table (only ``position`` is required)."""
    reader.only("position", "target", "up", "fov_degrees", "near", "far")
    return Camera(
        position=_vec3(reader, "position"),
        target=_vec3(reader, "target", [0.0, 0.0, 0.0]),
        up=_vec3(reader, "up", [0.0, 1.0, 0.0]),
        fov_degrees=reader.number("fov_degrees", 45.0, minimum=5.0, maximum=150.0),
        near=reader.number("near", 0.1, minimum=1e-4),
        far=reader.number("far", 100.0, minimum=0.01),
    )


def camera_overrides(reader: Reader) -> dict[str, Any]:
    """The fields a check replaces in its scene's camera (validated like a camera table)."""
    reader.only("position", "target", "up", "fov_degrees", "near", "far")
    out: dict[str, Any] = {}
    for name in ("position", "target", "up"):
        if reader.has(name):
            out[name] = _vec3(reader, name)
    for name in ("fov_degrees", "near", "far"):
        if reader.has(name):
            out[name] = reader.number(name)
    return out


def _vec3(reader: Reader, name: str, default: Any = ...) -> tuple[float, float, float]:
    x, y, z = reader.vector(name, 3, default)
    return (x, y, z)


def _read_mesh(mesh: Reader, folder: Path) -> MeshSpec:
    kind = mesh.text("type")
    if kind not in _MESH_PARAMS:
        raise mesh.fail("type", f"unknown mesh type {kind!r} (one of {', '.join(_MESH_PARAMS)})")
    params: list[tuple[str, MeshParam]] = []
    for name in mesh.table:
        if name == "type":
            continue
        kind_of = _MESH_PARAMS[kind].get(name)
        if kind_of is None:
            raise mesh.fail(name, f"not a parameter of {kind} (expected {', '.join(_MESH_PARAMS[kind])})")
        if kind_of is str:
            path = (folder / mesh.text(name)).resolve()
            if not path.is_file():
                raise mesh.fail(name, f"mesh file {mesh.text(name)!r} not found beside the scene")
            params.append((name, str(path)))
        else:
            params.append((name, mesh.integer(name, minimum=1) if kind_of is int else mesh.number(name, minimum=1e-6)))
    if kind in _FILE_MESHES and not params:
        raise mesh.fail("file", f"an {kind} mesh needs `file`, the file's path from the scene file")
    spec = MeshSpec(kind, tuple(sorted(params)))
    if kind in _FILE_MESHES:
        try:
            mesh_of(spec)
        except ValueError as exc:
            raise mesh.fail("file", str(exc)) from exc
    return spec


def _read_model(model: Reader) -> Model:
    model.only("rotation_axis", "rotation_degrees", "scale", "translation")
    axis = _vec3(model, "rotation_axis", [0.0, 1.0, 0.0])
    if math.hypot(*axis) < 1e-9:
        raise model.fail("rotation_axis", "must not be the zero vector")
    return Model(axis, model.number("rotation_degrees", 0.0), model.number("scale", 1.0, minimum=1e-3),
                 _vec3(model, "translation", [0.0, 0.0, 0.0]))


def _read_objects(top: Reader, folder: Path) -> tuple[SceneObject, ...]:
    if top.has("objects"):
        if top.has("mesh") or top.has("model"):
            raise top.fail("objects", "a scene has either [[objects]] or one [mesh] and [model], not both")
        out = []
        for o in top.tables("objects"):
            o.only("mesh", "model")
            out.append(SceneObject(_read_mesh(o.sub("mesh"), folder), _read_model(o.sub("model", {}))))
        if not out:
            raise top.fail("objects", "a scene needs at least one object")
        return tuple(out)
    return (SceneObject(_read_mesh(top.sub("mesh"), folder), _read_model(top.sub("model", {}))),)


def load_scene(path: Path) -> Scene:
    """Load and validate one scene file; errors name the file and key."""
    top = Reader(path, read_toml(path))
    top.only("name", "description", "mesh", "model", "objects", "camera", "background")
    objects = _read_objects(top, path.parent)
    name = top.text("name", path.stem)
    if name != path.stem:
        raise top.fail("name", f"must match the file name {path.stem!r}")
    return Scene(
        name=name,
        description=top.text("description", ""),
        objects=objects,
        camera=read_camera(top.sub("camera")),
        background=_vec3(top, "background", [0.0, 0.0, 0.0]),
    )


def load_scenes(folder: Path) -> dict[str, Scene]:
    """Every ``*.toml`` scene in a folder, by name."""
    return {p.stem: load_scene(p) for p in sorted(folder.glob("*.toml"))}
