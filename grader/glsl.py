"""Reading GLSL source: versions, declarations, the stage interface, and Mesa's compiler messages."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_VERSION = re.compile(r"^[ \t]*#[ \t]*version[ \t]+(\d+)(?:[ \t]+(\w+))?", re.M)
_DECL = re.compile(
    r"(?<!subroutine )(?P<layout>layout\s*\((?P<lq>[^)]*)\)\s*)?"
    r"(?:(?:flat|smooth|noperspective|centroid|highp|mediump|lowp)\s+)*"
    r"(?<!subroutine )\b(?P<qual>uniform|in|out|attribute|varying)\s+"
    r"(?:(?:flat|smooth|noperspective|centroid|highp|mediump|lowp)\s+)*"
    r"(?P<type>\w+)\s+(?P<names>[^;{}()]+);"
)
_LOCATION = re.compile(r"\blocation\s*=\s*(\d+)")
_MESA_MESSAGE = re.compile(r"^\s*(\d+):(\d+)\((\d+)\):\s*(?:preprocessor\s+)?(error|warning)\s*:(.*)$")
# Words no GLSL shader uses (``mul(`` is left out: a GLSL helper may well be called that).
_HLSL_MARKERS = re.compile(r"\b(float[234](?:x[234])?|half[234]|cbuffer|SV_\w+|Texture2D|SamplerState)\b")
# Mesa quotes names as `name' or 'name'; the grader's own messages use `name`.
_MESA_QUOTE = re.compile(r"`([^`']*)'|'(\w+)'")
_SEMICOLON_EXPECTED = re.compile(r"^syntax error, unexpected .*, expecting .*';'")
# HLSL intrinsics a student coming from SHADERed's default template reaches for, and their GLSL.
_HLSL_FUNCTIONS = {
    "saturate": "clamp(x, 0.0, 1.0)", "lerp": "mix(a, b, t)", "frac": "fract(x)", "rsqrt": "inversesqrt(x)",
    "mul": "the * operator (matrix * vector)", "ddx": "dFdx(x)", "ddy": "dFdy(x)", "atan2": "atan(y, x)",
    "fmod": "mod(x, y)", "tex2D": "texture(sampler, uv)", "float2": "vec2(...)", "float3": "vec3(...)",
    "float4": "vec4(...)",
}

MIN_VERSION = 330
MAX_VERSION = 450
DESKTOP_VERSIONS = (330, 400, 410, 420, 430, 440, 450)


def strip_comments(text: str) -> str:
    """Remove comments while keeping every newline (so line numbers stay)."""
    return _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") + " ", text)


def blank_comments(text: str) -> str:
    """Replace every comment character but newlines by a space (so lines and columns stay)."""
    return _COMMENT.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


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


def has_code(text: str) -> bool:
    """Whether anything but comments and white space is left."""
    return bool(strip_comments(text).strip())


# --- versions --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class VersionInfo:
    """The ``#version`` directive of a source."""

    number: int | None
    profile: str | None
    line: int | None


def version_of(text: str) -> VersionInfo:
    """The first ``#version`` directive, if any."""
    clean = strip_comments(text)
    m = _VERSION.search(clean)
    if not m:
        return VersionInfo(None, None, None)
    return VersionInfo(int(m.group(1)), m.group(2), clean.count("\n", 0, m.start()) + 1)


def hlsl_marker(text: str) -> tuple[str, int] | None:
    """The first HLSL-only word of the source (``float4``, ``SV_Target``, …) and its line, if any."""
    clean = strip_comments(text)
    m = _HLSL_MARKERS.search(clean)
    if not m:
        return None
    return m.group(1), clean.count("\n", 0, m.start()) + 1


def hlsl_message(marker: tuple[str, int]) -> str:
    """What to tell a student who handed in HLSL."""
    word, line = marker
    return (f"this looks like HLSL (`{word}` on line {line}), SHADERed's default language; this exercise is "
            "graded as GLSL: start from SHADERed's '3D GLSL' template, begin the file with "
            "'#version 330 core' and use vec3/vec4 instead of float3/float4 and an `out vec4` instead of "
            "SV_Target")


def _old_version_hints(text: str) -> str:
    clean = strip_comments(text)
    hints = []
    if re.search(r"\b(attribute|varying)\b", clean):
        hints.append("'in'/'out' instead of 'attribute'/'varying'")
    if re.search(r"\bgl_FragColor\b", clean):
        hints.append("an `out vec4` of your own instead of gl_FragColor")
    if re.search(r"\btexture2D\s*\(", clean):
        hints.append("texture() instead of texture2D()")
    return f" and use {' and '.join(hints)}" if hints else ""


def version_problem(text: str) -> str | None:
    """A message saying what to change when the source is not GLSL 330–450 core, else None."""
    info = version_of(text)
    if info.number is None:
        marker = hlsl_marker(text)
        return hlsl_message(marker) if marker else None
    shown = f"#version {info.number}" + (f" {info.profile}" if info.profile else "")
    if info.profile == "es":
        return (f"'{shown}' is GLSL ES (OpenGL ES/WebGL); this exercise needs desktop GLSL: "
                "write '#version 330 core' instead")
    if info.number < MIN_VERSION:
        return (f"'{shown}' is older than GLSL 3.30: write '#version 330 core'"
                f"{_old_version_hints(text)}")
    if info.number > MAX_VERSION:
        return (f"'{shown}' is newer than the grader's renderer supports (GLSL 3.30 to 4.50): "
                "write '#version 450 core' (or '#version 330 core') instead")
    if info.number not in DESKTOP_VERSIONS:
        listed = ", ".join(str(v) for v in DESKTOP_VERSIONS)
        return f"'{shown}' is not a GLSL version ({listed} are): write '#version 330 core'"
    if info.profile == "compatibility":
        return (f"'{shown}' asks for the compatibility profile, which the grader's renderer does not "
                f"provide: write '#version {info.number} core'")
    if info.profile not in (None, "core"):
        return f"'{info.profile}' is not a GLSL profile: write '#version {info.number} core'"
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


# --- the compiler's log ----------------------------------------------------------------------------


@dataclass(frozen=True)
class CompilerMessage:
    """One message of the driver's log, mapped back to the student's own line (and column)."""

    severity: str
    line: int | None
    column: int | None
    text: str
    undeclared: str | None = None  # the name of an ``undeclared`` identifier, for a hint


def parse_log(log: str, line_offset: int = 0) -> list[CompilerMessage]:
    """Mesa's ``0:LINE(COL): error: text`` lines; lines the grader prepended are subtracted.

    Mesa's indented "candidates are:" lines are folded into the message they belong to.
    """
    out: list[CompilerMessage] = []
    for raw in log.splitlines():
        m = _MESA_MESSAGE.match(raw)
        if m:
            body = m.group(5)
            if out and body.startswith("  "):
                joint = " " if out[-1].text.endswith(":") else ", "
                out[-1] = replace(out[-1], text=out[-1].text + joint + body.strip())
                continue
            if int(m.group(2)) == 0:  # Mesa's 0:0(0): about the whole shader, not a place in it
                out.append(CompilerMessage(m.group(4), None, None, body.strip()))
                continue
            line = int(m.group(2)) - line_offset
            out.append(CompilerMessage(m.group(4), max(line, 1), int(m.group(3)), body.strip()))
        elif raw.strip() and not set(raw.strip()) <= {"="}:
            text = raw.strip()
            if text.lower().startswith(("glsl compiler failed", "glsl linker failed", "vertex_shader",
                                        "fragment_shader", "geometry_shader")) or text == "Program":
                continue
            severity = "warning" if text.startswith("warning:") else "error"
            out.append(CompilerMessage(severity, None, None, text.removeprefix(f"{severity}:").strip()))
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


def mesa_quotes(text: str) -> str:
    """Mesa's `name' and 'name' quoting turned into the grader's `name`."""
    return _MESA_QUOTE.sub(lambda m: f"`{m.group(1) if m.group(1) is not None else m.group(2)}`", text)


def source_column(code_line: str, mesa_column: int) -> int | None:
    """The 1-based column in the student's line of Mesa's column, or None when it is past the line.

    Mesa counts (1-based, in bytes) in the preprocessed line, where every run of white space and
    comments is a single space; ``code_line`` must have its comments blanked.
    """
    position = 0
    i = 0
    while i < len(code_line):
        if code_line[i].isspace():
            start = i
            while i < len(code_line) and code_line[i].isspace():
                i += 1
            position += 1
            if position >= mesa_column:
                return start + 1
            continue
        size = len(code_line[i].encode("utf-8"))
        if position < mesa_column <= position + size:
            return i + 1
        position += size
        i += 1
    return len(code_line.rstrip()) + 1 if mesa_column == position + 1 else None


def _previous_code_line(code: list[str], line: int) -> int | None:
    for k in range(line - 1, 0, -1):
        stripped = code[k - 1].strip()
        if stripped and not stripped.startswith("#"):
            return k
    return None


def _unclosed_brace(code: list[str]) -> tuple[int, int] | None:
    """(line, column) of the ``{`` that is most likely never closed.

    A ``}`` closes the innermost open ``{`` whose line is indented like the ``}``'s own line, so in
    ``void main() { if (x) {`` … ``}`` the ``if`` is the one left open, as its indentation shows.
    """
    stack: list[tuple[int, int, int]] = []
    for number, text in enumerate(code, start=1):
        indent = len(text) - len(text.lstrip())
        for column, char in enumerate(text, start=1):
            if char == "{":
                stack.append((number, column, indent))
            elif char == "}" and stack:
                same = [i for i, (_, _, level) in enumerate(stack) if level == indent]
                stack.pop(same[-1] if same and column == indent + 1 else -1)
    return stack[0][:2] if stack else None


def _non_ascii(code: list[str]) -> tuple[int, int, str] | None:
    for number, text in enumerate(code, start=1):
        for column, char in enumerate(text, start=1):
            if ord(char) > 127:
                return number, column, char
    return None


_REWORDED = {
    "#version must appear on the first line": " (only comments and blank lines may come before it)",
    "Illegal non-directive after #": " (a misspelled directive? GLSL knows #version, #define, #ifdef, #if, "
                                     "#else, #endif, #undef, #error, #pragma, #extension and #line)",
    "size mismatch for matrix multiplication": " (a mat4 multiplies a vec4: write `m * vec4(v, 1.0)` for a point, "
                                               "or `mat3(m) * v` for a direction)",
}


def _reword(text: str) -> str:
    """Mesa's terse messages with the usual cause added."""
    function = re.fullmatch(r"no function with name `(\w+)`", text)
    if function:
        name = function.group(1)
        hlsl = f": `{name}` is HLSL; in GLSL write {_HLSL_FUNCTIONS[name]}" if name in _HLSL_FUNCTIONS else ""
        return f"there is no function `{name}`{hlsl}"
    if text.startswith("assignment to read-only variable"):
        return text + (" (a fragment shader's `in` variables and all uniforms are read-only: copy the value into "
                       "a local variable and change that)")
    return text + _REWORDED.get(text, "")


def _syntax(m: CompilerMessage, text: str, column: int | None, code: list[str]) -> CompilerMessage | None:
    """A syntax error placed where the student must edit: the line that lacks a `;`, the unclosed `{`."""
    line = m.line
    code_line = code[line - 1] if line is not None and 1 <= line <= len(code) else None
    if text.startswith("syntax error, unexpected end of file") and (brace := _unclosed_brace(code)):
        return replace(m, line=brace[0], column=brace[1], text=f"this `{{` is never closed: add the missing `}}` "
                       f"(the compiler reached the end of the file: {text})")
    if code_line is None or column is None:
        return None
    token = re.match(r"\w+|\S", code_line[column - 1:])
    if not _SEMICOLON_EXPECTED.match(text):
        return replace(m, column=column, text=f"syntax error at `{token.group(0)}`: "
                       f"{text.removeprefix('syntax error, ')}") if token else None
    previous = _previous_code_line(code, line) if line is not None and not code_line[:column - 1].strip() else None
    if previous is not None:  # the unexpected token starts its line: the `;` belongs after the previous one
        return replace(m, line=previous, column=len(code[previous - 1].rstrip()) + 1,
                       text=f"missing `;` at the end of this line (the compiler stopped at line {line}: {text})")
    return replace(m, column=column, text=f"expected `;` before `{token.group(0)}` ({text})") if token else None


def _explain(m: CompilerMessage, code: list[str]) -> CompilerMessage:
    """One message in the student's terms: the right column, and the usual cause where Mesa is terse."""
    text = mesa_quotes(m.text)
    column = None
    if m.line is not None and 1 <= m.line <= len(code) and m.column is not None:
        column = source_column(code[m.line - 1], m.column)
    undeclared = re.fullmatch(r"`(\w+)` undeclared", text)
    if undeclared:
        return replace(m, column=column, text=f"`{undeclared.group(1)}` is not declared",
                       undeclared=undeclared.group(1))
    if text.startswith("syntax error"):
        placed = _syntax(m, text, column, code)
        if placed is not None:
            return placed
    return replace(m, column=column, text=_reword(text))


def _cascade(m: CompilerMessage, root_lines: set[int | None]) -> bool:
    """An error that only follows from an earlier one (an undeclared name makes an ``error`` type)."""
    if re.search(r"[(,]\s*error\s*[,)]|`error'", m.text):
        return True
    return m.line in root_lines and ("non-numeric" in m.text or "must be numeric" in m.text)


def explain_log(log: str, text: str, line_offset: int = 0) -> list[CompilerMessage]:
    """A failed stage's log as messages on the student's own lines, columns and words.

    Warnings are dropped (after an error they are echoes of it), and so are errors that only follow
    from an earlier one; a non-ASCII character, which stops Mesa's lexer, is reported as such.
    """
    code = blank_comments(text).split("\n")
    messages = [m for m in parse_log(log, line_offset) if m.severity == "error"]
    out: list[CompilerMessage] = []
    roots: set[int | None] = set()
    bad = _non_ascii(code)
    if bad is not None:
        line, column, char = bad
        out.append(CompilerMessage("error", line, column, f"`{char}` (U+{ord(char):04X}) is not allowed in GLSL "
                                   "code: names and operators must be ASCII (comments may use any character)"))
        messages = [m for m in messages if m.line != line]
    for m in messages:
        if _cascade(m, roots):
            continue
        explained = _explain(m, code)
        if explained.undeclared or explained.text.startswith("there is no function"):
            roots.add(m.line)
        out.append(explained)
    marker = hlsl_marker(text)
    if marker is not None and version_of(text).number is not None:
        out.insert(0, CompilerMessage("error", marker[1], None, hlsl_message(marker)))
    return out


# --- the source itself -----------------------------------------------------------------------------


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


def identifiers(text: str) -> set[str]:
    """Every word of the code that could be a name (for 'did you mean')."""
    return set(re.findall(r"\b[A-Za-z_]\w*\b", strip_comments(text)))


def source_line(text: str, line: int | None) -> str | None:
    """The student's line ``line`` (1-based), stripped of trailing space."""
    if line is None:
        return None
    lines = text.split("\n")
    return lines[line - 1].rstrip() if 1 <= line <= len(lines) else None
