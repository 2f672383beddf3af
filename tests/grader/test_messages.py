"""What a student is told about compile, link and interface problems: the file, the line, the fix.

Every case is graded for real (the session grader, Mesa), and the assertions read the result document.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from grader.glsl import blank_comments, explain_log, source_column

from ..conftest import ROOT, STARTER

Grade = Callable[..., dict[str, Any]]
Write = Callable[..., Path]

EXAMPLE = ROOT / "examples" / "submission"

# The handout's Phong (no point light): ambient, diffuse and specular pass.
PHONG = """\
#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 L = normalize(light_dir);
    vec3 R = reflect(-L, N);
    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(dot(N, L), 0.0) * light_color;
    vec3 specular = k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    frag_color = vec4(ambient + diffuse + specular, 1.0);
}
"""
CORE = ("ambient", "diffuse", "specular")


def edit(text: str, *changes: tuple[str, str]) -> str:
    """``text`` with each (old, new) replaced; every ``old`` must be there."""
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    return text


def line_of(text: str, snippet: str) -> int:
    """The 1-based line of the first line containing ``snippet``."""
    return next(n for n, line in enumerate(text.split("\n"), start=1) if snippet in line)


def passed(doc: dict[str, Any]) -> dict[str, bool]:
    return {t["id"]: t["passed"] for t in doc["tasks"]}


def task_text(doc: dict[str, Any], task: str) -> str:
    return " ".join(next(t for t in doc["tasks"] if t["id"] == task)["messages"])


def of(doc: dict[str, Any], severity: str, file: str | None = None) -> list[dict[str, Any]]:
    return [m for m in doc["messages"] if m["severity"] == severity and (file is None or m.get("file") == file)]


def one(doc: dict[str, Any], severity: str, needle: str) -> dict[str, Any]:
    found = [m for m in of(doc, severity) if needle in m["text"]]
    assert len(found) == 1, doc["messages"]
    return found[0]


# --- compile errors --------------------------------------------------------------------------------


def test_missing_semicolon_is_placed_at_the_end_of_the_line_that_lacks_it(write_program: Write,
                                                                          grade: Grade) -> None:
    # Mesa reports the next token (two lines further down, past a blank line): the student needs this line.
    broken = edit(PHONG, ("    vec3 L = normalize(light_dir);\n", "    vec3 L = normalize(light_dir)\n\n"))
    doc = grade(write_program(broken))
    assert doc["status"] == "compile_error"
    [error] = of(doc, "error")
    line = line_of(broken, "vec3 L = normalize(light_dir)")
    assert (error["file"], error["line"]) == ("phong.frag", line)
    assert error["column"] == len("    vec3 L = normalize(light_dir)") + 1
    assert error["source_line"] == "    vec3 L = normalize(light_dir)"
    assert "missing `;`" in error["text"]
    assert all(t["points"] == 0 for t in doc["tasks"])


def test_an_error_in_each_stage_names_each_file(write_program: Write, grade: Grade) -> None:
    vertex = edit(STARTER.read_text(), ("    v_position = world.xyz;", "    v_position = world.xyz"))
    fragment = edit(PHONG, ("frag_color = vec4(ambient + diffuse + specular, 1.0);",
                            "frag_color = vec4(ambient + diffuse + specular 1.0);"))
    doc = grade(write_program(fragment, vertex))
    assert doc["status"] == "compile_error"
    by_file = {m["file"]: m for m in of(doc, "error")}
    assert set(by_file) == {"phong.vert", "phong.frag"}, doc["messages"]
    assert by_file["phong.vert"]["line"] == line_of(vertex, "v_position = world.xyz")
    assert by_file["phong.vert"]["source_line"] == "    v_position = world.xyz"
    assert by_file["phong.frag"]["line"] == line_of(fragment, "specular 1.0")
    assert by_file["phong.frag"]["column"] == fragment.split("\n")[by_file["phong.frag"]["line"] - 1].index("1.0") + 1


def test_a_stage_with_an_unsupported_version_does_not_hide_the_other_stages_errors(write_program: Write,
                                                                                   grade: Grade) -> None:
    vertex = edit(STARTER.read_text(), ("#version 330 core", "#version 120"))
    fragment = edit(PHONG, ("vec3 R = reflect(-L, N);", "vec3 R = reflect(-L, N)"))
    doc = grade(write_program(fragment, vertex))
    assert doc["status"] == "compile_error"
    by_file = {m["file"]: m for m in of(doc, "error")}
    assert by_file["phong.vert"]["line"] == 1 and "'#version 330 core'" in by_file["phong.vert"]["text"]
    assert by_file["phong.frag"]["line"] == line_of(fragment, "vec3 R = reflect(-L, N)")


def test_an_undeclared_name_points_at_it_and_suggests_the_declared_uniform(write_program: Write,
                                                                           grade: Grade) -> None:
    broken = edit(PHONG, ("vec3 L = normalize(light_dir);", "vec3 L = normalize(lightDirection);"))
    doc = grade(write_program(broken))
    assert doc["status"] == "compile_error"
    [error] = of(doc, "error")  # Mesa's follow-up "no matching function for normalize(error)" is dropped
    line = line_of(broken, "lightDirection")
    assert (error["file"], error["line"]) == ("phong.frag", line)
    assert error["column"] == broken.split("\n")[line - 1].index("lightDirection") + 1
    assert error["source_line"] == "    vec3 L = normalize(lightDirection);"
    assert "`lightDirection` is not declared" in error["text"] and "`light_dir`" in error["text"]


def test_a_missing_version_is_assumed_and_lines_stay_the_students(write_program: Write, grade: Grade) -> None:
    broken = edit(PHONG, ("#version 330 core\n", ""), ("vec3 R = reflect(-L, N);", "vec3 R = reflect(-L, N)"))
    doc = grade(write_program(broken))
    assert doc["status"] == "compile_error"
    assert one(doc, "warning", "#version")["line"] == 1
    [error] = of(doc, "error")
    assert error["line"] == line_of(broken, "vec3 R = reflect(-L, N)")
    assert error["source_line"] == "    vec3 R = reflect(-L, N)"


def test_a_utf8_byte_order_mark_is_accepted(write_program: Write, grade: Grade) -> None:
    doc = grade(write_program("\ufeff" + PHONG, "\ufeff" + STARTER.read_text()))
    assert doc["status"] == "graded"
    assert all(passed(doc)[t] for t in CORE), doc["tasks"]
    assert not of(doc, "error") and not of(doc, "warning")


def test_crlf_line_endings_are_graded(write_program: Write, grade: Grade) -> None:
    doc = grade(write_program(PHONG.replace("\n", "\r\n"), STARTER.read_text().replace("\n", "\r\n")))
    assert doc["status"] == "graded"
    assert all(passed(doc)[t] for t in CORE), doc["tasks"]


def test_crlf_line_endings_keep_error_lines(write_program: Write, grade: Grade) -> None:
    broken = edit(PHONG, ("vec3 R = reflect(-L, N);", "vec3 R = reflect(-L, N)"))
    doc = grade(write_program(broken.replace("\n", "\r\n")))
    [error] = of(doc, "error")
    assert error["line"] == line_of(broken, "vec3 R = reflect(-L, N)")
    assert error["source_line"] == "    vec3 R = reflect(-L, N)"


HLSL = """\
cbuffer cbPerFrame : register(b0)
{
    float3 lightDir;
};

float4 main(float4 position : SV_POSITION, float3 normal : NORMAL) : SV_Target
{
    return float4(saturate(dot(normal, lightDir)) * float3(1, 1, 1), 1);
}
"""


@pytest.mark.parametrize(("source", "line", "says"), [
    ("// Exercise 4\n" + edit(PHONG, ("#version 330 core", "#version 120")), 2, ("older", "'#version 330 core'")),
    (edit(PHONG, ("#version 330 core", "#version 300 es")), 1, ("GLSL ES", "'#version 330 core'")),
    (edit(PHONG, ("#version 330 core", "#version 460")), 1, ("newer", "'#version 450 core'")),
    (edit(PHONG, ("#version 330 core", "#version 330 compatibility")), 1, ("compatibility", "'#version 330 core'")),
    (HLSL, 1, ("HLSL", "float4", "'#version 330 core'")),
], ids=["120", "300es", "460", "compatibility", "hlsl"])
def test_unsupported_languages_say_what_to_change(source: str, line: int, says: tuple[str, ...],
                                                  write_program: Write, grade: Grade) -> None:
    doc = grade(write_program(source))
    assert doc["status"] == "compile_error"
    [error] = of(doc, "error")
    assert (error["file"], error["line"]) == ("phong.frag", line)
    assert error["source_line"] == source.split("\n")[line - 1]
    for needle in says:
        assert needle in error["text"]


def test_hlsl_behind_a_version_line_is_recognised(write_program: Write, grade: Grade) -> None:
    source = "#version 330 core\n" + HLSL
    doc = grade(write_program(source))
    assert doc["status"] == "compile_error"
    hlsl = one(doc, "error", "HLSL")
    assert (hlsl["line"], hlsl["source_line"]) == (2, "cbuffer cbPerFrame : register(b0)")
    assert "`cbuffer`" in hlsl["text"]


# --- the stage interface and link errors -----------------------------------------------------------


def test_a_fragment_input_the_vertex_shader_never_writes_is_a_link_error(write_program: Write,
                                                                         grade: Grade) -> None:
    broken = edit(PHONG, ("in vec3 v_normal;", "in vec3 v_norm;"), ("normalize(v_normal)", "normalize(v_norm)"))
    doc = grade(write_program(broken))
    assert doc["status"] == "link_error"
    [error] = of(doc, "error")
    assert (error["file"], error["line"]) == ("phong.frag", line_of(broken, "in vec3 v_norm;"))
    assert error["source_line"] == "in vec3 v_norm;"
    assert "`v_norm`" in error["text"] and "did you mean `v_normal`" in error["text"]


def test_a_vertex_output_never_assigned_is_a_warning(write_program: Write, grade: Grade) -> None:
    vertex = edit(STARTER.read_text(), ("    v_normal = mat3(matGeo) * normal;\n", ""))
    doc = grade(write_program(PHONG, vertex))
    assert doc["status"] == "graded"
    warning = one(doc, "warning", "`v_normal`")
    assert (warning["file"], warning["line"]) == ("phong.vert", line_of(vertex, "out vec3 v_normal;"))
    assert "never assigned" in warning["text"]


@pytest.mark.parametrize(("fragment", "file", "snippet", "says"), [
    (edit(PHONG, ("void main()", "void mian()")), "phong.frag", "void mian()", ("no `main`", "`mian`")),
    (edit(PHONG, ("in vec3 v_normal;", "in vec4 v_normal;"), ("normalize(v_normal)", "normalize(v_normal.xyz)")),
     "phong.frag", "in vec4 v_normal;", ("`v_normal`", "vec4", "vec3", "same type")),
    (edit(PHONG, ("in vec3 v_normal;", "flat in vec3 v_normal;")), "phong.frag", "flat in vec3 v_normal;",
     ("`v_normal`", "interpolation")),
], ids=["no-main", "type-mismatch", "interpolation-mismatch"])
def test_link_errors_are_readable_and_placed(fragment: str, file: str, snippet: str, says: tuple[str, ...],
                                             write_program: Write, grade: Grade) -> None:
    doc = grade(write_program(fragment))
    assert doc["status"] == "link_error"
    [error] = of(doc, "error")
    assert (error["file"], error["line"]) == (file, line_of(fragment, snippet))
    for needle in says:
        assert needle in error["text"]
    assert "'" not in error["text"].replace("grader's", "")  # Mesa's `name' quoting is rewritten


# --- uniforms --------------------------------------------------------------------------------------


def test_aliases_vec4_uniforms_and_unused_ones_are_noted_and_graded(write_program: Write, grade: Grade) -> None:
    source = edit(PHONG,
                  ("uniform vec3 camera_pos;", "uniform vec4 camera_pos;"),
                  ("camera_pos - v_position", "camera_pos.xyz - v_position"),
                  ("uniform vec3 light_dir;", "uniform vec4 uLightDir;"),
                  ("normalize(light_dir)", "normalize(uLightDir.xyz)"),
                  ("uniform vec3 k_d;", "uniform vec3 Kd;\nuniform vec3 rim_color;"),
                  ("k_d *", "Kd *"),
                  ("uniform vec3 light_color;", "uniform vec3 lightColor;"),
                  ("* light_color", "* lightColor"))
    doc = grade(write_program(source))
    assert doc["status"] == "graded"
    assert all(passed(doc)[t] for t in CORE), doc["tasks"]
    for name, canonical in (("uLightDir", "light_dir"), ("Kd", "k_d"), ("lightColor", "light_color")):
        note = one(doc, "info", f"`{name}` read as `{canonical}`")
        assert (note["file"], note["line"]) == ("phong.frag", line_of(source, f" {name};"))
        assert note["source_line"].endswith(f" {name};")
    for name in ("camera_pos", "uLightDir"):
        assert "vec4" in one(doc, "info", f"`{name}` is a vec4")["text"]
    unused = one(doc, "info", "`rim_color`")
    assert "never used" in unused["text"] and unused["line"] == line_of(source, "rim_color")
    assert doc["programs"][0]["bindings"]["uLightDir"] == "light_dir"


def test_unknown_and_wrongly_typed_uniforms_are_named_and_grading_goes_on(write_program: Write,
                                                                          grade: Grade) -> None:
    source = edit(PHONG, ("uniform vec3 light_dir;", "uniform vec3 uLight;"),
                  ("normalize(light_dir)", "normalize(uLight)"), ("uniform vec3 k_d;", "uniform float k_d;"))
    doc = grade(write_program(source))
    assert doc["status"] == "graded"
    unknown = one(doc, "warning", "`uLight`")
    assert (unknown["file"], unknown["line"], unknown["source_line"]) == \
        ("phong.frag", line_of(source, "uniform vec3 uLight;"), "uniform vec3 uLight;")
    assert "did you mean `light_dir`?" in unknown["text"]
    wrong = one(doc, "error", "`k_d`")
    assert (wrong["file"], wrong["line"], wrong["source_line"]) == \
        ("phong.frag", line_of(source, "uniform float k_d;"), "uniform float k_d;")
    assert "declared as float" in wrong["text"] and "`uniform vec3 k_d;`" in wrong["text"]
    result = passed(doc)
    assert result["ambient"] and not result["diffuse"], doc["tasks"]


# --- vertex inputs ---------------------------------------------------------------------------------


@pytest.mark.parametrize("change", [
    (("layout(location = 0) in vec3 pos;", "in vec3 aPos;"),
     ("layout(location = 1) in vec3 normal;", "in vec3 aNormal;"),
     ("vec4(pos, 1.0)", "vec4(aPos, 1.0)"), ("* normal;", "* aNormal;")),
    (("layout(location = 0) in vec3 pos;",
      "layout(location = 1) in vec3 nrm;\nlayout(location = 0) in vec3 vertex_in;"),
     ("layout(location = 1) in vec3 normal;", ""),
     ("vec4(pos, 1.0)", "vec4(vertex_in, 1.0)"), ("* normal;", "* nrm;")),
], ids=["aliases-without-layout", "explicit-locations-odd-names"])
def test_vertex_inputs_are_found_by_alias_or_location(change: tuple[tuple[str, str], ...], write_program: Write,
                                                      grade: Grade) -> None:
    doc = grade(write_program(PHONG, edit(STARTER.read_text(), *change)))
    assert doc["status"] == "graded"
    assert all(passed(doc)[t] for t in CORE), doc["tasks"]
    assert not of(doc, "error") and not of(doc, "warning"), doc["messages"]


def test_a_vec4_position_input_keeps_the_example_at_full_marks(tmp_path: Path, grade: Grade) -> None:
    vertex = edit((EXAMPLE / "phong.vert").read_text(), ("in vec3 pos;", "in vec4 pos;"),
                  ("matGeo * vec4(pos, 1.0)", "matGeo * pos"))
    folder = tmp_path / "vec4"
    folder.mkdir()
    (folder / "phong.vert").write_text(vertex, encoding="utf-8")
    for name in ("phong.frag", "blinn.frag"):
        (folder / name).write_text((EXAMPLE / name).read_text(), encoding="utf-8")
    doc = grade(folder)
    assert doc["status"] == "graded"
    assert all(passed(doc).values()), doc["tasks"]
    assert (doc["score"], doc["bonus_score"]) == (5.0, 2.0)


def test_a_vertex_input_of_the_wrong_size_is_named(write_program: Write, grade: Grade) -> None:
    vertex = edit(STARTER.read_text(), ("in vec3 pos;", "in vec2 pos;"), ("vec4(pos, 1.0)", "vec4(pos, 0.0, 1.0)"))
    doc = grade(write_program(PHONG, vertex))
    error = one(doc, "error", "`pos`")
    assert (error["file"], error["line"]) == ("phong.vert", line_of(vertex, "in vec2 pos;"))
    assert "vec3" in error["text"]


# --- task messages ---------------------------------------------------------------------------------


def test_unclamped_pow_fails_specular_with_a_nan_message(write_program: Write, grade: Grade) -> None:
    doc = grade(write_program(edit(PHONG, ("pow(max(dot(R, V), 0.0), shininess)", "pow(dot(R, V), shininess)"))))
    assert doc["status"] == "graded"
    assert not passed(doc)["specular"]
    text = task_text(doc, "specular")
    assert "NaN" in text and "pow()" in text


def test_a_hard_coded_light_direction_names_the_uniform_to_declare(write_program: Write, grade: Grade) -> None:
    doc = grade(write_program(edit(PHONG, ("uniform vec3 light_dir;\n", ""),
                                   ("normalize(light_dir)", "normalize(vec3(1.0, 1.0, 1.0))"))))
    assert doc["status"] == "graded"
    result = passed(doc)
    assert result["ambient"] and not result["diffuse"] and not result["specular"], doc["tasks"]
    for task in ("diffuse", "specular"):
        assert "`uniform vec3 light_dir;`" in task_text(doc, task)


def test_a_program_that_fails_to_compile_costs_only_its_own_tasks(write_program: Write, grade: Grade) -> None:
    good = write_program(PHONG, name="phong")
    bad = write_program(edit(PHONG, ("vec3 R = reflect(-L, N);", "vec3 R = reflect(-L, N)")), name="broken")
    doc = grade(good, bad)
    assert doc["status"] == "graded"
    assert all(passed(doc)[t] for t in CORE), doc["tasks"]
    [error] = of(doc, "error")
    assert error["file"] == "broken.frag" and "missing `;`" in error["text"]
    assert {p["name"]: p["status"] for p in doc["programs"]} == {"phong.frag": "graded",
                                                                 "broken.frag": "compile_error"}


# --- the log itself --------------------------------------------------------------------------------


def test_mesa_columns_count_collapsed_white_space_and_comments() -> None:
    # Mesa's preprocessor turns every run of white space and comments into one space before counting.
    assert source_column("\t\t  c =   vec4(x);", 2) == 5
    assert source_column(blank_comments("  /*  */ c = vec4(  foo, 1.0);"), 12) == 21
    assert source_column("x;", 3) == 3  # just past the end: where a missing token would go
    assert source_column("x;", 9) is None


def test_an_unclosed_brace_is_placed_on_the_block_left_open() -> None:
    text = "void main() {\n    if (x) {\n        y();\n\n    z();\n}\n"
    [message] = explain_log("0:6(2): error: syntax error, unexpected end of file\n", text)
    assert (message.line, message.column) == (2, 12)
    assert "never closed" in message.text


def test_a_non_ascii_name_is_reported_instead_of_mesas_end_of_file() -> None:
    text = "void main() {\n    float \u03b1 = 1.0;\n}\n"
    log = "0:2(8): error: syntax error, unexpected end of file, expecting ',' or ';'\n"
    [message] = explain_log(log, text)
    assert (message.line, message.column) == (2, 11)
    assert "U+03B1" in message.text


def test_gl_frag_color_under_core_is_graded_with_a_warning_naming_the_line(write_program: Write,
                                                                          grade: Grade) -> None:
    legacy = edit(PHONG, ("out vec4 frag_color;\n", ""), ("frag_color = vec4", "gl_FragColor = vec4"))
    doc = grade(write_program(legacy))
    assert doc["status"] == "graded" and all(passed(doc)[t] for t in CORE), doc["tasks"]
    warning = one(doc, "warning", "gl_FragColor")
    assert warning["line"] == line_of(legacy, "gl_FragColor = vec4") and "out vec4" in warning["text"]
    compatible = edit(legacy, ("#version 330 core", "#version 330 compatibility"))
    assert not [m for m in of(grade(write_program(compatible)), "warning") if "gl_FragColor" in m["text"]]


def test_a_float_intensity_beside_the_light_colour_is_explained_not_retyped(write_program: Write,
                                                                           grade: Grade) -> None:
    scaled = edit(PHONG, ("uniform vec3 light_color;", "uniform vec3 light_color;\nuniform float light_intensity;"),
                  ("* light_color;\n    vec3 specular", "* light_color * light_intensity;\n    vec3 specular"))
    doc = grade(write_program(scaled))
    error = one(doc, "error", "light_intensity")
    assert error["line"] == line_of(scaled, "uniform float light_intensity;")
    assert "already reads as `light_color`" in error["text"] and "vec3 light_intensity" not in error["text"]
