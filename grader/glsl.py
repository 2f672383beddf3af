"""Reading GLSL source: one tokenizer, versions, declarations, the stage interface, and Mesa's messages."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import NamedTuple

_VERSION = re.compile(r"^[ \t]*#[ \t]*version[ \t]+(\d+)(?:[ \t]+(\w+))?", re.M)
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


# --- the tokenizer ---------------------------------------------------------------------------------
# Every scanner of student text reads these tokens, made in one pass.  Each alternative is possessive
# (it never gives back what it consumed), so a match costs what it consumes: lexing is linear, and so is
# every scanner below, which walks the tokens once (pathological inputs: tests/grader/test_scanner_fuzz.py).

_LEX = re.compile(
    r"(?P<space>[ \t\r\f\v]++)"
    r"|(?P<newline>\n)"
    r"|(?P<line_comment>//[^\n]*+)"
    r"|(?P<open_comment>/\*)"
    r"|(?P<word>[A-Za-z_][A-Za-z0-9_]*+)"
    r"|(?P<number>0[xX][0-9A-Fa-f]*+[uU]?+|[0-9]++(?:\.[0-9]*+)?+(?:[eE][-+]?+[0-9]++)?+[uUfFlL]*+"
    r"|\.[0-9]++(?:[eE][-+]?+[0-9]++)?+[fFlL]*+)"
    r"|(?P<punct>==|!=|<=|>=|&&|\|\||\^\^|\+\+|--|<<=?+|>>=?+|[-+*/%&|^]=|##|[^\n])"
)
_QUALIFIERS = ("uniform", "in", "out", "attribute", "varying")
_DECL_MODIFIERS = frozenset({"flat", "smooth", "noperspective", "centroid", "highp", "mediump", "lowp"})
_UNIFORM_MODIFIERS = frozenset({"highp", "mediump", "lowp", "precise", "invariant", "const"})
_ASSIGNMENTS = frozenset({"=", "+=", "-=", "*=", "/="})


class Token(NamedTuple):
    """One token of the code: ``word``, ``number``, ``punct`` or ``directive`` (a ``#`` opening a line)."""

    kind: str
    text: str
    start: int
    line: int


@dataclass(frozen=True)
class Lexed:
    """A source as tokens (comments left out) and the spans of its comments."""

    tokens: tuple[Token, ...]
    comments: tuple[tuple[int, int], ...]


class WorkMeter:
    """Counts the scanners' steps (tokenizer steps and tokens visited), which the fuzz tests bound.

    A measure for tests, never a limit: increments from several threads may be lost.
    """

    def __init__(self) -> None:
        self.steps = 0


METER = WorkMeter()


@lru_cache(maxsize=8)  # the few sources of the program being graded are read many times over
def tokenize(text: str) -> Lexed:
    """The source's tokens and comment spans, in one pass.

    An unclosed ``/*`` is not a comment (as before: the compiler reports it), so the code after it is
    still read; once one ``/*`` has no end, no later one has either.
    """
    tokens: list[Token] = []
    comments: list[tuple[int, int]] = []
    line, pos, steps, size = 1, 0, 0, len(text)
    line_start, closable = True, True
    match = _LEX.match
    while pos < size:
        m = match(text, pos)
        assert m is not None  # the last alternative takes any character but a newline
        kind, end = m.lastgroup, m.end()
        steps += 1
        if kind == "newline":
            line, line_start = line + 1, True
        elif kind == "line_comment":
            comments.append((pos, end))
        elif kind == "open_comment":
            close = text.find("*/", end) if closable else -1
            if closable:
                steps += (close if close >= 0 else size) - end
            if close < 0:
                closable = False
                tokens.append(Token("punct", "/", pos, line))
                pos, line_start = pos + 1, False
                continue
            end = close + 2
            comments.append((pos, end))
            line += text.count("\n", pos, end)
        elif kind != "space":
            directive = line_start and m.group() == "#"
            tokens.append(Token("directive" if directive else str(kind), m.group(), pos, line))
            line_start = False
        pos = end
    METER.steps += steps  # matches plus characters searched for comment ends: at most 2 per character
    return Lexed(tuple(tokens), tuple(comments))


def clear_caches() -> None:
    """Forget every cached token list and index (so a measurement of the work starts from nothing)."""
    for cached in (tokenize, _declarations, _written, _word_lines):
        cached.cache_clear()


def _code_tokens(text: str) -> tuple[Token, ...]:
    lexed = tokenize(text)
    METER.steps += len(lexed.tokens)  # the caller walks them once
    return lexed.tokens


def _replace_comments(text: str, blank: bool) -> str:
    comments = tokenize(text).comments
    if not comments:
        return text
    parts: list[str] = []
    last = 0
    for start, end in comments:
        comment = text[start:end]
        parts.append(text[last:start])
        parts.append(re.sub(r"[^\n]", " ", comment) if blank else "\n" * comment.count("\n") + " ")
        last = end
    parts.append(text[last:])
    return "".join(parts)


def strip_comments(text: str) -> str:
    """Remove comments while keeping every newline (so line numbers stay)."""
    return _replace_comments(text, blank=False)


def blank_comments(text: str) -> str:
    """Replace every comment character but newlines by a space (so lines and columns stay)."""
    return _replace_comments(text, blank=True)


def _next_of(tokens: Sequence[Token], texts: frozenset[str]) -> list[int]:
    """For each index, the index of the first token at or after it whose text is in ``texts`` (else len)."""
    out = [len(tokens)] * (len(tokens) + 1)
    for i in range(len(tokens) - 1, -1, -1):
        out[i] = i if tokens[i].text in texts else out[i + 1]
    METER.steps += len(tokens)
    return out


@dataclass(frozen=True)
class Declaration:
    """A global ``uniform``, ``in`` or ``out`` declaration of one name."""

    qualifier: str
    type: str
    name: str
    line: int
    location: int | None
    array: bool


def _layout_location(tokens: Sequence[Token]) -> int | None:
    """``location = N`` inside a ``layout(...)``."""
    for i in range(len(tokens) - 2):
        if tokens[i].text == "location" and tokens[i + 1].text == "=" and tokens[i + 2].kind == "number":
            digits = re.match(r"[0-9]+", tokens[i + 2].text)
            return int(digits.group()) if digits else None
    return None


def declarations(text: str) -> list[Declaration]:
    """Global interface declarations (comma lists split, arrays flagged), with 1-based lines.

    ``[layout(...)] [modifiers] uniform|in|out|attribute|varying [modifiers] TYPE names;`` where the names
    hold no ``{}()`` (a block or an initialiser with a call is not such a declaration).
    """
    return list(_declarations(text))


@lru_cache(maxsize=8)  # asked again for every message placed on a declaration
def _declarations(text: str) -> tuple[Declaration, ...]:
    tokens = _code_tokens(text)
    stops = _next_of(tokens, frozenset({";", "{", "}", "(", ")"}))
    layout_of = _layouts(tokens)
    out: list[Declaration] = []
    i, n = 0, len(tokens)
    while i < n:
        t = tokens[i]
        if t.kind != "word" or t.text not in _QUALIFIERS or (i and tokens[i - 1].text == "subroutine"):
            i += 1
            continue
        j = i + 1
        while j < n and tokens[j].text in _DECL_MODIFIERS:  # runs after different qualifiers never overlap
            j += 1
        end = stops[j + 1] if j + 1 <= n else n
        if j + 1 >= end or tokens[j].kind != "word" or end >= n or tokens[end].text != ";":
            i += 1
            continue
        out.extend(_declared(t, tokens[j].text, tokens[j + 1:end], _location(tokens, i, layout_of)))
        i = end + 1
    return tuple(out)


def _layouts(tokens: Sequence[Token]) -> dict[int, int]:
    """Index of each ``)`` that closes a ``layout(`` -> the index of that ``layout`` (the first since the
    previous ``)``: a layout's parentheses hold no ``)``)."""
    found: dict[int, int] = {}
    first: int | None = None
    for i, t in enumerate(tokens):
        if t.text == ")":
            if first is not None:
                found[i] = first
            first = None
        elif first is None and t.text == "layout" and i + 1 < len(tokens) and tokens[i + 1].text == "(":
            first = i
    METER.steps += len(tokens)
    return found


def _location(tokens: Sequence[Token], qualifier: int, layout_of: dict[int, int]) -> int | None:
    """The location of the ``layout(...)`` right before a qualifier (only modifiers between them)."""
    k = qualifier - 1
    while k >= 0 and tokens[k].text in _DECL_MODIFIERS:  # the run belongs to this qualifier alone
        k -= 1
    if k < 0 or k not in layout_of:
        return None
    return _layout_location(tokens[layout_of[k] + 2:k])  # each `)` serves one qualifier at most


def _declared(qualifier: Token, type_: str, names: Sequence[Token], location: int | None) -> list[Declaration]:
    out: list[Declaration] = []
    for part in _split(names, ","):
        before = _split(part, "=")[0]
        if before and before[0].kind in ("word", "number"):
            out.append(Declaration(qualifier.text, type_, before[0].text, qualifier.line, location,
                                   any(t.text == "[" for t in before)))
    return out


def _split(tokens: Sequence[Token], separator: str) -> list[Sequence[Token]]:
    """The tokens cut at every token ``separator`` (a ``=`` also cuts at ``==``, ``<=``… as text would)."""
    parts: list[Sequence[Token]] = []
    start = 0
    for i, t in enumerate(tokens):
        if t.text == separator or (separator == "=" and "=" in t.text):
            parts.append(tokens[start:i])
            start = i + 1
    parts.append(tokens[start:])
    return parts


def declared_uniform_names(text: str) -> tuple[str, ...]:
    """Names of the uniforms a source declares: comma lists, initialisers and block members included."""
    tokens = _code_tokens(text)
    head_stop = _next_of(tokens, frozenset({";", "{"}))
    semicolon = _next_of(tokens, frozenset({";"}))
    brace = _next_of(tokens, frozenset({"}"}))
    names: list[str] = []
    i, n = 0, len(tokens)
    while i < n:
        if tokens[i].kind != "word" or tokens[i].text != "uniform":
            i += 1
            continue
        stop = head_stop[i + 1]
        if stop >= n:
            break  # no `;` after it, so none after any later `uniform` either
        if tokens[stop].text == ";":
            names.extend(_declarator_names(tokens[i + 1:stop]))
            i = stop + 1
            continue
        close = brace[stop + 1]
        end = semicolon[close + 1] if close < n else n
        if end < n:  # uniform Block { members; } instance;
            for member in _split(tokens[stop + 1:close], ";"):
                names.extend(_declarator_names(member))
        else:  # a `{` never closed, or no `;` after its `}`: the head is all there is
            end = semicolon[stop]
            if end >= n:
                break
            names.extend(_declarator_names(tokens[i + 1:stop]))
        i = end + 1
    return tuple(names)


def _declarator_names(tokens: Sequence[Token]) -> list[str]:
    """The declared names of ``[modifiers] type a, b[2], c = vec3(1, 2, 3)``."""
    depth = [0] * (len(tokens) + 1)  # a difference array: tokens inside balanced (...) are dropped
    opened: list[int] = []
    for i, t in enumerate(tokens):
        if t.text == "(":
            opened.append(i)
        elif t.text == ")" and opened:
            depth[opened.pop()] += 1
            depth[i + 1] -= 1
    kept: list[Token] = []
    level, bracket = 0, -1  # inside [...] up to its first `]`; an unclosed `[` is kept
    closing = _next_of(tokens, frozenset({"]"}))
    for i, t in enumerate(tokens):
        level += depth[i]
        if level or i <= bracket:
            continue
        if t.text == "[" and closing[i] < len(tokens):
            bracket = closing[i]
            continue
        kept.append(t)
    METER.steps += 2 * len(tokens)
    parts = _split(kept, ",")
    first = [t.text for t in _split(parts[0], "=")[0] if t.kind == "word" and t.text not in _UNIFORM_MODIFIERS]
    if len(first) < 2:
        return []
    names = [first[-1]]
    for part in parts[1:]:
        word = next((t.text for t in _split(part, "=")[0] if t.kind == "word"), None)
        if word:
            names.append(word)
    return names


def code_without_uniforms(text: str) -> str:
    """The code without comments and ``uniform …;`` declarations: what the shader computes with."""
    tokens = _code_tokens(text)
    semicolon = _next_of(tokens, frozenset({";"}))
    cuts: list[tuple[int, int]] = []
    i, n = 0, len(tokens)
    while i < n:
        if tokens[i].kind == "word" and tokens[i].text == "uniform":
            end = semicolon[i]
            if end >= n:
                break
            cuts.append((tokens[i].start, tokens[end].start + 1))
            i = end
        i += 1
    if not cuts:
        return strip_comments(text)
    parts: list[str] = []  # cut in the original (no cut falls inside a comment), then strip
    last = 0
    for start, end in cuts:
        parts.extend((text[last:start], " "))
        last = end
    parts.append(text[last:])
    return strip_comments("".join(parts))


def has_code(text: str) -> bool:
    """Whether anything but comments and white space is left."""
    return bool(tokenize(text).tokens)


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
    columns, first_space = _mesa_columns(code_line)
    if mesa_column < 1:
        return first_space
    if mesa_column < len(columns):
        return columns[mesa_column]
    return len(code_line.rstrip()) + 1 if mesa_column == len(columns) else None


@lru_cache(maxsize=64)  # Mesa may report thousands of errors on one long line
def _mesa_columns(code_line: str) -> tuple[tuple[int, ...], int | None]:
    """Mesa's position -> the student's column (index 0 unused), and where the first space run starts."""
    columns = [0]
    first_space: int | None = None
    i = 0
    while i < len(code_line):
        if code_line[i].isspace():
            start = i
            while i < len(code_line) and code_line[i].isspace():
                i += 1
            columns.append(start + 1)
            first_space = start + 1 if first_space is None else first_space
            continue
        columns.extend([i + 1] * len(code_line[i].encode("utf-8")))
        i += 1
    METER.steps += len(code_line) + 1
    return tuple(columns), first_space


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
    opened: list[tuple[int, int]] = []  # every `{` as (line, column)
    closed: list[bool] = []
    stack: list[int] = []  # indices into ``opened``; closed ones are dropped when they surface
    by_indent: dict[int, list[int]] = {}
    for number, text in enumerate(code, start=1):
        indent = len(text) - len(text.lstrip())
        for column, char in enumerate(text, start=1):
            if char == "{":
                stack.append(len(opened))
                by_indent.setdefault(indent, []).append(len(opened))
                opened.append((number, column))
                closed.append(False)
            elif char == "}":
                same = _top_open(by_indent.get(indent, []), closed) if column == indent + 1 else None
                chosen = same if same is not None else _top_open(stack, closed)
                if chosen is not None:
                    closed[chosen] = True
    # Each index is pushed once on each list and dropped once: linear however the braces nest.
    METER.steps += sum(len(text) + 1 for text in code) + 2 * len(opened)
    return next((opened[i] for i, done in enumerate(closed) if not done), None)


def _top_open(indices: list[int], closed: list[bool]) -> int | None:
    while indices and closed[indices[-1]]:
        indices.pop()
    return indices[-1] if indices else None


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
    """Whether ``name`` is assigned anywhere in the source (``name``, ``name[i]`` or ``name.xyz`` then ``=``)."""
    return name in _written(text)


@lru_cache(maxsize=8)
def _written(text: str) -> frozenset[str]:
    """Every name the source assigns, in one pass (callers ask about many names of one source)."""
    tokens = _code_tokens(text)
    closing = _next_of(tokens, frozenset({"]"}))
    n = len(tokens)
    found: set[str] = set()
    for i, t in enumerate(tokens):
        if t.kind != "word":
            continue
        k = i + 1
        if k < n and tokens[k].text == "[" and closing[k] < n:
            k = closing[k] + 1
        if k + 1 < n and tokens[k].text == "." and tokens[k + 1].kind in ("word", "number"):
            k += 2
        if k < n and tokens[k].text in _ASSIGNMENTS:
            found.add(t.text)
    return frozenset(found)


def uses_variable(text: str, name: str, declared_line: int) -> bool:
    """Whether ``name`` appears anywhere but on its declaration line."""
    return any(line != declared_line for line in _word_lines(text).get(name, ()))


@lru_cache(maxsize=8)
def _word_lines(text: str) -> dict[str, tuple[int, ...]]:
    """Each word -> the first two lines it appears on (enough to tell 'elsewhere than line N')."""
    lines: dict[str, tuple[int, ...]] = {}
    for t in _code_tokens(text):
        if t.kind == "word":
            seen = lines.get(t.text, ())
            if len(seen) < 2 and t.line not in seen:
                lines[t.text] = (*seen, t.line)
    return lines


def identifiers(text: str) -> set[str]:
    """Every word of the code that could be a name (for 'did you mean')."""
    return {t.text for t in _code_tokens(text) if t.kind == "word"}


def parameterless_functions(text: str) -> list[str]:
    """Names of the functions defined as ``void NAME()`` or ``void NAME(void)``."""
    tokens = _code_tokens(text)
    found = []
    for i in range(len(tokens) - 3):
        if tokens[i].text != "void" or tokens[i + 1].kind != "word" or tokens[i + 2].text != "(":
            continue
        k = i + 4 if tokens[i + 3].text == "void" else i + 3
        if k + 1 < len(tokens) and tokens[k].text == ")" and tokens[k + 1].text == "{":
            found.append(tokens[i + 1].text)
    return found


def source_line(text: str, line: int | None) -> str | None:
    """The student's line ``line`` (1-based), stripped of trailing space."""
    if line is None:
        return None
    lines = text.split("\n")
    return lines[line - 1].rstrip() if 1 <= line <= len(lines) else None


# --- which stage a source is -----------------------------------------------------------------------

# Built-in names only one stage may use.
_FRAGMENT_ONLY = frozenset({"gl_FragColor", "gl_FragData", "gl_FragCoord", "gl_FrontFacing", "gl_PointCoord",
                            "gl_FragDepth", "discard", "dFdx", "dFdy", "fwidth"})
_VERTEX_ONLY = frozenset({"gl_VertexID", "gl_InstanceID", "attribute"})


@dataclass(frozen=True)
class StageGuess:
    """The stage a source's code shows (None when it shows none, or both) and the evidence, in words."""

    stage: str | None
    reason: str


def stage_of(text: str) -> StageGuess:
    """Whether the code is a vertex or a fragment shader: a write to ``gl_Position`` makes a vertex
    shader; a fragment-only built-in (``gl_FragColor``, ``discard``, ``dFdx``…) or, without any
    ``gl_Position``, an ``out vec4`` makes a fragment shader."""
    tokens = _code_tokens(text)
    words = {t.text for t in tokens if t.kind == "word"}
    vertex: list[str] = []
    fragment: list[str] = []
    if writes_variable(text, "gl_Position"):
        vertex.append("it writes gl_Position")
    if used := sorted(words & _VERTEX_ONLY):
        vertex.append(f"it uses {', '.join(used)}")
    if used := sorted(words & _FRAGMENT_ONLY):
        fragment.append(f"it uses {', '.join(used)}")
    colour = next((d for d in declarations(text) if d.qualifier == "out" and d.type == "vec4"), None)
    if colour is not None and "gl_Position" not in words:
        fragment.append(f"it declares `out vec4 {colour.name}` and no gl_Position")
    if vertex and fragment:
        return StageGuess(None, f"{' and '.join(vertex)}, like a vertex shader, but {' and '.join(fragment)}, "
                          "like a fragment shader")
    if vertex or fragment:
        return StageGuess("vertex" if vertex else "fragment", " and ".join(vertex or fragment))
    return StageGuess(None, "it neither writes gl_Position nor declares an `out vec4` colour")
