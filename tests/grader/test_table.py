"""The CLI table shows a task's state: pass, FAIL, or not attempted (a bonus task nothing attempts)."""

from __future__ import annotations

from typing import Any

from grader.results import CheckResult, TaskResult, TaskState
from grader.table import format_result


def _task(task_id: str, passed: bool, state: TaskState | None) -> dict[str, Any]:
    check = CheckResult("a check", "sphere", passed, 0.2, {}, {})
    task = TaskResult(task_id, task_id, passed, float(passed), float(passed), 1.0, task_id == "bonus", "phong",
                      (check,), ("why",), state=state).to_json()
    if state is None:  # a document older than ``state``
        del task["state"]
    return task


def test_the_table_says_not_attempted_and_shows_no_match_for_it() -> None:
    doc = {"tasks": [_task("base", True, "passed"), _task("wrong", False, "failed"),
                     _task("bonus", False, "not_attempted"), _task("old", False, None)],
           "status": "graded", "score": 1.0, "max_score": 3.0, "bonus_score": 0.0, "messages": [], "renderer": "x"}
    rows = {line.split()[0]: line for line in format_result(doc).splitlines()[2:6]}
    assert "pass" in rows["base"] and "FAIL" in rows["wrong"] and "FAIL" in rows["old"]
    assert "not attempted" in rows["bonus"] and "0.200" not in rows["bonus"] and "0.200" in rows["wrong"]
