"""Measuring a failing term: each family recovers the parameter it was given, analytically (no rendering)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grader.assignment import Assignment, Task
from grader.measure import Sample, fit_exponent, fit_falloff, fit_gain, fit_gamma, fit_offset, measure_task

SIZE = 48


def _task(assignment: Assignment, task_id: str) -> Task:
    return next(t for t in assignment.tasks if t.id == task_id)


def _disc() -> tuple[np.ndarray, np.ndarray]:
    """A covered disc and, on it, a cosine falling from 1 at the centre to 0 at the rim."""
    y, x = np.mgrid[0:SIZE, 0:SIZE]
    r = np.hypot(x - SIZE / 2 + 0.5, y - SIZE / 2 + 0.5) / (SIZE / 2 - 2)
    return r < 1.0, np.clip(1.0 - r, 0.0, 1.0)


def _sample(task: Task, check_index: int, student: np.ndarray, reference: np.ndarray,
            positions: np.ndarray | None = None) -> Sample:
    covered, _ = _disc()
    st = np.repeat(student[..., None], 3, axis=2).astype(np.float32)
    ref = np.repeat(reference[..., None], 3, axis=2).astype(np.float32)
    return Sample(task.checks[check_index], st, ref, np.clip(st, 0, 1), np.clip(ref, 0, 1), covered, positions,
                  0.02)


def _factor(task: Task, check_index: int) -> float:
    values = task.checks[check_index].uniform_map()
    out = 1.0
    for qid in task.difference:
        out *= float(values[qid][0])  # the test checks use grey values in their first channel
    return out


def test_a_stray_factor_is_measured_as_a_gain(assignment: Assignment) -> None:
    task = _task(assignment, "diffuse")
    _, cosine = _disc()
    reference = 0.6 * cosine
    fit = fit_gain(_sample(task, 0, 0.5 * reference, reference), task, assignment.feedback)
    assert fit is not None and fit.value == pytest.approx(0.5, abs=1e-3) and fit.share == 1.0


def test_a_shifted_cosine_is_measured_in_units_of_the_factors(assignment: Assignment) -> None:
    task = _task(assignment, "diffuse")
    f = np.array([0.9 * 0.7, 0.45 * 0.7, 0.2 * 0.7])  # k_d · light_color of the first diffuse check
    _, cosine = _disc()
    covered, _ = _disc()
    ref = cosine[..., None] * f
    st = np.clip(cosine + 0.1, 0.0, None)[..., None] * f * covered[..., None]
    sample = Sample(task.checks[0], st.astype(np.float32), ref.astype(np.float32), st.astype(np.float32),
                    ref.astype(np.float32), covered, None, 0.02)
    fit = fit_offset(sample, task, assignment.feedback)
    assert fit is not None and fit.value == pytest.approx(0.1, abs=0.01) and fit.extra == pytest.approx(1.0, abs=0.02)


def test_the_exponent_of_a_lobe_is_measured_against_the_checks_shininess(assignment: Assignment) -> None:
    task = _task(assignment, "specular")
    index = 1  # the broad bright highlight, shininess 4
    alpha = float(task.checks[index].uniform_map()["shininess"][0])
    factor = _factor(task, index)
    _, cosine = _disc()
    sample = _sample(task, index, factor * cosine ** (alpha + 1), factor * cosine ** alpha)
    fit = fit_exponent(sample, task, assignment.feedback, "shininess")
    assert fit is not None and fit.value == pytest.approx(alpha + 1, abs=0.05) and fit.expected == alpha


def test_the_power_of_a_falloff_is_measured_from_world_positions(assignment: Assignment) -> None:
    task = _task(assignment, "point_light")
    light = np.asarray(task.checks[0].uniform_map()["point_light_pos"], dtype=np.float64)
    y, x = np.mgrid[0:SIZE, 0:SIZE] / SIZE * 4.0 - 2.0
    positions = np.stack([x, np.full_like(x, -1.0), y], axis=-1)
    d = np.linalg.norm(positions - light, axis=-1)
    _, cosine = _disc()
    reference = 0.5 + 0.4 * cosine
    sample = _sample(task, 0, reference * d ** 2 / d, reference, positions)  # 1/d instead of 1/d²
    fit = fit_falloff(sample, task, assignment.feedback, "point_light_pos", 2.0)
    assert fit is not None and fit.value == pytest.approx(1.0, abs=0.01) and fit.share == 1.0


def test_gamma_encoding_is_measured_on_the_full_image(assignment: Assignment) -> None:
    task = _task(assignment, "ambient")
    _, cosine = _disc()
    reference = 0.05 + 0.9 * cosine
    fit = fit_gamma(_sample(task, 0, reference ** (1 / 2.2), reference), task, assignment.feedback)
    assert fit is not None and fit.value == pytest.approx(2.2, abs=0.01)


def test_a_measurement_needs_most_failing_checks_to_agree(assignment: Assignment) -> None:
    task = _task(assignment, "diffuse")
    _, cosine = _disc()
    reference = 0.6 * cosine
    agree = [_sample(task, i, 0.5 * reference, reference) for i in range(3)]
    found = measure_task(task, agree, assignment.feedback)
    assert [m.family for m in found] == ["gain"] and found[0].holds == 3 and found[0].confidence == 1.0
    # A term that is right in two checks and half as bright in one is not "half as bright".
    mixed = [_sample(task, 0, 0.5 * reference, reference), *(_sample(task, i, 0.9 * reference + 0.2 * cosine ** 4,
                                                                      reference) for i in (1, 2))]
    assert [m.family for m in measure_task(task, mixed, assignment.feedback) if m.family == "gain"] == []


def test_the_manifest_holds_every_threshold(assignment: Assignment) -> None:
    text = (Path(assignment.root) / "assignment.toml").read_text(encoding="utf-8")
    for key in ("fit_match", "fit_checks", "gain_margin", "offset_margin", "exponent_margin", "power_margin",
                "gamma_margin", "min_pixels"):
        assert f"\n{key} = " in text
    assert all(t.measure is not None for t in assignment.tasks)
