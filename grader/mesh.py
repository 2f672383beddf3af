"""Meshes generated with exact normals, as interleaved (position, normal) vertices and triangle indices."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

F32 = npt.NDArray[np.float32]
U32 = npt.NDArray[np.uint32]


@dataclass(frozen=True)
class Mesh:
    """Vertices (N×6: position xyz, normal xyz) and counter-clockwise triangles (M×3)."""

    vertices: F32
    indices: U32


def _finish(positions: npt.NDArray[np.float64], normals: npt.NDArray[np.float64],
            triangles: npt.NDArray[np.int64]) -> Mesh:
    """Drop degenerate triangles and orient the rest counter-clockwise seen from their normal's side."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    area = np.linalg.norm(face, axis=1)
    keep = area > 1e-12
    triangles, face = triangles[keep], face[keep]
    outward = normals[triangles].sum(axis=1)
    flip = np.einsum("ij,ij->i", face, outward) < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    vertices = np.hstack([positions, normals]).astype(np.float32)
    return Mesh(np.ascontiguousarray(vertices), np.ascontiguousarray(triangles.astype(np.uint32)))


def _grid_triangles(rows: int, cols: int) -> npt.NDArray[np.int64]:
    """Two triangles per cell of a (rows+1)×(cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    i0 = (r * (cols + 1) + c).ravel()
    i1, i2, i3 = i0 + 1, i0 + cols + 1, i0 + cols + 2
    return np.concatenate([np.stack([i0, i2, i1], 1), np.stack([i1, i2, i3], 1)]).astype(np.int64)


def uv_sphere(radius: float = 1.0, stacks: int = 32, slices: int = 48) -> Mesh:
    """A UV sphere around the origin, poles on ±Y, normals exactly radial."""
    theta = np.linspace(0.0, np.pi, stacks + 1)[:, None]
    phi = np.linspace(0.0, 2.0 * np.pi, slices + 1)[None, :]
    n = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta) * np.ones_like(phi),
                  np.sin(theta) * np.sin(phi)], axis=-1).reshape(-1, 3)
    return _finish(n * radius, n, _grid_triangles(stacks, slices))


def torus(major: float = 1.0, minor: float = 0.4, rings: int = 48, sides: int = 24) -> Mesh:
    """A torus around the Y axis with exact normals."""
    u = np.linspace(0.0, 2.0 * np.pi, rings + 1)[:, None]
    v = np.linspace(0.0, 2.0 * np.pi, sides + 1)[None, :]
    n = np.stack([np.cos(v) * np.cos(u), np.sin(v) * np.ones_like(u), np.cos(v) * np.sin(u)],
                 axis=-1).reshape(-1, 3)
    centre = np.stack([np.cos(u) * np.ones_like(v), np.zeros_like(u * v), np.sin(u) * np.ones_like(v)],
                      axis=-1).reshape(-1, 3)
    return _finish(centre * major + n * minor, n, _grid_triangles(rings, sides))


def icosphere(radius: float = 1.0, subdivisions: int = 1) -> Mesh:
    """A low-poly sphere from a subdivided icosahedron: flat faces, exact radial vertex normals."""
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
    """A square ground plane in XZ centred on the origin, normal +Y."""
    s = np.linspace(-size / 2.0, size / 2.0, divisions + 1)
    x, z = np.meshgrid(s, s, indexing="ij")
    positions = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    normals = np.tile([0.0, 1.0, 0.0], (x.size, 1))
    return _finish(positions, normals, _grid_triangles(divisions, divisions))


GENERATORS = {"uv_sphere": uv_sphere, "torus": torus, "icosphere": icosphere, "plane": plane}
