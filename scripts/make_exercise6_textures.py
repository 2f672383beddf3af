"""Make exercise 6's textures and its crate mesh, deterministically (run it again: the same bytes).

Run: .venv/bin/python scripts/make_exercise6_textures.py  (writes reference_shaders/exercise6/textures/*.png
and reference_shaders/exercise6/scenes/crate.obj)

Every picture is 64×64 and asymmetric in u and in v, so that a flipped or swapped coordinate shows:
- ``albedo.png``: sRGB-encoded colour; red rises with u, green with v, with a darker checker on top.
- ``tiles.png``: another sRGB colour map (the check that the texture itself is read, not a constant).
- ``specular.png``: linear grey levels: bright stripes along u that fade with v (a specular mask).
- ``bumps.png``: a tangent-space normal map (OpenGL convention, +Y is +v) of a height field of round
  bumps, each encoded as n * 0.5 + 0.5.
- ``flat.png``: the flat normal (0, 0, 1) encoded; ``white.png``: white.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent / "reference_shaders" / "exercise6"
SIZE = 64
F64 = npt.NDArray[np.float64]


def _grid() -> tuple[F64, F64]:
    """Texel centres: u along the row (left to right), v up the picture (its last row is v ≈ 0)."""
    c = (np.arange(SIZE) + 0.5) / SIZE
    u, v = np.meshgrid(c, c[::-1])
    return u, v


def _save(name: str, rgb: F64) -> None:
    data = np.clip(np.round(rgb * 255.0), 0, 255).astype(np.uint8)
    Image.fromarray(data, "RGB").save(ROOT / "textures" / name, optimize=True)


def albedo() -> F64:
    u, v = _grid()
    checker = ((np.floor(u * 4) + np.floor(v * 4)) % 2)[..., None]
    base = np.stack([0.25 + 0.7 * u, 0.2 + 0.7 * v, 0.35 + 0.0 * u], axis=-1)
    return base * (0.6 + 0.4 * checker)


def tiles() -> F64:
    u, v = _grid()
    ring = np.hypot((u * 3) % 1 - 0.5, (v * 2) % 1 - 0.5)
    return np.stack([0.8 - 0.5 * ring, 0.5 + 0.3 * v, 0.3 + 0.6 * ring * u], axis=-1)


def specular() -> F64:
    u, v = _grid()
    stripes = 0.5 + 0.5 * np.cos(2 * np.pi * 3 * u)
    grey = 0.1 + 0.85 * stripes * (0.3 + 0.7 * v)
    return np.repeat(grey[..., None], 3, axis=-1)


def bumps() -> F64:
    """Normals of h(u, v) = 0.1·Σ bumps (height in units of the texture's width)."""
    u, v = _grid()
    centres = [(0.25, 0.3, 0.18), (0.7, 0.35, 0.14), (0.45, 0.75, 0.2)]
    du = np.zeros_like(u)
    dv = np.zeros_like(v)
    for cu, cv, r in centres:
        g = np.exp(-((u - cu) ** 2 + (v - cv) ** 2) / (r * r))
        du += 0.1 * g * -2 * (u - cu) / (r * r)
        dv += 0.1 * g * -2 * (v - cv) / (r * r)
    n = np.stack([-du, -dv, np.ones_like(u)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return n * 0.5 + 0.5


def crate() -> str:
    """A cube (side 1.6) with each face mapped to the whole texture, upright seen from outside; the front
    face (+Z) mirrored in u, so that its tangents have handedness w = −1."""
    lines = ["# exercise 6's crate: made by scripts/make_exercise6_textures.py", "o crate"]
    faces = [((1, 0, 0), (0, 0, -1)), ((-1, 0, 0), (0, 0, 1)), ((0, 1, 0), (1, 0, 0)),
             ((0, -1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0))]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    for index, (normal, right) in enumerate(faces):
        n, r = np.array(normal, dtype=float), np.array(right, dtype=float)
        up = np.cross(n, r)
        lines.append(f"vn {n[0]:g} {n[1]:g} {n[2]:g}")
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = 0.8 * (n + su * r + sv * up)
            lines.append(f"v {p[0]:g} {p[1]:g} {p[2]:g}")
        a = 4 * index
        uvs = (2, 1, 4, 3) if normal == (0, 0, 1) else (1, 2, 3, 4)
        lines.append(" ".join(["f"] + [f"{a + k + 1}/{uvs[k]}/{index + 1}" for k in range(4)]))
    return "\n".join(lines) + "\n"


def main() -> None:
    (ROOT / "textures").mkdir(parents=True, exist_ok=True)
    _save("albedo.png", albedo())
    _save("tiles.png", tiles())
    _save("specular.png", specular())
    _save("bumps.png", bumps())
    _save("flat.png", np.broadcast_to(np.array([0.5, 0.5, 1.0]), (SIZE // 8, SIZE // 8, 3)).copy())
    _save("white.png", np.ones((SIZE // 8, SIZE // 8, 3)))
    (ROOT / "scenes" / "crate.obj").write_text(crate(), encoding="utf-8")


if __name__ == "__main__":
    main()
