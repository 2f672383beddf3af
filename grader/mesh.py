"""Meshes as vertex attributes (position, normal, uv, tangent, colour) and counter-clockwise triangles.

The built-in generators give every attribute exactly (normals, UVs and tangents from the surface's own
parametrisation); a Wavefront OBJ or glTF file (read with trimesh) gives positions, normals and UVs, and its
tangents are computed per vertex from the UV derivatives of the triangles around it, orthonormalised
against the normal, with the handedness in w (the bitangent is ``w * cross(N, T)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
U32 = npt.NDArray[np.uint32]

# Attribute -> components per vertex, as stored (a shader may read fewer: a vec3 tangent drops w).
ATTRIBUTES = {"position": 3, "normal": 3, "uv": 2, "tangent": 4, "color": 4}


@dataclass(frozen=True, eq=False)
class Mesh:
    """Per-vertex attributes by name (N×components float32; see ATTRIBUTES) and triangles (M×3)."""

    attributes: dict[str, F32]
    indices: U32

    @property
    def vertices(self) -> F32:
        """Position and normal interleaved (N×6), the layout of the first meshes."""
        out: F32 = np.ascontiguousarray(np.hstack([self.attributes["position"], self.attributes["normal"]]))
        return out

    def has(self, attribute: str) -> bool:
        """Whether the mesh carries this attribute."""
        return attribute in self.attributes


def tangent_frame(normals: F64, dpdu: F64, dpdv: F64) -> F64:
    """Tangents (N×4): ``dpdu`` made orthogonal to the normal and unit length, w = +1 when
    ``cross(N, T)`` points along ``dpdv`` (the direction of increasing v), else −1."""
    t = dpdu - normals * np.einsum("ij,ij->i", dpdu, normals)[:, None]
    length = np.linalg.norm(t, axis=1)
    # Where dP/du vanishes or is parallel to N (a degenerate UV), any tangent orthogonal to N does.
    bad = length < 1e-12
    if bad.any():
        helper = np.where(np.abs(normals[bad, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        t[bad] = np.cross(normals[bad], helper)
        length[bad] = np.linalg.norm(t[bad], axis=1)
    t /= length[:, None]
    w = np.where(np.einsum("ij,ij->i", np.cross(normals, t), dpdv) < 0.0, -1.0, 1.0)
    return np.hstack([t, w[:, None]])


def _finish(positions: F64, normals: F64, triangles: npt.NDArray[np.int64], uvs: F64 | None = None,
            tangents: F64 | None = None, colors: F64 | None = None) -> Mesh:
    """Drop degenerate triangles and orient the rest counter-clockwise seen from their normal's side."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    area = np.linalg.norm(face, axis=1)
    keep = area > 1e-12
    triangles, face = triangles[keep], face[keep]
    outward = normals[triangles].sum(axis=1)
    flip = np.einsum("ij,ij->i", face, outward) < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    if colors is None:
        colors = np.ones((positions.shape[0], 4))  # no colours of its own: white, opaque
    named = {"position": positions, "normal": normals, "uv": uvs, "tangent": tangents, "color": colors}
    attributes = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in named.items() if v is not None}
    return Mesh(attributes, np.ascontiguousarray(triangles.astype(np.uint32)))


def _grid_triangles(rows: int, cols: int) -> npt.NDArray[np.int64]:
    """Two triangles per cell of a (rows+1)×(cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    i0 = (r * (cols + 1) + c).ravel()
    i1, i2, i3 = i0 + 1, i0 + cols + 1, i0 + cols + 2
    return np.concatenate([np.stack([i0, i2, i1], 1), np.stack([i1, i2, i3], 1)]).astype(np.int64)


def _flat(*arrays: F64) -> list[F64]:
    return [a.reshape(-1, a.shape[-1]) for a in arrays]


def uv_sphere(radius: float = 1.0, stacks: int = 32, slices: int = 48) -> Mesh:
    """A UV sphere around the origin, poles on ±Y, normals exactly radial.

    u runs once round the equator, eastwards seen from outside (u = 1 − φ/2π); v from 0 at the south
    pole to 1 at the north pole: a texture reads upright and unmirrored from outside.
    """
    theta = np.linspace(0.0, np.pi, stacks + 1)[:, None]
    phi = np.linspace(0.0, 2.0 * np.pi, slices + 1)[None, :]
    ones = np.ones_like(theta * phi)
    n = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta) * ones, np.sin(theta) * np.sin(phi)], axis=-1)
    uv = np.stack([1.0 - phi / (2.0 * np.pi) * ones, 1.0 - theta / np.pi * ones], axis=-1)
    dpdu = np.stack([np.sin(phi) * ones, 0.0 * ones, -np.cos(phi) * ones], axis=-1)  # unit: no sinθ factor
    dpdv = -np.stack([np.cos(theta) * np.cos(phi), -np.sin(theta) * ones, np.cos(theta) * np.sin(phi)], axis=-1)
    n, uv, dpdu, dpdv = _flat(n, uv, dpdu, dpdv)
    return _finish(n * radius, n, _grid_triangles(stacks, slices), uv, tangent_frame(n, dpdu, dpdv))


def torus(major: float = 1.0, minor: float = 0.4, rings: int = 48, sides: int = 24) -> Mesh:
    """A torus around the Y axis with exact normals; u once round the ring (1 − angle/2π, eastwards seen
    from outside), v once round the tube (starting outside, going up)."""
    u = np.linspace(0.0, 2.0 * np.pi, rings + 1)[:, None]
    v = np.linspace(0.0, 2.0 * np.pi, sides + 1)[None, :]
    ones = np.ones_like(u * v)
    n = np.stack([np.cos(v) * np.cos(u), np.sin(v) * ones, np.cos(v) * np.sin(u)], axis=-1)
    centre = np.stack([np.cos(u) * ones, 0.0 * ones, np.sin(u) * ones], axis=-1)
    uv = np.stack([1.0 - u / (2.0 * np.pi) * ones, v / (2.0 * np.pi) * ones], axis=-1)
    dpdu = np.stack([np.sin(u) * ones, 0.0 * ones, -np.cos(u) * ones], axis=-1)
    dpdv = np.stack([-np.sin(v) * np.cos(u), np.cos(v) * ones, -np.sin(v) * np.sin(u)], axis=-1)
    n, centre, uv, dpdu, dpdv = _flat(n, centre, uv, dpdu, dpdv)
    return _finish(centre * major + n * minor, n, _grid_triangles(rings, sides), uv, tangent_frame(n, dpdu, dpdv))


def icosphere(radius: float = 1.0, subdivisions: int = 1) -> Mesh:
    """A low-poly sphere from a subdivided icosahedron: flat faces, exact radial vertex normals (no UVs:
    a spherical map would wrap round inside the triangles on its seam)."""
    t = (1.0 + 5.0**0.5) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    points = [np.array(v, dtype=np.float64) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        faces = _subdivide(faces, points)
    n = np.array(points)
    return _finish(n * radius, n, np.array(faces, dtype=np.int64))


def _subdivide(faces: list[tuple[int, int, int]], points: list[npt.NDArray[np.float64]]
               ) -> list[tuple[int, int, int]]:
    """Split each triangle into four, pushing the new midpoints onto the unit sphere."""
    midpoint: dict[tuple[int, int], int] = {}

    def middle(i: int, j: int) -> int:
        key = (min(i, j), max(i, j))
        if key not in midpoint:
            m = points[i] + points[j]
            points.append(m / np.linalg.norm(m))
            midpoint[key] = len(points) - 1
        return midpoint[key]

    refined = []
    for a, b, c in faces:
        ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
        refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    return refined


def plane(size: float = 6.0, divisions: int = 8) -> Mesh:
    """A square ground plane in XZ centred on the origin, normal +Y; u along +X, v along −Z (upright seen
    from above with the camera on the +Z side), the whole texture once over the plane."""
    s = np.linspace(-size / 2.0, size / 2.0, divisions + 1)
    x, z = np.meshgrid(s, s, indexing="ij")
    positions = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    normals = np.tile([0.0, 1.0, 0.0], (x.size, 1))
    uv = np.stack([(x.ravel() + size / 2.0) / size, (size / 2.0 - z.ravel()) / size], axis=1)
    tangents = np.tile([1.0, 0.0, 0.0, 1.0], (x.size, 1))
    return _finish(positions, normals, _grid_triangles(divisions, divisions), uv, tangents)


GENERATORS = {"uv_sphere": uv_sphere, "torus": torus, "icosphere": icosphere, "plane": plane}


def computed_tangents(positions: F64, normals: F64, uvs: F64, triangles: npt.NDArray[np.int64]) -> F64:
    """Per-vertex tangents from the UV derivatives of the triangles (MikkTSpace-like): each triangle's
    dP/du and dP/dv, weighted by its area, summed at its vertices, then orthonormalised against the
    vertex normal, with the handedness in w."""
    p0, p1, p2 = (positions[triangles[:, i]] for i in range(3))
    t0, t1, t2 = (uvs[triangles[:, i]] for i in range(3))
    e1, e2 = p1 - p0, p2 - p0
    d1, d2 = t1 - t0, t2 - t0
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    # A triangle whose UVs have no area says nothing about the tangent.
    inv = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0.0, 1.0, det), 0.0)[:, None]
    dpdu = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    dpdv = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
    # Each triangle's directions of increasing u and v, weighted by its area (a sliver counts little).
    area = np.linalg.norm(np.cross(e1, e2), axis=1)[:, None]
    scale = area / np.maximum(np.linalg.norm(dpdu, axis=1, keepdims=True), 1e-30)
    scale_v = area / np.maximum(np.linalg.norm(dpdv, axis=1, keepdims=True), 1e-30)
    sum_u = np.zeros_like(positions)
    sum_v = np.zeros_like(positions)
    for i in range(3):
        np.add.at(sum_u, triangles[:, i], dpdu * scale)
        np.add.at(sum_v, triangles[:, i], dpdv * scale_v)
    return tangent_frame(normals, sum_u, sum_v)


MESH_FILES = {".obj": "obj", ".gltf": "gltf", ".glb": "glb"}  # suffix -> trimesh's file type


def load_mesh_file(path: Path) -> Mesh:
    """A Wavefront OBJ or glTF file as one mesh: its faces triangulated (a glTF's nodes placed by their
    transforms), a vertex for every distinct (position, uv, normal) corner; normals from the file (else
    smooth area-weighted ones), UVs from the file (none when it has none: the mesh then has no uv and no
    tangent; a glTF's v is turned to OpenGL's, 0 at the bottom of the image), tangents computed.

    Raises:
        ValueError: the file holds no triangles, or cannot be read as OBJ or glTF.
    """
    import trimesh  # imported here: only assignments with mesh files need it

    kind = MESH_FILES.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"{path.name}: a mesh file is .obj, .gltf or .glb")
    try:
        loaded = trimesh.load(str(path), file_type=kind, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on a malformed file
        raise ValueError(f"cannot read {path.name} as a {kind.upper()} file: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"{path.name} holds no triangles")
    positions = np.asarray(loaded.vertices, dtype=np.float64)
    triangles = np.asarray(loaded.faces, dtype=np.int64)
    normals = np.asarray(loaded.vertex_normals, dtype=np.float64)
    normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    raw_uv = getattr(loaded.visual, "uv", None)
    uvs = np.asarray(raw_uv, dtype=np.float64) if raw_uv is not None and len(raw_uv) == len(positions) else None
    tangents = computed_tangents(positions, normals, uvs, triangles) if uvs is not None else None
    return _finish(positions, normals, triangles, uvs, tangents)
