"""Turning a student's program source into a linked, bound GL program, or into precise messages."""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field

import moderngl

from grader.assignment import Assignment
from grader.glsl import (
    declarations,
    ensure_version,
    explain_log,
    has_code,
    identifiers,
    mesa_quotes,
    parameterless_functions,
    parse_log,
    source_line,
    split_stage_logs,
    strip_comments,
    uses_variable,
    version_of,
    version_problem,
    writes_variable,
)
from grader.interface import (
    ActiveInput,
    ActiveUniform,
    Binding,
    NameTable,
    bind_inputs,
    bind_uniforms,
    normalise,
    uniform_table,
)
from grader.render import Image, Renderer
from grader.results import Message, Severity
from grader.scene import Scene
from grader.submission import ProgramSource, SourceFile

_STAGES = ("vertex", "fragment")
_SAMPLERS = {0x8B5D, 0x8B5E, 0x8B5F, 0x8B60, 0x8B62, 0x8DC1, 0x8DC4, 0x8DC5}  # GL sampler types: 1D..cube, arrays
_NAME_HINTS = 20  # undeclared names per stage that get a 'did you mean'
_DECLARE_FIRST = ": declare it before using it"


@dataclass
class PreparedProgram:
    """The outcome of compiling one student program."""

    source: ProgramSource
    status: str
    messages: list[Message] = field(default_factory=list)
    program: moderngl.Program | None = None
    binding: Binding | None = None
    # Student renders by (scene, uniform bytes): tasks that share a situation share the draw.
    renders: dict[tuple[Scene, bytes], Image] = field(default_factory=dict)
    # Quantities the source declares as uniforms (whether or not the compiler kept them).
    declared_uniforms: set[str] = field(default_factory=set)
    # Quantities of the uniforms the linked program kept, whatever their type.
    active_uniforms: set[str] = field(default_factory=set)
    # Vertex arrays by mesh: every check of a scene reuses one.
    vertex_arrays: dict[tuple[object, ...], moderngl.VertexArray] = field(default_factory=dict)
    # Whether the linked program samples any texture (bound by the grader or not).
    samplers: bool = False

    @property
    def name(self) -> str:
        """The program's label (its fragment file or SHADERed pass)."""
        return self.source.name

    def release(self) -> None:
        """Free the GL program and its vertex arrays."""
        for vao in self.vertex_arrays.values():
            vao.release()
        self.vertex_arrays.clear()
        if self.program is not None:
            self.program.release()
            self.program = None


@dataclass(frozen=True)
class _Stage:
    """One stage as compiled: the student's file, the text handed to the driver, the lines prepended."""

    file: SourceFile
    text: str
    offset: int


def _located(sf: SourceFile, severity: Severity, text: str, line: int | None, column: int | None = None
             ) -> Message:
    return Message(severity, text, file=sf.name, line=line, column=column, source_line=source_line(sf.text, line))


def _declaration_line(sf: SourceFile, qualifier: str | None, name: str) -> int | None:
    return next((d.line for d in declarations(sf.text)
                 if d.name == name and qualifier in (None, d.qualifier)), None)


# --- compiling -------------------------------------------------------------------------------------


def _check_sources(source: ProgramSource, out: PreparedProgram) -> dict[str, _Stage]:
    """Empty files and unsupported versions (messages on ``out``); the stages ready to compile."""
    stages: dict[str, _Stage] = {}
    for stage, sf in zip(_STAGES, (source.vertex, source.fragment), strict=True):
        if not has_code(sf.text):
            out.messages.append(Message("error", f"{sf.name} has no code: it is empty or holds only comments",
                                        file=sf.name))
            continue
        problem = version_problem(sf.text)
        if problem:
            out.messages.append(_located(sf, "error", problem, version_of(sf.text).line or 1))
            continue
        text, offset = ensure_version(sf.text)
        if offset:
            out.messages.append(_located(sf, "warning", "the shader has no #version line; the grader assumed "
                                         "'#version 330 core': add it as the first line", 1))
        stages[stage] = _Stage(sf, text, offset)
    return stages


def _input_hint(assignment: Assignment, name: str) -> str | None:
    """For a vertex shader's undeclared name that is one of the interface's vertex inputs: how to declare it."""
    qid, _ = NameTable({v.id: v.aliases for v in assignment.vertex_inputs}).resolve(name)
    v = next((v for v in assignment.vertex_inputs if v.id == qid), None)
    if v is None:
        return None
    glsl = {"uv": "vec2", "tangent": "vec4"}.get(v.attribute, "vec3")
    return f": if it is the mesh's {v.attribute}, declare `layout(location = {v.location}) in {glsl} {name};`"


# The fixed-function built-ins that core GLSL removed, and what the grader's interface gives instead (the
# matrix names are the renderer's, grader.render.scene_matrices; inputs are named from the manifest).
_FIXED_FUNCTION = {
    "gl_ModelViewProjectionMatrix": "`uniform mat4 matMVP;` (or `matVP * matGeo`)",
    "gl_ModelViewMatrix": "`matView * matGeo` (`uniform mat4 matView; uniform mat4 matGeo;`); for world-space "
                          "lighting `matGeo` alone",
    "gl_ProjectionMatrix": "`uniform mat4 matProj;`",
    "gl_NormalMatrix": "`mat3(matGeo)` for a world-space normal (the objects are only rotated, uniformly scaled "
                       "and moved), or `mat3(transpose(inverse(matView * matGeo)))` in view space",
    "gl_Vertex": "the position input, location 0",
    "gl_Normal": "the normal input, location 1",
}


def _fixed_function_hint(assignment: Assignment, name: str) -> str:
    """The migration message of a fixed-function built-in: what to use instead (never another built-in)."""
    instead = _FIXED_FUNCTION[name]
    for v in assignment.vertex_inputs:
        if instead.endswith(f"location {v.location}"):
            instead = f"{instead.rsplit(',', 1)[0]}: `layout(location = {v.location}) in vec3 {v.id};`"
    return f": it is a fixed-function built-in, which core GLSL (#version 330 and later) removed; instead use {instead}"


def _undeclared_hint(assignment: Assignment, text: str, name: str, stage: str = "fragment") -> str:
    """How to fix an undeclared name: the migration of a fixed-function built-in, the student's own uniform
    for it, the uniform to declare, the vertex input to declare (in the vertex shader), or a typo."""
    if name in _FIXED_FUNCTION:
        return _fixed_function_hint(assignment, name)
    table = uniform_table(assignment)
    qid, _ = table.resolve(name)
    if qid is not None:
        q = assignment.quantity(qid)
        mine = [d.name for d in declarations(text) if d.qualifier == "uniform" and table.resolve(d.name)[0] == qid]
        if mine:
            return f": did you mean `{mine[0]}`, your uniform for the {q.description}?"
        return f": if it is the {q.description}, declare `{q.declaration(name)}`"
    if stage == "vertex":
        hint = _input_hint(assignment, name)
        if hint is not None:
            return hint
    known = {normalise(n): n for n in sorted(identifiers(text) - {name} - set(_FIXED_FUNCTION), reverse=True)}
    close = difflib.get_close_matches(normalise(name), list(known), n=1, cutoff=0.75)
    return f": did you mean `{known[close[0]]}`?" if close else _DECLARE_FIRST


def _compile_messages(assignment: Assignment, error: str, stages: dict[str, _Stage]) -> list[Message]:
    """moderngl's compile error text as messages on the student's files, lines and columns."""
    messages = []
    for stage, log in split_stage_logs(error).items():
        if stage not in stages:
            continue
        st = stages[stage]
        hinted = 0
        for m in explain_log(log, st.file.text, st.offset):
            hint = ""
            if m.undeclared:
                # Each hint compares the name with every word of the source: a few, not thousands.
                near = hinted < _NAME_HINTS
                hint = _undeclared_hint(assignment, st.file.text, m.undeclared, stage) if near else _DECLARE_FIRST
                hinted += 1
            messages.append(_located(st.file, "error", m.text + hint, m.line, m.column))
    return messages


_TRIVIAL = {"vertex": "void main() { gl_Position = vec4(0.0, 0.0, 0.0, 1.0); }\n",
            "fragment": "out vec4 grader_color;\nvoid main() { grader_color = vec4(1.0); }\n"}


def _probe(renderer: Renderer, stage: str, st: _Stage) -> str | None:
    """One stage's own compile errors, found by pairing it with a trivial other stage: moderngl stops at
    the first stage that fails, and a student should not have to fix one file at a time."""
    info = version_of(st.text)
    header = f"#version {info.number}" + (f" {info.profile}" if info.profile else "") + "\n"
    other = header + _TRIVIAL["fragment" if stage == "vertex" else "vertex"]
    shaders = (st.text, other) if stage == "vertex" else (other, st.text)
    try:
        renderer.program(*shaders).release()
    except moderngl.Error as exc:
        return str(exc) if f"{stage}_shader" in str(exc) else None
    return None


def _compile_failure(renderer: Renderer, assignment: Assignment, error: str | None, stages: dict[str, _Stage]
                     ) -> list[Message]:
    """Messages for every stage that does not compile: the one moderngl reported, then the others'."""
    messages = _compile_messages(assignment, error, stages) if error else []
    for stage, st in stages.items():
        # moderngl compiles the vertex shader first: after a fragment error it is known to be fine.
        if error is None or (stage == "fragment" and "fragment_shader" not in error):
            probe = _probe(renderer, stage, st)
            messages += _compile_messages(assignment, probe, stages) if probe else []
    return messages


def _link_message(text: str, source: ProgramSource) -> Message:
    """One line of the linker's log, placed on the declaration it is about."""
    vertex, fragment = source.vertex, source.fragment
    lacks = re.fullmatch(r"(vertex|fragment) shader lacks `main`", text)
    if lacks:
        sf = vertex if lacks.group(1) == "vertex" else fragment
        near = difflib.get_close_matches("main", parameterless_functions(sf.text), n=1, cutoff=0.5)
        if near:
            line = next((n for n, t in enumerate(sf.text.split("\n"), 1) if re.search(rf"\b{near[0]}\s*\(", t)),
                        None)
            return _located(sf, "error", f"the {lacks.group(1)} shader has no `main` function: `{near[0]}` "
                            "should be called `main`", line)
        return Message("error", f"the {lacks.group(1)} shader has no `main` function: every shader needs "
                       "`void main() { ... }`", file=sf.name)
    typed = re.fullmatch(r"vertex shader output `(\w+)` declared as type `([^`]+)`, but fragment shader input "
                         r"declared as type `([^`]+)`", text)
    if typed:
        name, out_type, in_type = typed.groups()
        out_line = _declaration_line(vertex, "out", name)
        at = f" (line {out_line})" if out_line else ""
        return _located(fragment, "error", f"`{name}` is a {in_type} input here, but {vertex.name} declares the "
                        f"output `{name}` as a {out_type}{at}: give both the same type",
                        _declaration_line(fragment, "in", name))
    for name in re.findall(r"`(\w+)`", text):
        for sf, qualifier in ((fragment, "in"), (vertex, "out"), (fragment, None), (vertex, None)):
            line = _declaration_line(sf, qualifier, name)
            if line is not None:
                return _located(sf, "error", f"link error: {text}", line)
    return Message("error", f"link error: {text}", file=fragment.name)


def _link_messages(error: str, source: ProgramSource) -> list[Message]:
    messages = [_link_message(mesa_quotes(m.text), source) for m in parse_log(error) if m.severity == "error"]
    return messages or [Message("error", "the program failed to link", file=source.fragment.name)]


# --- between and around the stages -----------------------------------------------------------------


def _stage_interface(vertex: SourceFile, fragment: SourceFile) -> list[Message]:
    """Fragment inputs that the vertex shader does not write (Mesa links these silently)."""
    outs = {d.name: d for d in declarations(vertex.text) if d.qualifier in ("out", "varying")}
    messages = []
    for d in declarations(fragment.text):
        if d.qualifier not in ("in", "varying") or d.location is not None:
            continue
        if not uses_variable(fragment.text, d.name, d.line):
            continue
        if d.name not in outs:
            written = ", ".join(f"`{n}`" for n in outs) or "nothing"
            near = difflib.get_close_matches(d.name, list(outs), n=1, cutoff=0.6)
            hint = f": did you mean `{near[0]}`? The names must match" if near else "; the names must match"
            messages.append(_located(fragment, "error", f"fragment input `{d.name}` is not written by the vertex "
                                     f"shader {vertex.name} (it writes {written}){hint}", d.line))
        elif not writes_variable(vertex.text, d.name):
            messages.append(_located(vertex, "warning", f"`{d.name}` is declared as an output but never "
                                     "assigned, so the fragment shader reads an undefined value",
                                     outs[d.name].line))
    return messages


def _fragment_outputs(fragment: SourceFile) -> list[Message]:
    """The fragment colour is the single ``out vec4``: say so when there are several or none."""
    outs = [d for d in declarations(fragment.text) if d.qualifier == "out"]
    if len(outs) > 1:
        names = ", ".join(f"`{d.name}`" for d in outs)
        return [_located(fragment, "warning", f"the fragment shader declares {len(outs)} outputs ({names}); "
                         "only the one at location 0 is graded: declare a single `out vec4`", outs[1].line)]
    clean = strip_comments(fragment.text)
    legacy = re.search(r"\bgl_FragColor\b", clean)
    if legacy and version_of(fragment.text).profile != "compatibility":
        return [_located(fragment, "warning", "`gl_FragColor` is not part of GLSL 330 core (it was removed in "
                         "1.40); Mesa accepts it, other drivers reject the shader: declare `out vec4 frag_color;` "
                         "and assign that instead", clean.count("\n", 0, legacy.start()) + 1)]
    if not outs and not legacy:
        return [Message("warning", "the fragment shader declares no `out vec4` colour, so it draws nothing: "
                        "declare `out vec4 frag_color;` and assign it in main()", file=fragment.name)]
    return []


def _uniform_block(source: ProgramSource, name: str) -> Message:
    for sf in (source.fragment, source.vertex):
        for number, text in enumerate(strip_comments(sf.text).split("\n"), start=1):
            if re.search(rf"\buniform\s+{re.escape(name)}\b", text):
                return _located(sf, "warning", f"the uniform block `{name}` is not set by the grader, so its "
                                "members stay zero: declare them as plain uniforms (`uniform vec3 k_d;`)", number)
    return Message("warning", f"the uniform block `{name}` is not set by the grader: declare its members as plain "
                   "uniforms")


def _bind(assignment: Assignment, source: ProgramSource, program: moderngl.Program) -> tuple[Binding, list[Message]]:
    """Bind the linked program's uniforms and inputs to the assignment's quantities."""
    uniforms, inputs, blocks = [], [], []
    for name in program:
        member = program[name]
        if isinstance(member, moderngl.Uniform):
            uniforms.append(ActiveUniform(name, int(getattr(member, "gl_type", 0)), int(member.array_length)))
        elif isinstance(member, moderngl.Attribute):
            inputs.append(ActiveInput(name, int(member.dimension), getattr(member, "shape", "f") == "f"))
        elif isinstance(member, moderngl.UniformBlock):
            blocks.append(_uniform_block(source, name))
    bound, messages = bind_uniforms(assignment, uniforms,
                                    [(source.vertex.name, source.vertex.text),
                                     (source.fragment.name, source.fragment.text)], source.bindings)
    fed, input_messages = bind_inputs(assignment, inputs, (source.vertex.name, source.vertex.text))
    messages = messages + blocks + input_messages
    position = next((i for i in fed if i.attribute == "position"), None)
    normal = next((i.name for i in fed if i.attribute == "normal"), None)
    binding = Binding(tuple(bound), position.name if position else None, normal,
                      position.components if position else 3, tuple(messages), tuple(fed))
    return binding, messages


def prepare_program(renderer: Renderer, assignment: Assignment, source: ProgramSource) -> PreparedProgram:
    """Check versions, compile and link, check the stage interface, and bind the interface."""
    out = PreparedProgram(source, "graded")
    stages = _check_sources(source, out)
    if len(stages) < len(_STAGES):
        out.status = "compile_error"
        out.messages.extend(_compile_failure(renderer, assignment, None, stages))
        return out
    try:
        program = renderer.program(stages["vertex"].text, stages["fragment"].text)
    except moderngl.Error as exc:
        error = str(exc)
        if "linker failed" in error.lower():
            out.status = "link_error"
            out.messages.extend(_link_messages(error, source))
            return out
        out.status = "compile_error"
        messages = _compile_failure(renderer, assignment, error, stages)
        out.messages.extend(messages or [Message("error", f"the program failed to compile: {error.strip()}",
                                                 file=source.fragment.name)])
        return out
    interface_errors = _stage_interface(source.vertex, source.fragment)
    out.messages.extend(interface_errors + _fragment_outputs(source.fragment))
    if any(m.severity == "error" for m in interface_errors):
        program.release()
        out.status = "link_error"
        return out
    out.binding, messages = _bind(assignment, source, program)
    out.messages.extend(messages)
    out.program = program
    table = uniform_table(assignment)
    out.declared_uniforms = {qid for sf in (source.vertex, source.fragment) for d in declarations(sf.text)
                             if d.qualifier == "uniform" for qid in [table.resolve(d.name)[0]] if qid}
    out.active_uniforms = {qid for name in program if isinstance(program[name], moderngl.Uniform)
                           for qid in [table.resolve(name)[0]] if qid}
    out.samplers = any(isinstance(m := program[name], moderngl.Uniform) and getattr(m, "gl_type", 0) in _SAMPLERS
                       for name in program)
    return out
