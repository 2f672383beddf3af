"""The submission corpus: every correct rewrite earns its tasks, every seeded mistake loses its own.

Each folder under ``tests/corpus/correct`` and ``tests/corpus/mistakes`` is one submission plus an
``expect.toml``:

- ``pass`` / ``fail``: task ids whose ``passed`` must be true / false (tasks in neither are not asserted);
  the submission must then be ``graded``.
- ``status`` (instead of pass/fail): the expected submission status, with ``error_file`` (a message must
  name that file) and optionally ``error_line`` (an int, or a list of acceptable lines: Mesa reports a
  missing semicolon on the line of the next token, a friendlier grader on the line that lacks it).
- ``messages_mention``: strings that some message of the result (top level, task or check) must contain.
- ``messages_omit``: strings that no message of the result may contain.
- ``not_attempted``: task ids whose ``state`` must be ``not_attempted`` (a bonus task nothing attempts).
- ``task_messages`` / ``task_omit``: per task id, strings that the task's messages or hint must / may not
  contain.
- a case holding a ``.zip`` hands in the zip itself, as a student uploads it.
- ``hint_task`` and ``hint``: the diagnostic hint id (or a list of acceptable ids) that task should get;
  ``tests/grader/test_hints.py`` holds the catalogue to a hit rate over these, not each case to its id.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tests" / "corpus"
ASSIGNMENT_DIR = ROOT / "reference_shaders" / "exercise4"
TASK_IDS = ("ambient", "diffuse", "specular", "blinn_phong", "point_light")
STATUSES = ("graded", "compile_error", "link_error", "invalid_submission", "timeout", "crashed")
KINDS = ("correct", "mistakes")


def _case_dirs() -> list[Path]:
    return [d for kind in KINDS for d in sorted((CORPUS / kind).iterdir()) if d.is_dir()]


CASES = [pytest.param(d, id=f"{d.parent.name}/{d.name}") for d in _case_dirs()]


def _expect(case: Path) -> dict[str, Any]:
    return tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))


def submission_paths(case: Path) -> list[Path]:
    """What a case hands in: its zip(s) when it holds any (as uploaded), else the folder itself."""
    zips = sorted(case.glob("*.zip"))
    return zips or [case]


# Each case's result document, graded once per session: tests/grader/test_hints.py reads the same cases
# (grading is deterministic, so a second grading would only repeat the first).
_DOCUMENTS: dict[Path, dict[str, Any]] = {}


def graded(grader: Any, case: Path) -> dict[str, Any]:
    """The case's result document, from the session's first grading of it."""
    if case not in _DOCUMENTS:
        _DOCUMENTS[case] = grader.grade_paths(submission_paths(case)).to_json()
    return _DOCUMENTS[case]


def _lines(value: Any) -> list[int]:
    return [value] if isinstance(value, int) else list(value)


# ---------------------------------------------------------------- the corpus itself (no grader needed)


@pytest.mark.parametrize("case", CASES)
def test_expectation_is_well_formed(case: Path) -> None:
    """Every case has a readable expect.toml with known keys, task ids and statuses."""
    exp = _expect(case)
    assert isinstance(exp.get("description"), str) and exp["description"], "description is required"
    known = {"description", "pass", "fail", "status", "error_file", "error_line", "messages_mention", "hint",
             "hint_task", "messages_omit", "not_attempted", "task_messages", "task_omit"}
    assert not set(exp) - known, f"unknown keys {sorted(set(exp) - known)}"
    submission = [p for p in case.rglob("*") if p.is_file() and p.name != "expect.toml"]
    assert submission, "the case has no submission files"
    if "status" in exp:
        assert exp["status"] in STATUSES and exp["status"] != "graded"
        assert "pass" not in exp and "fail" not in exp, "a status case asserts no tasks"
        assert (case / exp["error_file"]).is_file() or any(p.name == exp["error_file"] for p in submission)
        if "error_line" in exp:
            assert all(isinstance(n, int) and n >= 1 for n in _lines(exp["error_line"]))
        return
    passed, failed = exp.get("pass", []), exp.get("fail", []) + exp.get("not_attempted", [])
    assert set(passed) <= set(TASK_IDS) and set(failed) <= set(TASK_IDS), "unknown task id"
    assert not set(passed) & set(failed), "a task cannot both pass and fail"
    if case.parent.name == "correct":
        assert {"ambient", "diffuse", "specular"} <= set(passed), "a correct case earns the three base tasks"
    else:
        assert failed, "a mistake must fail at least the task whose term it breaks"


# ---------------------------------------------------------------- grading


@pytest.fixture(scope="module")
def assignment() -> Any:
    from grader.assignment import load_assignment

    return load_assignment(ASSIGNMENT_DIR)


@pytest.fixture(scope="module")
def grader(assignment: Any) -> Iterator[Any]:
    from grader.grade import Grader

    made = Grader(assignment)
    yield made
    for name in ("close", "release"):
        closer = getattr(made, name, None)
        if callable(closer):
            closer()
            break


def _describe_task(task: dict[str, Any]) -> str:
    out = [f"  task {task['id']}: passed={task['passed']} score={task.get('score')} program={task.get('program')}"]
    for check in task.get("checks", []):
        line = (
            f"    - {check.get('name')} [{check.get('scene')}] passed={check.get('passed')} "
            f"match={check.get('match')} largest_cluster={check.get('largest_cluster')}"
        )
        if check.get("message"):
            line += f": {check['message']}"
        out.append(line)
    out += [f"    * {m}" for m in task.get("messages", [])]
    if task.get("hint"):
        out.append(f"    hint: {task['hint']}")
    return "\n".join(out)


def _describe_messages(doc: dict[str, Any]) -> str:
    out = []
    for m in doc.get("messages", []):
        where = ":".join(str(m[k]) for k in ("file", "line") if m.get(k) is not None)
        out.append(f"  [{m.get('severity')}] {where + ': ' if where else ''}{m.get('text')}")
    return "\n".join(out) or "  (no messages)"


def _all_texts(doc: dict[str, Any]) -> list[str]:
    texts = [str(m.get("text", "")) for m in doc.get("messages", [])]
    for task in doc.get("tasks", []):
        texts += [str(t) for t in task.get("messages", [])]
        texts += [str(c["message"]) for c in task.get("checks", []) if c.get("message")]
        if task.get("hint"):
            texts += [str(v) for v in task["hint"].values()]
    return texts


def _names_file(reported: Any, expected: str) -> bool:
    if not reported:
        return False
    posix = str(reported).replace("\\", "/")
    return posix == expected or posix.endswith("/" + expected) or Path(posix).name == expected


@pytest.mark.parametrize("case", CASES)
def test_corpus_case(grader: Any, case: Path) -> None:
    """Grade one corpus submission and compare it with its expect.toml."""
    exp = _expect(case)
    doc = graded(grader, case)
    header = f"{case.parent.name}/{case.name}: {exp['description']}\nstatus={doc['status']}"
    problems: list[str] = []

    if "status" in exp:
        if doc["status"] != exp["status"]:
            problems.append(f"status is {doc['status']!r}, expected {exp['status']!r}")
        lines = _lines(exp["error_line"]) if "error_line" in exp else None
        hits = [
            m
            for m in doc.get("messages", [])
            if _names_file(m.get("file"), exp["error_file"]) and (lines is None or m.get("line") in lines)
        ]
        if not hits:
            want = exp["error_file"] + (f" line {' or '.join(map(str, lines))}" if lines else "")
            problems.append(f"no message names {want}")
    else:
        if doc["status"] != "graded":
            problems.append(f"status is {doc['status']!r}, expected 'graded'")
        tasks = {t["id"]: t for t in doc.get("tasks", [])}
        wanted = [(t, True) for t in exp.get("pass", [])] + [(t, False) for t in exp.get("fail", [])]
        for task_id, should_pass in wanted:
            task = tasks.get(task_id)
            if task is None:
                problems.append(f"task {task_id} is missing from the result")
            elif bool(task["passed"]) != should_pass:
                verdict = "passed" if task["passed"] else "failed"
                problems.append(
                    f"task {task_id} {verdict}, expected {'pass' if should_pass else 'fail'}:\n" + _describe_task(task)
                )

        for task_id in exp.get("not_attempted", []):
            if task_id in tasks and tasks[task_id].get("state") != "not_attempted":
                problems.append(f"task {task_id} is {tasks[task_id].get('state')!r}, expected 'not_attempted'")
        for task_id, needles in exp.get("task_messages", {}).items():
            task = tasks.get(task_id, {})
            said = " ".join([*task.get("messages", []), *(task.get("hint") or {}).values()])
            problems += [f"task {task_id} does not say {n!r}: {said}" for n in needles if n not in said]
        for task_id, needles in exp.get("task_omit", {}).items():
            task = tasks.get(task_id, {})
            said = " ".join([*task.get("messages", []), *(task.get("hint") or {}).values()])
            problems += [f"task {task_id} says {n!r}: {said}" for n in needles if n in said]

    texts = _all_texts(doc)
    for needle in exp.get("messages_mention", []):
        if not any(needle in t for t in texts):
            problems.append(f"no message mentions {needle!r}")
    for needle in exp.get("messages_omit", []):
        problems += [f"a message says {needle!r}: {t}" for t in texts if needle in t]

    assert not problems, header + "\n" + "\n".join(problems) + "\nmessages:\n" + _describe_messages(doc)
