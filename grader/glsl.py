"""Reading GLSL source: versions, declarations, the stage interface, and Mesa's compiler messages."""

from __future__ import annotations

import re
from dataclasses import dataclass

_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_VERSION = re.compile(r"^[ \t]*#[ \t]*version[ \t]+(\d+)(?:[ \t]+(\w+))?", re.M)
_DECL = re.compile(
    r"(?P<layout>layout\s*\((?P<lq>[^)]*)\)\s*)?"
    r"(?:(?:flat|smooth|noperspective|centroid|highp|mediump|lowp)\s+)*"
    r"\b(?P<qual>uniform|in|out|attribute|varying)\s+"
    r"(?:(?:flat|smooth|noperspective|centroid|highp|mediump|lowp)\s+)*"
    r"(?P<type>\w+)\s+(?P<names>[^;{}()]+);"
)
_LOCATION = re.compile(r"\blocation\s*=\s*(\d+)")
_MESA_MESSAGE = re.compile(r"^\s*(\d+):(\d+)\((\d+)\):\s*(error|warning)\s*:\s*(.*)$")
_HLSL_MARKERS = re.compile(r"\b(float[234](x[234])?|cbuffer|SV_\w+|Texture2D|SamplerState|mul\s*\()")

MIN_VERSION = 330
MAX_VERSION = 450


def strip_comments(text: str) -> str:
    """Remove comments while keeping every newline (so line numbers stay)."""
    return _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") + " ", text)


@dataclass(frozen=True)
class Declaration:
    """A global ``uniform``, ``in`` or ``out`` declaration of one name."""

    qualifier: str
    type: str
    name: str
    line: int
    location: int | None
    array: bool


def declarations(text: str) -> list[Declaration]:
    """Global interface declarations (comma lists split, arrays flagged), with 1-based lines."""
    clean = strip_comments(text)
    out: list[Declaration] = []
    for m in _DECL.finditer(clean):
        line = clean.count("\n", 0, m.start("qual")) + 1
        loc = _LOCATION.search(m.group("lq") or "")
        for raw in m.group("names").split(","):
            part = raw.split("=")[0].strip()
            name = re.match(r"\w+", part)
            if not name:
                continue
            out.append(Declaration(m.group("qual"), m.group("type"), name.group(0), line,
                                   int(loc.group(1)) if loc else None, "[" in part))
    return out


@dataclass(frozen=True)
class VersionInfo:
    """The ``#version`` directive of a source."""

    number: int | None
    profile: str | None
    line: int | None


def version_of(text: str) -> VersionInfo:
    """The first ``#version`` directive, if any."""
    m = _VERSION.search(strip_comments(text))
    if not m:
        return VersionInfo(None, None, None)
    return VersionInfo(int(m.group(1)), m.group(2), text.count("\n", 0, m.start()) + 1)


def version_problem(text: str) -> str | None:
    """A message saying what to change when the source is not GLSL 330–450 core, else None."""
    info = version_of(text)
    clean = strip_comments(text)
    if info.number is None and _HLSL_MARKERS.search(clean):
        return ("this looks like HLSL (float4, SV_Target, mul(...)), SHADERed's default language; "
                "this exercise is graded as GLSL: start from SHADERed's '3D GLSL' template and begin "
                "the file with '#version 330 core'")
    if info.profile == "es":
        return (f"'#version {info.number} es' is GLSL ES; this exercise needs desktop GLSL: "
                "write '#version 330 core' instead")
    if info.number is not None and info.number < MIN_VERSION:
        return (f"'#version {info.number}' is older than GLSL 3.30; write '#version 330 core' and use "
                "'in'/'out' instead of 'attribute'/'varying' and an 'out vec4' instead of gl_FragColor")
    if info.number is not None and info.number > MAX_VERSION:
        return f"'#version {info.number}' is newer than this renderer supports; use 330 to 450"
    return None


def ensure_version(text: str) -> tuple[str, int]:
    """The source with ``#version 330 core`` prepended when it has none, and the lines added."""
    if version_of(text).number is not None:
        return text, 0
    return "#version 330 core\n" + text, 1


def with_defines(text: str, defines: tuple[str, ...]) -> str:
    """Insert ``#define`` lines right after the ``#version`` line."""
    if not defines:
        return text
    lines = text.split("\n")
    at = version_of(text).line or 0
    return "\n".join(lines[:at] + [f"#define {d}" for d in defines] + lines[at:])


@dataclass(frozen=True)
class CompilerMessage:
    """One line of the driver's log, mapped back to the student's own line number."""

    severity: str
    line: int | None
    column: int | None
    text: str


def parse_log(log: str, line_offset: int = 0) -> list[CompilerMessage]:
    """Mesa's ``0:LINE(COL): error: text`` lines; lines the grader prepended are subtracted."""
    out = []
    for raw in log.splitlines():
        m = _MESA_MESSAGE.match(raw)
        if m:
            line = int(m.group(2)) - line_offset
            out.append(CompilerMessage(m.group(4), max(line, 1), int(m.group(3)), m.group(5).strip()))
        elif raw.strip() and not set(raw.strip()) <= {"="}:
            text = raw.strip()
            if text.lower().startswith(("glsl compiler failed", "glsl linker failed",
                                        "vertex_shader", "fragment_shader", "geometry_shader")):
                continue
            out.append(CompilerMessage("error", None, None, text.removeprefix("error: ")))
    return out


def split_stage_logs(error_text: str) -> dict[str, str]:
    """moderngl's compile error text split into ``{"vertex": log, "fragment": log}``."""
    parts: dict[str, str] = {}
    current = None
    for raw in error_text.splitlines():
        stage = raw.strip().removesuffix("_shader")
        if raw.strip() in ("vertex_shader", "fragment_shader"):
            current = stage
            parts[current] = ""
            continue
        if current:
            parts[current] += raw + "\n"
    return parts


def writes_variable(text: str, name: str) -> bool:
    """Whether ``name`` is assigned anywhere in the source (outside its declaration)."""
    clean = strip_comments(text)
    assign = re.compile(rf"\b{re.escape(name)}\b(\s*\[[^\]]*\])?(\s*\.\s*\w+)?\s*([-+*/]?=)(?!=)")
    return any(True for _ in assign.finditer(clean))


def uses_variable(text: str, name: str, declared_line: int) -> bool:
    """Whether ``name`` appears anywhere but on its declaration line."""
    for number, line in enumerate(strip_comments(text).split("\n"), start=1):
        if number != declared_line and re.search(rf"\b{re.escape(name)}\b", line):
            return True
    return False


def source_line(text: str, line: int | None) -> str | None:
    """The student's line ``line`` (1-based), stripped of trailing space."""
    if line is None:
        return None
    lines = text.split("\n")
    return lines[line - 1].rstrip() if 1 <= line <= len(lines) else None
