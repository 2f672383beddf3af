"""The CLI table shows a task's state: pass, FAIL, or not attempted (a bonus task nothing attempts)."""

from __future__ import annotations

from typing import Any

from grader.table import format_result


def _task(task_id: str, passed: bool, state: str | None) -> dict[str, Any]:
    task: dict[str, Any] = {"id": task_id, "passed": passed, "points": 1.0 if passed else 0.0, "max_points": 1.0,
                            "bonus": task_id == "bonus", "checks": [{"match": 0.2}], "messages": ["why"],
                            "hint": None}
    if state is not None:
        task["state"] = state
    return task


def test_the_table_says_not_attempted_and_shows_no_match_for_it() -> None:
    doc = {"tasks": [_task("base", True, "passed"), _task("wrong", False, "failed"),
                     _task("bonus", False, "not_attempted"), _task("old", False, None)],
           "status": "graded", "score": 1.0, "max_score": 3.0, "bonus_score": 0.0, "messages": [], "renderer": "x"}
    rows = {line.split()[0]: line for line in format_result(doc).splitlines()[2:6]}
    assert "pass" in rows["base"] and "FAIL" in rows["wrong"] and "FAIL" in rows["old"]
    assert "not attempted" in rows["bonus"] and "0.200" not in rows["bonus"] and "0.200" in rows["wrong"]
