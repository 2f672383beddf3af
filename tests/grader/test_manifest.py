"""The exercise4 manifest itself: valid, and every check keeps the reference below saturation."""

from __future__ import annotations

from pathlib import Path

import pytest

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentError
from grader.grade import Grader

from ..conftest import ROOT


def test_every_check_stays_below_saturation(assignment: Assignment, grader: Grader) -> None:
    too_bright = []
    for task in assignment.tasks:
        for check in task.checks:
            peak, _ = grader.reference_saturation(task, check)
            if peak > 1.0:
                too_bright.append(f"{task.id}/{check.name}: {peak:.3f}")
    assert not too_bright, "saturating checks hide the term they grade: " + ", ".join(too_bright)


def test_a_hard_coded_white_light_or_full_reflectivity_elsewhere_cannot_saturate_a_check(
        assignment: Assignment, grader: Grader) -> None:
    """Headroom: a student who hard-codes another term's colour (1, 1, 1) must not lose this task's point
    to saturation; a cluster no larger than the verdict tolerates is allowed.  A reflectivity the task
    switches off (k_s = 0 in the ambient and diffuse checks, so that a lobe that blows up is 0 there) is
    left out: hard-coded, it makes a lobe without this task's factors, which cancels in the term whatever
    the display shows (tests/corpus/mistakes/hardcoded_k_s_white)."""
    white = (1.0, 1.0, 1.0)
    problems = []
    for task in assignment.tasks:
        for check in task.checks:
            for qid in ("light_color", "k_d", "k_s"):
                if qid in task.depends_on or qid in task.difference:
                    continue
                if qid.startswith("k_") and not any(check.uniform_map()[qid]):
                    continue
                _, count = grader.reference_saturation(task, check, {qid: white})
                if count > assignment.compare.max_cluster:
                    problems.append(f"{task.id}/{check.name} with {qid}=1: {count} saturated pixels")
    assert not problems, "; ".join(problems)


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
])
def test_invalid_manifest_names_file_and_key(tmp_path: Path, old: str, new: str, key: str) -> None:
    with pytest.raises(AssignmentError) as info:
        load_assignment(_broken_copy(tmp_path, old, new))
    assert info.value.key == key and info.value.path.endswith("assignment.toml")
