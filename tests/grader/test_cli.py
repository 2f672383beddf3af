"""The ``shadergrade grade`` command, run as a user runs it (a subprocess), on each backend."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from grader.context import osmesa_library

from ..conftest import ROOT
from ..waiting import wait_until

EXAMPLE = ROOT / "examples" / "submission"


def run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "grader.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=240, cwd=ROOT)


def test_table_output_and_exit_zero() -> None:
    proc = run("grade", EXAMPLE)
    assert proc.returncode == 0, proc.stderr
    assert "ambient" in proc.stdout and "point_light (bonus)" in proc.stdout
    assert "status: graded   score: 5 / 3" in proc.stdout


def test_json_is_the_result_document(tmp_path: Path) -> None:
    proc = run("grade", "--json", "--images", tmp_path / "img", EXAMPLE / "phong.vert", EXAMPLE / "phong.frag")
    assert proc.returncode == 0, proc.stderr
    doc: dict[str, Any] = json.loads(proc.stdout)
    assert list(doc) == ["status", "score", "max_score", "bonus_score", "tasks", "messages", "programs",
                         "renderer", "assignment"]
    assert doc["assignment"]["id"] == "exercise4" and "llvmpipe" in doc["renderer"]
    task = doc["tasks"][0]
    assert {"id", "title", "passed", "score", "points", "max_points", "bonus", "program", "checks",
            "messages", "hint"} <= set(task)
    check = task["checks"][0]
    assert {"name", "scene", "passed", "match", "uniforms", "camera"} <= set(check)
    assert check["uniforms"]["ambient_color"] == [0.1, 0.1, 0.1]
    for kind in ("student", "reference", "diff", "composite"):
        assert (tmp_path / "img" / "ambient" / f"01-{kind}.png").is_file()


def test_compile_error_exits_three_with_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "phong.frag"
    bad.write_text("#version 330 core\nout vec4 c;\nvoid main() {\n    c = vec4(1.0)\n}\n")
    proc = run("grade", "--json", bad)
    assert proc.returncode == 3
    doc = json.loads(proc.stdout)
    assert doc["status"] == "compile_error"
    error = next(m for m in doc["messages"] if m["severity"] == "error")
    assert (error["file"], error["line"]) == ("phong.frag", 4)  # the line missing its semicolon


def test_usage_errors_exit_two(tmp_path: Path) -> None:
    assert run("grade").returncode == 2
    proc = run("grade", "--assignment", tmp_path / "nowhere", EXAMPLE)
    assert proc.returncode == 2 and "no such assignment" in proc.stderr


def test_invalid_submission_exits_three(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    proc = run("grade", "--json", tmp_path / "notes.txt")
    assert proc.returncode == 3
    assert json.loads(proc.stdout)["status"] == "invalid_submission"


@pytest.mark.osmesa
@pytest.mark.skipif(osmesa_library() is None, reason="libOSMesa is not installed (removed from Mesa 25.1 on)")
def test_osmesa_backend_gives_the_same_verdicts_as_egl() -> None:
    docs = {}
    for backend in ("egl", "osmesa"):
        proc = run("grade", "--json", "--renderer", backend, EXAMPLE)
        assert proc.returncode == 0, proc.stderr
        docs[backend] = json.loads(proc.stdout)
    assert docs["osmesa"]["renderer"].endswith("[osmesa]") and docs["egl"]["renderer"].endswith("[egl]")
    for doc in docs.values():
        doc.pop("renderer")
    assert docs["egl"] == docs["osmesa"]


def test_an_endless_loop_ends_as_timeout_instead_of_hanging(tmp_path: Path) -> None:
    fragment = (EXAMPLE / "phong.frag").read_text().replace(
        "outColor = vec4(color, 1.0);",
        "float c = color.r;\n    for (int i = 0; i < 100000000; i++) { c += sin(c * 1.0001 + float(i)); }\n"
        "    outColor = vec4(color + 1e-30 * c, 1.0);")
    (tmp_path / "phong.frag").write_text(fragment)
    proc = run("grade", "--json", "--timeout", "1", tmp_path / "phong.frag")  # 1 s: twice, then the verdict
    assert proc.returncode == 3, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["status"] == "timeout"
    assert any(m.get("file") == "phong.frag" and "grading stopped after 1 s" in m["text"] for m in doc["messages"])


def _children(pid: int) -> set[int]:
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


def test_sigterm_stops_the_command_and_its_worker(tmp_path: Path) -> None:
    fragment = (EXAMPLE / "phong.frag").read_text().replace(
        "outColor = vec4(color, 1.0);",
        "float c = color.r;\n    for (int i = 0; i < 100000000; i++) { c += sin(c * 1.0001 + float(i)); }\n"
        "    outColor = vec4(color + 1e-30 * c, 1.0);")
    (tmp_path / "phong.frag").write_text(fragment)
    proc = subprocess.Popen([sys.executable, "-m", "grader.cli", "grade", "--timeout", "120",
                             str(tmp_path / "phong.frag")], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    children = wait_until(lambda: _children(proc.pid), "the command starting a worker", interval=0.2)
    time.sleep(2.0)  # the worker is inside the endless draw by now
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    time.sleep(0.5)
    for pid in children:
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text()


def test_a_reader_that_goes_away_is_not_a_grader_failure() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "grader.cli", "grade", str(EXAMPLE)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # like `| head` exiting before the table is written
    with proc.stderr:
        stderr = proc.stderr.read()
    assert proc.wait(timeout=240) == 141, stderr
    assert "Traceback" not in stderr and "grader failed" not in stderr


def test_a_renderer_that_cannot_start_exits_one_with_the_reason() -> None:
    proc = run("grade", "--renderer", "gpu", EXAMPLE)  # this machine has only Mesa's software renderer
    if proc.returncode == 0:
        pytest.skip("this machine has a hardware EGL device")
    assert proc.returncode == 1, proc.stderr
    assert "could not start" in proc.stderr and "hardware EGL device" in proc.stderr
    assert "Traceback" not in proc.stderr
