"""Rendering a task's own term: the inclusion-exclusion sum of renders with its quantities zeroed.

For quantities q1..qn the term is  Σ over subsets S of (−1)^|S| · clamp(render with S set to zero),
clamped to ±term_ceiling rather than to the display's [0, 1].  Every part of the image that does
not depend on all of q1..qn cancels, so a hard-coded or broken value in another term cannot cost this
task its point, even where it saturates what the student sees.

A term rendered with a Variation (one quantity set to another value) is the same sum in a neighbouring
situation: the difference of the two removes whatever does not depend on that quantity (the part of
another term that shares the task's factors), and a NaN that appears in one and not the other comes
from a quantity the task's term does not depend on.
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Iterator
from dataclasses import dataclass

import moderngl
import numpy as np
import numpy.typing as npt

from grader.assignment import Assignment, Check, Quantity, Variation
from grader.compare import Comparison
from grader.interface import Binding, UniformBinding
from grader.program import PreparedProgram
from grader.render import Frame, Renderer, scene_matrices
from grader.scene import Scene

Image = npt.NDArray[np.float32]
# A sampler's write: this mark, its texture unit (int32) and the texture id ("" for the neutral texel).  The
# id is in the bytes so that a render's cache key (the uniforms' bytes) names the texture it was drawn with.
TEXTURE_MARK = b"\0texture\0"


@dataclass(frozen=True)
class Leak:
    """A failing check whose term is the reference's plus what another term put into the task's factors:
    a constant that none of the varied quantities changes (an ambient term multiplied by k_d, say), and a
    part that changes with a quantity the term does not depend on (a specular lobe multiplied by k_d moves
    with the camera), left out by taking each pixel from the render where it is least.  It is excused when
    a task that explains each kind fails (``explained_by``); that task is charged for it."""

    reference: str
    offset: tuple[float, ...]          # the constant, per channel (within the tolerance of 0: none)
    moving: int                        # pixels where a part that moves with an independent quantity was left out
    comparison: Comparison             # the term so reduced, against the reference
    varied: tuple[Variation, ...]      # the renders whose differences matched the reference's
    tolerance: float

    @property
    def constant(self) -> bool:
        """Whether a constant was left out."""
        return max(abs(v) for v in self.offset) > self.tolerance

    def kinds(self) -> tuple[str, ...]:
        """What was left out: "constant", "independent" (a moving part), or both."""
        return (("constant",) if self.constant else ()) + (("independent",) if self.moving else ())


def subsets(difference: tuple[str, ...]) -> Iterator[tuple[int, frozenset[str]]]:
    """(sign, quantities set to zero) for every subset of ``difference``."""
    for r in range(len(difference) + 1):
        for combo in itertools.combinations(difference, r):
            yield (-1) ** r, frozenset(combo)


def uniform_bytes(assignment: Assignment, binding: Binding, check: Check, zeroed: frozenset[str],
                  variations: tuple[Variation, ...] = ()) -> list[tuple[str, bytes]]:
    """The bytes to write into each bound uniform for this check, with ``zeroed`` quantities at zero and
    each variation's quantity at its value."""
    values = check.uniform_map()
    for variation in variations:
        values[variation.quantity] = variation.value
    matrices = scene_matrices(check.scene)
    out = []
    units = texture_units(assignment, binding)
    for b in binding.uniforms:
        q = assignment.quantity(b.quantity)
        if q.role == "texture":
            chosen = values[b.quantity]
            key = "" if b.quantity in zeroed else str(chosen)  # zeroed: the quantity's neutral texel
            data = TEXTURE_MARK + struct.pack("<i", units[b.name]) + key.encode()
        elif q.role == "matrix":
            data = np.ascontiguousarray(matrices[q.matrix or q.id].T).tobytes()  # GL wants column-major
        elif q.role == "camera":
            position = values.get(b.quantity, check.scene.camera.position)
            eye = list(position) + ([1.0] if b.components == 4 else [])
            data = np.asarray(eye, dtype=np.float32).tobytes()
        else:
            value = values[b.quantity]
            assert not isinstance(value, str)
            data = _value_bytes(q, b, [0.0] * len(value) if b.quantity in zeroed else list(value))
        out.append((b.name, data))
    return out


def _value_bytes(q: Quantity, b: UniformBinding, value: list[float]) -> bytes:
    """A quantity's value as the uniform reads it: its element of an array, the whole array (zeros past the
    quantity's length), an int, or floats (a vec3 written to a vec4 gets w = 1 for points and colours)."""
    if q.type == "int":
        return struct.pack("<i", int(value[0]))
    size = q.size
    elements = [value[i:i + size] for i in range(0, len(value), size)]
    if b.element is not None:
        elements = [elements[b.element]]
    elif q.length:
        elements = (elements + [[0.0] * size] * b.length)[:b.length]
    w = 1.0 if q.role in ("position", "color") else 0.0
    flat = [c for e in elements for c in (e + [w] if b.components == 4 and size == 3 else e)]
    return np.asarray(flat, dtype=np.float32).tobytes()


def object_writes(assignment: Assignment, binding: Binding, scene: Scene, index: int) -> list[tuple[str, bytes]]:
    """The matrix uniforms of a scene's object ``index`` (each object of a scene has its model transform)."""
    matrices = scene_matrices(scene, 1.0, index)
    out = []
    for b in binding.uniforms:
        q = assignment.quantity(b.quantity)
        if q.role == "matrix":
            out.append((b.name, np.ascontiguousarray(matrices[q.matrix or q.id].T).tobytes()))
    return out


def draw(renderer: Renderer, assignment: Assignment, prepared: PreparedProgram, scene: Scene,
         writes: list[tuple[str, bytes]], with_depth: bool = False) -> Frame:
    """Set the uniforms and draw every object of the scene with the program's (cached) vertex arrays."""
    assert prepared.program is not None and prepared.binding is not None
    textures = write_uniforms(prepared.program, writes)
    if textures or prepared.samplers:
        units = texture_units(assignment, prepared.binding)
        neutral = {units[b.name]: assignment.quantity(b.quantity).neutral for b in prepared.binding.uniforms
                   if b.name in units}
        renderer.bind_textures([(unit, assignment.texture(tid) if tid else None, neutral[unit])
                                for unit, tid in textures])
    renderer.begin(scene)
    for index, obj in enumerate(scene.objects):
        if index:
            write_uniforms(prepared.program, object_writes(assignment, prepared.binding, scene, index))
        key = (obj.mesh,)
        if key not in prepared.vertex_arrays:
            prepared.vertex_arrays[key] = renderer.vertex_array(prepared.program, obj.mesh,
                                                                prepared.binding.vertex_inputs())
        renderer.draw_mesh(prepared.vertex_arrays[key], obj.mesh)
    return renderer.read(with_depth)


def clamp(color: Image) -> Image:
    """What the student would see: RGB clamped to [0, 1] (NaN stays NaN, so it is caught)."""
    return np.clip(color, 0.0, 1.0)


def texture_units(assignment: Assignment, binding: Binding) -> dict[str, int]:
    """The texture unit of each sampler the program reads, in the order of the binding."""
    samplers = [b.name for b in binding.uniforms if assignment.quantity(b.quantity).role == "texture"]
    return {name: unit for unit, name in enumerate(samplers)}


def write_uniforms(program: moderngl.Program, writes: list[tuple[str, bytes]]) -> list[tuple[int, str]]:
    """Write uniform values into a linked program; return the (unit, texture id or "" for neutral) that the
    sampler writes ask for, to bind before drawing."""
    textures = []
    for name, data in writes:
        member = program[name]
        assert isinstance(member, moderngl.Uniform)
        if data.startswith(TEXTURE_MARK):
            (unit,) = struct.unpack_from("<i", data, len(TEXTURE_MARK))
            member.value = unit
            textures.append((unit, data[len(TEXTURE_MARK) + 4:].decode()))
        else:
            member.write(data)
    return textures


def uniform_offset(student: Image, reference: Image, coverage: npt.NDArray[np.bool_], tolerance: float,
                   share: float) -> tuple[Image, tuple[float, ...]] | None:
    """The constant by which a student's term exceeds the reference's over the object: as an image (that
    constant on the object, zero elsewhere) and per channel; None when there is no such constant.

    The constant is the per-channel median of the difference over the covered pixels (0 when that is
    within the tolerance).  None when it is negative beyond the tolerance (another term adds light, it
    never takes a constant away) or when fewer than ``share`` of the pixels are within the tolerance of
    it (the difference is not a constant; the caller's verdict on the reduced term decides the rest).
    """
    diff = (student - reference)[coverage]
    diff = diff[np.isfinite(diff).all(axis=1)]
    if not diff.shape[0]:
        return None
    offset = np.median(diff, axis=0)
    if np.abs(offset).max() <= tolerance:
        offset = np.zeros_like(offset)
    elif offset.min() < -tolerance:
        return None
    if float((np.abs(diff - offset).max(axis=1) <= tolerance).mean()) < share:
        return None
    out = np.zeros_like(student)
    out[coverage] = offset
    return out, tuple(round(float(v), 3) for v in offset)


def least(term: Image, other: Image) -> Image:
    """Per pixel and channel the smaller of two renders of a term (a NaN loses to a number)."""
    out: Image = np.fmin(term, other)
    return out


def fill_from(term: Image, other: Image) -> tuple[Image, int, bool]:
    """``term`` with its NaN pixels taken from ``other`` where that is a number; how many were taken, and
    whether none is left."""
    holes = np.isnan(term).any(axis=2)
    usable = holes & ~np.isnan(other).any(axis=2)
    filled = term.copy()
    filled[usable] = other[usable]
    return filled, int(usable.sum()), not bool((holes & ~usable).any())
