"""Unpacking a class download: student ids from LMS names, and hostile entries refused (no rendering)."""

from __future__ import annotations

import io
import os
import stat
import zipfile
from pathlib import Path

import pytest

from grader import digest
from grader.errors import SubmissionError
from grader.extract import content_hash, extract, identify
from grader.submission import SourceFile, load_submission_bytes


@pytest.mark.parametrize(("name", "expected"), [
    ("Ann Lee_101_assignsubmission_file_", ("101", "Ann Lee", "")),
    ("José García_7_assignsubmission_file_phong.frag", ("7", "José García", "phong.frag")),
    ("Ann Lee_101_assignsubmission_onlinetext_", ("101", "Ann Lee", "")),
    ("smithjohn_201_301_Phong.frag", ("201", "smithjohn", "Phong.frag")),
    ("smithjohn_LATE_201_302_phong-1.frag", ("201", "smithjohn", "phong-1.frag")),
    ("alice.zip", ("alice", "alice", "alice.zip")),
    ("bob", ("bob", "bob", "")),
])
def test_student_ids_come_from_lms_names(name: str, expected: tuple[str, str, str]) -> None:
    assert identify(name) == expected


def _zip(entries: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def test_moodle_folders_and_files_of_one_participant_are_one_student(tmp_path: Path) -> None:
    (tmp_path / "class.zip").write_bytes(_zip({
        "Ann Lee_101_assignsubmission_file_/phong.frag": b"// a",
        "Ann Lee_101_assignsubmission_onlinetext_/onlinetext.html": b"<p>hi</p>",
        "Bo Chan_102_assignsubmission_file_phong.frag": b"// b",
    }))
    result = extract(tmp_path / "class.zip", tmp_path / "out")
    assert [(s.id, s.name) for s in result.students] == [("101", "Ann Lee"), ("102", "Bo Chan")]
    assert sorted(p.name for p in (tmp_path / "out" / "101").iterdir()) == ["onlinetext.html", "phong.frag"]
    assert (tmp_path / "out" / "102" / "phong.frag").read_bytes() == b"// b"
    assert not result.refused


def test_a_nested_zip_bomb_is_refused_and_the_rest_kept(tmp_path: Path) -> None:
    inner = _zip({"phong.frag": b"// ok", "big.frag": b"\0" * (4 * 2**20)})
    (tmp_path / "class.zip").write_bytes(_zip({"Ann Lee_101_assignsubmission_file_/sub.zip": inner}))
    result = extract(tmp_path / "class.zip", tmp_path / "out")
    assert [r.student for r in result.refused] == ["101"]
    assert "zip bomb" in result.refused[0].reason and result.refused[0].entry.endswith("sub.zip!big.frag")
    assert [p.name for p in (tmp_path / "out" / "101").iterdir()] == ["phong.frag"]


def test_an_unreadable_zip_is_refused_not_raised(tmp_path: Path) -> None:
    (tmp_path / "class.zip").write_bytes(b"PK\x03\x04 not really")
    result = extract(tmp_path / "class.zip", tmp_path / "out")
    assert result.students == [] and "not a readable zip" in result.refused[0].reason


def test_a_folder_source_refuses_symlinks_and_undecodable_names(tmp_path: Path) -> None:
    source = tmp_path / "class"
    (source / "ann").mkdir(parents=True)
    (source / "ann" / "phong.frag").write_text("// ann")
    (tmp_path / "secret.txt").write_text("secret")
    os.symlink(tmp_path / "secret.txt", source / "ann" / "phong.vert")
    os.symlink(tmp_path / "secret.txt", source / "mallory.frag")
    (source / os.fsdecode(b"\xff\xfe.frag")).write_text("// undecodable")
    result = extract(source, tmp_path / "out")
    reasons = sorted(r.reason for r in result.refused)
    assert reasons == ["symbolic link", "symbolic link", "the name is not valid UTF-8"]
    assert [s.id for s in result.students] == ["ann"]
    assert [p.name for p in (tmp_path / "out" / "ann").iterdir()] == ["phong.frag"]


def test_the_content_hash_follows_names_and_bytes(tmp_path: Path) -> None:
    for name in ("a", "b", "c"):
        (tmp_path / name).mkdir()
    (tmp_path / "a" / "phong.frag").write_text("x")
    (tmp_path / "b" / "phong.frag").write_text("x")
    (tmp_path / "c" / "other.frag").write_text("x")
    assert content_hash(tmp_path / "a") == content_hash(tmp_path / "b") != content_hash(tmp_path / "c")


def test_the_batch_and_the_service_hash_the_same_files_alike(tmp_path: Path) -> None:
    # Names chosen so that path order and text order differ ("a-b" < "a/b" as text, not as paths).
    files = {"a/b.frag": b"1", "a-b.frag": b"2", "a/c/d.vert": b"3"}
    for name, data in files.items():
        (tmp_path / "ann" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "ann" / name).write_bytes(data)
    uploaded = list(reversed(files.items()))
    assert content_hash(tmp_path / "ann") == digest.content_hash(uploaded)
    assert digest.content_hash(uploaded) != digest.content_hash([("a/b.frag", b"2"), ("a-b.frag", b"1"),
                                                                 ("a/c/d.vert", b"3")])


def _hostile_entry(kind: str) -> tuple[zipfile.ZipInfo, bytes]:
    if kind == "symlink":
        info = zipfile.ZipInfo("lighting/phong.frag")
        info.external_attr = (stat.S_IFLNK | 0o777) << 16
        return info, b"/etc/passwd"
    if kind == "bomb":
        info = zipfile.ZipInfo("lighting/phong.frag")
        info.compress_type = zipfile.ZIP_DEFLATED
        return info, b"\0" * (4 * 2**20)
    names = {"slip": "../../phong.frag", "absolute": "/etc/phong.frag", "drive": "C:/phong.frag",
             "control": "lighting/pho\x1bng.frag"}
    return zipfile.ZipInfo(names[kind]), b"void main() {}"


@pytest.mark.parametrize("kind", ["slip", "absolute", "drive", "control", "symlink", "bomb"])
def test_the_batch_and_an_upload_refuse_the_same_zip_entries(kind: str, tmp_path: Path) -> None:
    info, data = _hostile_entry(kind)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr(info, data)
    (tmp_path / "class.zip").write_bytes(_zip({"Ann Lee_101_assignsubmission_file_/sub.zip": buffer.getvalue()}))
    result = extract(tmp_path / "class.zip", tmp_path / "out")
    assert [r.entry.rsplit("!", 1)[-1] for r in result.refused] == [info.filename]
    starter = SourceFile("starter.vert", "void main() {}")
    said = {"slip": "unsafe entry", "absolute": "unsafe entry", "drive": "unsafe entry",
            "control": "control characters", "symlink": "symbolic link", "bomb": "zip bomb"}[kind]
    with pytest.raises(SubmissionError, match=f"^sub.zip: sub.zip .*{said}"):
        load_submission_bytes([("sub.zip", buffer.getvalue())], starter, lambda _name: False)
