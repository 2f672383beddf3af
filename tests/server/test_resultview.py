"""What the result page reads from a document: a task's state, including the document's not_attempted."""

from __future__ import annotations

from server.web.resultview import task_state


def test_the_page_shows_the_documents_not_attempted_state() -> None:
    assert task_state({"passed": False, "state": "not_attempted", "checks": [{"passed": False}]}) == "not attempted"
    assert task_state({"passed": False, "state": "failed", "checks": [{"passed": False}]}) == "failed"
    assert task_state({"passed": True, "state": "passed", "checks": []}) == "passed"
    assert task_state({"passed": False, "checks": []}) == "not attempted"  # no program was graded on it
