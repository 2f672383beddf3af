"""Mutation testing of an assignment's checks: grade wrong versions of the reference shaders.

The "suite" is the assignment's checks, the "code" its reference programs.  ``grader.mutate`` makes
the mutants; this module grades each with the real grader (one ``Grader``, one GL context), and says
per mutant which tasks kill it (a task the unmutated program passes and the mutant fails) and by what
margin.  The margin of a check is the pixel tolerance, in units of the manifest's ``pixel_tolerance``,
at which its verdict flips: above 1 a failing check would still fail with a tolerance that many times
larger (×1.1: killed by a hair), below 1 a passing check would fail only with a tolerance that much
tighter (×0.8: nearly killed).  A task's margin is its worst check's (the largest); a killed mutant's
is its strongest task's, a survivor's its closest.

Survivors are rendered beside their program on random situations (scenes, cameras, model transforms
and uniform values, some quantities zero); one that matches everywhere within a twentieth of the
tolerance is *equivalent* (no check could kill it) and left out of the score, as are *stillborn*
mutants that do not compile.  Mutation score = killed / (killed + survived).

A checked-in list of mutants (``mutants.toml`` beside the manifest) names the tasks each must fail;
``survives = "why"`` marks a known survivor of today's checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from grader.assignment import DERIVED_ROLES, Assignment, Check, Quantity, Task
from grader.compare import compare
from grader.data import Reader, read_toml
from grader.errors import AssignmentError
from grader.glsl import with_defines
from grader.grade import Grader
from grader.isolate import Image, draw, uniform_bytes
from grader.mutate import Context, Edit, Mutant, ProgramText, generate, program_text
from grader.program import PreparedProgram, prepare_program
from grader.results import GradeResult
from grader.scene import Scene
from grader.submission import ProgramSource, SourceFile, Submission

MUTANTS_FILE = "mutants.toml"
LOWEST, HIGHEST = -6.0, 6.0  # margins are searched between ×1/64 and ×64 (log2), to about 3 %
_STEPS = 7


# --- margins -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CheckMargin:
    """One check of one task, as the grader judged it, with its margin (None: could not be measured)."""

    task: str
    check: str
    passed: bool
    match: float
    largest_cluster: int
    margin: float | None


def flip_margin(student: Image, reference: Image, scene_geometry: Any, assignment: Assignment,
                ignore_nan: bool, failed: bool) -> float:
    """The tolerance factor at which ``compare`` changes its verdict (clamped to [1/64, 64])."""
    settings = assignment.compare

    def fails(log2: float) -> bool:
        scaled = replace(settings, pixel_tolerance=settings.pixel_tolerance * 2.0 ** log2)
        return not compare(student, reference, scene_geometry, scaled, ignore_nan).passed

    low, high = (0.0, HIGHEST) if failed else (LOWEST, 0.0)  # fails at low, passes at high
    if failed and fails(HIGHEST):
        return float(2.0 ** HIGHEST)
    if not failed and not fails(LOWEST):
        return float(2.0 ** LOWEST)
    for _ in range(_STEPS):
        middle = (low + high) / 2
        low, high = (middle, high) if fails(middle) else (low, middle)
    return float(2.0 ** ((low + high) / 2))


@contextmanager
def recording(grader: Grader) -> Iterator[list[CheckMargin]]:
    """Record every check the grader judges, with its margin, while the block runs.

    The grader's own verdict is kept as it is; the margin re-runs the final comparison of the check
    at other tolerances, after confirming that it reproduces the grader's verdict (when it does not,
    e.g. because a check combines several comparisons, the margin is None).
    """
    records: list[CheckMargin] = []
    original = grader._check

    def check(*args: Any, **kwargs: Any) -> Any:
        evaluated = original(*args, **kwargs)
        values = (*args, *kwargs.values())
        task = next((a for a in values if isinstance(a, Task)), None)
        situation = next((a for a in values if isinstance(a, Check)), None)
        if task is not None and situation is not None:
            records.append(_margin(grader, task, situation, evaluated))
        return evaluated

    grader._check = check  # type: ignore[method-assign]
    try:
        yield records
    finally:
        del grader._check


def _margin(grader: Grader, task: Task, check: Check, evaluated: Any) -> CheckMargin:
    result = evaluated.result
    margin = None
    try:  # the grader's internals: should they change, verdicts stay right and margins become unknown
        geometry = grader._geometry_of(check.scene)
        isolated = evaluated.student_term is not evaluated.student_image
        for ignore_nan in dict.fromkeys((task.ignore_nan and isolated, False, task.ignore_nan)):
            again = compare(evaluated.student_term, evaluated.reference_term, geometry, grader.assignment.compare,
                            ignore_nan)
            if again.passed == result.passed and abs(again.match - result.match) < 1e-9:
                margin = flip_margin(evaluated.student_term, evaluated.reference_term, geometry, grader.assignment,
                                     ignore_nan, not result.passed)
                break
    except AttributeError:
        margin = None
    return CheckMargin(task.id, check.name, result.passed, result.match, result.largest_cluster, margin)


# --- outcomes ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TaskOutcome:
    """A task the unmutated program passes, graded on the mutant."""

    id: str
    killed: bool
    margin: float | None
    worst: CheckMargin | None
    hint: str | None = None


@dataclass(frozen=True)
class MutantResult:
    """What the checks made of one mutant."""

    mutant: Mutant
    status: str  # killed, survived, equivalent, stillborn
    tasks: tuple[TaskOutcome, ...] = ()
    message: str | None = None  # the compiler's complaint (stillborn)
    largest_difference: float | None = None  # over the random situations (survivors)

    @property
    def killers(self) -> tuple[TaskOutcome, ...]:
        return tuple(t for t in self.tasks if t.killed)

    @property
    def margin(self) -> float | None:
        """The strongest kill's margin (killed), the closest task's (survived)."""
        pool = self.killers or self.tasks
        values = [t.margin for t in pool if t.margin is not None]
        return max(values) if values else None

    @property
    def failed_tasks(self) -> set[str]:
        return {t.id for t in self.killers}


def _worst(checks: Sequence[CheckMargin]) -> CheckMargin | None:
    """The check that disagrees most: the largest margin (lowest match where margins are unknown)."""
    if not checks:
        return None
    return max(checks, key=lambda c: (c.margin if c.margin is not None else -1.0, -c.match))


@dataclass
class Analysis:
    """Grades mutants of one assignment's programs with one grader."""

    grader: Grader
    programs: dict[str, ProgramText] = field(default_factory=dict)
    situations: int = 32
    seed: int = 0
    hints: bool = False
    baseline: dict[str, set[str]] = field(default_factory=dict)  # program → tasks it passes
    _originals: dict[str, PreparedProgram] = field(default_factory=dict)
    _random: list[Check] | None = None

    @property
    def assignment(self) -> Assignment:
        return self.grader.assignment

    def program(self, pid: str) -> ProgramText:
        if pid not in self.programs:
            self.programs[pid] = program_text(self.assignment.program(pid))
        return self.programs[pid]

    def passing(self, pid: str) -> set[str]:
        """The tasks the unmutated (flattened) program passes."""
        if pid not in self.baseline:
            program = self.program(pid)
            result = self._grade(program, {u.file: u.text for u in program.units()}, pid)
            if result.status != "graded":
                raise AssignmentError(str(self.assignment.root / "assignment.toml"), f"programs.{pid}",
                                      f"the flattened program does not compile: {_first_error(result)}")
            self.baseline[pid] = {t.id for t in result.tasks if t.passed}
        return self.baseline[pid]

    def _source(self, program: ProgramText, sources: dict[str, str], name: str) -> ProgramSource:
        """The (mutated) flattened sources as a student's program; the defines are passed on as well,
        in case a source uses one as a value."""
        ref = self.assignment.program(program.id)
        vertex, fragment = program.vertex.file, program.fragment.file
        return ProgramSource(name, SourceFile(vertex, with_defines(sources[vertex], ref.vertex_defines)),
                             SourceFile(fragment, with_defines(sources[fragment], ref.defines)))

    def _grade(self, program: ProgramText, sources: dict[str, str], name: str) -> GradeResult:
        hints, self.grader.hints = self.grader.hints, self.hints
        try:
            return self.grader.grade(Submission((self._source(program, sources, name),), ()))
        finally:
            self.grader.hints = hints

    def run(self, mutant: Mutant) -> MutantResult:
        """Grade one mutant (and test a survivor for equivalence)."""
        program = self.program(mutant.program)
        expected = self.passing(mutant.program)
        sources = mutant.sources(program)
        with recording(self.grader) as records:
            result = self._grade(program, sources, mutant.id or "mutant")
        if result.status != "graded":
            return MutantResult(mutant, "stillborn", message=_first_error(result))
        outcomes = []
        for task in result.tasks:
            if task.id not in expected:
                continue
            checks = [r for r in records if r.task == task.id]
            worst = _worst(checks)
            hint = task.hint["id"] if task.hint else None
            outcomes.append(TaskOutcome(task.id, not task.passed, worst.margin if worst else None, worst, hint))
        if any(o.killed for o in outcomes):
            return MutantResult(mutant, "killed", tuple(outcomes))
        difference = self.difference(program, sources)
        if difference is not None and difference <= self.assignment.compare.pixel_tolerance / 20:
            return MutantResult(mutant, "equivalent", tuple(outcomes), largest_difference=difference)
        return MutantResult(mutant, "survived", tuple(outcomes), largest_difference=difference)

    # --- equivalence ----------------------------------------------------------------------------

    def difference(self, program: ProgramText, sources: dict[str, str]) -> float | None:
        """The largest difference between the mutant's and the program's renders over the random
        situations (NaN where only one is NaN counts as infinite); None if the mutant cannot be drawn."""
        self.grader.gl.use()
        original = self._prepared(program, {u.file: u.text for u in program.units()}, keep=True)
        mutated = self._prepared(program, sources, keep=False)
        if mutated is None:
            return None
        try:
            if original is None:
                return None
            ceiling = self.assignment.compare.term_ceiling
            largest = 0.0
            for check in self.random_situations():
                a, b = (np.clip(self._render(p, check), -ceiling, ceiling) for p in (original, mutated))
                nan_a, nan_b = np.isnan(a), np.isnan(b)
                if (nan_a != nan_b).any():
                    return math.inf
                both = ~nan_a
                scale = np.maximum(1.0, np.abs(a[both]))
                largest = max(largest, float((np.abs(a[both] - b[both]) / scale).max(initial=0.0)))
            return largest
        finally:
            mutated.release()

    def _prepared(self, program: ProgramText, sources: dict[str, str], keep: bool) -> PreparedProgram | None:
        if keep and program.id in self._originals:
            return self._originals[program.id]
        prepared = prepare_program(self.grader.renderer, self.assignment, self._source(program, sources, program.id))
        if prepared.status != "graded":
            return None
        if keep:
            self._originals[program.id] = prepared
        return prepared

    def _render(self, prepared: PreparedProgram, check: Check) -> Image:
        assert prepared.program is not None and prepared.binding is not None
        writes = uniform_bytes(self.assignment, prepared.binding, check, frozenset())
        return draw(self.grader.renderer, self.assignment, prepared, check.scene, writes).color

    def random_situations(self) -> list[Check]:
        """Random scenes, cameras, model transforms and uniform values (a fixed seed)."""
        if self._random is None:
            rng = np.random.default_rng(self.seed)
            self._random = [_random_check(self.assignment, self.assignment.scenes[i % len(self.assignment.scenes)],
                                          rng, i) for i in range(self.situations)]
        return self._random

    def close(self) -> None:
        for prepared in self._originals.values():
            prepared.release()
        self._originals.clear()


def _unit(rng: np.random.Generator) -> tuple[float, float, float]:
    v = rng.normal(size=3)
    v /= np.linalg.norm(v)
    return float(v[0]), float(v[1]), float(v[2])


def _random_check(assignment: Assignment, scene: Scene, rng: np.random.Generator, index: int) -> Check:
    eye = _unit(rng)
    eye = (eye[0], 0.25 + 0.7 * abs(eye[1]), eye[2])  # from above: a plane is seen from its front
    distance = rng.uniform(3.0, 5.5) / math.sqrt(sum(c * c for c in eye))
    model = replace(scene.model, rotation_axis=_unit(rng), rotation_degrees=float(rng.uniform(0, 360)),
                    scale=float(rng.uniform(0.6, 1.5)))
    situation = scene.with_camera({"position": tuple(c * distance for c in eye)}).with_model(model)
    defaults = dict(assignment.defaults)
    values: dict[str, tuple[float, ...] | str] = {}
    for q in assignment.quantities:
        if q.role in DERIVED_ROLES:
            continue
        default = defaults[q.id]
        if isinstance(default, str) or q.role == "count":  # a texture, a count: the published one
            values[q.id] = default
            continue
        size = q.size
        values[q.id] = tuple(c for start in range(0, len(default), size)
                             for c in _random_value(q, default[start:start + size], rng))
    return Check(f"random situation {index + 1}", situation, tuple(sorted(values.items())))


def _random_value(q: Quantity, default: tuple[float, ...], rng: np.random.Generator) -> tuple[float, ...]:
    """A random value of a quantity's element: inside its declared range (nothing outside it is a situation
    of the task), else near its published default, by role."""
    role = q.role
    if q.range is not None:
        low, high = q.range
        if role == "color" and low <= 0.0 and rng.random() < 0.2:
            return (0.0,) * len(default)
        return tuple(float(x) for x in rng.uniform(low, high, len(default)))
    if role == "direction":
        return _unit(rng)[:len(default)]
    if role == "position":
        return tuple(float(x) for x in rng.uniform(-2.2, 2.2, len(default)))
    if role == "color":
        top = max(1.0, *default)
        return (0.0,) * len(default) if rng.random() < 0.2 else tuple(
            float(x) for x in rng.uniform(0.0, top, len(default)))
    return tuple(float(d * 2.0 ** rng.uniform(-3.0, 1.5)) if d else float(rng.uniform(0.0, 1.0)) for d in default)


def _first_error(result: GradeResult) -> str:
    errors = [m for m in result.messages if m.severity == "error"]
    message = errors[0] if errors else (result.messages[0] if result.messages else None)
    if message is None:
        return result.status
    where = f"{message.file}:{message.line}: " if message.file and message.line else ""
    return f"{result.status}: {where}{message.text}"


# --- the checked-in list -------------------------------------------------------------------------------


def load_mutant_file(path: Path, assignment: Assignment) -> list[Mutant]:
    """The mutants of a ``mutants.toml``: each an edit (``find`` → ``replace``, the text found exactly
    once in the flattened file) or several (``[[mutants.edits]]``), with the tasks it must fail."""
    top = Reader(path, read_toml(path))
    top.only("mutants")
    programs = {p.id: p for p in assignment.programs}
    out, names = [], set()
    for entry in top.tables("mutants"):
        entry.only("name", "program", "operator", "kills", "survives", "file", "find", "replace", "edits")
        name = entry.text("name")
        if name in names:
            raise entry.fail("name", f"duplicate mutant name {name!r}")
        names.add(name)
        pid = entry.text("program", assignment.programs[0].id)
        if pid not in programs:
            raise entry.fail("program", f"unknown program {pid!r} (declared: {', '.join(programs)})")
        program = program_text(programs[pid])
        kills = entry.strings("kills")
        unknown = [t for t in kills if t not in {task.id for task in assignment.tasks}]
        if not kills or unknown:
            raise entry.fail("kills", f"name the tasks the mutant must fail (unknown: {', '.join(unknown)})"
                             if unknown else "name at least one task the mutant must fail")
        parts = entry.tables("edits") if entry.has("edits") else [entry]
        if entry.has("edits"):
            for part in parts:
                part.only("file", "find", "replace")
        edits = [_edit(part, program) for part in parts]
        first = edits[0]
        unit = next(u for u in program.units() if u.file == first.file)
        line = unit.line(first.start)
        survives = entry.text("survives") if entry.has("survives") else None
        out.append(Mutant(entry.text("operator", "checked_in"), pid, first.file, line,
                          unit.text[first.start:first.end], first.text, tuple(edits), id=name, kills=kills,
                          survives=survives, name=name))
    return out


def _edit(part: Reader, program: ProgramText) -> Edit:
    file = part.text("file", program.fragment.file)
    units = {u.file: u for u in program.units()}
    if file not in units:
        raise part.fail("file", f"not a file of program {program.id!r} ({', '.join(units)})")
    find, text = part.text("find"), part.text("replace")
    flat = units[file].text
    count = flat.count(find)
    if count != 1:
        raise part.fail("find", f"found {count} times in {file} as program {program.id!r} compiles it "
                        "(it must be found exactly once: quote more of the line)")
    start = flat.index(find)
    return Edit(file, start, start + len(find), text)


def checked_in_verdict(result: MutantResult) -> str:
    """``killed`` (fails every task it names), ``survives`` (known survivor, still surviving),
    ``now killed`` (a known survivor that the checks now kill), ``UNEXPECTED SURVIVOR``, or the
    mutant's own status when it did not grade (``stillborn``)."""
    if result.status == "stillborn":
        return "stillborn"
    missing = set(result.mutant.kills) - result.failed_tasks
    if result.mutant.survives is not None:
        return "survives" if missing else "now killed"
    return "UNEXPECTED SURVIVOR" if missing else "killed"


# --- the catalogue of known mistakes ------------------------------------------------------------------


@dataclass(frozen=True)
class CatalogueResult:
    """One variant of a catalogued mistake, graded as a student's program: it must fail the tasks its
    mistake names (else its hint can never be shown there, and the checks let a known mistake pass)."""

    mistake: str
    variant: int
    program: str
    tasks: tuple[str, ...]
    failed: tuple[str, ...]
    # The checks it fails, as "task: check" (empty when it did not compile): what tells it from the others.
    signature: tuple[str, ...] = ()

    @property
    def missed(self) -> tuple[str, ...]:
        """The named tasks the variant passes."""
        return tuple(t for t in self.tasks if t not in self.failed)


def grade_program(grader: Grader, pid: str) -> GradeResult:
    """Grade a manifest program or mistake variant (by id) as if a student had handed it in."""
    ref = grader.assignment.program(pid)
    source = ProgramSource(pid, SourceFile(ref.vertex, with_defines(ref.vertex_source, ref.vertex_defines)),
                           SourceFile(ref.fragment, with_defines(ref.fragment_source, ref.defines)))
    hints, grader.hints = grader.hints, False
    try:
        return grader.grade(Submission((source,), ()))
    finally:
        grader.hints = hints


def grade_catalogue(grader: Grader, advance: Callable[[], None] | None = None,
                    before: Callable[[str], None] | None = None) -> list[CatalogueResult]:
    """Every variant of every catalogued mistake, graded; ``before`` is told each variant's id first."""
    out = []
    for mistake in grader.assignment.mistakes:
        for index, variant in enumerate(mistake.variants):
            if before:
                before(variant.id)
            result = grade_program(grader, variant.id)
            failed = tuple(t.id for t in result.tasks if not t.passed)
            signature = tuple(f"{t.id}: {c.name}" for t in result.tasks for c in t.checks if not c.passed)
            out.append(CatalogueResult(mistake.id, index, variant.id, mistake.tasks, failed,
                                       signature if result.status == "graded" else ()))
            if advance:
                advance()
    return out


# --- the whole run -----------------------------------------------------------------------------------


@dataclass
class Report:
    """Every mutant's result, the checked-in list's, and the baseline of each program."""

    assignment: Assignment
    results: list[MutantResult]
    checked_in: list[MutantResult]
    baseline: dict[str, set[str]]
    epsilon: float
    situations: int
    catalogue: list[CatalogueResult] = field(default_factory=list)

    def by_status(self, status: str) -> list[MutantResult]:
        return [r for r in self.results if r.status == status]

    @property
    def score(self) -> float | None:
        killed, survived = len(self.by_status("killed")), len(self.by_status("survived"))
        return killed / (killed + survived) if killed + survived else None

    def to_json(self) -> dict[str, Any]:
        counts = {s: len(self.by_status(s)) for s in ("killed", "survived", "equivalent", "stillborn")}
        return {
            "assignment": {"id": self.assignment.id, "version": self.assignment.version},
            "settings": {"epsilon": self.epsilon, "situations": self.situations,
                         "pixel_tolerance": self.assignment.compare.pixel_tolerance,
                         "min_match": self.assignment.compare.min_match,
                         "max_cluster": self.assignment.compare.max_cluster},
            "baseline": {pid: sorted(tasks) for pid, tasks in self.baseline.items()},
            "counts": counts,
            "score": None if self.score is None else round(self.score, 4),
            "mutants": [_result_json(r) for r in self.results],
            "checked_in": [{**_result_json(r), "verdict": checked_in_verdict(r), "kills": list(r.mutant.kills),
                            "survives": r.mutant.survives} for r in self.checked_in],
            "catalogue": [{"mistake": c.mistake, "variant": c.variant, "tasks": list(c.tasks),
                           "failed": list(c.failed), "missed": list(c.missed)} for c in self.catalogue],
        }

    def failures(self) -> list[str]:
        """What ``--fail-on-survivors`` fails on: generated survivors, checked-in mutants that survive
        unexpectedly (or no longer compile), catalogued mistakes that pass a task they name."""
        out = [f"survivor {r.mutant.id}: {r.mutant.describe()}" for r in self.by_status("survived")]
        out += [f"checked-in mutant {r.mutant.name!r}: {checked_in_verdict(r)}" for r in self.checked_in
                if checked_in_verdict(r) in ("UNEXPECTED SURVIVOR", "stillborn")]
        out += [f"catalogued mistake {c.mistake} (variant {c.variant}) passes {', '.join(c.missed)}"
                for c in self.catalogue if c.missed]
        return out


def _round(value: float | None) -> float | None:
    return None if value is None else float(f"{value:.3g}")


def _result_json(r: MutantResult) -> dict[str, Any]:
    m = r.mutant
    return {
        "id": m.id, "operator": m.operator, "program": m.program, "file": m.file, "line": m.line,
        "before": m.before, "after": m.after, "status": r.status, "margin": _round(r.margin),
        "killed_by": [t.id for t in r.killers],
        "tasks": [{"id": t.id, "killed": t.killed, "margin": _round(t.margin), "hint": t.hint,
                   "worst_check": None if t.worst is None else {
                       "name": t.worst.check, "passed": t.worst.passed, "match": round(t.worst.match, 4),
                       "largest_cluster": t.worst.largest_cluster, "margin": _round(t.worst.margin)}}
                  for t in r.tasks],
        "message": r.message, "largest_difference": _round(r.largest_difference),
    }


def analyse(grader: Grader, mutants: Sequence[Mutant], checked_in: Sequence[Mutant] = (),
            situations: int = 32, seed: int = 0, hints: bool = False, epsilon: float = 0.0,
            catalogue: bool = False, advance: Callable[[], None] | None = None,
            before: Callable[[str], None] | None = None) -> Report:
    """Grade every mutant (then the checked-in ones, then the catalogued mistakes' variants when asked)
    with ``grader``; ``before`` is told what comes next (a mutant's description, a variant's id),
    ``advance`` after each."""
    analysis = Analysis(grader, situations=situations, seed=seed, hints=hints)
    try:
        mistakes = grade_catalogue(grader, advance, before) if catalogue else []
        results: list[MutantResult] = []
        listed: list[MutantResult] = []
        for group, mutant in [*((results, m) for m in mutants), *((listed, m) for m in checked_in)]:
            if before:
                before(f"mutant {mutant.id}: {mutant.describe()}")
            group.append(analysis.run(mutant))
            if advance:
                advance()
        return Report(grader.assignment, results, listed, dict(analysis.baseline), epsilon, situations, mistakes)
    finally:
        analysis.close()


def mutants_of(assignment: Assignment, programs: Sequence[str] | None = None, operators: Sequence[str] | None = None,
               epsilon: float = 0.1) -> list[Mutant]:
    """Generate the mutants of the assignment's programs (all of them, or those named), keeping those of
    the named operators; the ids number every mutant of the programs, whichever operators are kept."""
    ids = list(programs) if programs else [p.id for p in assignment.programs]
    known = {p.id for p in assignment.programs}
    for pid in ids:
        if pid not in known:
            raise AssignmentError(str(assignment.root / "assignment.toml"), "programs",
                                  f"no program {pid!r} (declared: {', '.join(sorted(known))})")
    texts = [program_text(assignment.program(pid)) for pid in ids]
    everything = generate(texts, Context(assignment, epsilon))  # numbered before filtering: ids stay put
    return [m for m in everything if not operators or m.operator in operators]


# --- text ----------------------------------------------------------------------------------------------


def _factor(value: float | None) -> str:
    if value is None:
        return "×?"
    if value >= 2.0 ** HIGHEST:
        return f"×≥{2 ** HIGHEST:g}"
    if value <= 2.0 ** LOWEST:
        return f"×≤1/{2 ** -LOWEST:g}"
    return f"×{value:.2g}" if value < 10 else f"×{value:.0f}"


def _task_text(t: TaskOutcome, assignment: Assignment) -> str:
    c = assignment.compare
    if t.worst is None:
        return f"{t.id} {_factor(t.margin)}"
    w = t.worst
    hint = f", hint {t.hint}" if t.hint else ""
    return (f"{t.id} {_factor(t.margin)} ({w.check}: {100 * w.match:.1f}% match of {100 * c.min_match:g}%, "
            f"cluster {w.largest_cluster} of {c.max_cluster}{hint})")


def format_report(report: Report, weakest: int = 10) -> str:
    """The report as text: killed, survivors, equivalent, stillborn, the weakest kills, the score."""
    a = report.assignment
    lines = [f"{a.id} ({a.version}): {len(report.results)} mutants of "
             f"{len({r.mutant.program for r in report.results})} program(s); margin ×k = the pixel tolerance "
             f"(× {a.compare.pixel_tolerance:g}) at which the worst check's verdict flips"]
    for pid, tasks in report.baseline.items():
        lines.append(f"  {pid} passes {', '.join(t.id for t in a.tasks if t.id in tasks)}")
    sections: tuple[tuple[str, str, Callable[[MutantResult], str]], ...] = (
        ("killed", "KILLED", lambda r: "; ".join(_task_text(t, a) for t in r.killers)),
        ("survived", "SURVIVED", lambda r: "closest: " + _closest(r, a)),
        ("equivalent", "EQUIVALENT (left out of the score)",
         lambda r: f"renders as the program on {report.situations} random situations "
                   f"(largest difference {r.largest_difference:.1g})"),
        ("stillborn", "STILLBORN (does not compile; left out)", lambda r: r.message or ""))
    for status, title, detail in sections:
        group = report.by_status(status)
        if not group:
            continue
        lines += ["", f"{title}: {len(group)}"]
        for r in group:
            lines.append(f"  {r.mutant.id} {r.mutant.program:<12} {r.mutant.describe()}")
            lines.append(f"       {detail(r)}")
    killed = sorted((r for r in report.by_status("killed") if r.margin is not None), key=lambda r: r.margin or 0.0)
    if killed:
        lines += ["", f"weakest kills (the {min(weakest, len(killed))} smallest margins):"]
        lines += [f"  {_factor(r.margin):>7}  {r.mutant.id} {r.mutant.describe()}" for r in killed[:weakest]]
    if report.checked_in:
        lines += ["", f"checked-in mutants ({MUTANTS_FILE}): {len(report.checked_in)}"]
        for r in report.checked_in:
            verdict = checked_in_verdict(r)
            lines.append(f"  {verdict:<19} {r.mutant.name}: must fail {', '.join(r.mutant.kills)}; fails "
                         f"{', '.join(sorted(r.failed_tasks)) or 'nothing'} (margin {_factor(r.margin)})")
            if verdict == "now killed":
                lines.append("                      the checks kill it now: remove its `survives` line")
    if report.catalogue:
        missed = [c for c in report.catalogue if c.missed]
        lines += ["", f"catalogued mistakes: {len(report.catalogue)} variants, "
                  f"{len(report.catalogue) - len(missed)} fail every task their mistake names"]
        lines += [f"  SURVIVES            {c.mistake} (variant {c.variant}) passes {', '.join(c.missed)}"
                  for c in missed]
    counts = {s: len(report.by_status(s)) for s in ("killed", "survived", "equivalent", "stillborn")}
    score = report.score
    lines += ["", f"mutation score: {counts['killed']}/{counts['killed'] + counts['survived']} killed"
              + (f" ({100 * score:.1f}%)" if score is not None else "")
              + f"; {counts['equivalent']} equivalent and {counts['stillborn']} stillborn left out"]
    return "\n".join(lines)


def _closest(r: MutantResult, assignment: Assignment) -> str:
    closest = max(r.tasks, key=lambda t: t.margin or 0.0, default=None)
    difference = "" if r.largest_difference is None else f"; differs by up to {r.largest_difference:.2g} " \
                 "on random situations"
    if closest is None:
        return "no task to kill it" + difference
    if closest.margin is not None and closest.margin <= 2.0 ** LOWEST:
        return f"no check sees a difference (every margin {_factor(closest.margin)})" + difference
    return _task_text(closest, assignment) + difference


def format_summary(report: Report) -> str:
    """A few lines for ``assignment validate --mutants``: the score, the survivors, the checked-in list."""
    full = format_report(report, weakest=5).split("\n")
    keep, skipping = [], False
    for line in full:
        if line.startswith(("KILLED", "EQUIVALENT", "STILLBORN")):
            skipping = True
        elif line.startswith(("SURVIVED", "weakest", "checked-in", "catalogued", "mutation score")):
            skipping = False
        if not skipping:
            keep.append(line)
    return "\n".join(keep)


def format_listing(mutants: Sequence[Mutant]) -> str:
    """The mutants without grading: id, program, operator, file:line, before → after."""
    lines = [f"{m.id} {m.program:<12} {m.describe()}" for m in mutants]
    return "\n".join(lines + [f"{len(mutants)} mutants"])


def dumps_report(report: Report) -> str:
    """The report as JSON text."""
    import json

    return json.dumps(report.to_json(), indent=2, ensure_ascii=False) + "\n"
