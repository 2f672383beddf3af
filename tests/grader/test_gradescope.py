"""Gradescope: the autograder zip, and ``gradescope run --root`` writing a valid results.json."""

from __future__ import annotations

import json
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

from grader import gradescope

from ..conftest import ROOT
from .conftest import ClassBatch, run_cli

EXAMPLE = ROOT / "examples" / "submission"


def _valid(results: dict[str, Any]) -> None:
    """The shape Gradescope's harness reads."""
    assert isinstance(results["score"], float | int) and isinstance(results["output"], str)
    for test in results["tests"]:
        assert {"name", "score", "max_score", "output", "visibility", "status"} <= set(test)
        assert test["visibility"] in ("visible", "hidden", "after_due_date", "after_published")
        assert test["status"] in ("passed", "failed") and 0 <= test["score"] <= test["max_score"] or (
            test["max_score"] == 0 and test["score"] == 0)


def test_run_grades_the_submission_folder(tmp_path: Path) -> None:
    shutil.copytree(EXAMPLE, tmp_path / "submission")
    proc = run_cli("gradescope", "run", "--root", tmp_path)
    assert proc.returncode == 0, proc.stderr
    results = json.loads((tmp_path / "results" / "results.json").read_text(encoding="utf-8"))
    _valid(results)
    assert results["score"] == 5 and [t["status"] for t in results["tests"]] == ["passed"] * 5
    assert results["tests"][3]["name"].endswith("(bonus)")


def test_a_compile_error_is_a_failed_test_with_the_message(class_batch: ClassBatch) -> None:
    results = gradescope.results(class_batch.results["103"]["result"])
    _valid(results)
    first = results["tests"][0]
    assert (first["name"], first["status"]) == ("Compiles", "failed")
    assert "phong.frag:18" in first["output"] and "|" in first["output"]  # file, line and the source line
    assert results["score"] == 0


def test_package_holds_setup_run_and_the_project(tmp_path: Path) -> None:
    proc = run_cli("gradescope", "package", "--assignment", "exercise4", "--out", tmp_path / "autograder.zip")
    assert proc.returncode == 0, proc.stderr
    with zipfile.ZipFile(tmp_path / "autograder.zip") as archive:
        names = set(archive.namelist())
        assert {"setup.sh", "run_autograder", "pyproject.toml", "grader/cli.py", "scripts/system-deps.sh",
                "reference_shaders/exercise4/assignment.toml"} <= names
        assert not any("__pycache__" in n or n.startswith(("tests/", ".venv")) for n in names)
        for script in ("setup.sh", "run_autograder"):
            assert stat.S_IMODE(archive.getinfo(script).external_attr >> 16) == 0o755
        run = archive.read("run_autograder").decode()
        assert "python -m grader.cli gradescope run --root /autograder --assignment exercise4" in run
        assert "system-deps.sh" in archive.read("setup.sh").decode()


def test_the_templates_ship_as_package_data(tmp_path: Path) -> None:
    # setuptools' own build step on a copy of the project: what it copies is what a wheel holds.
    project = tmp_path / "project"
    shutil.copytree(ROOT / "grader", project / "grader", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, project / name)
    build = ("import sys, setuptools; sys.argv = ['setup.py', '-q', 'build_py', '-d', sys.argv[1]]; "
             "setuptools.setup()")
    proc = subprocess.run([sys.executable, "-c", build, str(tmp_path / "lib")], cwd=project, capture_output=True,
                          text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    source = ROOT / "grader" / "templates"
    expected = {p.relative_to(source).as_posix() for p in source.rglob("*")
                if p.is_file() and "__pycache__" not in p.parts}
    built = tmp_path / "lib" / "grader" / "templates"
    assert {p.relative_to(built).as_posix() for p in built.rglob("*") if p.is_file()} == expected
    assert {"report/index.html", "gradescope/run_autograder"} <= expected
