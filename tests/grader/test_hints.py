"""Diagnostic hints: the catalogue names the right mistake, and a correct submission never gets a hint."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import Assignment
from grader.grade import Grader

from ..conftest import ROOT
from .test_corpus import graded

CORPUS = ROOT / "tests" / "corpus"
# The mistakes the grading-core issue lists, by catalogue id (hard-coded quantities are interface hints).
REQUIRED = {"no_renormalisation", "unclamped_n_dot_l", "unclamped_r_dot_v", "reflect_sign",
            "light_direction_negated", "phong_instead_of_blinn", "linear_falloff", "no_falloff",
            "ambient_missing", "ambient_without_k_a", "normals_not_rotated", "constant_view_vector",
            "specular_tinted_by_k_d", "camera_position_ignored", "half_vector_not_normalised"}


def _expect(case: Path) -> dict[str, Any]:
    return tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))


def test_catalogue_covers_the_listed_mistakes(assignment: Assignment) -> None:
    assert {m.id for m in assignment.mistakes} >= REQUIRED
    for mistake in assignment.mistakes:
        assert mistake.hint and all(t in {task.id for task in assignment.tasks} for t in mistake.tasks)


def test_hints_name_the_right_mistake_for_at_least_80_percent(grader: Grader) -> None:
    cases = [c for c in sorted((CORPUS / "mistakes").iterdir()) if "hint" in _expect(c)]
    assert len(cases) >= 20
    misses = []
    for case in cases:
        exp = _expect(case)
        wanted = exp["hint"] if isinstance(exp["hint"], list) else [exp["hint"]]
        doc = graded(grader, case)
        task = next(t for t in doc["tasks"] if t["id"] == exp["hint_task"])
        got = task["hint"]["id"] if task["hint"] else None
        if got not in wanted:
            misses.append(f"{case.name}: {exp['hint_task']} got {got}, expected {wanted}")
    rate = 1 - len(misses) / len(cases)
    assert rate >= 0.8, f"hit rate {rate:.0%}; misses: " + "; ".join(misses)
    print(f"hint hit rate {rate:.0%} over {len(cases)} cases; misses: {misses}")


@pytest.mark.parametrize("case", sorted((CORPUS / "correct").iterdir()), ids=lambda p: p.name)
def test_a_correct_submission_never_gets_a_hint(grader: Grader, case: Path) -> None:
    doc = graded(grader, case)
    assert [t["id"] for t in doc["tasks"] if t["hint"]] == []


def test_hint_appears_in_the_document_with_id_and_text(grader: Grader) -> None:
    doc = grader.grade_paths([CORPUS / "mistakes" / "reflect_l_n"]).to_json()
    task = next(t for t in doc["tasks"] if t["id"] == "specular")
    assert task["hint"]["id"] == "reflect_sign" and "reflect(-light_dir, normal)" in task["hint"]["text"]
    assert next(t for t in doc["tasks"] if t["id"] == "ambient")["hint"] is None


def test_a_declared_but_unused_term_is_named_rather_than_a_lookalike_mistake(grader: Grader,
                                                                             assignment: Assignment) -> None:
    # The starter writes black: every term is missing, which a catalogued mistake may happen to resemble;
    # the unused uniform is the certain explanation.  Its bonus uniforms are only declared (and named in
    # comments), which attempts no bonus task, so those get no hint.
    starter = assignment.root
    doc = grader.grade_paths([starter / "starter.vert", starter / "starter.frag"]).to_json()
    hints = {t["id"]: t["hint"]["id"] if t["hint"] else None for t in doc["tasks"]}
    assert hints == {"ambient": "unused_uniform:ambient_color", "diffuse": "unused_uniform:k_d",
                     "specular": "unused_uniform:k_s", "blinn_phong": None, "point_light": None}
