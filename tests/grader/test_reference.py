"""The reference programs against the manifest: full marks, and the Phong/Blinn distinction."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from grader.assignment import Assignment
from grader.context import create_context
from grader.glsl import with_defines
from grader.grade import Grader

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


# --- how a task's term is isolated ----------------------------------------------------------------

CORPUS = ROOT / "tests" / "corpus"
TUTORIAL = CORPUS / "mistakes" / "shared_factor_tutorial_hard_coded_specular"


def test_every_check_says_how_it_was_judged_and_every_task_how_it_isolates(
        assignment: Assignment, grade: Callable[..., dict[str, Any]]) -> None:
    from grader.results import ISOLATION

    for case in (EXAMPLE, TUTORIAL, CORPUS / "mistakes" / "reflect_l_n"):
        doc = grade(case)
        for task, spec in zip(doc["tasks"], assignment.tasks, strict=True):
            assert task["isolation"]["difference"] == list(spec.difference)
            assert task["isolation"].get("vary", []) == list(spec.vary)
            for check in task["checks"]:
                assert check["isolation"] in ISOLATION, check
                assert check["isolation"] != "varied" or check["passed"]
    example = grade(EXAMPLE)
    assert {c["isolation"] for t in example["tasks"] for c in t["checks"] if c["passed"]} <= {"image"}


def test_a_term_that_shares_its_factors_with_other_terms_is_judged_on_its_own(
        grade: Callable[..., dict[str, Any]]) -> None:
    # (ambient + diffuse + specular) * k_d, ambient = 0.1 * light_color, specular 0.5 * pow(R.V, 32) * C_L.
    doc = grade(TUTORIAL)
    tasks = {t["id"]: t for t in doc["tasks"]}
    assert tasks["diffuse"]["passed"] and not tasks["ambient"]["passed"] and not tasks["specular"]["passed"]
    diffuse = tasks["diffuse"]
    assert all(c["isolation"] == "varied" and c["passed"] for c in diffuse["checks"]), diffuse["checks"]
    assert all("charged to `ambient` and `specular`" in c["message"] for c in diffuse["checks"])
    assert any("another term leaks into this task's factors" in m for m in diffuse["messages"])
    # ... and the tasks charged say where their share was found.
    assert any("the checks of `diffuse` found a constant" in m for m in tasks["ambient"]["messages"])
    assert any("the checks of `diffuse` found a part" in m and "moves with `camera_pos`" in m
               for m in tasks["specular"]["messages"])


def test_an_image_that_is_nan_almost_everywhere_earns_nothing(
        write_program: Callable[..., Path], grade: Callable[..., dict[str, Any]]) -> None:
    # NaN is left out of the ambient and diffuse terms only while most of the object is a number.
    source = REFERENCE.read_text().replace("frag_color = vec4(color, 1.0);",
                                           "frag_color = vec4(color + vec3(log(-1.0 - abs(v_position.x))), 1.0);")
    doc = grade(write_program(source, name="nan_everywhere"))
    assert doc["status"] == "graded" and not any(passed(doc).values()), doc["tasks"]


def test_warm_renders_every_reference_term_a_submission_needs(assignment: Assignment) -> None:
    """After ``warm()``, grading (a leak, NaN that another term causes, failing checks) renders no reference
    term and no geometry of its own: none of the grader's work is charged to a student."""
    from grader.grade import Grader

    grader = Grader(assignment, hints=False)
    try:
        grader.warm()
        terms, geometry = set(grader._reference_terms), set(grader._geometry)
        for case in (TUTORIAL, CORPUS / "mistakes" / "point_specular_unclamped",
                     CORPUS / "mistakes" / "shared_factor_times_light_color", EXAMPLE):
            assert grader.grade_paths([case]).status == "graded"
        assert set(grader._reference_terms) == terms and set(grader._geometry) == geometry
    finally:
        grader.close()


def test_a_correct_program_costs_one_render_per_check_situation(assignment: Assignment, grader: Grader,
                                                                 monkeypatch: Any) -> None:
    grader.warm()
    situations = {(c.scene, c.uniforms) for t in assignment.tasks for c in t.checks}
    draws = []
    original = grader._draw
    monkeypatch.setattr(grader, "_draw", lambda *args, **kw: draws.append(1) or original(*args, **kw))
    doc = grader.grade_paths([EXAMPLE / "phong.vert", EXAMPLE / "blinn.frag"]).to_json()  # earns every task
    assert all(passed(doc).values()) and len(doc["programs"]) == 1
    assert len(draws) == len(situations)


def test_a_grader_draws_in_its_own_context_after_another_came_and_went(grader: Grader) -> None:
    """Creating a context makes it current, and a released one stays current until another is made so: a
    Grader makes its own current before drawing, so its documents do not change and it raises no GL error
    (the autouse ``gl_error_free`` reads the shared grader's context after the test)."""
    before = grader.grade_paths([EXAMPLE]).dumps()
    other = create_context()
    other.ctx.program(vertex_shader="#version 330 core\nvoid main() { gl_Position = vec4(0.0); }",
                      fragment_shader="#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }")
    other.release()
    assert grader.grade_paths([EXAMPLE]).dumps() == before
