"""The validator's checks of an assignment folder: what an author gets wrong that grading alone never shows.

Static (no GL): every define a program or mistake variant sets is tested by its shader (a misspelt one
compiles to the reference), and a task's ``difference`` names only quantities its term depends on.

Rendered, one step at a time (``Steps`` names each step before it starts, so a watcher can stop one
that never ends and say which): the starter and every reference program and mistake variant compile;
a reference reads only uniforms the interface declares (a misspelt one reads 0, so its term is
silently missing from every check); each reference passes its own checks; no check saturates; every
``vary`` alternative changes the term and no ``independent`` one does; no check's term is about zero
(a submission without the term would pass it); every catalogued mistake fails the tasks it names and
fails a different set of checks from every other mistake (else no check tells the two apart).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from grader.assignment import Assignment, ReferenceProgram, Task
from grader.compare import compare
from grader.glsl import with_defines
from grader.grade import Grader
from grader.interface import uniform_table
from grader.mutants import CatalogueResult, grade_catalogue
from grader.program import PreparedProgram, prepare_program
from grader.results import Message
from grader.submission import ProgramSource, SourceFile, Submission

# A `vary` alternative must change the reference's term by more than twice the tolerance in at least
# this share of the pixels where the term shows (in the check or in the alternative).
VARY_EVIDENCE = 0.5


@dataclass(frozen=True)
class Problem:
    """Something wrong with the assignment: where (file and key) and what."""

    file: str
    key: str
    text: str

    def __str__(self) -> str:
        return f"{self.file}: {self.key}: {self.text}" if self.key else f"{self.file}: {self.text}"


Step = Callable[[str, str], None]  # (manifest key, what is being done), before each step


def manifest_of(assignment: Assignment) -> str:
    """The manifest's path, as problems name it."""
    return str(assignment.root / "assignment.toml")


def _check_key(assignment: Assignment, task: Task, j: int) -> str:
    index = assignment.tasks.index(task)
    return f"tasks[{index}].checks[{j}] ({task.id}: {task.checks[j].name})"


def _variant_keys(assignment: Assignment) -> dict[str, str]:
    """Every program id (references and mistake variants) → its manifest key."""
    keys = {p.id: f"programs.{p.id}" for p in assignment.programs}
    for i, mistake in enumerate(assignment.mistakes):
        for j, variant in enumerate(mistake.variants):
            keys[variant.id] = f"mistakes[{i}].variants[{j}] ({mistake.id})"
    return keys


# --- static ------------------------------------------------------------------------------------------


def _unused_defines(program: ReferenceProgram) -> list[tuple[str, str]]:
    """(define, file) for each define that the shader it is passed to never tests."""
    out = []
    for defines, name, text in ((program.defines, program.fragment, program.fragment_source),
                                (program.vertex_defines, program.vertex, program.vertex_source)):
        out += [(d, name) for d in defines if not re.search(rf"\b{re.escape(d)}\b", text)]
    return out


def static_problems(assignment: Assignment) -> list[Problem]:
    """The checks that need no GL: defines that no shader tests, differences outside depends_on."""
    manifest = manifest_of(assignment)
    keys = _variant_keys(assignment)
    problems = []
    for program in (*assignment.programs, *(v for m in assignment.mistakes for v in m.variants)):
        for define, file in _unused_defines(program):
            problems.append(Problem(manifest, keys[program.id], f"define {define!r} is not tested in {file} "
                                    "(misspelt?): the program compiles as if it were not set"))
    for index, task in enumerate(assignment.tasks):
        outside = [q for q in task.difference if q not in task.depends_on]
        if outside:
            problems.append(Problem(manifest, f"tasks[{index}].difference ({task.id})",
                                    f"{', '.join(outside)} is not in depends_on: zeroing a quantity the term "
                                    "does not depend on does not remove the task's term (list the quantities "
                                    "the term is multiplied by)"))
    return problems


# --- compiling -----------------------------------------------------------------------------------------


def _where(message: Message) -> str:
    return ":".join(str(p) for p in (message.file, message.line) if p is not None)


def _errors(prepared: PreparedProgram) -> str:
    errors = [m for m in prepared.messages if m.severity == "error"] or prepared.messages
    return "; ".join(f"{_where(m)}: {m.text}" if _where(m) else m.text for m in errors) or prepared.status


def _prepare(grader: Grader, program: ReferenceProgram) -> PreparedProgram:
    source = ProgramSource(program.id,
                           SourceFile(program.vertex, with_defines(program.vertex_source, program.vertex_defines)),
                           SourceFile(program.fragment, with_defines(program.fragment_source, program.defines)))
    return prepare_program(grader.renderer, grader.assignment, source)


def _undeclared_uniforms(assignment: Assignment, prepared: PreparedProgram) -> list[str]:
    """The active uniforms of a reference that are no quantity of the interface."""
    assert prepared.program is not None
    table = uniform_table(assignment)
    names = [n for n in prepared.program if isinstance(prepared.program[n], moderngl.Uniform)]
    return [n for n in names if table.resolve(n.split("[")[0])[0] is None]


def _did_you_mean(assignment: Assignment, name: str) -> str:
    close = difflib.get_close_matches(name, [q.id for q in assignment.quantities], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def compile_problems(grader: Grader, step: Step) -> tuple[list[Problem], bool]:
    """The starter, every reference and every mistake variant compiled; (problems, every reference
    compiles)."""
    assignment = grader.assignment
    manifest = manifest_of(assignment)
    problems = []
    if assignment.starter_fragment_source is not None and assignment.starter_fragment_name is not None:
        step("starter_fragment", "compiling the starter shaders")
        starter = prepare_program(grader.renderer, assignment, ProgramSource(
            "starter", SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source),
            SourceFile(assignment.starter_fragment_name, assignment.starter_fragment_source)))
        if starter.status != "graded":
            problems.append(Problem(manifest, "starter_fragment", f"the starter does not compile ({starter.status}): "
                                    f"{_errors(starter)}"))
        starter.release()
    references_compile = True
    keys = _variant_keys(assignment)
    for program in (*assignment.programs, *(v for m in assignment.mistakes for v in m.variants)):
        step(keys[program.id], f"compiling {program.id}")
        prepared = _prepare(grader, program)
        reference = program in assignment.programs
        if prepared.status != "graded":
            references_compile = references_compile and not reference
            what = "reference" if reference else "mistake variant"
            problems.append(Problem(manifest, keys[program.id], f"the {what} does not compile "
                                    f"({prepared.status}): {_errors(prepared)}"))
            continue
        if reference:
            for name in _undeclared_uniforms(assignment, prepared):
                problems.append(Problem(manifest, keys[program.id], f"the reference reads uniform {name!r}, which "
                                        f"the interface does not declare{_did_you_mean(assignment, name)}: the "
                                        "grader never sets it, so it reads 0"))
        prepared.release()
    return problems, references_compile


# --- rendering -----------------------------------------------------------------------------------------


def own_checks(grader: Grader, pid: str, previews: Path) -> list[Problem]:
    """Grade reference ``pid`` as a student's program: it must pass every task it is a reference of."""
    assignment = grader.assignment
    ref = assignment.program(pid)
    source = ProgramSource(pid, SourceFile(ref.vertex, with_defines(ref.vertex_source, ref.vertex_defines)),
                           SourceFile(ref.fragment, with_defines(ref.fragment_source, ref.defines)))
    document = grader.grade(Submission((source,), ()), previews / pid).to_json()
    problems = []
    for task, result in zip(assignment.tasks, document["tasks"], strict=True):
        if pid not in task.references:
            continue
        for j, check in enumerate(result["checks"]):
            if not check["passed"]:
                problems.append(Problem(manifest_of(assignment), _check_key(assignment, task, j),
                                        f"reference {pid!r} fails its own check ({100 * check['match']:.1f}% match)"))
    return problems


def saturation(grader: Grader, task: Task) -> list[Problem]:
    """No reference render of the task's checks goes above 1 (that would hide the term)."""
    problems = []
    for j, check in enumerate(task.checks):
        peak, count = grader.reference_saturation(task, check)
        if count:
            problems.append(Problem(manifest_of(grader.assignment), _check_key(grader.assignment, task, j),
                                    f"the reference saturates: {count} pixels above 1 (brightest {peak:.2f}); "
                                    "lower the light or reflectivity values"))
    return problems


def variations(grader: Grader, task: Task) -> list[Problem]:
    """Every ``vary`` alternative changes the term; no ``independent`` one does."""
    problems = []
    tolerance = grader.assignment.compare.pixel_tolerance
    for j, check in enumerate(task.checks):
        where = _check_key(grader.assignment, task, j)
        for pid in task.references:
            for variation in check.vary:
                share, _ = grader.variation_effect(pid, task, check, variation)
                if share < VARY_EVIDENCE:
                    problems.append(Problem(manifest_of(grader.assignment), where,
                                            f"vary {variation.describe()} changes reference {pid!r}'s term in "
                                            f"only {100 * share:.0f}% of its pixels; choose a value that changes "
                                            f"at least {100 * VARY_EVIDENCE:.0f}%"))
            for variation in check.independent:
                _, change = grader.variation_effect(pid, task, check, variation)
                if change > tolerance / 2:
                    problems.append(Problem(manifest_of(grader.assignment), where,
                                            f"independent {variation.describe()} changes reference {pid!r}'s "
                                            f"term (by up to {change:.3f}): the term depends on it"))
    return problems


def empty_terms(grader: Grader, task: Task) -> list[Problem]:
    """A check whose reference term a black image matches passes a submission without the term."""
    assignment = grader.assignment
    empty = []
    for check in task.checks:
        geometry = grader._geometry_of(check.scene)
        terms = [grader._reference_term(pid, check, task.difference)[0] for pid in task.references]
        empty.append(all(compare(np.zeros_like(t), t, geometry, assignment.compare, task.ignore_nan).passed
                         for t in terms))
    index = assignment.tasks.index(task)
    if task.difference and all(empty):
        return [Problem(manifest_of(assignment), f"tasks[{index}].difference ({task.id})",
                        f"the term that zeroing {', '.join(task.difference)} isolates is about zero in every "
                        "check: the difference does not remove the task's term (list the quantities the term "
                        "is multiplied by), and a submission without the term passes")]
    return [Problem(manifest_of(assignment), _check_key(assignment, task, j),
                    "the reference's term is about zero everywhere (a black image passes this check): choose "
                    "values that light the object") for j, is_empty in enumerate(empty) if is_empty]


# --- the catalogue -------------------------------------------------------------------------------------


def catalogue_problems(grader: Grader, results: list[CatalogueResult]) -> list[Problem]:
    """Every variant fails the tasks its mistake names; no two mistakes fail the same checks with the same
    images (then no check, and no hint, tells them apart)."""
    assignment = grader.assignment
    manifest = manifest_of(assignment)
    index = {m.id: i for i, m in enumerate(assignment.mistakes)}
    problems = []
    for c in results:
        if c.missed:
            problems.append(Problem(manifest, f"mistakes[{index[c.mistake]}].variants[{c.variant}] ({c.mistake})",
                                    f"the variant passes {', '.join(c.missed)}, which the mistake names: no check "
                                    "sees it (a misspelt define, or checks that miss the mistake)"))
    by_signature: dict[tuple[str, ...], list[CatalogueResult]] = {}
    for c in results:
        if c.signature:
            by_signature.setdefault(c.signature, []).append(c)
    reported: set[tuple[str, str]] = set()
    for signature, same in by_signature.items():
        for i, a in enumerate(same):
            for b in same[i + 1:]:
                pair = (a.mistake, b.mistake)
                if a.mistake == b.mistake or pair in reported or not _look_alike(grader, a, b):
                    continue
                reported.add(pair)
                problems.append(Problem(manifest, f"mistakes[{index[b.mistake]}] ({b.mistake})",
                                        f"variant {b.variant} fails the checks that variant {a.variant} of mistake "
                                        f"{a.mistake!r} fails ({_signature_text(signature)}), with the same images: "
                                        f"no check tells {a.mistake!r} and {b.mistake!r} apart"))
    return problems


def _look_alike(grader: Grader, a: CatalogueResult, b: CatalogueResult) -> bool:
    """Whether two variants' terms match in every check they fail (they fail the same ones)."""
    checks = {f"{t.id}: {c.name}": (t, c) for t in grader.assignment.tasks for c in t.checks}
    for name in a.signature:
        task, check = checks[name]
        term_a = grader._reference_term(a.program, check, task.difference)[0]
        term_b = grader._reference_term(b.program, check, task.difference)[0]
        if not compare(term_a, term_b, grader._geometry_of(check.scene), grader.assignment.compare,
                       task.ignore_nan).passed:
            return False
    return True


def _signature_text(signature: tuple[str, ...], most: int = 4) -> str:
    shown = ", ".join(signature[:most])
    return shown + (f" and {len(signature) - most} more" if len(signature) > most else "")


# --- the whole run ---------------------------------------------------------------------------------


def rendered_problems(grader: Grader, previews: Path, step: Step) -> Iterator[Problem]:
    """Every rendered check, step by step (see the module docstring)."""
    assignment = grader.assignment
    found, references_compile = compile_problems(grader, step)
    yield from found
    if not references_compile:
        return  # no check can be rendered, or judged, without its references
    keys = _variant_keys(assignment)
    for program in assignment.programs:
        step(keys[program.id], f"grading reference {program.id} against its own checks")
        yield from own_checks(grader, program.id, previews)
    for index, task in enumerate(assignment.tasks):
        step(f"tasks[{index}] ({task.id})", f"rendering task {task.id}'s checks")
        yield from saturation(grader, task)
        yield from variations(grader, task)
        yield from empty_terms(grader, task)
    results = grade_catalogue(grader, before=lambda pid: step(keys[pid], f"grading {pid}"))
    step("mistakes", "comparing the catalogued mistakes' failing checks")
    yield from catalogue_problems(grader, results)
