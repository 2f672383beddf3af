"""``GradeResult.from_json``: the one reader of the result document, the inverse of ``to_json``."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from grader.errors import ResultDocumentError
from grader.results import GradeResult, Message

from .conftest import ClassBatch


def test_every_document_of_a_class_reads_back_to_itself(class_batch: ClassBatch) -> None:
    documents = [line["result"] for line in class_batch.results.values() if line["result"] is not None]
    assert {d["status"] for d in documents} >= {"graded", "compile_error"}  # both shapes are read
    for document in documents:
        assert GradeResult.from_json(document).to_json() == document


def test_a_compile_error_reads_as_its_message_with_file_line_and_source(class_batch: ClassBatch) -> None:
    result = GradeResult.from_json(class_batch.results["103"]["result"])
    assert result.status == "compile_error" and not result.graded
    (error,) = [m for m in result.messages if m.severity == "error"]
    assert error.where.startswith("phong.frag:18") and error.source_line
    assert error.describe() == f"error: {error.where}: {error.text}\n    | {error.source_line}"


def _graded(class_batch: ClassBatch) -> dict[str, Any]:
    return next(line["result"] for line in class_batch.results.values()
                if line["result"] is not None and line["result"]["status"] == "graded")


@pytest.mark.parametrize(("damage", "problem"), [
    (lambda d: d.pop("tasks"), "document has no 'tasks'"),
    (lambda d: d.update(status="fine"), "unknown status 'fine'"),
    (lambda d: d["tasks"].__setitem__(0, "ambient"), "task is not an object"),
    (lambda d: d["tasks"][0]["checks"][0].pop("match"), "check has no 'match'"),
    (lambda d: d["tasks"][0].update(points="many"), "task is malformed"),
])
def test_a_malformed_document_is_refused_naming_the_part(class_batch: ClassBatch, damage: Any, problem: str) -> None:
    document = copy.deepcopy(_graded(class_batch))
    damage(document)
    with pytest.raises(ResultDocumentError, match=problem):
        GradeResult.from_json(document)


def test_keys_added_later_default_so_older_documents_read(class_batch: ClassBatch) -> None:
    document = copy.deepcopy(_graded(class_batch))
    for key in ("bonus_score", "programs", "renderer"):
        del document[key]
    for task in document["tasks"]:
        task.pop("isolation", None)
        task.pop("hint", None)
    result = GradeResult.from_json(document)
    assert (result.bonus_score, result.programs, result.renderer) == (0.0, (), "")
    assert all(t.hint is None and t.isolation is None for t in result.tasks)


def test_a_message_without_a_file_has_no_location() -> None:
    message = Message.from_json({"severity": "warning", "text": "no point light found"})
    assert (message.where, message.describe()) == ("", "warning: no point light found")
