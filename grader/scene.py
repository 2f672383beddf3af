"""Scenes as data: camera, mesh, model transform and background, loaded from ``scenes/*.toml``."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from grader import mesh as meshes
from grader.data import Reader, read_toml

Mat4 = npt.NDArray[np.float64]

_MESH_PARAMS = {
    "uv_sphere": {"radius": float, "stacks": int, "slices": int},
    "torus": {"major": float, "minor": float, "rings": int, "sides": int},
    "icosphere": {"radius": float, "subdivisions": int},
    "plane": {"size": float, "divisions": int},
}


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
class Scene:
    """One scene file."""

    name: str
    description: str
    mesh_type: str
    mesh_params: tuple[tuple[str, float | int], ...]
    model: Model
    camera: Camera
    background: tuple[float, float, float]

    def build_mesh(self) -> meshes.Mesh:
        """Generate the scene's mesh."""
        generator: Any = meshes.GENERATORS[self.mesh_type]
        mesh: meshes.Mesh = generator(**dict(self.mesh_params))
        return mesh

    def with_camera(self, overrides: dict[str, Any]) -> Scene:
        """The scene seen from a camera with some fields replaced."""
        return replace(self, camera=replace(self.camera, **overrides)) if overrides else self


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


def load_scene(path: Path) -> Scene:
    """Load and validate one scene file; errors name the file and key."""
    top = Reader(path, read_toml(path))
    top.only("name", "description", "mesh", "model", "camera", "background")
    mesh = top.sub("mesh")
    kind = mesh.text("type")
    if kind not in _MESH_PARAMS:
        raise mesh.fail("type", f"unknown mesh type {kind!r} (one of {', '.join(_MESH_PARAMS)})")
    params: list[tuple[str, float | int]] = []
    for name in mesh.table:
        if name == "type":
            continue
        kind_of = _MESH_PARAMS[kind].get(name)
        if kind_of is None:
            raise mesh.fail(name, f"not a parameter of {kind} (expected {', '.join(_MESH_PARAMS[kind])})")
        params.append((name, mesh.integer(name, minimum=1) if kind_of is int
                       else mesh.number(name, minimum=1e-6)))
    model = top.sub("model", {})
    model.only("rotation_axis", "rotation_degrees", "scale", "translation")
    axis = _vec3(model, "rotation_axis", [0.0, 1.0, 0.0])
    if math.hypot(*axis) < 1e-9:
        raise model.fail("rotation_axis", "must not be the zero vector")
    name = top.text("name", path.stem)
    if name != path.stem:
        raise top.fail("name", f"must match the file name {path.stem!r}")
    return Scene(
        name=name,
        description=top.text("description", ""),
        mesh_type=kind,
        mesh_params=tuple(sorted(params)),
        model=Model(axis, model.number("rotation_degrees", 0.0),
                    model.number("scale", 1.0, minimum=1e-3), _vec3(model, "translation", [0.0, 0.0, 0.0])),
        camera=read_camera(top.sub("camera")),
        background=_vec3(top, "background", [0.0, 0.0, 0.0]),
    )


def load_scenes(folder: Path) -> dict[str, Scene]:
    """Every ``*.toml`` scene in a folder, by name."""
    return {p.stem: load_scene(p) for p in sorted(folder.glob("*.toml"))}
