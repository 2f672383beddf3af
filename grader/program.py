"""Turning a student's program source into a linked, bound GL program, or into precise messages."""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl

from grader.assignment import Assignment
from grader.glsl import (
    declarations,
    ensure_version,
    parse_log,
    source_line,
    split_stage_logs,
    uses_variable,
    version_of,
    version_problem,
    writes_variable,
)
from grader.interface import ActiveUniform, Binding, bind_inputs, bind_uniforms
from grader.render import Image, Renderer
from grader.results import Message
from grader.scene import Scene
from grader.submission import ProgramSource, SourceFile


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

    @property
    def name(self) -> str:
        """The program's label (its fragment file or SHADERed pass)."""
        return self.source.name


def _located(sf: SourceFile, severity: str, text: str, line: int | None, column: int | None = None
             ) -> Message:
    return Message(severity, text, file=sf.name, line=line, column=column,  # type: ignore[arg-type]
                   source_line=source_line(sf.text, line))


def _compile_messages(error: str, stages: dict[str, tuple[SourceFile, int]]) -> tuple[str, list[Message]]:
    """Map moderngl's compile/link error text to (status, messages on the student's files)."""
    if "linker failed" in error.lower():
        fragment = stages["fragment"][0]
        msgs = [Message("error", f"link error: {m.text}", file=fragment.name) for m in parse_log(error)]
        return "link_error", msgs or [Message("error", "the program failed to link", file=fragment.name)]
    messages = []
    for stage, log in split_stage_logs(error).items():
        sf, offset = stages[stage]
        for m in parse_log(log, offset):
            messages.append(_located(sf, "error" if m.severity == "error" else "warning", m.text,
                                     m.line, m.column))
    if not messages:
        messages = [Message("error", error.strip())]
    return "compile_error", messages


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
            messages.append(_located(fragment, "error", f"fragment input `{d.name}` is not written by the vertex "
                                     f"shader {vertex.name} (it writes {written}); the names must match",
                                     d.line))
        elif not writes_variable(vertex.text, d.name):
            messages.append(_located(vertex, "warning", f"`{d.name}` is declared as an output but never "
                                     "assigned, so the fragment shader reads an undefined value",
                                     outs[d.name].line))
    return messages


def prepare_program(renderer: Renderer, assignment: Assignment, source: ProgramSource) -> PreparedProgram:
    """Check versions, compile and link, check the stage interface, and bind the interface."""
    out = PreparedProgram(source, "graded")
    stages: dict[str, tuple[SourceFile, int]] = {}
    texts = {}
    for stage, sf in (("vertex", source.vertex), ("fragment", source.fragment)):
        problem = version_problem(sf.text)
        if problem:
            out.status = "compile_error"
            out.messages.append(_located(sf, "error", problem, version_of(sf.text).line or 1))
            continue
        text, offset = ensure_version(sf.text)
        if offset:
            out.messages.append(_located(sf, "warning", "the shader has no #version line; the grader assumed "
                                         "'#version 330 core': add it as the first line", 1))
        stages[stage] = (sf, offset)
        texts[stage] = text
    if out.status != "graded":
        return out
    try:
        program = renderer.program(texts["vertex"], texts["fragment"])
    except moderngl.Error as exc:
        out.status, messages = _compile_messages(str(exc), stages)
        out.messages.extend(messages)
        return out
    interface_errors = _stage_interface(source.vertex, source.fragment)
    out.messages.extend(interface_errors)
    if any(m.severity == "error" for m in interface_errors):
        program.release()
        out.status = "link_error"
        return out
    uniforms, attributes = [], {}
    for name in program:
        member = program[name]
        if isinstance(member, moderngl.Uniform):
            uniforms.append(ActiveUniform(name, int(getattr(member, "gl_type", 0)), int(member.array_length)))
        elif isinstance(member, moderngl.Attribute):
            attributes[name] = int(member.dimension)
    bound, messages = bind_uniforms(assignment, uniforms,
                                    [(source.vertex.name, source.vertex.text),
                                     (source.fragment.name, source.fragment.text)], source.bindings)
    position, normal, components, input_messages = bind_inputs(assignment, attributes,
                                                               (source.vertex.name, source.vertex.text))
    out.messages.extend(messages + input_messages)
    out.program = program
    out.binding = Binding(tuple(bound), position, normal, components, tuple(messages + input_messages))
    return out
