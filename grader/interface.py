"""Binding a student's uniforms and vertex inputs to the assignment's quantities.

Matching is exact first (canonical name or alias), then by a normalised name (a leading ``u_`` or a
``u`` before a capital dropped, underscores dropped, case folded) accepted only when exactly one
quantity matches.  A SHADERed ``system=`` binding is authoritative over the name.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from grader.assignment import Assignment, Quantity
from grader.glsl import Declaration, declarations, source_line, uses_variable
from grader.mesh import ATTRIBUTES
from grader.results import Message, Severity

GL_TYPES = {0x1406: "float", 0x8B50: "vec2", 0x8B51: "vec3", 0x8B52: "vec4", 0x8B5A: "mat2", 0x8B5B: "mat3",
            0x8B5C: "mat4", 0x8B65: "mat2x3", 0x8B66: "mat2x4", 0x8B67: "mat3x2", 0x8B68: "mat3x4",
            0x8B69: "mat4x2", 0x8B6A: "mat4x3", 0x1404: "int", 0x8B53: "ivec2", 0x8B54: "ivec3",
            0x8B55: "ivec4", 0x1405: "uint", 0x8DC6: "uvec2", 0x8DC7: "uvec3", 0x8DC8: "uvec4", 0x8B56: "bool",
            0x8B57: "bvec2", 0x8B58: "bvec3", 0x8B59: "bvec4", 0x140A: "double", 0x8FFC: "dvec2",
            0x8FFD: "dvec3", 0x8FFE: "dvec4", 0x8B5E: "sampler2D", 0x8B60: "samplerCube"}


_INDEX = re.compile(r"\[\d+\]")


def element_index(name: str) -> int | None:
    """The array index of a struct member's name (``lights[2].color`` → 2), else None."""
    found = re.match(r"\w+\[(\d+)\]\.", name)
    return int(found.group(1)) if found else None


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
    element: int | None = None  # an element of an array quantity (``lights[2].color``), else None
    length: int = 1             # a uniform array of the whole quantity (``uniform vec3 light_dirs[4]``)


@dataclass(frozen=True)
class InputBinding:
    """A student's vertex input fed from a mesh attribute."""

    name: str
    input: str          # the interface's vertex input id (``pos``, ``normal``, ``uv``...)
    attribute: str      # the mesh attribute (grader.mesh.ATTRIBUTES)
    components: int     # as the shader declares it


@dataclass(frozen=True)
class Binding:
    """Everything the renderer needs to feed one student program, and what to tell the student."""

    uniforms: tuple[UniformBinding, ...]
    position: str | None
    normal: str | None
    position_components: int
    messages: tuple[Message, ...]
    inputs: tuple[InputBinding, ...] = ()

    def vertex_inputs(self) -> tuple[tuple[str, str, int], ...]:
        """(input name, mesh attribute, components) for the renderer."""
        return tuple((i.name, i.attribute, i.components) for i in self.inputs)

    def bound_quantities(self) -> set[str]:
        """Quantities the program actually reads."""
        return {u.quantity for u in self.uniforms}


class NameTable:
    """Resolves names to quantity ids for one assignment."""

    def __init__(self, entries: Mapping[str, tuple[str, ...]],
                 descriptions: Mapping[str, str] | None = None) -> None:
        self.exact: dict[str, str] = {}
        self.loose: dict[str, set[str]] = {}
        self.words: dict[str, frozenset[str]] = {}      # every word of a quantity's names and description
        self.spellings: dict[str, list[str]] = {}       # its names, normalised
        for qid, aliases in entries.items():
            words: set[str] = set(name_words((descriptions or {}).get(qid, "")))
            for name in (qid, *aliases):
                self.exact[name] = qid
                self.loose.setdefault(normalise(name), set()).add(qid)
                words |= name_words(name)
                self.spellings.setdefault(qid, []).append(normalise(name))
            self.words[qid] = frozenset(words)

    def resolve(self, name: str) -> tuple[str | None, str]:
        """(quantity id or None, how: ``exact``/``alias``/``normalised``/``member``); array indices are
        left out (``lights[2].color`` is looked up as ``lights.color``)."""
        name = _INDEX.sub("", name)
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

    def suggest(self, name: str, fits: Callable[[str], bool] | None = None,
                wanted: Callable[[str], bool] | None = None) -> str | None:
        """The quantity a name most likely means, for 'did you mean'; None when none or several fit.

        Only a quantity that ``fits`` (a type the name's uniform can hold) is suggested.  A quantity scores
        by the words the names share (``light.ambient`` → ambient light A; ``mvpMatrix`` → the
        model·view·projection matrix; a light's ``diffuse`` is its colour, not a material's reflectivity),
        or by spelling for a typo; one that is ``wanted`` (not read by another uniform yet) comes first, and
        a tie between two equally good quantities suggests nothing rather than a guess.
        """
        key = set(name_words(name))
        spelling = normalise(name.replace(".", ""))
        if "mat" in key and fits is not None and not any(fits(q) for q, w in self.words.items() if "mat" in w):
            key = (key - {"mat"}) | {"material"}  # `MatAmb` as a vec3 is a material's, not a matrix
        if "light" in key and key & {"diffuse", "specular"}:
            key.add("color")  # a light's diffuse or specular part is its colour
        scores: dict[str, float] = {}
        for qid, words in self.words.items():
            if fits is not None and not fits(qid):
                continue
            shared = len(key & words) / len(key | words) if key | words else 0.0
            if ("light" in key) != ("light" in words) and "material" in key | words:
                shared *= 0.5  # a light's colour is not a material's reflectivity, nor the other way
            parts = {"ambient", "diffuse", "specular"}
            if key & parts and words & parts and not key & words & parts:
                shared *= 0.5  # an ambient quantity is not a diffuse one
            if "light" in key and "point" in words and "point" not in key:
                shared *= 0.8  # a light that does not say so is the directional one
            typo = max(difflib.SequenceMatcher(None, spelling, loose).ratio() for loose in self.spellings[qid])
            scores[qid] = max(shared, 0.9 * typo if typo >= 0.8 else 0.0)
        ranked = sorted((qid for qid, s in scores.items() if s >= 0.25),
                        key=lambda qid: (wanted is not None and not wanted(qid), -round(scores[qid], 3)))
        if not ranked:
            return None
        if len(ranked) > 1 and round(scores[ranked[1]], 3) == round(scores[ranked[0]], 3) and \
                (wanted is None or wanted(ranked[0]) == wanted(ranked[1])):
            return None
        return ranked[0]


# Words inside uniform names, folded to one meaning each: `MatAmb` is a material's ambient reflectivity,
# `lightColour` a light's colour, `MVP` the model, view and projection matrices together.
_SYNONYMS = {"amb": "ambient", "dif": "diffuse", "diff": "diffuse", "spec": "specular", "col": "color",
             "colour": "color", "intensity": "color", "lgt": "light", "position": "pos", "direction": "dir",
             "geo": "model", "world": "model", "projection": "proj", "matrix": "mat", "cam": "camera",
             "eye": "camera", "shine": "shininess", "exponent": "shininess", "gloss": "shininess",
             "glossiness": "shininess", "reflectivity": "material", "object": "material", "surface": "material",
             "k": "material", "mtl": "material"}
_COMBINED = {"mvp": ("model", "view", "proj"), "vp": ("view", "proj"), "mv": ("model", "view")}
_STOP = {"the", "of", "towards", "and", "for", "u"}


def name_words(name: str) -> frozenset[str]:
    """The meaningful words of a name or description: camelCase, snake_case, struct members and ``·``
    split, synonyms folded, single letters (other than ``k``) and filler words dropped."""
    out: set[str] = set()
    for part in re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+", name):
        word = part.lower()
        if word in _COMBINED:
            out.update(_COMBINED[word])
            continue
        word = _SYNONYMS.get(word, word)
        if (len(word) > 1 or word == "material") and word not in _STOP and not word.isdigit():
            out.add(word)
    return frozenset(out)


def uniform_table(assignment: Assignment) -> NameTable:
    """The assignment's uniform names."""
    return NameTable({q.id: q.aliases for q in assignment.quantities},
                     {q.id: q.description for q in assignment.quantities})


def is_lighting_uniform(assignment: Assignment, name: str) -> bool:
    """Whether a uniform name reads a lighting quantity (not a transform matrix)."""
    qid, _ = uniform_table(assignment).resolve(name)
    return qid is not None and assignment.quantity(qid).role not in ("matrix", "camera")


def _type_ok(q: Quantity, glsl_type: str) -> int | None:
    """Components to write when ``glsl_type`` can hold quantity ``q`` (vec4 for vec3 too), else None."""
    if glsl_type == q.type:
        return {"float": 1, "int": 1, "vec2": 2, "vec3": 3, "vec4": 4, "mat3": 9, "mat4": 16, "sampler2D": 1}[q.type]
    if q.type == "vec3" and glsl_type == "vec4":
        return 4
    return None


def _fits(assignment: Assignment, glsl_type: str) -> Callable[[str], bool]:
    """Whether a quantity can be set through a uniform of ``glsl_type``."""
    return lambda qid: _type_ok(assignment.quantity(qid), glsl_type) is not None


@dataclass(frozen=True)
class _Declared:
    """Where a uniform is declared: the file, its text and the declaration."""

    file: str
    text: str
    decl: Declaration


class _Sources:
    """The uniform declarations of a program's sources, to place messages on the student's lines."""

    def __init__(self, sources: list[tuple[str, str]]) -> None:
        self.declared: dict[str, list[_Declared]] = {}
        for file, text in sources:
            for d in declarations(text):
                if d.qualifier == "uniform":
                    self.declared.setdefault(d.name, []).append(_Declared(file, text, d))

    def find(self, name: str) -> _Declared | None:
        """The declaration of a uniform's root name, preferring a file that uses it."""
        found = self.declared.get(_root(name), [])
        used = [d for d in found if uses_variable(d.text, d.decl.name, d.decl.line)]
        return (used or found)[0] if found else None

    def message(self, severity: Severity, text: str, name: str) -> Message:
        """A message on the line that declares ``name`` (when the source shows one)."""
        d = self.find(name)
        if d is None:
            return Message(severity, text)
        return Message(severity, text, file=d.file, line=d.decl.line, source_line=source_line(d.text, d.decl.line))


def _root(name: str) -> str:
    return name.split(".")[0].split("[")[0]


def _declared_type(sources: _Sources, u: ActiveUniform) -> str:
    """The uniform's type as the student wrote it (the driver's type for struct members)."""
    d = sources.find(u.name)
    if d is not None and u.name == d.decl.name:
        return d.decl.type
    return GL_TYPES.get(u.gl_type, f"GL type 0x{u.gl_type:04x}")


def bind_uniforms(assignment: Assignment, active: list[ActiveUniform], sources: list[tuple[str, str]],
                  overrides: Mapping[str, str]) -> tuple[list[UniformBinding], list[Message]]:
    """Bind active uniforms; report aliases, unknown names, wrong types and unused declarations."""
    table = uniform_table(assignment)
    where = _Sources(sources)
    bindings: list[UniformBinding] = []
    messages: list[Message] = []
    unknown: list[ActiveUniform] = []
    mistyped: list[tuple[ActiveUniform, str, str]] = []
    seen: set[str] = set()
    for u in sorted(active, key=lambda a: a.name):
        seen.add(_root(u.name))
        if u.name.startswith("gl_"):
            continue
        qid, how = (overrides[u.name], "sprj") if u.name in overrides else table.resolve(u.name)
        if qid is None:
            unknown.append(u)
            continue
        q = assignment.quantity(qid)
        gl_type = _declared_type(where, u)
        element = element_index(u.name)
        fits = u.array_length == 1 if not q.length else (element is None) != (u.array_length == 1)
        components = _type_ok(q, gl_type) if fits else None
        if components is None:
            mistyped.append((u, qid, gl_type))
            continue
        if q.length and element is not None and element >= q.length:
            messages.append(where.message("warning", f"`{u.name}` is beyond the {q.length} elements of {qid} "
                                          "the grader sets, so it stays zero", u.name))
            continue
        bindings.append(UniformBinding(u.name, qid, components, how, element, u.array_length))
        if how != "exact":
            via = {"sprj": " from its SHADERed system binding", "member": " as a struct member"}.get(how, "")
            messages.append(where.message("info", f"`{u.name}` read as `{qid}`{via}", u.name))
        if components == 4 and q.type == "vec3":
            w = "1" if q.role in ("position", "color", "camera") else "0"
            messages.append(where.message("info", f"`{u.name}` is a vec4; the grader passes {q.id} as its xyz "
                                          f"with w = {w}", u.name))
    bound = {b.quantity for b in bindings}
    for u, qid, gl_type in mistyped:
        messages.append(where.message("error", _mistyped_text(assignment, u, qid, gl_type, bindings), u.name))
    for u in unknown:
        hint = table.suggest(u.name, fits=_fits(assignment, _declared_type(where, u)),
                             wanted=lambda qid: qid not in bound)
        tail = f"; did you mean `{hint}`?" if hint else ""
        messages.append(where.message("warning", f"`{u.name}` is not part of this exercise's interface, so the "
                                      f"grader leaves it at zero{tail}", u.name))
    messages.extend(_shared_quantities(bindings))
    for name, found in sorted(where.declared.items()):
        d = found[0]
        if name not in seen and not d.decl.array:
            messages.append(Message("info", f"`{name}` is declared but never used, so the compiler removed it",
                                    file=d.file, line=d.decl.line, source_line=source_line(d.text, d.decl.line)))
    return bindings, messages


def _mistyped_text(assignment: Assignment, u: ActiveUniform, qid: str, gl_type: str,
                   bindings: list[UniformBinding]) -> str:
    """Why a uniform whose name reads a quantity cannot be set, and what to write instead."""
    q = assignment.quantity(qid)
    shown = gl_type if u.array_length == 1 else f"an array {gl_type}[{u.array_length}]"
    if q.length:
        return (f"`{u.name}` is declared as {shown}, but {q.description} is an array of {q.length} {q.type}: declare "
                f"`uniform {q.type} {u.name}[{q.length}];` or an array of structs with a {q.type} member (the grader "
                "cannot set it, so it stays zero)")
    reader = next((b.name for b in bindings if b.quantity == qid), None)
    if reader is not None:  # e.g. `float light_intensity` beside `vec3 light_color`
        return (f"`{u.name}` ({shown}) is another name for {q.description}, which your shader already reads as "
                f"`{reader}`; the grader cannot set it, so it stays zero: fold it into `{reader}` (the grader "
                f"varies that) or remove it")
    return (f"`{u.name}` is declared as {shown}, but {q.description} is a {q.type}: declare "
            f"`uniform {q.type} {u.name};` (the grader cannot set it, so it stays zero)")


def _shared_quantities(bindings: list[UniformBinding]) -> list[Message]:
    counts: dict[str, int] = {}
    for b in bindings:
        counts[b.quantity] = counts.get(b.quantity, 0) + 1
    out = []
    for qid, n in counts.items():
        if n > 1:
            names = ", ".join(f"`{b.name}`" for b in bindings if b.quantity == qid)
            out.append(Message("warning", f"{names} all read `{qid}`; the grader sets each of them"))
    return out


@dataclass(frozen=True)
class ActiveInput:
    """A vertex input the linked program kept: its components and whether they are floats."""

    name: str
    components: int
    floats: bool = True


# Words in an input's name that say which attribute it is, for inputs with neither a location nor a known name.
_GUESSES = (("position", "pos"), ("normal", "norm"), ("uv", "uv"), ("uv", "tex"), ("tangent", "tang"),
            ("color", "col"))
_WHAT = {"position": "the position", "normal": "the normal", "uv": "the texture coordinates",
         "tangent": "the tangent (xyz, handedness in w)", "color": "the vertex colour"}
_SIZES = {"position": (3, 4), "normal": (3, 4), "uv": (2,), "tangent": (3, 4), "color": (3, 4)}
_GLSL = {2: "vec2", 3: "vec3", 4: "vec4"}
_COUNTS = {2: "two", 3: "three", 4: "four"}


def _supplied(assignment: Assignment) -> str:
    return ", ".join(f"{v.id} (location {v.location})" for v in sorted(assignment.vertex_inputs,
                                                                       key=lambda v: v.location))


def bind_inputs(assignment: Assignment, active: list[ActiveInput], vertex: tuple[str, str]
                ) -> tuple[list[InputBinding], list[Message]]:
    """Bind the vertex inputs to the interface's: explicit location first, then name, then a guess."""
    file, text = vertex
    table = NameTable({v.id: v.aliases for v in assignment.vertex_inputs})
    by_location = {v.location: v for v in assignment.vertex_inputs}
    by_id = {v.id: v for v in assignment.vertex_inputs}
    by_attribute = {v.attribute: v for v in assignment.vertex_inputs}
    decls = {d.name: d for d in declarations(text) if d.qualifier in ("in", "attribute")}

    def at(severity: Severity, message: str, name: str | None = None) -> Message:
        d = decls.get(name) if name else None
        if d is None:
            return Message(severity, message, file=file)
        return Message(severity, message, file=file, line=d.line, source_line=source_line(text, d.line))

    found: dict[str, ActiveInput] = {}
    out: list[InputBinding] = []
    messages: list[Message] = []
    for a in sorted(active, key=lambda i: i.name):
        if a.name.startswith("gl_"):
            continue
        location = decls[a.name].location if a.name in decls else None
        if location is not None:
            v = by_location.get(location)
        else:
            qid = table.resolve(a.name)[0]
            v = by_id.get(qid) if qid else None
        if v is None and location is None:
            guess = {attr for attr, key in _GUESSES if key in a.name.lower() and attr in by_attribute}
            v = by_attribute[guess.pop()] if len(guess) == 1 else None
            if v is not None:
                messages.append(at("warning", f"vertex input `{a.name}` read as `{v.id}`; SHADERed binds inputs by "
                                   f"location only, so add `layout(location = {v.location})`", a.name))
        if v is None:
            where = f"location {location}" if location is not None else "its name"
            messages.append(at("error", f"vertex input `{a.name}` ({where}) is none of the inputs the grader "
                               f"supplies ({_supplied(assignment)}), so the grader feeds it nothing", a.name))
        elif v.id in found:
            messages.append(at("error", f"vertex inputs `{found[v.id].name}` and `{a.name}` both read `{v.id}`",
                               a.name))
        else:
            found[v.id] = a
            sizes = _SIZES[v.attribute]
            if not a.floats or a.components not in sizes:
                shown = " (or ".join(_GLSL[n] for n in sizes) + (")" if len(sizes) > 1 else "")
                count = _COUNTS[ATTRIBUTES[v.attribute]]
                messages.append(at("error", f"vertex input `{a.name}` is {_WHAT[v.attribute]}, {count} floats "
                                   f"per vertex: declare it as a {shown}", a.name))
            out.append(InputBinding(a.name, v.id, v.attribute, a.components))
    if not any(b.attribute == "position" for b in out):
        position = by_attribute.get("position")
        at_location = position.location if position else 0
        messages.append(at("error", "the vertex shader reads no position input: declare "
                           f"`layout(location = {at_location}) in vec3 pos;`"))
    return out, messages

