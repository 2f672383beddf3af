"""An assignment as data: a folder with ``assignment.toml``, reference shaders and a starter shader.

The manifest declares the interface (quantities, their uniform types and accepted aliases, vertex
inputs), the published default values, the reference programs, and the tasks with their checks.
Everything is validated at load time; errors name the file and the key.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grader.bundled import bundled
from grader.data import Reader, check_vector, read_toml
from grader.errors import AssignmentError
from grader.mesh import ATTRIBUTES
from grader.scene import MATRIX_SIZES, Scene, camera_overrides, load_scene
from grader.texture import Texture, read_textures

UNIFORM_TYPES = {"float": 1, "int": 1, "vec2": 2, "vec3": 3, "vec4": 4, "mat3": 9, "mat4": 16, "sampler2D": 1}
ROLES = ("color", "direction", "position", "scalar", "matrix", "camera", "texture", "count")
DERIVED_ROLES = ("matrix", "camera")  # computed from the scene by the grader, never set by a check
MATRICES = ("matVP", "matGeo", "matView", "matProj", "matMVP")  # every interface declares these
INPUT_ATTRIBUTES = {"pos": "position"}  # a vertex input's mesh attribute when it has no `attribute` key

Vector = tuple[float, ...]
Value = Vector | str  # a texture quantity's value is the id of one of the manifest's [textures]
@dataclass(frozen=True)
class Quantity:
    """A value the grader passes to the student's shader as a uniform."""

    id: str
    type: str
    role: str
    aliases: tuple[str, ...]
    description: str
    # The values it may take (each component), as declared: every value of the manifest lies inside,
    # and random situations (the mutation report's) are drawn inside.  None: no declared range.
    range: tuple[float, float] | None = None
    matrix: str | None = None  # role "matrix": which one the grader computes (grader.scene.MATRIX_SIZES)
    # role "texture": the RGBA colour of the one-texel texture bound when the quantity is "zeroed"
    neutral: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    length: int = 0  # an array of this many elements (its value holds them one after the other); 0: not one
    counts: tuple[str, ...] = ()  # role "count": the array quantities whose used length it gives

    @property
    def size(self) -> int:
        """Floats in one element."""
        return UNIFORM_TYPES[self.type]

    def declaration(self, name: str | None = None) -> str:
        """The GLSL declaration that reads it: ``uniform vec3 light_dirs[4];``."""
        return f"uniform {self.type} {name or self.id}" + (f"[{self.length}];" if self.length else ";")


@dataclass(frozen=True)
class VertexInput:
    """A vertex attribute the grader supplies."""

    id: str
    location: int
    aliases: tuple[str, ...]
    attribute: str = "position"  # the mesh attribute it reads (grader.mesh.ATTRIBUTES)


@dataclass(frozen=True)
class ReferenceProgram:
    """A reference program: shader files plus preprocessor switches."""

    id: str
    vertex: str
    fragment: str
    defines: tuple[str, ...]
    vertex_source: str
    fragment_source: str
    vertex_defines: tuple[str, ...] = ()


@dataclass(frozen=True)
class Mistake:
    """A known student mistake: programs that make it, the tasks it costs, and a teacher's hint."""

    id: str
    tasks: tuple[str, ...]
    hint: str
    variants: tuple[ReferenceProgram, ...]


@dataclass(frozen=True)
class Variation:
    """Another value for one quantity of a check: the check rendered again with only that value changed.

    For a quantity of role ``camera`` the value is the camera position the shader is told (its uniform);
    the view itself, and so every pixel's place, stays the scene's.
    """

    quantity: str
    value: Value

    def describe(self) -> str:
        """``quantity = value`` as the feedback writes it."""
        if isinstance(self.value, str):
            return f"{self.quantity} = texture {self.value!r}"
        return f"{self.quantity} = ({', '.join(f'{v:g}' for v in self.value)})"


@dataclass(frozen=True)
class Check:
    """One rendering situation of a task: a scene (and camera) and every uniform value.

    ``vary``: renders of the same situation with one quantity the task's term depends on changed (the
    finite differences that tell the term from a constant another term puts into its factors);
    ``independent``: renders with one quantity the term does *not* depend on changed (a NaN that moves with
    it comes from another term, and the pixel is judged in the render where it is a number).
    """

    name: str
    scene: Scene
    uniforms: tuple[tuple[str, Value], ...]
    vary: tuple[Variation, ...] = ()
    independent: tuple[Variation, ...] = ()

    def uniform_map(self) -> dict[str, Value]:
        """The uniform values by quantity id."""
        return dict(self.uniforms)


@dataclass(frozen=True)
class Task:
    """A graded task: points, the quantities whose difference isolates its term, and its checks."""

    id: str
    title: str
    points: float
    bonus: bool
    partial_credit: bool
    difference: tuple[str, ...]
    depends_on: tuple[str, ...]
    references: tuple[str, ...]
    checks: tuple[Check, ...]
    ignore_nan: bool = False
    # A hint needs an attempt: a declared uniform or a word in the program (none: always attempted).
    attempt_uniforms: tuple[str, ...] = ()
    attempt_words: tuple[str, ...] = ()
    # The quantities the checks vary (see Check.vary and Check.independent), and the tasks whose failure
    # explains what another term puts into this task's factors: a constant that the varied quantities do
    # not change (``constant``), or a part that changes with a quantity the term does not depend on
    # (``moving``).
    vary: tuple[str, ...] = ()
    independent: tuple[str, ...] = ()
    constant_explained_by: tuple[str, ...] = ()
    moving_explained_by: tuple[str, ...] = ()
    # Which parameters of the reference's formula the feedback measures when the task fails.
    measure: Measure | None = None

    @property
    def explained_by(self) -> tuple[str, ...]:
        """Every task whose failure may explain a leak into this task's factors."""
        return tuple(dict.fromkeys((*self.constant_explained_by, *self.moving_explained_by)))


MEASURE_FAMILIES = ("gain", "offset", "exponent", "falloff", "gamma")


@dataclass(frozen=True)
class Measure:
    """A task's measurable parameters (grader/measure.py): the families to fit, the quantity that is the
    term's exponent (``exponent``), and the light position whose distance it falls off with (``falloff``)
    with the reference's power."""

    families: tuple[str, ...]
    exponent: str | None = None
    light: str | None = None
    power: float = 2.0


@dataclass(frozen=True)
class FeedbackSettings:
    """When a measured parameter is reported (the reasons live as comments in the manifest)."""

    fit_match: float = 0.97
    fit_checks: float = 0.6
    agreement: float = 0.15
    gain_margin: float = 0.06
    offset_margin: float = 0.03
    exponent_margin: float = 0.08
    power_margin: float = 0.15
    gamma_margin: float = 0.15
    min_pixels: int = 30


@dataclass(frozen=True)
class CompareSettings:
    """How two images are compared (the reasons live as comments in the manifest)."""

    size: int
    pixel_tolerance: float
    min_match: float
    max_cluster: int
    edge_radius: int
    term_ceiling: float = 65536.0
    term_range: float = 4.0
    nan_share: float = 0.5


@dataclass(frozen=True)
class Assignment:
    """A loaded, validated assignment."""

    id: str
    title: str
    version: str
    root: Path
    quantities: tuple[Quantity, ...]
    vertex_inputs: tuple[VertexInput, ...]
    defaults: tuple[tuple[str, Value], ...]
    programs: tuple[ReferenceProgram, ...]
    tasks: tuple[Task, ...]
    scenes: tuple[Scene, ...]
    starter_vertex_name: str
    starter_vertex_source: str
    compare: CompareSettings
    max_programs: int
    mistakes: tuple[Mistake, ...] = ()
    feedback: FeedbackSettings = FeedbackSettings()
    starter_fragment_name: str | None = None  # a template students start from (optional)
    starter_fragment_source: str | None = None
    textures: tuple[Texture, ...] = ()
    handout_name: str | None = None  # the handout students read (Markdown), shown on the assignment's page
    handout_source: str | None = None

    def quantity(self, qid: str) -> Quantity:
        """The quantity with this id."""
        return next(q for q in self.quantities if q.id == qid)

    def texture(self, tid: str) -> Texture:
        """The texture with this id."""
        return next(t for t in self.textures if t.id == tid)

    def program(self, pid: str) -> ReferenceProgram:
        """The reference (or mistake-variant) program with this id."""
        return next(p for p in (*self.programs, *(v for m in self.mistakes for v in m.variants)) if p.id == pid)

    @property
    def max_score(self) -> float:
        """Sum of the non-bonus points."""
        return sum(t.points for t in self.tasks if not t.bonus)


def _read_quantities(top: Reader) -> tuple[Quantity, ...]:
    out = []
    section = top.sub("interface").sub("uniforms")
    for qid in section.table:
        q = section.sub(qid)
        q.only("type", "role", "aliases", "description", "range", "matrix", "neutral", "length", "counts")
        kind = q.text("type")
        if kind not in UNIFORM_TYPES:
            raise q.fail("type", f"unsupported type {kind!r} (one of {', '.join(UNIFORM_TYPES)})")
        role = q.text("role")
        if role not in ROLES:
            raise q.fail("role", f"unknown role {role!r} (one of {', '.join(ROLES)})")
        matrix = None
        if role == "matrix":
            matrix = q.text("matrix", qid)
            if matrix not in MATRIX_SIZES:
                raise q.fail("matrix", f"unknown matrix {matrix!r} (one of {', '.join(MATRIX_SIZES)})")
            if UNIFORM_TYPES[kind] != MATRIX_SIZES[matrix] ** 2:
                raise q.fail("type", f"{matrix} is a mat{MATRIX_SIZES[matrix]}")
        elif q.has("matrix"):
            raise q.fail("matrix", "only a quantity of role \"matrix\" names a matrix")
        if (role == "texture") != (kind == "sampler2D"):
            raise q.fail("role", "a sampler2D quantity has the role \"texture\", and only it")
        if q.has("neutral") and role != "texture":
            raise q.fail("neutral", "only a texture has a neutral colour")
        r, g, b, a = q.vector("neutral", 4, [0.0, 0.0, 0.0, 1.0])
        length = q.integer("length", 0, minimum=2) if q.has("length") else 0
        if length and role in ("matrix", "camera", "texture", "count"):
            raise q.fail("length", f"a quantity of role {role!r} cannot be an array")
        if (role == "count") != (kind == "int"):
            raise q.fail("role", "an int quantity has the role \"count\" (the used length of arrays), and only it")
        counts = q.strings("counts", []) if role == "count" else ()
        if role == "count" and not counts:
            raise q.fail("counts", "a count names the array quantities whose used length it is")
        out.append(Quantity(qid, kind, role, q.strings("aliases", []), q.text("description", ""),
                            _range(q, role), matrix, (r, g, b, a), length, counts))
    missing = [m for m in MATRICES if m not in {q.id for q in out}]
    if missing:
        raise section.fail(missing[0], "the transform matrices must all be declared (the grader computes them)")
    lengths = {q.id: q.length for q in out}
    for quantity in out:
        for array in quantity.counts:
            if not lengths.get(array):
                raise section.sub(quantity.id).fail("counts", f"{array!r} is not an array quantity of the interface")
    return tuple(out)


def _range(q: Reader, role: str) -> tuple[float, float] | None:
    """A quantity's declared ``range = [low, high]`` (of each component), if any."""
    if not q.has("range"):
        return None
    if role in ("direction", *DERIVED_ROLES):
        raise q.fail("range", f"a quantity of role {role!r} has no range (directions are unit vectors)")
    low, high = check_vector(q, "range", q.table["range"], 2)
    if not low < high:
        raise q.fail("range", f"the low end {low:g} must be below the high end {high:g}")
    return low, high


def _read_inputs(top: Reader) -> tuple[VertexInput, ...]:
    section = top.sub("interface").sub("inputs")
    out = []
    for iid in section.table:
        v = section.sub(iid)
        v.only("location", "aliases", "attribute")
        attribute = v.text("attribute", INPUT_ATTRIBUTES.get(iid, iid))
        if attribute not in ATTRIBUTES:
            raise v.fail("attribute", f"unknown vertex attribute {attribute!r} (one of {', '.join(ATTRIBUTES)}); "
                         "name the input after one or give `attribute`")
        out.append(VertexInput(iid, v.integer("location", minimum=0), v.strings("aliases", []), attribute))
    for what in ("location", "attribute"):
        seen = [getattr(x, what) for x in out]
        twice = next((x for x in out if seen.count(getattr(x, what)) > 1), None)
        if twice is not None:
            raise section.fail(twice.id, f"two vertex inputs share the {what} {getattr(twice, what)!r}")
    if not any(x.attribute == "position" for x in out):
        raise section.fail("pos", "the interface needs a position input")
    return tuple(out)


def _check_scene_attributes(top: Reader, inputs: tuple[VertexInput, ...], scenes: dict[str, Scene],
                            tasks: tuple[Task, ...]) -> None:
    """Every scene a check draws carries every vertex attribute the interface supplies."""
    for task in tasks:
        for check in task.checks:
            lacking = [v.id for v in inputs if v.attribute not in check.scene.attributes()]
            if lacking:
                raise top.fail("interface", f"scene {check.scene.name!r} (check {check.name!r}) has no "
                               f"{lacking[0]!r} for the vertex input of that name: use a mesh that has it")


def _read_value(reader: Reader, name: str, raw: Any, q: Quantity, textures: dict[str, Texture]) -> Value:
    """One value of a quantity: a texture id, a number, or a vector (a direction normalised)."""
    if q.role == "texture":
        if not isinstance(raw, str) or raw not in textures:
            raise reader.fail(name, f"expected the id of a texture (one of {', '.join(textures) or 'none declared'})")
        return raw
    if q.length:
        if not isinstance(raw, list) or len(raw) != q.length:
            raise reader.fail(name, f"expected a list of the {q.length} elements of the array")
        return tuple(c for item in raw for c in _element(reader, name, item, q))
    if q.role == "count":
        if isinstance(raw, bool) or not isinstance(raw, int) or raw < 0:
            raise reader.fail(name, f"expected a whole number of elements, got {raw!r}")
        return (float(raw),)
    return _element(reader, name, raw, q)


def _element(reader: Reader, name: str, raw: Any, q: Quantity) -> Vector:
    """One number or vector (an array's element), a direction normalised."""
    vec = check_vector(reader, name, [raw] if q.size == 1 and not isinstance(raw, list) else raw, q.size)
    if q.role == "direction":
        length = math.sqrt(sum(c * c for c in vec))
        if length < 1e-9:
            raise reader.fail(name, "a direction must not be the zero vector")
        vec = tuple(round(c / length, 6) for c in vec)
    return vec


def _read_values(reader: Reader, quantities: dict[str, Quantity], textures: dict[str, Texture]
                 ) -> dict[str, Value]:
    values: dict[str, Value] = {}
    for name, raw in reader.table.items():
        q = quantities.get(name)
        if q is None or q.role in DERIVED_ROLES:
            raise reader.fail(name, "not a uniform quantity of this assignment's interface")
        value = values[name] = _read_value(reader, name, raw, q, textures)
        if q.role == "count" and not isinstance(value, str):
            for array in q.counts:
                if value[0] > quantities[array].length:
                    raise reader.fail(name, f"{array} has only {quantities[array].length} elements")
        if q.range is not None and not isinstance(value, str) \
                and not all(q.range[0] <= c <= q.range[1] for c in value):
            raise reader.fail(name, f"({', '.join(f'{c:g}' for c in value)}) is outside the range "
                              f"[{q.range[0]:g}, {q.range[1]:g}] that interface.uniforms.{name} declares")
    return values


def _read_program(p: Reader, pid: str, root: Path, default_vertex: str | None = None,
                  default_fragment: str | None = None) -> ReferenceProgram:
    p.only("vertex", "fragment", "defines", "vertex_defines")
    vert = p.text("vertex", default_vertex if default_vertex is not None else ...)
    frag = p.text("fragment", default_fragment if default_fragment is not None else ...)
    sources = []
    for key, rel in (("vertex", vert), ("fragment", frag)):
        path = root / rel
        if not path.is_file():
            raise p.fail(key, f"shader file {rel!r} not found in {root}")
        sources.append(path.read_text(encoding="utf-8"))
    return ReferenceProgram(pid, vert, frag, p.strings("defines", []), sources[0], sources[1],
                            p.strings("vertex_defines", []))


def _read_programs(top: Reader, root: Path) -> tuple[ReferenceProgram, ...]:
    section = top.sub("programs")
    return tuple(_read_program(section.sub(pid), pid, root) for pid in section.table)


def _read_mistakes(top: Reader, root: Path, tasks: tuple[Task, ...], base: ReferenceProgram
                   ) -> tuple[Mistake, ...]:
    out = []
    task_ids = {t.id for t in tasks}
    for m in top.tables("mistakes", []):
        m.only("id", "tasks", "variants", "hint")
        mid = m.text("id")
        for tid in m.strings("tasks"):
            if tid not in task_ids:
                raise m.fail("tasks", f"unknown task {tid!r}")
        variants = tuple(_read_program(v, f"mistake:{mid}:{i}", root, base.vertex, base.fragment)
                         for i, v in enumerate(m.tables("variants")))
        if not variants:
            raise m.fail("variants", "a mistake needs at least one variant")
        out.append(Mistake(mid, m.strings("tasks"), m.text("hint"), variants))
    ids = [x.id for x in out]
    if len(set(ids)) != len(ids):
        raise top.fail("mistakes", "mistake ids must be unique")
    return tuple(out)


def _read_compare(top: Reader) -> CompareSettings:
    c = top.sub("compare")
    c.only("size", "pixel_tolerance", "min_match", "max_cluster", "edge_radius", "term_ceiling",
           "term_range", "nan_share")
    return CompareSettings(
        size=c.integer("size", minimum=16),
        pixel_tolerance=c.number("pixel_tolerance", minimum=0.0, maximum=1.0),
        min_match=c.number("min_match", minimum=0.0, maximum=1.0),
        max_cluster=c.integer("max_cluster", minimum=0),
        edge_radius=c.integer("edge_radius", minimum=0),
        term_ceiling=c.number("term_ceiling", 65536.0, minimum=1.0),
        term_range=c.number("term_range", 4.0, minimum=1.0),
        nan_share=c.number("nan_share", 0.5, minimum=0.0, maximum=1.0),
    )


def _read_variations(reader: Reader, ctx: _LoadContext, difference: tuple[str, ...],
                     values: dict[str, Value], camera: Vector, kind: str) -> tuple[Variation, ...]:
    """A ``vary`` or ``independent`` table: quantity -> list of alternative values, each different from
    the check's own value (an alternative equal to it would carry no evidence)."""
    out = []
    for name, raw in reader.table.items():
        q = ctx.quantities.get(name)
        if q is None or q.role == "matrix":
            raise reader.fail(name, "not a uniform quantity of this assignment's interface (nor the camera)")
        if name in difference:
            raise reader.fail(name, f"{name!r} is in the task's difference already (it is set to zero there); "
                              f"{kind} names the quantities the term depends on non-linearly")
        if not isinstance(raw, list) or not raw or not all(isinstance(v, list | int | float | str) for v in raw):
            raise reader.fail(name, "expected a list of alternative values, e.g. [[0.5, 0.5, 0.7]]")
        if q.role == "texture":
            for item in raw:
                if not isinstance(item, str) or item not in ctx.textures or item == values[name]:
                    raise reader.fail(name, f"expected ids of other textures than the check's own "
                                      f"({', '.join(ctx.textures)})")
                out.append(Variation(name, item))
            continue
        size = 3 if q.role == "camera" else UNIFORM_TYPES[q.type]
        own = camera if q.role == "camera" else values[name]
        assert not isinstance(own, str)
        for item in raw:
            if q.role == "camera":
                vec = check_vector(reader, name, item, size)
            else:
                vec = _read_value(reader, name, item, q, ctx.textures)  # type: ignore[assignment]
            if max(abs(a - b) for a, b in zip(vec, own, strict=True)) < 1e-3:
                raise reader.fail(name, f"alternative {list(vec)} is the check's own value: it carries no evidence")
            out.append(Variation(name, vec))
    return tuple(out)


def _read_task(t: Reader, ctx: _LoadContext) -> Task:
    t.only("id", "title", "points", "bonus", "partial_credit", "difference", "depends_on",
           "references", "base", "checks", "nan", "attempt_uniforms",
           "attempt_words", "vary", "independent", "explained_by", "measure")
    difference = t.strings("difference", [])
    for name in difference + t.strings("depends_on", []):
        if name not in ctx.quantities:
            raise t.fail("difference", f"{name!r} is not a quantity of the interface")
    references = t.strings("references")
    if not references:
        raise t.fail("references", "at least one reference program is needed")
    for ref in references:
        if ref not in ctx.programs:
            raise t.fail("references", f"unknown program {ref!r} (declared: {', '.join(ctx.programs)})")
    nan = t.text("nan", "wrong")
    if nan not in ("wrong", "ignore"):
        raise t.fail("nan", f"expected \"wrong\" or \"ignore\", got {nan!r}")
    base = _read_values(t.sub("base", {}), ctx.quantities, ctx.textures)
    explained = t.sub("explained_by", {})
    explained.only("constant", "independent")
    constant_by, moving_by = explained.strings("constant", []), explained.strings("independent", [])
    checks = []
    for c in t.tables("checks"):
        c.only("name", "scene", "uniforms", "camera", "vary", "independent")
        scene_name = c.text("scene")
        if scene_name not in ctx.scenes:
            raise c.fail("scene", f"unknown scene {scene_name!r} (available: {', '.join(ctx.scenes)})")
        scene = ctx.scenes[scene_name].with_camera(camera_overrides(c.sub("camera", {})))
        values = {**ctx.defaults, **base, **_read_values(c.sub("uniforms", {}), ctx.quantities, ctx.textures)}
        variations = {}
        for kind in ("vary", "independent"):
            # A check's own table replaces the task's for that kind.
            source = c if c.has(kind) else t
            variations[kind] = _read_variations(source.sub(kind, {}), ctx, difference, values,
                                                scene.camera.position, kind)
        checks.append(Check(c.text("name"), scene, tuple(sorted(values.items())), variations["vary"],
                            variations["independent"]))
    if not checks:
        raise t.fail("checks", "a task needs at least one check")
    vary = tuple(dict.fromkeys(v.quantity for c in checks for v in c.vary))
    independent = tuple(dict.fromkeys(v.quantity for c in checks for v in c.independent))
    both = set(vary) & set(independent)
    if both:
        raise t.fail("independent", f"{sorted(both)[0]!r} cannot be both a quantity the term depends on (vary) "
                     "and one it does not (independent)")
    if vary and not (constant_by or moving_by):
        raise t.fail("vary", "a task that varies quantities needs `explained_by`: the tasks whose failure "
                     "explains what another term puts into this task's factors")
    if moving_by and not independent:
        raise t.fail("explained_by", "`independent` explanations need `independent` quantities to vary")
    return Task(
        id=t.text("id"), title=t.text("title"), points=t.number("points", minimum=0.0),
        bonus=t.flag("bonus", False), partial_credit=t.flag("partial_credit", False),
        difference=difference, depends_on=t.strings("depends_on", []), references=references,
        checks=tuple(checks), ignore_nan=nan == "ignore",
        attempt_uniforms=t.strings("attempt_uniforms", []), attempt_words=t.strings("attempt_words", []),
        vary=vary, independent=independent, constant_explained_by=constant_by, moving_explained_by=moving_by,
        measure=_read_measure(t, ctx) if t.has("measure") else None,
    )


def _read_measure(t: Reader, ctx: _LoadContext) -> Measure:
    m = t.sub("measure")
    m.only("families", "exponent", "light", "power")
    families = m.strings("families")
    for family in families:
        if family not in MEASURE_FAMILIES:
            raise m.fail("families", f"unknown family {family!r} (known: {', '.join(MEASURE_FAMILIES)})")
    exponent = m.text("exponent") if m.has("exponent") else None
    light = m.text("light") if m.has("light") else None
    for key, qid, role in (("exponent", exponent, "scalar"), ("light", light, "position")):
        if qid is not None and (qid not in ctx.quantities or ctx.quantities[qid].role != role):
            raise m.fail(key, f"{qid!r} is not a {role} quantity of the interface")
    if ("exponent" in families) != (exponent is not None):
        raise m.fail("exponent", "the `exponent` family and the `exponent` quantity go together")
    if ("falloff" in families) != (light is not None):
        raise m.fail("light", "the `falloff` family and the `light` quantity go together")
    return Measure(families, exponent, light, m.number("power", 2.0, minimum=0.0))


def _read_feedback(top: Reader) -> FeedbackSettings:
    if not top.has("feedback"):
        return FeedbackSettings()
    f = top.sub("feedback")
    f.only("fit_match", "fit_checks", "agreement", "gain_margin", "offset_margin", "exponent_margin",
           "power_margin", "gamma_margin", "min_pixels")
    share = {"minimum": 0.0, "maximum": 1.0}
    d = FeedbackSettings()
    return FeedbackSettings(
        fit_match=f.number("fit_match", d.fit_match, **share), fit_checks=f.number("fit_checks", d.fit_checks, **share),
        agreement=f.number("agreement", d.agreement, **share),
        gain_margin=f.number("gain_margin", d.gain_margin, **share),
        offset_margin=f.number("offset_margin", d.offset_margin, **share),
        exponent_margin=f.number("exponent_margin", d.exponent_margin, **share),
        power_margin=f.number("power_margin", d.power_margin, **share),
        gamma_margin=f.number("gamma_margin", d.gamma_margin, **share),
        min_pixels=f.integer("min_pixels", d.min_pixels, minimum=1))


def _check_explanations(top: Reader, tasks: tuple[Task, ...]) -> None:
    """``explained_by`` names other tasks, and no task is explained, through others, by itself."""
    ids = {t.id for t in tasks}
    for index, task in enumerate(tasks):
        for other in task.explained_by:
            if other not in ids or other == task.id:
                raise AssignmentError(str(top.path), f"tasks[{index}].explained_by",
                                      f"{other!r} is not another task of this assignment")
    graph = {t.id: t.explained_by for t in tasks}

    def reaches(start: str, target: str, seen: frozenset[str] = frozenset()) -> bool:
        return any(n == target or (n not in seen and reaches(n, target, seen | {n})) for n in graph[start])

    for index, task in enumerate(tasks):
        if reaches(task.id, task.id):
            raise AssignmentError(str(top.path), f"tasks[{index}].explained_by",
                                  f"task {task.id!r} explains itself through explained_by")


def explanation_order(tasks: tuple[Task, ...]) -> list[Task]:
    """The tasks with every task after those in its ``explained_by`` (their verdicts come first)."""
    done: dict[str, Task] = {}
    pending = list(tasks)
    while pending:
        ready = [t for t in pending if all(o in done for o in t.explained_by)]
        for t in ready:
            done[t.id] = t
            pending.remove(t)
    return list(done.values())


@dataclass
class _LoadContext:
    quantities: dict[str, Quantity]
    programs: dict[str, ReferenceProgram]
    scenes: dict[str, Scene]
    defaults: dict[str, Value]
    textures: dict[str, Texture]


def load_assignment(root: Path) -> Assignment:
    """Load and validate an assignment folder.

    Args:
        root: the folder holding ``assignment.toml``.

    Returns:
        The assignment; its ``version`` combines the manifest's version with a hash of every file used.
    """
    manifest = root / "assignment.toml"
    top = Reader(manifest, read_toml(manifest))
    top.only("id", "title", "version", "scenes", "starter_vertex", "starter_fragment", "handout", "max_programs",
             "compare", "interface", "defaults", "programs", "tasks", "mistakes", "textures", "feedback")
    quantities = _read_quantities(top)
    qmap = {q.id: q for q in quantities}
    textures = read_textures(top, root)
    defaults = _read_values(top.sub("defaults"), qmap, textures)
    missing = [q.id for q in quantities if q.role not in DERIVED_ROLES and q.id not in defaults]
    if missing:
        raise top.sub("defaults").fail(missing[0], "every uniform quantity needs a published default value")
    programs = _read_programs(top, root)
    scene_paths = sorted((root / top.text("scenes")).glob("*.toml"))
    if not scene_paths:
        raise top.fail("scenes", f"no scene files (*.toml) in {root / top.text('scenes')}")
    scenes = {p.stem: load_scene(p) for p in scene_paths}
    ctx = _LoadContext(qmap, {p.id: p for p in programs}, scenes, defaults, textures)
    tasks = tuple(_read_task(t, ctx) for t in top.tables("tasks"))
    ids = [t.id for t in tasks]
    if len(set(ids)) != len(ids):
        raise top.fail("tasks", "task ids must be unique")
    _check_explanations(top, tasks)
    inputs = _read_inputs(top)
    _check_scene_attributes(top, inputs, scenes, tasks)
    starter = top.text("starter_vertex")
    if not (root / starter).is_file():
        raise top.fail("starter_vertex", f"file {starter!r} not found")
    fragment = top.text("starter_fragment") if top.has("starter_fragment") else None
    if fragment is not None and not (root / fragment).is_file():
        raise top.fail("starter_fragment", f"file {fragment!r} not found")
    handout = top.text("handout") if top.has("handout") else None
    handout_source = _read_handout(top, root, handout) if handout is not None else None
    mistakes = _read_mistakes(top, root, tasks, programs[0])
    shaders = [root / name for p in (*programs, *(v for m in mistakes for v in m.variants))
               for name in (p.vertex, p.fragment)]
    meshes = [f for scene in scenes.values() for f in scene.files()]
    used = [manifest, *scene_paths, *meshes, *shaders, root / starter, *(t.path for t in textures.values()),
            *([root / fragment] if fragment is not None else []), *([root / handout] if handout is not None else [])]
    return Assignment(
        id=top.text("id"), title=top.text("title"), version=_version(top.text("version"), root, used), root=root,
        quantities=quantities, vertex_inputs=inputs,
        defaults=tuple(sorted(defaults.items())), programs=programs, tasks=tasks,
        scenes=tuple(scenes.values()), starter_vertex_name=starter,
        starter_vertex_source=(root / starter).read_text(encoding="utf-8"),
        compare=_read_compare(top), max_programs=top.integer("max_programs", 3, minimum=1),
        mistakes=mistakes, textures=tuple(textures.values()), feedback=_read_feedback(top),
        starter_fragment_name=fragment,
        starter_fragment_source=(root / fragment).read_text(encoding="utf-8") if fragment is not None else None,
        handout_name=handout, handout_source=handout_source,
    )


HANDOUT_LIMIT = 256 * 1024  # bytes: a handout is text to read on a page, not a place for images


def _read_handout(top: Reader, root: Path, name: str) -> str:
    """The handout's text: a UTF-8 file inside the assignment folder, at most ``HANDOUT_LIMIT`` bytes."""
    path = root / name
    if not path.resolve().is_relative_to(root.resolve()):
        raise top.fail("handout", f"{name!r} is outside the assignment folder")
    if not path.is_file():
        raise top.fail("handout", f"file {name!r} not found")
    data = path.read_bytes()
    if len(data) > HANDOUT_LIMIT:
        raise top.fail("handout", f"{name!r} is {len(data)} bytes; a handout is at most {HANDOUT_LIMIT}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise top.fail("handout", f"{name!r} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def _version(declared: str, root: Path, used: list[Path]) -> str:
    """The manifest's version plus a hash of every file the assignment uses (by its path from the folder, so
    a file in a subfolder or outside it counts, and a renamed one changes the version too)."""
    digest = hashlib.sha256()
    for path in sorted(set(used)):
        name = os.path.relpath(path, root).replace(os.sep, "/")
        digest.update(name.encode() + b"\0" + hashlib.sha256(path.read_bytes()).digest())
    return f"{declared}+{digest.hexdigest()[:12]}"


def builtin_assignments_dir() -> Path:
    """Where the bundled assignments live (``reference_shaders/``, package data in a wheel)."""
    return bundled("reference_shaders").resolve()


def find_assignment(name_or_path: str) -> Path:
    """Resolve a built-in assignment id or a folder path."""
    candidate = Path(name_or_path)
    if (candidate / "assignment.toml").is_file():
        return candidate
    builtin = builtin_assignments_dir() / name_or_path
    if (builtin / "assignment.toml").is_file():
        return builtin
    raise AssignmentError(name_or_path, "", "no such assignment (neither a built-in id nor a folder "
                          "with assignment.toml)")


def describe_values(values: dict[str, Any]) -> dict[str, Any]:
    """Uniform values as JSON (a float for scalars, a list for vectors, a texture's id)."""
    return {k: (v if isinstance(v, str) else v[0] if len(v) == 1 else list(v)) for k, v in sorted(values.items())}
