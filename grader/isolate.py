"""Rendering a task's own term: the inclusion-exclusion sum of renders with its quantities zeroed.

For quantities q1..qn the term is  Σ over subsets S of (−1)^|S| · clamp(render with S set to zero),
clamped to ±term_ceiling rather than to the display's [0, 1].  Every part of the image that does
not depend on all of q1..qn cancels, so a hard-coded or broken value in another term cannot cost this
task its point, even where it saturates what the student sees.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import moderngl
import numpy as np
import numpy.typing as npt

from grader.assignment import Assignment, Check
from grader.interface import Binding
from grader.render import scene_matrices

Image = npt.NDArray[np.float32]


def subsets(difference: tuple[str, ...]) -> Iterator[tuple[int, frozenset[str]]]:
    """(sign, quantities set to zero) for every subset of ``difference``."""
    for r in range(len(difference) + 1):
        for combo in itertools.combinations(difference, r):
            yield (-1) ** r, frozenset(combo)


def uniform_bytes(assignment: Assignment, binding: Binding, check: Check, zeroed: frozenset[str]
                  ) -> list[tuple[str, bytes]]:
    """The bytes to write into each bound uniform for this check, with ``zeroed`` quantities at zero."""
    values = check.uniform_map()
    matrices = scene_matrices(check.scene)
    out = []
    for b in binding.uniforms:
        q = assignment.quantity(b.quantity)
        if q.role == "matrix":
            data = np.ascontiguousarray(matrices[b.quantity].T).tobytes()  # GL wants column-major
        elif q.role == "camera":
            eye = list(check.scene.camera.position) + ([1.0] if b.components == 4 else [])
            data = np.asarray(eye, dtype=np.float32).tobytes()
        else:
            vec = [0.0] * len(values[b.quantity]) if b.quantity in zeroed else list(values[b.quantity])
            if b.components == 4 and len(vec) == 3:
                vec.append(1.0 if q.role in ("position", "color") else 0.0)
            data = np.asarray(vec, dtype=np.float32).tobytes()
        out.append((b.name, data))
    return out


def clamp(color: Image) -> Image:
    """What the student would see: RGB clamped to [0, 1] (NaN stays NaN, so it is caught)."""
    return np.clip(color, 0.0, 1.0)


def write_uniforms(program: moderngl.Program, writes: list[tuple[str, bytes]]) -> None:
    """Write uniform values into a linked program."""
    for name, data in writes:
        member = program[name]
        assert isinstance(member, moderngl.Uniform)
        member.write(data)
