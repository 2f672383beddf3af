"""The exercise4 manifest itself: valid, and every check keeps the reference below saturation."""

from __future__ import annotations

from pathlib import Path

import pytest

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentError
from grader.glsl import with_defines
from grader.grade import Grader
from grader.submission import ProgramSource, SourceFile, Submission

from ..conftest import ROOT


def test_every_check_stays_below_saturation(assignment: Assignment, grader: Grader) -> None:
    too_bright = []
    for task in assignment.tasks:
        for check in task.checks:
            peak, _ = grader.reference_saturation(task, check)
            if peak > 1.0:
                too_bright.append(f"{task.id}/{check.name}: {peak:.3f}")
    assert not too_bright, "saturating checks hide the term they grade: " + ", ".join(too_bright)


def test_a_hard_coded_white_light_or_full_reflectivity_elsewhere_costs_no_task(
        assignment: Assignment, grader: Grader) -> None:
    """Headroom: a student who hard-codes another term's colour (1, 1, 1) must not lose this task's point,
    even where that saturates what the display shows (the term is summed from renders that are not
    clipped to [0, 1]).  Each reference, with the quantity made a white constant, still passes every
    task whose term does not use it."""
    problems = []
    for qid in ("light_color", "k_d", "k_s"):
        tasks = [t for t in assignment.tasks if qid not in t.depends_on and qid not in t.difference]
        for pid in dict.fromkeys(pid for t in tasks for pid in t.references):
            ref = assignment.program(pid)
            declaration = f"uniform vec3 {qid};"
            assert declaration in ref.fragment_source
            fragment = with_defines(ref.fragment_source.replace(declaration, f"const vec3 {qid} = vec3(1.0);"),
                                    ref.defines)
            source = ProgramSource(f"{pid}_{qid}", SourceFile(ref.vertex, ref.vertex_source),
                                   SourceFile(ref.fragment, fragment))
            document = grader.grade(Submission((source,), ())).to_json()
            verdicts = {t["id"]: t for t in document["tasks"]}
            for task in tasks:
                if pid in task.references and not verdicts[task.id]["passed"]:
                    failed = [c["name"] for c in verdicts[task.id]["checks"] if not c["passed"]]
                    problems.append(f"{pid} with {qid} = white fails {task.id}: {failed}")
    assert not problems, "; ".join(problems)


# That each `vary` value carries evidence and no `independent` one changes a reference's term is a lint of
# `assignment validate`, which test_validate.py runs on every built-in assignment.


def test_tasks_points_and_bonus_follow_the_contract(assignment: Assignment) -> None:
    summary = [(t.id, t.points, t.bonus) for t in assignment.tasks]
    assert summary == [("ambient", 1, False), ("diffuse", 1, False), ("specular", 1, False),
                       ("blinn_phong", 1, True), ("point_light", 1, True)]
    assert assignment.max_score == 3


def test_published_defaults_are_the_handouts(assignment: Assignment) -> None:
    d = dict(assignment.defaults)
    assert d["ambient_color"] == (0.1, 0.1, 0.1) and d["light_color"] == (1.0, 1.0, 1.0)
    assert d["k_a"] == d["k_d"] == (0.9, 0.45, 0.2) and d["k_s"] == (1.0, 1.0, 1.0)
    assert d["shininess"] == (32.0,)
    assert d["light_dir"] == pytest.approx((0.57735, 0.57735, 0.57735), abs=1e-5)


def _broken_copy(tmp_path: Path, old: str, new: str) -> Path:
    src = ROOT / "reference_shaders" / "exercise4"
    dst = tmp_path / "exercise4"
    dst.mkdir()
    for f in src.iterdir():
        (dst / f.name).write_bytes(f.read_bytes())
    manifest = dst / "assignment.toml"
    text = manifest.read_text()
    assert old in text
    manifest.write_text(text.replace(old, new, 1).replace('scenes = "../../scenes"', f'scenes = "{ROOT / "scenes"}"'))
    return dst


@pytest.mark.parametrize(("old", "new", "key"), [
    ('scene = "torus"', 'scene = "donut"', "tasks[0].checks[1].scene"),
    ("shininess = 32.0", 'shininess = "shiny"', "defaults.shininess"),
    ('references = ["phong"]', 'references = ["gouraud"]', "tasks[0].references"),
    ("min_match = 0.995", "min_match = 1.5", "compare.min_match"),
    ("k_a = [0.9, 0.45, 0.2]", "k_a = [0.9, 0.45]", "defaults.k_a"),
    ('difference = ["ambient_color"]', 'difference = ["ambient"]', "tasks[0].difference"),
    # How a term is isolated beyond its difference: varied quantities, and who explains a leak.
    ("vary = { light_dir = [[-0.35, -0.55, 0.76]] }", "vary = { k_d = [[0.1, 0.1, 0.1]] }", "tasks[1].vary.k_d"),
    ("vary = { light_dir = [[-0.35, -0.55, 0.76]] }", "vary = { light_dir = [[1.0, 1.0, 1.0]] }",
     "tasks[1].vary.light_dir"),  # the first diffuse check's own direction: no evidence
    ("vary = { light_dir = [[-0.35, -0.55, 0.76]] }", "vary = { light_dir = [0.2, 0.3] }", "tasks[1].vary.light_dir"),
    ("vary = { light_dir = [[-0.35, -0.55, 0.76]] }", "vary = { matVP = [[1.0]] }", "tasks[1].vary.matVP"),
    ('explained_by = { constant = ["ambient"], independent = ["specular"] }',
     'explained_by = { constant = ["ambiant"], independent = ["specular"] }', "tasks[1].explained_by"),
    ('explained_by = { constant = ["ambient"], independent = ["specular"] }',
     'explained_by = { constants = ["ambient"] }', "tasks[1].explained_by.constants"),
    ('explained_by = { constant = ["ambient"], independent = ["specular"] }', "", "tasks[1].vary"),
    ('id = "ambient"\n', 'id = "ambient"\nexplained_by = { constant = ["diffuse"] }\n', "tasks[0].explained_by"),
    ("nan_share = 0.5", "nan_share = 2.0", "compare.nan_share"),
    # What the feedback measures, and when it reports a measured parameter.
    ('measure = { families = ["gamma", "gain"] }', 'measure = { families = ["gamma", "slope"] }',
     "tasks[0].measure.families"),
    ('measure = { families = ["gamma", "gain"] }', 'measure = { families = ["exponent"] }',
     "tasks[0].measure.exponent"),
    ('measure = { families = ["gamma", "gain"] }', 'measure = { families = ["falloff"], light = "k_a" }',
     "tasks[0].measure.light"),
    ("fit_match = 0.97", "fit_match = 97", "feedback.fit_match"),
])
def test_invalid_manifest_names_file_and_key(tmp_path: Path, old: str, new: str, key: str) -> None:
    with pytest.raises(AssignmentError) as info:
        load_assignment(_broken_copy(tmp_path, old, new))
    assert info.value.key == key and info.value.path.endswith("assignment.toml")
