"""Diagnostic hints: each catalogue names the right mistake, and a correct submission never gets a hint.

The hit rate is measured over every assignment's corpus (``tests/grader/corpora.py``) with the documents
the corpus tests graded (a correct case's "no hint" is asserted there, in ``test_corpus_case``).
"""

from __future__ import annotations

import pytest

from grader.assignment import Assignment
from grader.grade import Grader

from ..conftest import Graders
from .corpora import Corpus, corpus_of, corpus_params, expect, grade_case, wanted_hints

# The mistakes the grading-core issue lists for exercise 4, by catalogue id (hard-coded quantities are
# interface hints).
REQUIRED = {"no_renormalisation", "unclamped_n_dot_l", "unclamped_r_dot_v", "reflect_sign",
            "light_direction_negated", "phong_instead_of_blinn", "linear_falloff", "no_falloff",
            "ambient_missing", "ambient_without_k_a", "normals_not_rotated", "constant_view_vector",
            "specular_tinted_by_k_d", "camera_position_ignored", "half_vector_not_normalised"}


def test_catalogue_covers_the_listed_mistakes(assignment: Assignment) -> None:
    assert {m.id for m in assignment.mistakes} >= REQUIRED
    for mistake in assignment.mistakes:
        assert mistake.hint and all(t in {task.id for task in assignment.tasks} for t in mistake.tasks)


@pytest.mark.parametrize("corpus", corpus_params())
def test_hints_name_the_right_mistake_for_the_corpus_hit_rate(graders: Graders, corpus: Corpus) -> None:
    cases = [c for c in corpus.cases("mistakes") if "hint" in expect(c)]
    assert cases and (len(cases) >= 20 or corpus.hint_rate == 1.0), \
        "a rate needs 20 hinted cases; a smaller corpus must name every hint (hint_rate = 1.0)"
    misses = []
    for case in cases:
        exp = expect(case)
        doc = grade_case(graders, corpus, case)
        task = next(t for t in doc["tasks"] if t["id"] == exp["hint_task"])
        got = task["hint"]["id"] if task["hint"] else None
        if got not in wanted_hints(exp):
            misses.append(f"{case.name}: {exp['hint_task']} got {got}, expected {wanted_hints(exp)}")
    rate = 1 - len(misses) / len(cases)
    assert rate >= corpus.hint_rate, f"hit rate {rate:.0%}; misses: " + "; ".join(misses)
    print(f"{corpus.assignment_id}: hint hit rate {rate:.0%} over {len(cases)} cases; misses: {misses}")


def test_hint_appears_in_the_document_with_id_and_text(graders: Graders) -> None:
    corpus = corpus_of("exercise4")
    doc = grade_case(graders, corpus, corpus.root / "mistakes" / "reflect_l_n")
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
