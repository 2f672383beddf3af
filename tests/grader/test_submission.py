"""Reading submissions: shader files, folders, zips and SHADERed projects into lighting programs."""

from __future__ import annotations

import io
import shutil
import stat
import struct
import zipfile
from pathlib import Path

import pytest

from grader.errors import SubmissionError
from grader.sprj import declared_uniforms
from grader.submission import (
    MAX_PROGRAMS,
    MAX_SOURCE_BYTES,
    SourceFile,
    Submission,
    load_submission,
    load_submission_bytes,
    read_sources,
)

FIXTURES = Path(__file__).parent / "submission_fixtures"
LIGHTING = {"light_dir", "light_color", "ambient_color", "k_a", "k_d", "k_s", "shininess", "lightPos"}
STARTER = SourceFile("starter.vert", "#version 330 core\nout vec3 v_position;\nout vec3 v_normal;\n")
FRAG = "#version 330\nuniform vec3 light_dir;\nout vec4 c;\nvoid main() { c = vec4(light_dir, 1); }\n"
VERT = "#version 330\nlayout(location = 0) in vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1); }\n"
PLAIN_FRAG = "#version 330\nuniform vec3 color;\nout vec4 c;\nvoid main() { c = vec4(color, 1); }\n"


def is_lighting_uniform(name: str) -> bool:
    return name in LIGHTING


def write(root: Path, files: dict[str, str | bytes]) -> Path:
    for name, content in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            path.write_text(content, encoding="utf-8", newline="")
        else:
            path.write_bytes(content)
    return root


def load(*paths: Path) -> Submission:
    return load_submission(list(paths), STARTER, is_lighting_uniform)


def load_error(*paths: Path) -> SubmissionError:
    with pytest.raises(SubmissionError) as info:
        load(*paths)
    return info.value


def zip_bytes(files: dict[str, bytes | str], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", method) as archive:
        for name, content in files.items():
            archive.writestr(name, content)
    return buffer.getvalue()


def pass_xml(name: str, vs: str, ps: str, variables: str = "", active: str = "true") -> str:
    return (
        f'<pass name="{name}" type="shader" active="{active}">'
        f'<shader type="vs" path="{vs}" entry="main" /><shader type="ps" path="{ps}" entry="main" />'
        f"<variables>{variables}</variables></pass>"
    )


def project_xml(*passes: str) -> str:
    body = "".join(passes)
    return f'<?xml version="1.0"?>\n<project version="2">\n<pipeline>{body}</pipeline>\n</project>\n'


def names(submission: Submission) -> list[str]:
    return [p.name for p in submission.programs]


# Loose shader files.


def test_fragments_pair_with_the_vertex_shader_of_the_same_stem(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG, "phong.vert": VERT, "toon.fs": FRAG, "toon.vs": VERT})
    sub = load(tmp_path)
    assert [(p.fragment.name, p.vertex.name) for p in sub.programs] == [
        ("phong.frag", "phong.vert"),
        ("toon.fs", "toon.vs"),
    ]
    assert not any(p.starter_vertex for p in sub.programs)


def test_ps_glsl_pairs_with_vs_glsl_case_insensitively(tmp_path: Path) -> None:
    write(tmp_path, {"PhongPS.glsl": FRAG, "PhongVS.glsl": VERT,
                     "blinn_ps.GLSL": FRAG, "blinn_vs.glsl": VERT})
    sub = load(tmp_path)
    assert {p.fragment.name: p.vertex.name for p in sub.programs} == {
        "PhongPS.glsl": "PhongVS.glsl",
        "blinn_ps.GLSL": "blinn_vs.glsl",
    }


def test_frag_glsl_and_fragment_suffixes_are_fragments(tmp_path: Path) -> None:
    write(tmp_path, {"a.frag.glsl": FRAG, "b.fragment": FRAG, "a.vert.glsl": VERT, "b.vertex": VERT})
    sub = load(tmp_path)
    assert {p.fragment.name: p.vertex.name for p in sub.programs} == {
        "a.frag.glsl": "a.vert.glsl",
        "b.fragment": "b.vertex",
    }


def test_the_only_vertex_shader_serves_every_fragment(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG, "blinn.frag": FRAG, "shared.vert": VERT})
    sub = load(tmp_path)
    assert names(sub) == ["blinn.frag", "phong.frag"]
    assert {p.vertex.name for p in sub.programs} == {"shared.vert"}


def test_stem_pairing_wins_over_the_only_vertex_rule_and_leftovers_are_noted(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG, "phong.vert": VERT, "extra.vert": VERT})
    sub = load(tmp_path)
    assert [p.vertex.name for p in sub.programs] == ["phong.vert"]
    assert any(n.severity == "warning" and n.file == "extra.vert" for n in sub.notes)


def test_ambiguous_pairing_names_the_fragment_and_the_candidates(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG, "a.vert": VERT, "b.vert": VERT})
    err = load_error(tmp_path)
    assert err.file == "phong.frag"
    assert "a.vert" in err.text and "b.vert" in err.text and "same name" in err.text


def test_a_lone_fragment_uses_the_starter_vertex_shader_with_a_note(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG})
    sub = load(tmp_path / "phong.frag")
    (program,) = sub.programs
    assert program.starter_vertex and program.vertex == STARTER and program.name == "phong.frag"
    (note,) = sub.notes
    assert note.severity == "info" and note.file == "phong.frag" and "starter vertex shader" in note.text


VERT_OUT = ("#version 330\nlayout(location = 0) in vec3 pos;\nout vec3 w_pos;\nout vec3 w_nrm;\n"
            "void main() { w_pos = pos; w_nrm = pos; gl_Position = vec4(pos, 1); }\n")
FRAG_IN = ("#version 330\nin vec3 w_pos;\nin vec3 w_nrm;\nuniform vec3 light_dir;\nout vec4 c;\n"
           "void main() { c = vec4(light_dir * dot(w_nrm, w_pos), 1); }\n")
STARTER_FRAG = ("#version 330\nin vec3 v_position;\nin vec3 v_normal;\nuniform vec3 light_dir;\nout vec4 c;\n"
                "void main() { c = vec4(light_dir * dot(v_normal, v_position), 1); }\n")


def pairs(submission: Submission) -> dict[str, str | None]:
    return {p.fragment.name: None if p.starter_vertex else p.vertex.name for p in submission.programs}


def test_a_fragment_without_a_namesake_shares_the_only_vertex_shader_and_a_note_says_so(tmp_path: Path) -> None:
    write(tmp_path, {"phong.vert": VERT_OUT, "phong.frag": FRAG_IN, "blinn.frag": FRAG_IN})
    sub = load(tmp_path)
    assert pairs(sub) == {"blinn.frag": "phong.vert", "phong.frag": "phong.vert"}
    (note,) = [n for n in sub.notes if n.file == "blinn.frag"]
    assert note.severity == "info"
    assert "paired with phong.vert, the only vertex shader" in note.text and "`vec3 w_pos`" in note.text
    assert not any(n.file == "phong.frag" for n in sub.notes)


def test_among_several_vertex_shaders_the_one_whose_outputs_are_the_inputs_is_chosen(tmp_path: Path) -> None:
    other = VERT_OUT.replace("w_pos", "p_world").replace("w_nrm", "n_world")
    write(tmp_path, {"phong.vert": VERT_OUT, "phong.frag": FRAG_IN, "toon.vert": other,
                     "toon.frag": FRAG_IN.replace("w_pos", "p_world").replace("w_nrm", "n_world"),
                     "blinn.frag": FRAG_IN})
    sub = load(tmp_path)
    assert pairs(sub)["blinn.frag"] == "phong.vert"
    assert any("outputs match this shader's inputs" in n.text for n in sub.notes if n.file == "blinn.frag")


def test_outputs_of_another_type_do_not_match_an_input(tmp_path: Path) -> None:
    vec4_out = VERT_OUT.replace("out vec3 w_pos", "out vec4 w_pos").replace("w_pos = pos", "w_pos = vec4(pos, 1)")
    write(tmp_path, {"a.vert": vec4_out, "a.frag": FRAG_IN, "b.vert": VERT_OUT, "b.frag": FRAG_IN,
                     "blinn.frag": FRAG_IN})
    assert pairs(load(tmp_path))["blinn.frag"] == "b.vert"


def test_a_vertex_shader_of_another_fragment_is_passed_over_for_the_starter_when_only_it_fits(
        tmp_path: Path) -> None:
    write(tmp_path, {"marker.vert": VERT, "marker.frag": PLAIN_FRAG, "phong.frag": STARTER_FRAG})
    sub = load(tmp_path)
    assert pairs(sub) == {"phong.frag": None}  # the marker program is skipped: it does no lighting
    (note,) = [n for n in sub.notes if n.file == "phong.frag" and "starter" in n.text]
    assert "starter vertex shader" in note.text and "no vertex shader of the submission writes its inputs" in note.text


def test_the_only_vertex_shader_is_used_even_when_its_outputs_do_not_match(tmp_path: Path) -> None:
    write(tmp_path, {"phong.vert": VERT_OUT, "phong.frag": FRAG_IN, "blinn.frag": FRAG_IN.replace("w_nrm", "nrm")})
    sub = load(tmp_path)
    assert pairs(sub)["blinn.frag"] == "phong.vert"
    assert any("do not match this shader's inputs" in n.text for n in sub.notes if n.file == "blinn.frag")


def test_two_vertex_shaders_that_both_fit_a_nameless_fragment_are_ambiguous(tmp_path: Path) -> None:
    write(tmp_path, {"a.vert": VERT_OUT, "b.vert": VERT_OUT, "blinn.frag": FRAG_IN})
    err = load_error(tmp_path)
    assert err.file == "blinn.frag" and "a.vert" in err.text and "b.vert" in err.text


@pytest.mark.parametrize(("fragment", "vertex"), [
    ("fragment_shader.glsl", "vertex_shader.glsl"),
    ("phong_frag.glsl", "phong_vert.glsl"),
    ("frag.glsl", "vert.glsl"),
    ("PhongFragment.glsl", "PhongVertex.glsl"),
    ("pixel.shader", "vertex.shader"),
])
def test_words_of_a_name_say_the_stage_and_pair_the_files(tmp_path: Path, fragment: str, vertex: str) -> None:
    write(tmp_path, {fragment: FRAG_IN, vertex: VERT_OUT})
    sub = load(tmp_path)
    assert pairs(sub) == {fragment: vertex}
    notes = {n.file: n.text for n in sub.notes}
    assert notes[fragment] == f"{fragment} was read as a fragment shader: its name says fragment"
    assert notes[vertex] == f"{vertex} was read as a vertex shader: its name says vertex"


@pytest.mark.parametrize(("fragment", "vertex"), [("Phong.fragmentshader", "Phong.vertexshader"),
                                                  ("lit.fsh", "lit.vsh")])
def test_fragmentshader_vertexshader_fsh_and_vsh_endings_pair(tmp_path: Path, fragment: str, vertex: str) -> None:
    write(tmp_path, {fragment: FRAG_IN, vertex: VERT_OUT})
    sub = load(tmp_path)
    assert pairs(sub) == {fragment: vertex} and not sub.notes


def test_the_code_says_the_stage_when_the_name_is_silent(tmp_path: Path) -> None:
    write(tmp_path, {"lighting.glsl": FRAG_IN, "transform.glsl": VERT_OUT})
    sub = load(tmp_path)
    assert pairs(sub) == {"lighting.glsl": "transform.glsl"}
    texts = [n.text for n in sub.notes]
    assert "transform.glsl was read as a vertex shader: it writes gl_Position" in texts
    assert "lighting.glsl was read as a fragment shader: it declares `out vec4 c` and no gl_Position" in texts


def test_gl_fragcolor_says_fragment(tmp_path: Path) -> None:
    write(tmp_path, {"old.glsl": "#version 120\nuniform vec3 light_dir;\n"
                                 "void main() { gl_FragColor = vec4(light_dir, 1.0); }\n"})
    (program,) = load(tmp_path).programs
    assert program.fragment.name == "old.glsl" and program.starter_vertex


def test_code_that_looks_like_both_stages_is_refused_naming_the_file(tmp_path: Path) -> None:
    write(tmp_path, {"both.glsl": "#version 330\nout vec4 c;\nvoid main() { gl_Position = vec4(0); discard; }\n"})
    err = load_error(tmp_path)
    assert err.file == "both.glsl" and "like a vertex shader, but it uses discard" in err.text


def test_an_unknown_stage_file_beside_a_project_is_left_to_the_project(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": project_xml(pass_xml("Main", "v.glsl", "f.glsl")), "v.glsl": VERT, "f.glsl": FRAG,
                     "old.glsl": FRAG})
    sub = load(tmp_path)
    assert names(sub) == ["Main"]
    assert any(n.file == "old.glsl" and "no pass of the SHADERed project uses it" in n.text for n in sub.notes)


def test_explicit_files_in_different_folders_pair_by_stem(tmp_path: Path) -> None:
    write(tmp_path, {"a/phong.frag": FRAG, "b/phong.vert": VERT})
    sub = load(tmp_path / "a" / "phong.frag", tmp_path / "b" / "phong.vert")
    assert [(p.fragment.name, p.vertex.name) for p in sub.programs] == [("phong.frag", "phong.vert")]


def test_directories_are_read_recursively_with_slash_names(tmp_path: Path) -> None:
    write(tmp_path, {"shaders/deep/PhongPS.glsl": FRAG, "shaders/deep/PhongVS.glsl": VERT})
    (program,) = load(tmp_path).programs
    assert program.fragment.name == "shaders/deep/PhongPS.glsl"
    assert program.fragment.text == FRAG


def test_the_same_file_handed_in_twice_counts_once(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG})
    assert names(load(tmp_path, tmp_path / "phong.frag")) == ["phong.frag"]


def test_two_different_files_with_one_name_are_rejected(tmp_path: Path) -> None:
    write(tmp_path, {"a/phong.frag": FRAG, "b/phong.frag": FRAG})
    err = load_error(tmp_path / "a", tmp_path / "b")
    assert err.file == "phong.frag" and "two files" in err.text


def test_programs_are_ordered_by_fragment_name(tmp_path: Path) -> None:
    write(tmp_path, {"zeta.frag": FRAG, "alpha.frag": FRAG, "mid.frag": FRAG})
    assert names(load(tmp_path)) == ["alpha.frag", "mid.frag", "zeta.frag"]


def test_more_than_three_programs_are_rejected_and_listed(tmp_path: Path) -> None:
    write(tmp_path, {f"p{i}.frag": FRAG for i in range(MAX_PROGRAMS + 1)})
    err = load_error(tmp_path)
    assert "found 4 lighting programs" in err.text and "at most 3" in err.text
    assert all(f"p{i}.frag" in err.text for i in range(4))


def test_non_shaders_in_a_folder_are_ignored_with_one_note(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG, "README.md": "hi", "photo.png": b"\x89PNG", ".DS_Store": b"\0",
                     "__MACOSX/._phong.frag": b"\0\1", ".git/config": "x"})
    sub = load(tmp_path)
    assert names(sub) == ["phong.frag"]
    (ignored,) = [n for n in sub.notes if "ignored" in n.text]
    assert ignored.severity == "info"
    assert "README.md" in ignored.text and "photo.png" in ignored.text
    assert ".DS_Store" not in ignored.text and "MACOSX" not in ignored.text and ".git" not in ignored.text


# Errors a student can act on.


def test_no_shader_found_lists_what_was_found(tmp_path: Path) -> None:
    write(tmp_path, {"README.md": "hi", "notes.txt": "x"})
    err = load_error(tmp_path)
    assert err.text.startswith("no fragment shader found: expected a .frag, .fs or *PS.glsl file")
    assert "README.md" in err.text and "notes.txt" in err.text


def test_an_empty_folder_says_so(tmp_path: Path) -> None:
    assert "empty" in load_error(tmp_path).text


def test_a_vertex_shader_without_a_fragment_shader_is_rejected(tmp_path: Path) -> None:
    write(tmp_path, {"phong.vert": VERT})
    err = load_error(tmp_path)
    assert err.file == "phong.vert" and "no fragment shader" in err.text


def test_an_explicit_non_shader_is_rejected_by_name(tmp_path: Path) -> None:
    write(tmp_path, {"photo.png": b"\x89PNG\r\n"})
    err = load_error(tmp_path / "photo.png")
    assert err.text.startswith("photo.png is not a shader") and err.file == "photo.png"


def test_a_glsl_file_whose_code_shows_no_stage_gets_a_renaming_hint(tmp_path: Path) -> None:
    write(tmp_path, {"phong.glsl": "#version 330\nuniform vec3 light_dir;\nvoid main() { }\n"})
    err = load_error(tmp_path / "phong.glsl")
    assert err.file == "phong.glsl" and "PS.glsl" in err.text
    assert "neither writes gl_Position nor declares an `out vec4`" in err.text


def test_hlsl_is_named_as_hlsl(tmp_path: Path) -> None:
    write(tmp_path, {"PhongPS.hlsl": "float4 main() : SV_TARGET { return 1; }"})
    assert "HLSL" in load_error(tmp_path).text


def test_a_missing_path_is_named(tmp_path: Path) -> None:
    missing = tmp_path / "nope" / "phong.frag"
    err = load_error(missing)
    assert err.file == str(missing) and "does not exist" in err.text


def test_a_source_over_64_kib_names_the_file_the_size_and_the_limit(tmp_path: Path) -> None:
    write(tmp_path, {"big.frag": FRAG + "//" + "x" * MAX_SOURCE_BYTES})
    err = load_error(tmp_path)
    assert err.file == "big.frag" and "64.1 KiB" in err.text and "at most 64 KiB" in err.text


def test_non_utf8_text_names_the_file_and_line(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": b"#version 330\n// caf\xe9\nvoid main() {}\n"})
    err = load_error(tmp_path)
    assert err.file == "phong.frag" and err.line == 2 and "UTF-8" in err.text


def test_utf16_text_is_named_as_utf16(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG.encode("utf-16")})
    assert "UTF-16" in load_error(tmp_path).text


def test_a_byte_order_mark_is_removed(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": b"\xef\xbb\xbf" + FRAG.encode()})
    (program,) = load(tmp_path).programs
    assert program.fragment.text == FRAG


def test_crlf_becomes_lf_and_keeps_line_numbers(tmp_path: Path) -> None:
    write(tmp_path, {"phong.frag": FRAG.replace("\n", "\r\n"), "phong.vert": VERT.replace("\n", "\r")})
    (program,) = load(tmp_path).programs
    assert program.fragment.text == FRAG and program.vertex.text == VERT


# Zip archives.


def test_a_zip_is_read_in_memory_with_nested_folders(tmp_path: Path) -> None:
    archive = tmp_path / "hand-in.zip"
    archive.write_bytes(zip_bytes({"ex4/shaders/phong.frag": FRAG, "ex4/shaders/phong.vert": VERT,
                                   "__MACOSX/ex4/shaders/._phong.frag": b"\0", "ex4/README.md": "hi"}))
    sub = load(archive)
    assert [(p.fragment.name, p.vertex.name) for p in sub.programs] == [
        ("ex4/shaders/phong.frag", "ex4/shaders/phong.vert")
    ]
    assert [n.text for n in sub.notes] == ["ignored 1 file(s) that are not shaders: ex4/README.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hand-in.zip"]


@pytest.mark.parametrize("entry", ["../evil.frag", "ok/../../evil.frag", "/etc/evil.frag", "C:/evil.frag",
                                   "..\\evil.frag"])
def test_an_unsafe_zip_entry_is_rejected(tmp_path: Path, entry: str) -> None:
    write(tmp_path, {"s.zip": zip_bytes({"phong.frag": FRAG, entry: FRAG})})
    err = load_error(tmp_path / "s.zip")
    assert err.file == "s.zip" and "unsafe entry" in err.text and repr(entry) in err.text


def test_a_symlink_zip_entry_is_rejected(tmp_path: Path) -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("phong.frag", FRAG)
        link = zipfile.ZipInfo("phong.vert")
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        archive.writestr(link, "/etc/passwd")
    write(tmp_path, {"s.zip": buffer.getvalue()})
    err = load_error(tmp_path / "s.zip")
    assert "symbolic link" in err.text and "'phong.vert'" in err.text


def test_a_highly_compressible_entry_is_a_zip_bomb(tmp_path: Path) -> None:
    write(tmp_path, {"bomb.zip": zip_bytes({"phong.frag": FRAG, "data.bin": b"\0" * (4 * 2**20)})})
    err = load_error(tmp_path / "bomb.zip")
    assert err.file == "bomb.zip" and "zip bomb" in err.text and "data.bin" in err.text


def test_a_zip_that_unpacks_past_16_mib_is_rejected(tmp_path: Path) -> None:
    chunks = {f"chunk{i}.bin": b"\0" * 2**20 for i in range(17)}  # each 1 MiB: under the ratio check
    write(tmp_path, {"big.zip": zip_bytes({"phong.frag": FRAG, **chunks})})
    err = load_error(tmp_path / "big.zip")
    assert "17.0 MiB" in err.text and "16 MiB" in err.text


def test_a_zip_that_understates_an_entry_size_is_read_with_a_cap(tmp_path: Path) -> None:
    data = bytearray(zip_bytes({"phong.frag": FRAG + "//" + "y" * (2 * MAX_SOURCE_BYTES)}))
    central = data.index(b"PK\x01\x02")
    struct.pack_into("<I", data, central + 24, 100)  # declared uncompressed size: 100 bytes
    write(tmp_path, {"liar.zip": bytes(data)})
    err = load_error(tmp_path / "liar.zip")
    assert err.file == "liar.zip" and "not a readable zip" in err.text


def test_a_zip_entry_over_64_kib_is_named(tmp_path: Path) -> None:
    write(tmp_path, {"s.zip": zip_bytes({"src/phong.frag": "x" * (70 * 1024)})})
    err = load_error(tmp_path / "s.zip")
    assert err.file == "src/phong.frag" and "70.0 KiB" in err.text


def test_a_corrupt_zip_is_named(tmp_path: Path) -> None:
    write(tmp_path, {"broken.zip": b"PK\x03\x04 this is not really a zip"})
    err = load_error(tmp_path / "broken.zip")
    assert err.file == "broken.zip" and "not a readable zip archive" in err.text


def test_a_truncated_zip_is_named(tmp_path: Path) -> None:
    write(tmp_path, {"cut.zip": zip_bytes({"phong.frag": FRAG * 50})[:-30]})
    assert load_error(tmp_path / "cut.zip").file == "cut.zip"


# Uploads.


def test_uploads_are_paired_like_files() -> None:
    sub = load_submission_bytes([("phong.frag", FRAG.encode()), ("phong.vert", VERT.encode())], STARTER,
                                is_lighting_uniform)
    assert [(p.fragment.name, p.vertex.name) for p in sub.programs] == [("phong.frag", "phong.vert")]


def test_an_uploaded_zip_is_opened() -> None:
    uploads = [("s.zip", zip_bytes({"a/PhongPS.glsl": FRAG}))]
    sub = load_submission_bytes(uploads, STARTER, is_lighting_uniform)
    assert names(sub) == ["a/PhongPS.glsl"] and sub.programs[0].starter_vertex


def test_an_uploaded_project_finds_its_flattened_shaders() -> None:
    uploads = [(p.name, p.read_bytes()) for p in [FIXTURES / "Phong.sprj", *FIXTURES.glob("shaders/*")]]
    sub = load_submission_bytes(uploads, STARTER, is_lighting_uniform)
    assert names(sub) == ["Phong"] and sub.programs[0].fragment.name == "PhongPS.glsl"


def test_an_uploaded_non_shader_is_rejected() -> None:
    with pytest.raises(SubmissionError, match=r"^photo\.png: photo\.png is not a shader"):
        load_submission_bytes([("photo.png", b"\x89PNG")], STARTER, is_lighting_uniform)


# SHADERed projects.


def test_the_fixture_project_yields_its_lighting_pass_with_system_bindings() -> None:
    sub = load(FIXTURES / "Phong.sprj")
    (program,) = sub.programs
    assert program.name == "Phong" and not program.starter_vertex
    assert program.vertex.name == "shaders/PhongVS.glsl" and program.fragment.name == "shaders/PhongPS.glsl"
    assert program.fragment.text == (FIXTURES / "shaders" / "PhongPS.glsl").read_text()
    assert dict(program.bindings) == {"matVP": "matVP", "matGeo": "matGeo", "camera_pos": "camera_pos"}
    (note,) = sub.notes
    assert note.file == "Phong.sprj" and "'LightMarker'" in note.text and "skipped" in note.text


def test_a_project_folder_does_not_count_its_shaders_twice() -> None:
    sub = load(FIXTURES)
    assert names(sub) == ["Phong"]
    assert not any("ignored" in n.text for n in sub.notes)


def test_a_project_in_a_zip_resolves_backslash_paths(tmp_path: Path) -> None:
    archive = Path(shutil.make_archive(str(tmp_path / "phong"), "zip", root_dir=FIXTURES.parent,
                                       base_dir=FIXTURES.name))
    sub = load(archive)
    assert names(sub) == ["Phong"]
    assert sub.programs[0].fragment.name == "submission_fixtures/shaders/PhongPS.glsl"
    # The marker pass's shaders are written with backslashes; they were found (else: an error).
    assert any("'LightMarker'" in n.text for n in sub.notes)


def test_a_zipped_project_may_name_shaders_of_any_extension(tmp_path: Path) -> None:
    files = {"p.sprj": project_xml(pass_xml("Main", "src/v.txt", "src/f.txt")), "src/v.txt": VERT,
             "src/f.txt": FRAG}
    write(tmp_path, {"s.zip": zip_bytes(dict(files))})
    (program,) = load(tmp_path / "s.zip").programs
    assert (program.vertex.text, program.fragment.text) == (VERT, FRAG)


def test_a_backslash_path_names_the_shader_with_slashes(tmp_path: Path) -> None:
    main = pass_xml("Main", "shaders\\PhongVS.glsl", "shaders\\PhongPS.glsl")
    write(tmp_path, {"p.sprj": project_xml(main), "shaders/PhongVS.glsl": VERT, "shaders/PhongPS.glsl": FRAG})
    (program,) = load(tmp_path / "p.sprj").programs
    assert (program.vertex.name, program.fragment.name) == ("shaders/PhongVS.glsl", "shaders/PhongPS.glsl")


def test_system_bindings_follow_the_system_attribute_even_for_mvp_names(tmp_path: Path) -> None:
    variables = (
        '<variable type="float4x4" name="matMVP" system="ViewProjection" />'
        '<variable type="float4x4" name="uView" system="View" />'
        '<variable type="float4x4" name="uProj" system="Projection" />'
        '<variable type="float3" name="eye" system="CameraPosition3" />'
        '<variable type="float" name="t" system="Time" />'
    )
    write(tmp_path, {"p.sprj": project_xml(pass_xml("Main", "v.glsl", "f.glsl", variables)),
                     "v.glsl": VERT, "f.glsl": FRAG})
    (program,) = load(tmp_path).programs
    assert dict(program.bindings) == {"matMVP": "matVP", "uView": "matView", "uProj": "matProj",
                                      "eye": "camera_pos"}


def test_inactive_and_geometry_only_passes_are_skipped_with_notes(tmp_path: Path) -> None:
    gs_only = ('<pass name="Geo" type="shader" active="true"><shader type="gs" used="true" path="f.glsl" '
               'entry="main" /></pass>')
    passes = [pass_xml("Main", "v.glsl", "f.glsl"), pass_xml("Old", "v.glsl", "missing.glsl", active="false")]
    write(tmp_path, {"p.sprj": project_xml(*passes, gs_only), "v.glsl": VERT, "f.glsl": FRAG})
    sub = load(tmp_path)
    assert names(sub) == ["Main"]
    texts = [n.text for n in sub.notes]
    assert any("'Old'" in t and "inactive" in t for t in texts)
    assert any("'Geo'" in t and "gs" in t for t in texts)


def test_a_pass_is_lighting_by_its_variables_and_not_by_commented_uniforms(tmp_path: Path) -> None:
    commented = "#version 330\n// uniform vec3 light_dir;\n/* uniform vec3 k_d; */\nvoid main() {}\n"
    write(tmp_path, {"p.sprj": project_xml(
        pass_xml("ByVariable", "v.glsl", "plain.glsl", '<variable type="float3" name="lightPos" />'),
        pass_xml("Commented", "v.glsl", "commented.glsl"),
    ), "v.glsl": VERT, "plain.glsl": PLAIN_FRAG, "commented.glsl": commented})
    sub = load(tmp_path)
    assert names(sub) == ["ByVariable"]
    assert any("'Commented'" in n.text for n in sub.notes)


def test_without_any_lighting_pass_every_pass_is_graded(tmp_path: Path) -> None:
    passes = [pass_xml("A", "v.glsl", "a.glsl"), pass_xml("B", "v.glsl", "b.glsl")]
    write(tmp_path, {"p.sprj": project_xml(*passes), "v.glsl": VERT,
                     "a.glsl": PLAIN_FRAG, "b.glsl": PLAIN_FRAG})
    sub = load(tmp_path)
    assert names(sub) == ["A", "B"] and any("every pass is graded" in n.text for n in sub.notes)


def test_the_program_limit_counts_lighting_passes_only(tmp_path: Path) -> None:
    files: dict[str, str | bytes] = {"v.glsl": VERT, **{f"f{i}.glsl": FRAG for i in range(4)},
                                     **{f"h{i}.glsl": PLAIN_FRAG for i in range(3)}}
    lit = [pass_xml(f"L{i}", "v.glsl", f"f{i}.glsl") for i in range(3)]
    helpers = [pass_xml(f"H{i}", "v.glsl", f"h{i}.glsl") for i in range(3)]
    write(tmp_path / "ok", {"p.sprj": project_xml(*lit, *helpers), **files})
    assert names(load(tmp_path / "ok")) == ["L0", "L1", "L2"]
    write(tmp_path / "four", {"p.sprj": project_xml(*lit, pass_xml("L3", "v.glsl", "f3.glsl")), **files})
    err = load_error(tmp_path / "four")
    assert "found 4 lighting programs (L0, L1, L2, L3)" in err.text


def test_passes_and_projects_with_the_same_shaders_count_once(tmp_path: Path) -> None:
    shutil.copytree(FIXTURES, tmp_path / "sub")
    shutil.copy(tmp_path / "sub" / "Phong.sprj", tmp_path / "sub" / "Phong-backup.sprj")
    assert names(load(tmp_path / "sub")) == ["Phong"]


def test_passes_with_one_name_in_two_projects_get_distinct_names(tmp_path: Path) -> None:
    write(tmp_path, {"a.sprj": project_xml(pass_xml("Main", "v.glsl", "a.glsl")),
                     "b.sprj": project_xml(pass_xml("Main", "v.glsl", "b.glsl")),
                     "v.glsl": VERT, "a.glsl": FRAG, "b.glsl": FRAG})
    assert names(load(tmp_path)) == ["Main", "Main (b.glsl)"]


def test_loose_shaders_beside_a_project_that_it_does_not_use_are_graded_too(tmp_path: Path) -> None:
    shutil.copytree(FIXTURES, tmp_path / "sub")
    write(tmp_path / "sub", {"extra.frag": FRAG})
    sub = load(tmp_path / "sub")
    assert names(sub) == ["Phong", "extra.frag"]
    assert sub.programs[1].starter_vertex


def test_malformed_project_xml_names_the_file_and_line(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": '<?xml version="1.0"?>\n<project version="2">\n<pipeline>\n</project>\n'})
    err = load_error(tmp_path / "p.sprj")
    assert err.file == "p.sprj" and err.line == 4 and "malformed XML" in err.text


def test_a_project_with_another_root_element_is_rejected(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": "<workspace />"})
    err = load_error(tmp_path / "p.sprj")
    assert err.file == "p.sprj" and "<workspace>" in err.text


def test_a_project_with_entities_is_rejected(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": '<!DOCTYPE p [<!ENTITY a "aaaa">]><project>&a;</project>'})
    assert "DOCTYPE" in load_error(tmp_path / "p.sprj").text


def test_a_missing_project_shader_is_named(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": project_xml(pass_xml("Main", "v.glsl", "shaders\\MainPS.glsl")),
                     "v.glsl": VERT})
    err = load_error(tmp_path)
    assert err.file == "p.sprj" and "shaders/MainPS.glsl" in err.text and "'Main'" in err.text


def test_a_project_shader_outside_the_submission_is_rejected(tmp_path: Path) -> None:
    write(tmp_path, {"sub/p.sprj": project_xml(pass_xml("Main", "../v.glsl", "C:\\Users\\me\\f.glsl")),
                     "v.glsl": VERT})
    err = load_error(tmp_path / "sub")
    assert "not in the submission" in err.text and "project's folder" in err.text


def test_a_project_with_no_gradable_pass_says_why(tmp_path: Path) -> None:
    write(tmp_path, {"p.sprj": project_xml(pass_xml("Main", "v.glsl", "f.glsl", active="false"))})
    err = load_error(tmp_path)
    assert err.file == "p.sprj" and "'Main'" in err.text and "inactive" in err.text


def test_declared_uniforms_reads_lists_initialisers_blocks_and_skips_comments() -> None:
    source = (
        "uniform vec3 light_dir, light_color; // uniform vec3 not_me;\n"
        "layout(location = 3) uniform highp float shininess = float(32);\n"
        "uniform vec3 k_a = vec3(1, 0.5, 0.2), k_d[2];\n"
        "/* uniform vec3 nor_me; */ uniform Material { vec3 k_s; float alpha; } material;\n"
        "in vec3 uniformity;\n"
    )
    expected = ("light_dir", "light_color", "shininess", "k_a", "k_d", "k_s", "alpha")
    assert declared_uniforms(source) == expected


def test_read_sources_returns_only_the_named_files_of_uploads_and_zips() -> None:
    uploads = [("s.zip", zip_bytes({"a/lit.frag": FRAG, "a/lit.vert": VERT, "a/other.frag": FRAG})),
               ("extra.vert", VERT.encode())]
    found = read_sources(uploads, ["a/lit.frag", "extra.vert", "missing.frag"])
    assert found == {"a/lit.frag": SourceFile("a/lit.frag", FRAG), "extra.vert": SourceFile("extra.vert", VERT)}


def test_read_sources_applies_the_zip_checks() -> None:
    with pytest.raises(SubmissionError, match="unsafe entry"):
        read_sources([("s.zip", zip_bytes({"../lit.frag": FRAG}))], ["lit.frag"])
