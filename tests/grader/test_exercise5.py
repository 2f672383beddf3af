"""The second built-in exercise (reference_shaders/exercise5), authored as data only.

- The folder is data with a handout, and its corpus has several correct rewrites and a hinted case per
  catalogued mistake.  The corpus itself (``tests/corpus_exercise5/``, found by its corpus.toml) is graded
  by the same parametrised tests as every assignment's (``test_corpus.py``, ``test_hints.py``), its
  checked-in mutants by ``test_mutants.py``, and ``assignment validate`` (every catalogued mistake fails
  the tasks it names) by ``test_validate.py``.
- The command line, as an instructor runs it: ``batch`` grades a class of exercise-5 submissions,
  ``gradescope package`` builds and ``gradescope run`` grades.

No assertion depends on time.
"""

from __future__ import annotations

import csv
import io
import json
import shutil
import zipfile
from pathlib import Path

from grader.assignment import load_assignment

from ..conftest import ROOT
from .conftest import run_cli
from .corpora import corpus_of, expect, wanted_hints

FOLDER = ROOT / "reference_shaders" / "exercise5"
CORPUS = corpus_of("exercise5")
EXERCISE = load_assignment(FOLDER)
TASK_IDS = tuple(t.id for t in EXERCISE.tasks)


# ---------------------------------------------------------------- the folder and the corpus (no GL)


def test_the_exercise_is_a_folder_of_data_with_a_handout() -> None:
    assert EXERCISE.id == "exercise5" and TASK_IDS == ("spot", "attenuation", "toon", "rim")
    assert [t.id for t in EXERCISE.tasks if t.bonus] == ["rim"]
    assert not list(FOLDER.rglob("*.py"))
    handout = (FOLDER / "handout.md").read_text(encoding="utf-8")
    for quantity in EXERCISE.quantities:
        if quantity.role not in ("matrix",):
            assert f"`{quantity.id}`" in handout, f"the handout does not name {quantity.id}"
    assert "min(floor(4" in handout, "the handout states the band rule"
    for task in EXERCISE.tasks:  # every task is judged on a term of its own
        assert task.difference and set(task.difference) <= set(task.depends_on)


def test_the_corpus_has_several_rewrites_and_a_case_per_catalogued_mistake() -> None:
    assert CORPUS.root == ROOT / "tests" / "corpus_exercise5"
    assert len(CORPUS.cases("correct")) >= 6
    hinted = {h for d in CORPUS.cases("mistakes") if "hint" in expect(d) for h in wanted_hints(expect(d))}
    assert {m.id for m in EXERCISE.mistakes} <= hinted


# (student folder, corpus case, expected status, tasks expected to score)
CLASS = {
    "ann": ("correct/handout_canonical", "graded", {"spot", "attenuation", "toon", "rim"}),
    "bo": ("correct/lone_fragment_structs", "graded", {"spot", "attenuation", "toon", "rim"}),
    "cy": ("mistakes/attenuation_d_instead_of_d2", "graded", {"spot", "toon", "rim"}),
    "di": ("mistakes/syntax_error_missing_semicolon", "compile_error", set()),
}


def test_batch_grades_a_class_of_exercise5_submissions(tmp_path: Path) -> None:
    for student, (case, _, _) in CLASS.items():
        shutil.copytree(CORPUS.root / case, tmp_path / "class" / student, ignore=shutil.ignore_patterns("expect.toml"))
    out = tmp_path / "grades"
    proc = run_cli("batch", tmp_path / "class", "--assignment", "reference_shaders/exercise5", "--out", out,
                   "--jobs", "1", "--no-report")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = {r["student"]: r for r in csv.DictReader(io.StringIO((out / "grades.csv").read_text(encoding="utf-8")))}
    assert set(rows) == set(CLASS)
    for student, (_, status, scoring) in CLASS.items():
        row = rows[student]
        assert row["status"] == status, row
        if status == "graded":
            assert {t for t in TASK_IDS if float(row[t]) > 0} == scoring, row
    documents = [json.loads(line) for line in (out / "results.jsonl").read_text(encoding="utf-8").splitlines()]
    assert {d["result"]["assignment"]["id"] for d in documents} == {"exercise5"}


def test_gradescope_packages_and_runs_exercise5(tmp_path: Path) -> None:
    proc = run_cli("gradescope", "package", "--assignment", "reference_shaders/exercise5", "--out",
                   tmp_path / "autograder.zip")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with zipfile.ZipFile(tmp_path / "autograder.zip") as archive:
        names = set(archive.namelist())
        run = archive.read("run_autograder").decode()
    assert {"reference_shaders/exercise5/assignment.toml", "reference_shaders/exercise5/reference.frag",
            "scenes/sphere.toml"} <= names
    assert "--assignment exercise5" in run
    shutil.copytree(CORPUS.root / "correct" / "ternary_bands_no_rim", tmp_path / "gs" / "submission",
                    ignore=shutil.ignore_patterns("expect.toml"))
    proc = run_cli("gradescope", "run", "--root", tmp_path / "gs", "--assignment", "exercise5")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    results = json.loads((tmp_path / "gs" / "results" / "results.json").read_text(encoding="utf-8"))
    assert [t["status"] for t in results["tests"]] == ["passed", "passed", "passed", "failed"]
    assert results["tests"][3]["name"].endswith("(bonus)") and results["score"] == 3

