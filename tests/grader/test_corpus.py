"""The submission corpora: every correct rewrite earns its tasks, every seeded mistake loses its own.

Every case of every assignment's corpus (``tests/grader/corpora.py`` finds them and documents the
``expect.toml`` format) is graded by its assignment's session grader and compared with its expectation;
a correct rewrite never gets a hint.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from grader.assignment import MEASURE_FAMILIES

from ..conftest import Graders
from .corpora import STATUSES, Corpus, case_params, expect, grade_case, wanted_hints


def _lines(value: Any) -> list[int]:
    return [value] if isinstance(value, int) else list(value)


# The grader's own hints, of any assignment: the object not drawn, a term silent in all or some of its
# quantities or not their product (``term_lacks:<quantity>`` below), a measured parameter of the formula.
GRADER_HINTS = {"nothing_drawn", "term_missing", "term_not_product", *(f"measured:{f}" for f in MEASURE_FAMILIES)}


def _known_hint(corpus: Corpus, hint: str) -> bool:
    """A catalogued mistake, one of the grader's own hints, or an interface hint about one of the interface's
    quantities."""
    if hint in GRADER_HINTS:
        return True
    kind, _, quantity = hint.partition(":")
    if not quantity:
        return hint in {m.id for m in corpus.assignment.mistakes}
    return bool(kind) and quantity in {q.id for q in corpus.assignment.quantities}


# ---------------------------------------------------------------- the corpus itself (no grader needed)


@pytest.mark.parametrize(("corpus", "case"), case_params())
def test_expectation_is_well_formed(corpus: Corpus, case: Path) -> None:
    """Every case has a readable expect.toml with known keys, task ids, statuses and hints."""
    exp = expect(case)
    tasks = {t.id for t in corpus.assignment.tasks}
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
    assert set(passed) <= tasks and set(failed) <= tasks, "unknown task id"
    assert not set(passed) & set(failed), "a task cannot both pass and fail"
    if case.parent.name == "correct":
        base = {t.id for t in corpus.assignment.tasks if not t.bonus}
        assert base <= set(passed), "a correct case earns every task that is not a bonus"
    else:
        assert failed, "a mistake must fail at least the task whose term it breaks"
    if "hint" in exp:
        assert exp["hint_task"] in failed, "a hint is expected on a task the case fails"
        assert all(_known_hint(corpus, h) for h in wanted_hints(exp)), "unknown hint id"


# ---------------------------------------------------------------- grading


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


def _status_problems(exp: dict[str, Any], doc: dict[str, Any]) -> list[str]:
    problems = []
    if doc["status"] != exp["status"]:
        problems.append(f"status is {doc['status']!r}, expected {exp['status']!r}")
    lines = _lines(exp["error_line"]) if "error_line" in exp else None
    hits = [m for m in doc.get("messages", [])
            if _names_file(m.get("file"), exp["error_file"]) and (lines is None or m.get("line") in lines)]
    if not hits:
        problems.append(f"no message names {exp['error_file']}" + (f" line {' or '.join(map(str, lines))}"
                                                                   if lines else ""))
    return problems


def _said(task: dict[str, Any]) -> str:
    """A task's messages and hint, as one text."""
    return " ".join([*task.get("messages", []), *(task.get("hint") or {}).values()])


def _task_problems(exp: dict[str, Any], doc: dict[str, Any], correct: bool) -> list[str]:
    problems = [] if doc["status"] == "graded" else [f"status is {doc['status']!r}, expected 'graded'"]
    tasks = {t["id"]: t for t in doc.get("tasks", [])}
    wanted = [(t, True) for t in exp.get("pass", [])] + [(t, False) for t in exp.get("fail", [])]
    for task_id, should_pass in wanted:
        task = tasks.get(task_id)
        if task is None:
            problems.append(f"task {task_id} is missing from the result")
        elif bool(task["passed"]) != should_pass:
            verdict = "passed" if task["passed"] else "failed"
            problems.append(f"task {task_id} {verdict}, expected {'pass' if should_pass else 'fail'}:\n"
                            + _describe_task(task))
    for task_id in exp.get("not_attempted", []):
        if task_id in tasks and tasks[task_id].get("state") != "not_attempted":
            problems.append(f"task {task_id} is {tasks[task_id].get('state')!r}, expected 'not_attempted'")
    for task_id, needles in exp.get("task_messages", {}).items():
        said = _said(tasks.get(task_id, {}))
        problems += [f"task {task_id} does not say {n!r}: {said}" for n in needles if n not in said]
    for task_id, needles in exp.get("task_omit", {}).items():
        said = _said(tasks.get(task_id, {}))
        problems += [f"task {task_id} says {n!r}: {said}" for n in needles if n in said]
    hinted = [t["id"] for t in doc.get("tasks", []) if t["hint"]]
    if correct and hinted:
        problems.append(f"a correct submission got hints on {hinted}")
    return problems


@pytest.mark.parametrize(("corpus", "case"), case_params())
def test_corpus_case(graders: Graders, corpus: Corpus, case: Path) -> None:
    """Grade one corpus submission and compare it with its expect.toml."""
    exp = expect(case)
    doc = grade_case(graders, corpus, case)
    header = f"{corpus.assignment_id}: {case.parent.name}/{case.name}: {exp['description']}\nstatus={doc['status']}"
    problems = _status_problems(exp, doc) if "status" in exp else _task_problems(exp, doc,
                                                                                 case.parent.name == "correct")
    texts = _all_texts(doc)
    problems += [f"no message mentions {needle!r}" for needle in exp.get("messages_mention", [])
                 if not any(needle in t for t in texts)]
    problems += [f"a message says {needle!r}: {t}" for needle in exp.get("messages_omit", []) for t in texts
                 if needle in t]
    assert not problems, header + "\n" + "\n".join(problems) + "\nmessages:\n" + _describe_messages(doc)
