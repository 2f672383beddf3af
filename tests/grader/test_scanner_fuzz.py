"""Every scanner of student text stays linear on hostile input: bounded by a step count, and a whole batch
of 64 KiB pathological sources by a CPU-time limit in a subprocess (never by a clock in the test).

The pathological shapes are the ones that froze the service (``uniform uniform …`` without a ``;`` made
the old uniform regex cubic) and their relatives: long runs of keywords, unclosed comments, deep ``#if``
nesting, huge macros, very long lines and words, and many unclosed ``{``, ``(`` and ``[``.
"""

from __future__ import annotations

import resource
import subprocess
import sys
from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grader import glsl
from grader.errors import SubmissionError
from grader.extract import identify
from grader.sprj import declared_uniforms
from grader.submission import SourceFile, load_submission_bytes

from ..conftest import ROOT

STARTER = SourceFile("starter.vert", "#version 330 core\nout vec3 v_position;\nout vec3 v_normal;\n")
# Mesa's message that sends the grader looking for the unclosed `{` (a scan of every character).
END_OF_FILE = "0:3(1): error: syntax error, unexpected end of file\n"


def _repeat(unit: str) -> Callable[[int], str]:
    return lambda size: unit * max(1, size // len(unit))


def _numbered(pattern: str) -> Callable[[int], str]:
    def make(size: int) -> str:
        parts, total, i = [], 0, 0
        while total < size:
            part = pattern.format(i=i)
            parts.append(part)
            total, i = total + len(part), i + 1
        return "".join(parts)
    return make


def _nested_ifs(size: int) -> str:
    depth = max(1, size // 16)
    return "#if 1\n" * depth + "uniform vec3 a;\n" + "#endif\n" * depth


def _huge_macro(size: int) -> str:
    return "#define BIG " + "uniform (" * max(1, size // 9) + "\nvoid main() { }\n"


def _macro_lines(size: int) -> str:
    return "#define M(x) \\\n" + "  uniform x in out \\\n" * max(1, size // 22) + "\n"


def _dead_block(size: int) -> str:
    body = _numbered("uniform float f{i}; in vec3 v{i}; out vec4 o{i}\n")(size)  # no `;` after the outs
    return "#version 330\n#if 0\n" + body + "#endif\nout vec4 c;\nvoid main() { c = vec4(1); }\n"


def _parens(size: int) -> str:
    half = max(1, size // 2)
    return "uniform vec3 a = " + "(" * half + ")" * half + ";"


PATHOLOGICAL: dict[str, Callable[[int], str]] = {
    "uniform without ;": _repeat("uniform "),
    "uniform block heads": _repeat("uniform B { "),
    "in out runs": _repeat("in out flat "),
    "layout( unclosed": _repeat("layout("),
    "layout(location) runs": _repeat("layout(location = 0) "),
    "void heads": _repeat("void f( "),
    "unclosed /*": _repeat("/* "),
    "one long comment": lambda size: "/*" + "*" * size,
    "comment closers": _repeat("*/ /"),
    "line comments": _repeat("// uniform\n"),
    "nested #if": _nested_ifs,
    "huge macro": _huge_macro,
    "continued macro": _macro_lines,
    "dead #if 0 block": _dead_block,
    "long line": _repeat("x"),
    "long identifier": lambda size: "uniform vec3 " + "a" * size + ";",
    "open braces": _repeat("{"),
    "braces in and out": lambda size: "{" * (size // 2) + "}" * (size // 2),
    "open parens": _repeat("("),
    "nested parens": _parens,
    "open brackets": lambda size: "uniform vec3 a" + "[" * size + ";",
    "indexed names": _repeat("a[ "),
    "assignments": _repeat("a.x = "),
    "declarations": _numbered("in float a{i};\n"),
    "comma list": lambda size: "uniform float " + _numbered("a{i}, ")(size) + "z;",
    "newlines": _repeat("\n"),
    "gl_Position writes": _repeat("gl_Position = "),
}


def _submission(text: str) -> object:
    """The text uploaded as a fragment shader beside a vertex shader, and as a file of unknown stage."""
    results: list[object] = []
    for files in ([("a.frag", text.encode()), ("b.vert", text.encode())], [("shader.glsl", text.encode())]):
        try:
            results.append(load_submission_bytes(files, STARTER, lambda name: name.startswith("light")))
        except SubmissionError as exc:  # refusing is fine; hanging is not
            results.append(exc.text)
    return results


def _errors_along_line_1(text: str) -> str:
    """A log as Mesa writes it for a line full of undeclared names: one error every 8 columns."""
    width = len(text.split("\n", 1)[0])
    return "".join(f"0:1({column}): error: `a` undeclared\n" for column in range(1, width + 1, 8))


ENTRY_POINTS: dict[str, Callable[[str], Any]] = {
    "strip_comments": glsl.strip_comments,
    "blank_comments": glsl.blank_comments,
    "declarations": glsl.declarations,
    "declared_uniforms": declared_uniforms,
    "code_without_uniforms": glsl.code_without_uniforms,
    "writes_variable": lambda text: glsl.writes_variable(text, "a"),
    "uses_variable": lambda text: glsl.uses_variable(text, "a", 1),
    "identifiers": glsl.identifiers,
    "has_code": glsl.has_code,
    "parameterless_functions": glsl.parameterless_functions,
    "stage_of": glsl.stage_of,
    "version_problem": glsl.version_problem,
    "explain_log": lambda text: glsl.explain_log(END_OF_FILE, text),
    "explain_log, an error every 8 columns": lambda text: glsl.explain_log(_errors_along_line_1(text), text),
    "load_submission_bytes": _submission,
}
# Tokenizer steps (at most 2 per character) plus each scanner's few walks over the tokens (8 at most
# today); reading a whole submission runs many scanners, twice here (as a pair and as one unknown file).
STEPS_PER_CHARACTER = 12
SUBMISSION_STEPS_PER_CHARACTER = 48


def bound(entry: str, text: str) -> int:
    """The most steps ``entry`` may take on ``text``."""
    factor = SUBMISSION_STEPS_PER_CHARACTER if entry == "load_submission_bytes" else STEPS_PER_CHARACTER
    return factor * len(text) + 64


def steps_of(entry: Callable[[str], Any], text: str) -> int:
    """The scanners' steps for one call, from cold caches."""
    glsl.clear_caches()
    before = glsl.METER.steps
    entry(text)
    return glsl.METER.steps - before


CASES = [pytest.param(case, entry, id=f"{case}-{entry}") for case in PATHOLOGICAL for entry in ENTRY_POINTS]


@pytest.mark.parametrize(("case", "entry"), CASES)
def test_steps_are_bounded_by_the_length_and_grow_linearly(case: str, entry: str) -> None:
    small, large = PATHOLOGICAL[case](4096), PATHOLOGICAL[case](8192)
    small_steps, large_steps = steps_of(ENTRY_POINTS[entry], small), steps_of(ENTRY_POINTS[entry], large)
    assert large_steps <= bound(entry, large)
    # Twice the input, at most about twice the work (a quadratic scanner would take four times).
    assert large_steps <= 2.2 * small_steps * len(large) / (2 * len(small)) + 64


def test_the_tokenizer_counts_its_steps() -> None:
    """The bound above measures something: lexing a source costs steps in proportion to it."""
    text = "uniform vec3 light_dir; // the light\n" * 100
    assert len(text) // 8 <= steps_of(glsl.tokenize, text) <= 2 * len(text)


def _run_batch(size: int, cpu_seconds: int) -> None:
    """Every entry point on every pathological source of ``size`` characters, within ``cpu_seconds`` of CPU."""
    resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds))
    for make in PATHOLOGICAL.values():
        text = make(size)
        for entry in ENTRY_POINTS.values():
            entry(text)
    for name in ("a_1_" * (size // 4), "x" * size + "_1_assignsubmission_file_", "a_" + "1" * size):
        identify(name)


def test_a_batch_of_64_kib_pathological_sources_finishes_within_a_cpu_limit() -> None:
    # CPU time, not wall time: the limit holds however loaded the machine is. The batch takes ~3 s of
    # CPU; the old uniform regex alone needed minutes on a tenth of this.
    code = "from tests.grader.test_scanner_fuzz import _run_batch; _run_batch(65536, 60)"
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr[-2000:]


# Random sources built from the pieces scanners care about.
PIECES = ["uniform", "in", "out", "layout", "(", ")", "{", "}", "[", "]", ";", ",", "=", "==", ".", "/*", "*/",
          "//", "\n", " ", "#", "#if 0\n", "#endif\n", "location", "0", "vec3", "vec4", "float", "a", "b",
          "gl_Position", "discard", "void", "main", "flat", "subroutine", "é", "\t"]
# Derandomised and without an example database: the same examples on every run, nothing written.
FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None)
SOURCES = st.lists(st.sampled_from(PIECES), max_size=400).map(" ".join) | st.text(max_size=400)


@FUZZ
@given(SOURCES)
def test_random_sources_are_scanned_within_the_step_bound(text: str) -> None:
    for name, entry in ENTRY_POINTS.items():
        assert steps_of(entry, text) <= bound(name, text)


@FUZZ
@given(SOURCES)
def test_comment_removal_keeps_lines_and_columns(text: str) -> None:
    assert glsl.strip_comments(text).count("\n") == text.count("\n")
    blanked = glsl.blank_comments(text)
    assert len(blanked) == len(text) and [i for i, c in enumerate(blanked) if c == "\n"] == \
        [i for i, c in enumerate(text) if c == "\n"]


@FUZZ
@given(SOURCES)
def test_declarations_are_on_lines_of_the_source_and_name_words_of_it(text: str) -> None:
    words = glsl.identifiers(text)
    lines = text.count("\n") + 1
    for d in glsl.declarations(text):
        assert 1 <= d.line <= lines and d.qualifier in ("uniform", "in", "out", "attribute", "varying")
        assert d.name in words or d.name.isdigit()
    assert set(declared_uniforms(text)) <= words


# What the scanners read (the linear rewrite keeps what the regexes read).


def test_code_without_uniforms_drops_declarations_and_comments_but_keeps_the_code() -> None:
    text = "uniform vec3 point_light_pos; // point light\nuniform float k, s;\nvoid main() { c = k * half_v; }\n"
    code = glsl.code_without_uniforms(text)
    assert "point" not in code and "uniform" not in code and "c = k * half_v;" in code
    assert glsl.code_without_uniforms("uniform uniform vec3 a") == "uniform uniform vec3 a"  # no `;`: kept


def test_declared_uniforms_reads_blocks_and_skips_an_unclosed_head() -> None:
    text = "uniform Light { vec3 dir; vec3 color; } light;\nuniform mat4 m[2], n = mat4(1.0);\nuniform vec3 x"
    assert declared_uniforms(text) == ("dir", "color", "m", "n")


def test_declarations_take_a_layout_location_across_modifiers_only() -> None:
    text = "layout(location = 1) flat in vec3 a;\nlayout(location = 2) uniform B { float f; };\nin vec3 b;\n"
    assert [(d.name, d.location, d.line) for d in glsl.declarations(text)] == [("a", 1, 1), ("b", None, 3)]


@pytest.mark.parametrize(("code", "stage"), [
    ("void main() { gl_Position = vec4(0); }", "vertex"),
    ("out vec4 c; void main() { c = vec4(1); }", "fragment"),
    ("void main() { gl_FragColor = vec4(1); }", "fragment"),
    ("attribute vec3 p; void main() { }", "vertex"),
    ("out vec4 c; void main() { gl_Position.x = 1.0; c = vec4(1); }", "vertex"),
    ("void f() { }", None),
    ("void main() { gl_Position = vec4(0); discard; }", None),
])
def test_stage_of_reads_the_stage_from_the_code(code: str, stage: str | None) -> None:
    assert glsl.stage_of("#version 330 core\n" + code).stage == stage
