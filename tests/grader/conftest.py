"""Fixtures of the batch tests.

- ``class_zip`` (session): a Moodle/Canvas-style class download built from the corpus, with hostile
  entries (zip-slip, absolute path, symlink, zip bomb, undecodable name), a nested per-student zip,
  an empty folder, a non-shader file and a compile error; see ``tests/grader/batch_fixtures/``.
- ``class_batch`` (session): ``shadergrade batch`` run once on it (a subprocess, as an instructor runs
  it) with the Moodle worksheet and Canvas gradebook fixtures; a ``ClassBatch`` with the output folder,
  the completed process and the parsed outputs.
- ``gl_error_free`` (function, autouse): for every test that uses a Grader fixture (the shared ``grader``
  or ``graders`` of ``tests/conftest.py``, or a module's own ``grader``/``exercise6``), asserts its GL context reports
  ``GL_NO_ERROR`` before and after the test, as moderngl's own suite does, so an error is pinned on the
  test that raised it rather than on a later one.
"""

from __future__ import annotations

import csv
import io
import json
import stat
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from grader.grade import Grader

from ..conftest import ROOT

CORPUS = ROOT / "tests" / "corpus"
FIXTURES = Path(__file__).resolve().parent / "batch_fixtures"
BAD_NAME = b"\xff\xfe\xfdbad.frag"  # not UTF-8, and no UTF-8 flag: refused, never guessed

# (student id, top-level prefix, corpus case or None, expected status)
STUDENTS = {
    "101": ("Ann Lee_101_assignsubmission_file_", "correct/lone_fragment", "graded"),
    "102": ("Bo Chan_102_assignsubmission_file_", "mistakes/diffuse_without_light_color", "graded"),
    "103": ("Cy Dee_103_assignsubmission_file_", "mistakes/syntax_error_missing_semicolon", "compile_error"),
    "104": ("Di Eve_104_assignsubmission_file_", None, "invalid_submission"),
    "105": ("Ed Fox_105_assignsubmission_file_", None, "invalid_submission"),
    "107": ("<i>Mallory&co<i>_107_assignsubmission_file_", "mistakes/reflect_l_n", "graded"),
    "201": ("smithjohn_201_301_", "correct/camera_from_inverse_view", "graded"),
}


GL_FIXTURES = ("grader", "exercise6")  # the fixtures that hold a GL context (and ``graders``, which holds several)


@pytest.fixture(autouse=True)
def gl_error_free(request: pytest.FixtureRequest) -> Iterator[None]:
    graders = [g for name in GL_FIXTURES if name in request.fixturenames
               and isinstance(g := request.getfixturevalue(name), Grader)]
    if "graders" in request.fixturenames:  # those made so far; one made during the test is checked after it
        graders += [g for g in request.getfixturevalue("graders").made.values() if g not in graders]
    # Reading ctx.error also clears it; each check reads it once, so a failure names the test that raised it.
    graders = list({id(g.gl): g for g in graders}.values())  # one check per context (reading clears it)
    # glGetError reads the current context, which another test's Grader may have left as another.
    for g in graders:
        g.gl.use()
        assert g.gl.ctx.error == "GL_NO_ERROR", f"a GL error was left before {request.node.name}"
    yield
    if "graders" in request.fixturenames:
        graders += [g for g in request.getfixturevalue("graders").made.values() if g not in graders]
    for g in {id(g.gl): g for g in graders}.values():
        g.gl.use()
        assert g.gl.ctx.error == "GL_NO_ERROR", f"{request.node.name} left a GL error"


def run_cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """``shadergrade ARGS`` as a subprocess from the project root."""
    return subprocess.run([sys.executable, "-m", "grader.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=240, cwd=ROOT)


def _shaders(case: str) -> list[Path]:
    return sorted(p for p in (CORPUS / case).iterdir() if p.suffix in (".frag", ".vert"))


def _nested_zip(case: str) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as inner:
        for path in _shaders(case):
            inner.write(path, f"lighting/{path.name}")
        inner.writestr("../../../nested-escape.frag", "void main() {}")  # zip-slip inside a student's zip
    return buffer.getvalue()


def build_class_zip(path: Path) -> Path:
    """Write the class download described in the module docstring to ``path``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for sid, (prefix, case, _) in STUDENTS.items():
            if sid == "102":
                archive.writestr(prefix + "/submission.zip", _nested_zip(case or ""))
            elif sid == "104":
                archive.writestr(prefix + "/", b"")  # an empty folder
            elif sid == "105":
                archive.writestr(prefix + "/readme.txt", "I could not get SHADERed to run, sorry")
            elif sid == "201":  # Canvas names every file, there are no folders
                for shader in _shaders(case or ""):
                    archive.write(shader, prefix + shader.name)
            else:
                for shader in _shaders(case or ""):
                    archive.write(shader, f"{prefix}/{shader.name}")
        archive.writestr("../escape.frag", "void main() {}")
        archive.writestr("/etc/absolute.frag", "void main() {}")
        link = zipfile.ZipInfo("Zed Link_108_assignsubmission_file_/phong.frag")
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        archive.writestr(link, "/etc/passwd")
        archive.writestr("Bo Mb_109_assignsubmission_file_/phong.frag", b"\0" * (8 * 2**20))  # ~1000:1
        archive.writestr("PLACEHOLDER.frag".replace("PLACEHOLDER", "X" * (len(BAD_NAME) - 5)), "void main() {}")
    data = path.read_bytes().replace(b"X" * (len(BAD_NAME) - 5) + b".frag", BAD_NAME)
    path.write_bytes(data)
    return path


@dataclass
class ClassBatch:
    """One run of ``shadergrade batch`` on the class zip."""

    out: Path
    process: subprocess.CompletedProcess[str]
    grades: list[dict[str, str]]
    results: dict[str, dict[str, Any]]


def read_outputs(out: Path) -> tuple[list[dict[str, str]], dict[str, dict[str, Any]]]:
    """(grades.csv rows, results.jsonl lines by student id)."""
    grades = list(csv.DictReader(io.StringIO((out / "grades.csv").read_text(encoding="utf-8"))))
    lines = [json.loads(line) for line in (out / "results.jsonl").read_text(encoding="utf-8").splitlines()]
    return grades, {line["student"]: line for line in lines}


@pytest.fixture(scope="session")
def class_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_class_zip(tmp_path_factory.mktemp("download") / "submissions.zip")


@pytest.fixture(scope="session")
def class_batch(class_zip: Path, tmp_path_factory: pytest.TempPathFactory) -> ClassBatch:
    out = tmp_path_factory.mktemp("batch") / "out"
    process = run_cli("batch", class_zip, "--assignment", "exercise4", "--out", out, "--jobs", "2",
                      "--moodle-worksheet", FIXTURES / "moodle_worksheet.csv",
                      "--canvas-gradebook", FIXTURES / "canvas_gradebook.csv")
    assert process.returncode == 0, process.stderr
    grades, results = read_outputs(out)
    return ClassBatch(out, process, grades, results)
