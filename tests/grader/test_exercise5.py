"""The second built-in exercise (reference_shaders/exercise5), authored as data only.

- Its corpus (``tests/corpus_exercise5/{correct,mistakes}/<case>/``, ``expect.toml`` in the format of
  ``tests/corpus``; see ``tests/grader/test_corpus.py``): every correct rewrite earns its tasks, every
  seeded mistake loses its own, and the catalogue names most seeded mistakes.
- Its mistake catalogue: every variant fails the tasks it names.  Its ``mutants.toml``: every listed
  mutant fails the tasks it names (a known survivor is a strict xfail).
- The command line, as an instructor runs it: ``assignment validate`` accepts the folder, ``batch``
  grades a class of exercise-5 submissions, ``gradescope package`` builds and ``gradescope run`` grades.

Everything is graded for real with one module-scoped Grader; no assertion depends on time.
"""

from __future__ import annotations

import csv
import io
import json
import shutil
import tomllib
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import load_assignment
from grader.grade import Grader
from grader.mutants import MUTANTS_FILE, Analysis, grade_program, load_mutant_file
from grader.mutate import Mutant

from ..conftest import ROOT
from .conftest import run_cli

FOLDER = ROOT / "reference_shaders" / "exercise5"
CORPUS = ROOT / "tests" / "corpus_exercise5"
EXERCISE = load_assignment(FOLDER)
TASK_IDS = tuple(t.id for t in EXERCISE.tasks)
BASE_TASKS = tuple(t.id for t in EXERCISE.tasks if not t.bonus)
STATUSES = ("graded", "compile_error", "link_error", "invalid_submission", "timeout", "crashed")
KINDS = ("correct", "mistakes")


def _case_dirs() -> list[Path]:
    return [d for kind in KINDS for d in sorted((CORPUS / kind).iterdir()) if d.is_dir()]


CASES = [pytest.param(d, id=f"{d.parent.name}/{d.name}") for d in _case_dirs()]


def _expect(case: Path) -> dict[str, Any]:
    return tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))


def _lines(value: Any) -> list[int]:
    return [value] if isinstance(value, int) else list(value)


@pytest.fixture(scope="module")
def exercise5() -> Iterator[Grader]:
    made = Grader(EXERCISE)
    yield made
    made.close()


def _describe(task: dict[str, Any]) -> str:
    out = [f"  task {task['id']}: passed={task['passed']} program={task.get('program')}"]
    out += [f"    - {c['name']} [{c['scene']}] passed={c['passed']} match={c['match']:.4f} "
            f"cluster={c['largest_cluster']}" for c in task.get("checks", [])]
    if task.get("hint"):
        out.append(f"    hint: {task['hint']['id']}")
    return "\n".join(out)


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


@pytest.mark.parametrize("case", CASES)
def test_expectation_is_well_formed(case: Path) -> None:
    exp = _expect(case)
    assert isinstance(exp.get("description"), str) and exp["description"], "description is required"
    known = {"description", "pass", "fail", "status", "error_file", "error_line", "hint", "hint_task"}
    assert not set(exp) - known, f"unknown keys {sorted(set(exp) - known)}"
    assert [p for p in case.rglob("*") if p.is_file() and p.name != "expect.toml"], "no submission files"
    if "status" in exp:
        assert exp["status"] in STATUSES and exp["status"] != "graded"
        assert "pass" not in exp and "fail" not in exp
        assert (case / exp["error_file"]).is_file()
        return
    passed, failed = exp.get("pass", []), exp.get("fail", [])
    assert set(passed) <= set(TASK_IDS) and set(failed) <= set(TASK_IDS), "unknown task id"
    assert not set(passed) & set(failed)
    if case.parent.name == "correct":
        assert set(BASE_TASKS) <= set(passed), "a correct case earns every task that is not a bonus"
    else:
        assert failed, "a mistake must fail at least the task whose term it breaks"
    if "hint" in exp:
        assert exp["hint_task"] in failed and exp["hint"] in {m.id for m in EXERCISE.mistakes}


def test_the_corpus_has_several_rewrites_and_a_case_per_catalogued_mistake() -> None:
    correct = [d for d in _case_dirs() if d.parent.name == "correct"]
    assert len(correct) >= 6
    hinted = {_expect(d).get("hint") for d in _case_dirs() if d.parent.name == "mistakes"}
    assert {m.id for m in EXERCISE.mistakes} <= hinted


# ---------------------------------------------------------------- grading the corpus


@pytest.mark.parametrize("case", CASES)
def test_corpus_case(exercise5: Grader, corpus_document: Any, case: Path) -> None:
    exp = _expect(case)
    doc = corpus_document(exercise5, case)  # graded once: the hints test reads the same documents
    header = f"{case.parent.name}/{case.name}: {exp['description']}\nstatus={doc['status']}"
    problems: list[str] = []
    if "status" in exp:
        if doc["status"] != exp["status"]:
            problems.append(f"status is {doc['status']!r}, expected {exp['status']!r}")
        lines = _lines(exp["error_line"]) if "error_line" in exp else None
        if not any(str(m.get("file", "")).endswith(exp["error_file"]) and (lines is None or m.get("line") in lines)
                   for m in doc["messages"]):
            problems.append(f"no message names {exp['error_file']} at line {lines}")
    else:
        if doc["status"] != "graded":
            problems.append(f"status is {doc['status']!r}, expected 'graded'")
        tasks = {t["id"]: t for t in doc["tasks"]}
        wanted = [(t, True) for t in exp.get("pass", [])] + [(t, False) for t in exp.get("fail", [])]
        for task_id, should_pass in wanted:
            if bool(tasks[task_id]["passed"]) != should_pass:
                problems.append(f"task {task_id} {'passed' if tasks[task_id]['passed'] else 'failed'}, expected "
                                f"{'pass' if should_pass else 'fail'}:\n" + _describe(tasks[task_id]))
        if case.parent.name == "correct":
            hinted = [t["id"] for t in doc["tasks"] if t["hint"] and t["id"] in exp.get("pass", [])]
            if hinted:
                problems.append(f"a passed task got a hint: {hinted}")
    assert not problems, header + "\n" + "\n".join(problems)


def test_hints_name_the_seeded_mistake_for_at_least_90_percent(exercise5: Grader, corpus_document: Any) -> None:
    cases = [c for c in sorted((CORPUS / "mistakes").iterdir()) if "hint" in _expect(c)]
    assert len(cases) >= 20
    misses = []
    for case in cases:
        exp = _expect(case)
        doc = corpus_document(exercise5, case)
        task = next(t for t in doc["tasks"] if t["id"] == exp["hint_task"])
        got = task["hint"]["id"] if task["hint"] else None
        if got != exp["hint"]:
            misses.append(f"{case.name}: {exp['hint_task']} got {got}, expected {exp['hint']}")
    rate = 1 - len(misses) / len(cases)
    assert rate >= 0.9, f"hit rate {rate:.0%}; misses: " + "; ".join(misses)


# ---------------------------------------------------------------- the catalogue and the checked-in mutants


def _catalogue() -> Iterator[object]:
    for mistake in EXERCISE.mistakes:
        for index, variant in enumerate(mistake.variants):
            yield pytest.param(mistake.tasks, variant.id, id=f"{mistake.id}-{index}")


@pytest.mark.parametrize(("tasks", "variant"), list(_catalogue()))
def test_a_catalogued_mistake_fails_the_tasks_it_names(exercise5: Grader, tasks: tuple[str, ...],
                                                       variant: str) -> None:
    result = grade_program(exercise5, variant)
    assert result.status == "graded", result.messages
    passed = {t.id for t in result.tasks if t.passed}
    assert not passed & set(tasks), f"{variant} passes {sorted(passed & set(tasks))}"


def _checked_in() -> Iterator[object]:
    for mutant in load_mutant_file(FOLDER / MUTANTS_FILE, EXERCISE):
        marks = [pytest.mark.xfail(strict=True, reason=mutant.survives)] if mutant.survives else []
        yield pytest.param(mutant, marks=marks, id=mutant.name.encode("ascii", "replace").decode())


@pytest.fixture(scope="module")
def analysis(exercise5: Grader) -> Iterator[Analysis]:
    made = Analysis(exercise5, situations=12)
    yield made
    made.close()


def test_the_unmutated_programs_pass_what_they_are_references_of(analysis: Analysis) -> None:
    for program in EXERCISE.programs:
        expected = {t.id for t in EXERCISE.tasks if program.id in t.references}
        assert expected <= analysis.passing(program.id), program.id


@pytest.mark.parametrize("mutant", list(_checked_in()))
def test_a_checked_in_mutant_is_killed(analysis: Analysis, mutant: Mutant) -> None:
    result = analysis.run(mutant)
    assert result.status != "stillborn", result.message
    missing = set(mutant.kills) - result.failed_tasks
    margins = {t.id: t.margin for t in result.tasks}
    assert not missing, f"{mutant.name!r} survives {sorted(missing)} (margins {margins})"


# ---------------------------------------------------------------- the command line


def test_validate_accepts_the_folder(tmp_path: Path) -> None:
    proc = run_cli("assignment", "validate", "reference_shaders/exercise5", "--out", tmp_path / "preview")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"valid: {len(TASK_IDS)} tasks" in proc.stdout
    for program in ("smooth_edge", "linear_edge"):
        assert (tmp_path / "preview" / program / "spot" / "01-reference.png").is_file()


# (student folder, corpus case, expected status, tasks expected to score)
CLASS = {
    "ann": ("correct/handout_canonical", "graded", {"spot", "attenuation", "toon", "rim"}),
    "bo": ("correct/lone_fragment_structs", "graded", {"spot", "attenuation", "toon", "rim"}),
    "cy": ("mistakes/attenuation_d_instead_of_d2", "graded", {"spot", "toon", "rim"}),
    "di": ("mistakes/syntax_error_missing_semicolon", "compile_error", set()),
}


def test_batch_grades_a_class_of_exercise5_submissions(tmp_path: Path) -> None:
    for student, (case, _, _) in CLASS.items():
        shutil.copytree(CORPUS / case, tmp_path / "class" / student, ignore=shutil.ignore_patterns("expect.toml"))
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
    shutil.copytree(CORPUS / "correct" / "ternary_bands_no_rim", tmp_path / "gs" / "submission",
                    ignore=shutil.ignore_patterns("expect.toml"))
    proc = run_cli("gradescope", "run", "--root", tmp_path / "gs", "--assignment", "exercise5")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    results = json.loads((tmp_path / "gs" / "results" / "results.json").read_text(encoding="utf-8"))
    assert [t["status"] for t in results["tests"]] == ["passed", "passed", "passed", "failed"]
    assert results["tests"][3]["name"].endswith("(bonus)") and results["score"] == 3

