"""The reference programs against the manifest: full marks, and the Phong/Blinn distinction."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from grader.assignment import Assignment
from grader.glsl import with_defines

from ..conftest import ROOT

EXAMPLE = ROOT / "examples" / "submission"
REFERENCE = ROOT / "reference_shaders" / "exercise4" / "reference.frag"


def passed(doc: dict[str, Any]) -> dict[str, bool]:
    return {t["id"]: t["passed"] for t in doc["tasks"]}


def test_example_submission_scores_full_marks(grade: Callable[..., dict[str, Any]]) -> None:
    doc = grade(EXAMPLE)
    assert doc["status"] == "graded"
    assert all(passed(doc).values()), doc["tasks"]
    assert (doc["score"], doc["max_score"], doc["bonus_score"]) == (5.0, 3.0, 2.0)


def test_every_reference_variant_passes_what_it_implements(
        assignment: Assignment, write_program: Callable[..., Path], grade: Callable[..., dict[str, Any]]) -> None:
    for defines in ((), ("GATED",), ("BLINN",), ("BLINN", "GATED")):
        doc = grade(write_program(with_defines(REFERENCE.read_text(), defines), name="ref_" + "_".join(defines)))
        result = passed(doc)
        blinn = "BLINN" in defines
        assert result == {"ambient": True, "diffuse": True, "specular": True, "blinn_phong": blinn,
                          "point_light": True}, (defines, doc["tasks"])


def test_phong_fails_blinn_phong_and_blinn_passes_both(grade: Callable[..., dict[str, Any]]) -> None:
    phong = grade(EXAMPLE / "phong.vert", EXAMPLE / "phong.frag")
    assert passed(phong)["specular"] and not passed(phong)["blinn_phong"]
    blinn = grade(EXAMPLE / "phong.vert", EXAMPLE / "blinn.frag")
    assert passed(blinn)["specular"] and passed(blinn)["blinn_phong"]


def test_same_input_gives_byte_identical_json(grader: Any) -> None:
    first = grader.grade_paths([EXAMPLE]).dumps()
    second = grader.grade_paths([EXAMPLE]).dumps()
    assert first == second
