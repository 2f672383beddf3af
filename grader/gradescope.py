"""Running inside Gradescope: the autograder zip, and the results file its harness reads.

Gradescope unpacks the zip into ``/autograder/source``, runs ``setup.sh`` once when the image is built,
and ``run_autograder`` per submission with the student's files in ``/autograder/submission``; it reads
``/autograder/results/results.json`` (tests with name, score, max_score, status, output, visibility).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from grader.assignment import Assignment, builtin_assignments_dir
from grader.bundled import DATA, bundled, package_dir
from grader.results import GradeResult, TaskResult
from grader.templates import render

_PROJECT = ("pyproject.toml", "README.md", "scripts/system-deps.sh")
_TREES = ("scenes", "reference_shaders")

# The scripts are templates in package data (``grader/templates/gradescope/``).
_SCRIPTS = ("setup.sh", "run_autograder")


def scripts(assignment_id: str) -> dict[str, str]:
    """``setup.sh`` and ``run_autograder`` for the assignment, by name."""
    return {name: render(f"gradescope/{name}", assignment=assignment_id) for name in _SCRIPTS}


def _add(archive: zipfile.ZipFile, path: Path, name: str, mode: int = 0o644) -> None:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))  # fixed: the same project, the same zip
    info.external_attr = (0o100000 | mode) << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    archive.writestr(info, path.read_bytes())


def _tree(folder: Path, prefix: str, skip: tuple[str, ...] = ()) -> dict[str, Path]:
    return {f"{prefix}/{path.relative_to(folder).as_posix()}": path for path in sorted(folder.rglob("*"))
            if path.is_file() and "__pycache__" not in path.parts and path.relative_to(folder).parts[0] not in skip}


def _project_files() -> dict[str, Path]:
    """The project the zip installs, by its name there: the same from a checkout as from an installed wheel
    (whose bundled files live inside the package, ``grader/_data/``)."""
    files = {name: bundled(name) for name in _PROJECT}
    files.update(_tree(package_dir(), "grader", skip=(DATA,)))
    for name in _TREES:
        files.update(_tree(bundled(name), name))
    return files


def package(assignment: Assignment, out: Path) -> list[str]:
    """Write the autograder zip (the project, the assignment, ``setup.sh``, ``run_autograder``); return its
    entries.  An assignment outside ``reference_shaders/`` is packed as ``reference_shaders/<id>/``, so
    a manifest that uses the bundled scenes (``scenes = "../../scenes"``) still finds them."""
    builtin = builtin_assignments_dir().resolve()
    files = {name: (path, 0o644) for name, path in _project_files().items()}
    root = assignment.root.resolve()
    if not root.is_relative_to(builtin):
        for path in sorted(root.rglob("*")):
            if path.is_file():
                files[f"reference_shaders/{assignment.id}/{path.relative_to(root).as_posix()}"] = (path, 0o644)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w") as archive:
        for name, (path, mode) in sorted(files.items()):
            _add(archive, path, name, mode)
        for name, text in scripts(assignment.id).items():
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = (0o100000 | 0o755) << 16
            archive.writestr(info, text)
    return [*_SCRIPTS, *sorted(files)]


def _task_output(task: TaskResult) -> str:
    lines = list(task.messages)
    if task.hint:
        lines.append(f"Hint: {task.hint.get('text', '')}")
    for check in task.checks:
        mark = "passed" if check.passed else "FAILED"
        lines.append(f"{mark}: {check.name} ({check.scene}, {100 * check.match:.1f}% match)")
    return "\n".join(lines)


def results(document: dict[str, Any]) -> dict[str, Any]:
    """The result document in Gradescope's results.json format (one test per task; a submission that
    could not be graded, e.g. a compile error, is a failed first test carrying the messages)."""
    result = GradeResult.from_json(document)
    tests: list[dict[str, Any]] = []
    status = result.status
    errors = [m for m in result.messages if m.severity == "error"]
    if status != "graded" or errors:
        name = {"compile_error": "Compiles", "link_error": "Links"}.get(status, "Can be graded")
        tests.append({"name": name, "score": 0, "max_score": 0, "status": "failed" if status != "graded" else "passed",
                      "output": "\n".join(m.describe() for m in errors) or status, "visibility": "visible"})
    for index, task in enumerate(result.tasks, start=1):
        tests.append({"name": task.title + (" (bonus)" if task.bonus else ""), "number": str(index),
                      "score": task.points, "max_score": task.max_points,
                      "status": "passed" if task.passed else "failed", "output": _task_output(task),
                      "visibility": "visible"})
    notes = [m.describe() for m in result.messages if m.severity != "error"]
    output = f"Status: {status}. Score {result.score:g} / {result.max_score:g} " \
             f"(bonus {result.bonus_score:g})." + ("\n" + "\n".join(notes) if notes else "")
    return {"score": result.score, "output": output, "visibility": "visible", "stdout_visibility": "hidden",
            "tests": tests, "extra_data": {"renderer": result.renderer,
                                           "assignment": {"id": result.assignment_id,
                                                          "version": result.assignment_version}}}


def failed_results(text: str) -> dict[str, Any]:
    """A results file for when the grader itself failed: says so, and never blames the student."""
    return {"score": 0, "output": f"The grader failed on this submission (not your fault): {text}. "
            "Please tell your instructor.", "visibility": "visible", "tests": []}


def write_results(root: Path, payload: dict[str, Any]) -> Path:
    """Write ``root/results/results.json``."""
    folder = root / "results"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "results.json"
    path.write_text(json.dumps(payload, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path
