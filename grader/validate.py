"""Checking an assignment folder as an instructor authors it: load it, render every reference, lint it.

1. the manifest, scenes and reference shaders load and validate (``load_assignment``; errors name file
   and key);
2. each reference program compiles and, graded as if a student had handed it in, passes the checks of
   every task that names it as a reference (a reference that fails its own checks is a broken manifest);
3. no check's reference render saturates (RGB above 1 hides a term and couples it to the others);
4. every ``vary`` alternative changes the reference's term in a good share of the object (a difference
   that changes nothing excuses on no evidence), and no ``independent`` one changes it at all (the
   term must not depend on what the grader varies to look past another term's NaN or lobe);

and the preview images (student = reference, reference, diff) of every check are written per program.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from grader.assignment import Assignment, load_assignment
from grader.errors import AssignmentError, GraderError
from grader.glsl import with_defines
from grader.grade import Grader
from grader.submission import ProgramSource, SourceFile, Submission


@dataclass(frozen=True)
class Problem:
    """Something wrong with the assignment: where (file and key) and what."""

    file: str
    key: str
    text: str

    def __str__(self) -> str:
        return f"{self.file}: {self.key}: {self.text}" if self.key else f"{self.file}: {self.text}"


def _source(assignment: Assignment, pid: str) -> ProgramSource:
    ref = assignment.program(pid)
    return ProgramSource(pid, SourceFile(ref.vertex, ref.vertex_source),
                         SourceFile(ref.fragment, with_defines(ref.fragment_source, ref.defines)))


def _check_program(grader: Grader, pid: str, previews: Path) -> list[Problem]:
    assignment = grader.assignment
    manifest = str(assignment.root / "assignment.toml")
    try:
        graded = grader.grade(Submission((_source(assignment, pid),), ()), previews / pid)
    except RuntimeError as exc:  # a task's other reference does not compile (Grader._reference)
        return [Problem(manifest, f"programs.{pid}", str(exc))]
    if not graded.graded:
        detail = "; ".join(m.text for m in graded.messages if m.severity == "error")
        return [Problem(manifest, f"programs.{pid}", f"the reference does not compile: {detail}")]
    problems = []
    for index, (task, result) in enumerate(zip(assignment.tasks, graded.tasks, strict=True)):
        if pid not in task.references:
            continue
        for j, check in enumerate(result.checks):
            if not check.passed:
                problems.append(Problem(manifest, f"tasks[{index}].checks[{j}] ({task.id}: {check.name})",
                                        f"reference {pid!r} fails its own check ({100 * check.match:.1f}% match)"))
    return problems


def _saturation(grader: Grader) -> list[Problem]:
    manifest = str(grader.assignment.root / "assignment.toml")
    problems = []
    for index, task in enumerate(grader.assignment.tasks):
        for j, check in enumerate(task.checks):
            peak, count = grader.reference_saturation(task, check)
            if count:
                problems.append(Problem(manifest, f"tasks[{index}].checks[{j}] ({task.id}: {check.name})",
                                        f"the reference saturates: {count} pixels above 1 (brightest {peak:.2f}); "
                                        "lower the light or reflectivity values"))
    return problems


# A `vary` alternative must change the reference's term by more than twice the tolerance in at least
# this share of the pixels where the term shows (in the check or in the alternative).
VARY_EVIDENCE = 0.5


def _variations(grader: Grader) -> list[Problem]:
    manifest = str(grader.assignment.root / "assignment.toml")
    problems = []
    tolerance = grader.assignment.compare.pixel_tolerance
    for index, task in enumerate(grader.assignment.tasks):
        for j, check in enumerate(task.checks):
            where = f"tasks[{index}].checks[{j}] ({task.id}: {check.name})"
            for pid in task.references:
                for variation in check.vary:
                    share, _ = grader.variation_effect(pid, task, check, variation)
                    if share < VARY_EVIDENCE:
                        problems.append(Problem(manifest, where, f"vary {variation.describe()} changes reference "
                                                f"{pid!r}'s term in only {100 * share:.0f}% of its pixels; "
                                                f"choose a value that changes at least {100 * VARY_EVIDENCE:.0f}%"))
                for variation in check.independent:
                    _, change = grader.variation_effect(pid, task, check, variation)
                    if change > tolerance / 2:
                        problems.append(Problem(manifest, where, f"independent {variation.describe()} changes "
                                                f"reference {pid!r}'s term (by up to {change:.3f}): the term "
                                                "depends on it"))
    return problems


def validate(path: Path, previews: Path, renderer: str | None = None) -> tuple[Assignment | None, list[Problem]]:
    """Validate the assignment at ``path``, writing previews under ``previews/<program>/<task>/``.

    Returns:
        The assignment (None when it does not load) and every problem found (empty: valid).
    """
    try:
        assignment = load_assignment(path)
    except AssignmentError as exc:
        return None, [Problem(exc.path, exc.key, exc.problem)]
    except (GraderError, OSError, ValueError) as exc:
        return None, [Problem(str(path / "assignment.toml"), "", str(exc))]
    grader = Grader(assignment, backend=renderer)
    try:
        problems: list[Problem] = []
        for program in assignment.programs:
            problems.extend(_check_program(grader, program.id, previews))
        problems.extend(_saturation(grader))
        problems.extend(_variations(grader))
    finally:
        grader.close()
    return assignment, problems
