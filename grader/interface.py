"""Binding a student's uniforms and vertex inputs to the assignment's quantities.

Matching is exact first (canonical name or alias), then by a normalised name (a leading ``u_`` or a
``u`` before a capital dropped, underscores dropped, case folded) accepted only when exactly one
quantity matches.  A SHADERed ``system=`` binding is authoritative over the name.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping
from dataclasses import dataclass

from grader.assignment import Assignment, Quantity
from grader.glsl import Declaration, declarations
from grader.results import Message

GL_TYPES = {0x1406: "float", 0x8B50: "vec2", 0x8B51: "vec3", 0x8B52: "vec4", 0x8B5B: "mat3",
            0x8B5C: "mat4", 0x1404: "int", 0x8B56: "bool", 0x8B5E: "sampler2D"}


def normalise(name: str) -> str:
    """``uLightDir`` → ``lightdir``; ``u_light_dir`` → ``lightdir``; ``Light_Dir`` → ``lightdir``."""
    if name.startswith("u_"):
        name = name[2:]
    elif re.match(r"u[A-Z]", name):
        name = name[1:]
    return name.replace("_", "").casefold()


@dataclass(frozen=True)
class ActiveUniform:
    """A uniform the linked program kept (from moderngl's introspection)."""

    name: str
    gl_type: int
    array_length: int


@dataclass(frozen=True)
class UniformBinding:
    """A student's uniform set from a quantity."""

    name: str
    quantity: str
    components: int
    how: str


@dataclass(frozen=True)
class Binding:
    """Everything the renderer needs to feed one student program, and what to tell the student."""

    uniforms: tuple[UniformBinding, ...]
    position: str | None
    normal: str | None
    position_components: int
    messages: tuple[Message, ...]

    def bound_quantities(self) -> set[str]:
        """Quantities the program actually reads."""
        return {u.quantity for u in self.uniforms}


class NameTable:
    """Resolves names to quantity ids for one assignment."""

    def __init__(self, entries: Mapping[str, tuple[str, ...]]) -> None:
        self.exact: dict[str, str] = {}
        self.loose: dict[str, set[str]] = {}
        for qid, aliases in entries.items():
            for name in (qid, *aliases):
                self.exact[name] = qid
                self.loose.setdefault(normalise(name), set()).add(qid)

    def resolve(self, name: str) -> tuple[str | None, str]:
        """(quantity id or None, how: ``exact``/``alias``/``normalised``/``member``)."""
        if name in self.exact:
            qid = self.exact[name]
            return qid, "exact" if qid == name else "alias"
        candidates = [name]
        if "." in name:  # a struct member: "light.direction" → "lightdirection", then "direction"
            candidates = [name.replace(".", "_"), name.rsplit(".", 1)[1]]
        for candidate in candidates:
            if candidate in self.exact:
                return self.exact[candidate], "member"
            match = self.loose.get(normalise(candidate), set())
            if len(match) == 1:
                return next(iter(match)), "normalised"
        return None, ""

    def suggest(self, name: str) -> str | None:
        """The closest known name's quantity, for 'did you mean'."""
        close = difflib.get_close_matches(normalise(name.rsplit(".", 1)[-1]), list(self.loose), n=1,
                                          cutoff=0.6)
        if not close:
            return None
        return sorted(self.loose[close[0]])[0]


def uniform_table(assignment: Assignment) -> NameTable:
    """The assignment's uniform names."""
    return NameTable({q.id: q.aliases for q in assignment.quantities})


def is_lighting_uniform(assignment: Assignment, name: str) -> bool:
    """Whether a uniform name reads a lighting quantity (not a transform matrix)."""
    qid, _ = uniform_table(assignment).resolve(name)
    return qid is not None and assignment.quantity(qid).role not in ("matrix", "camera")


def _type_ok(q: Quantity, glsl_type: str) -> int | None:
    """Components to write when ``glsl_type`` can hold quantity ``q`` (vec4 for vec3 too), else None."""
    if glsl_type == q.type:
        return {"float": 1, "vec3": 3, "vec4": 4, "mat4": 16}[q.type]
    if q.type == "vec3" and glsl_type == "vec4":
        return 4
    return None


def bind_uniforms(assignment: Assignment, active: list[ActiveUniform], sources: list[tuple[str, str]],
                  overrides: Mapping[str, str]) -> tuple[list[UniformBinding], list[Message]]:
    """Bind active uniforms; report aliases, unknown names, wrong types and unused declarations."""
    table = uniform_table(assignment)
    declared: dict[str, tuple[str, Declaration]] = {}
    for file, text in sources:
        for d in declarations(text):
            if d.qualifier == "uniform":
                declared.setdefault(d.name, (file, d))
    bindings: list[UniformBinding] = []
    messages: list[Message] = []
    seen: set[str] = set()

    def where(name: str) -> dict[str, object]:
        root = name.split(".")[0].split("[")[0]
        if root in declared:
            file, decl = declared[root]
            return {"file": file, "line": decl.line}
        return {}

    for u in sorted(active, key=lambda a: a.name):
        seen.add(u.name.split(".")[0].split("[")[0])
        if u.name.startswith("gl_"):
            continue
        qid: str | None
        if u.name in overrides:
            qid, how = overrides[u.name], "sprj"
        else:
            qid, how = table.resolve(u.name)
        if qid is None:
            hint = table.suggest(u.name)
            tail = f"; did you mean `{hint}`?" if hint else ""
            messages.append(Message("warning", f"`{u.name}` is not part of this exercise's interface, so the "
                                    f"grader leaves it at zero{tail}", **where(u.name)))  # type: ignore[arg-type]
            continue
        q = assignment.quantity(qid)
        gl_type = GL_TYPES.get(u.gl_type, f"type 0x{u.gl_type:04x}")
        components = _type_ok(q, gl_type) if u.array_length == 1 else None
        if components is None:
            shown = gl_type if u.array_length == 1 else f"{gl_type}[{u.array_length}]"
            messages.append(Message("error", f"`{u.name}` is declared as {shown}, but {q.description} is a "
                                    f"{q.type}: declare `uniform {q.type} {u.name};` (the grader cannot set "
                                    "it, so it stays zero)", **where(u.name)))  # type: ignore[arg-type]
            continue
        bindings.append(UniformBinding(u.name, qid, components, how))
        if how != "exact":
            via = {"sprj": "from its SHADERed system binding", "member": "as a struct member"}.get(how, "")
            messages.append(Message("info", f"`{u.name}` read as `{qid}` {via}".rstrip(),
                                    **where(u.name)))  # type: ignore[arg-type]
        if components == 4 and q.type == "vec3":
            messages.append(Message("info", f"`{u.name}` is a vec4; the grader passes {q.id} with w = "
                                    f"{'1' if q.role in ('position', 'color', 'camera') else '0'}",
                                    **where(u.name)))  # type: ignore[arg-type]
    counts: dict[str, int] = {}
    for b in bindings:
        counts[b.quantity] = counts.get(b.quantity, 0) + 1
    for qid, n in counts.items():
        if n > 1:
            names = ", ".join(f"`{b.name}`" for b in bindings if b.quantity == qid)
            messages.append(Message("warning", f"{names} all read `{qid}`; the grader sets each of them"))
    for name, (file, decl) in sorted(declared.items()):
        if name not in seen and not decl.array:
            messages.append(Message("info", f"`{name}` is declared but never used, so the compiler removed it",
                                    file=file, line=decl.line))
    return bindings, messages


def bind_inputs(assignment: Assignment, active: Mapping[str, int], vertex: tuple[str, str]
                ) -> tuple[str | None, str | None, int, list[Message]]:
    """Find the position and normal inputs: explicit location first, then name, then a guess."""
    file, text = vertex
    table = NameTable({v.id: v.aliases for v in assignment.vertex_inputs})
    by_location = {v.location: v.id for v in assignment.vertex_inputs}
    explicit = {d.name: d.location for d in declarations(text) if d.qualifier in ("in", "attribute")}
    found: dict[str, str] = {}
    messages: list[Message] = []
    for name in sorted(active):
        if name.startswith("gl_"):
            continue
        location = explicit.get(name)
        qid = by_location.get(location) if location is not None else table.resolve(name)[0]
        if qid is None and location is None:
            guess = [v for v, key in (("pos", "pos"), ("normal", "norm")) if key in name.lower()]
            qid = guess[0] if len(guess) == 1 else None
            if qid:
                messages.append(Message("warning", f"vertex input `{name}` read as `{qid}`; SHADERed binds "
                                        "inputs by location only, so add "
                                        f"`layout(location = {0 if qid == 'pos' else 1})`", file=file))
        if qid is None:
            messages.append(Message("error", f"vertex input `{name}` is neither the position "
                                    "(location 0) nor the normal (location 1)", file=file))
        elif qid in found:
            messages.append(Message("error", f"vertex inputs `{found[qid]}` and `{name}` both read `{qid}`",
                                    file=file))
        else:
            found[qid] = name
    position = found.get("pos")
    if position is None:
        messages.append(Message("error", "the vertex shader reads no position input: declare "
                                "`layout(location = 0) in vec3 pos;`", file=file))
    components = active.get(position, 3) if position else 3
    return position, found.get("normal"), components, messages
