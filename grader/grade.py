"""Grading a submission: every program's tasks, each judged on its own term, scored per the manifest."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from grader.assignment import Assignment, Check, Mistake, Task, Variation, describe_values, explanation_order
from grader.compare import Comparison, Geometry, compare, geometry_from_depth
from grader.context import GLContext, create_context
from grader.errors import SubmissionError
from grader.feedback import (
    NOTHING_DRAWN,
    charge_notes,
    drawn_where,
    excuse_note,
    leak_notes,
    measurement_hint,
    not_attempted_note,
    nothing_drawn_message,
    task_messages,
)
from grader.glsl import code_without_uniforms, declarations, with_defines
from grader.hints import (
    NEAR_MATCH,
    Evidence,
    attempted,
    choose,
    explains,
    interface_hint,
    missing_term_hint,
    needed,
)
from grader.images import check_stem, write_check_images
from grader.interface import is_lighting_uniform
from grader.isolate import (
    Image,
    Leak,
    clamp,
    draw,
    fill_from,
    least,
    subsets,
    uniform_bytes,
    uniform_offset,
)
from grader.measure import Measurement, Sample, measure_task, world_positions
from grader.program import PreparedProgram, prepare_program
from grader.render import Frame, Renderer
from grader.results import CheckResult, GradeResult, Message, Status, TaskResult
from grader.scene import Scene
from grader.submission import ProgramSource, SourceFile, Submission, load_submission, load_submission_bytes
from grader.timing import Timings

Progress = Callable[[str, str], None]


@dataclass
class _Evaluated:
    """One check of one program: the verdict and the images behind it."""

    result: CheckResult
    comparison: Comparison
    student_term: Image
    reference_term: Image
    student_image: Image
    reference_image: Image
    leak: Leak | None = None
    charged: tuple[str, ...] = ()  # the tasks an excused leak is charged to


class Grader:
    """Grades submissions of one assignment in one GL context (reused across submissions)."""

    def __init__(self, assignment: Assignment, backend: str | None = None, threads: int = 1,
                 gl: GLContext | None = None, hints: bool = True) -> None:
        self.assignment = assignment
        self.hints = hints  # diagnose failing tasks from the mistake catalogue
        self.gl = gl or create_context(backend, threads)
        self.gl.use()
        self.renderer = Renderer(self.gl, assignment.compare.size)
        self.timings = Timings()
        self._references: dict[str, PreparedProgram] = {}
        self._reference_terms: dict[tuple[str, Check, tuple[str, ...], tuple[Variation, ...]], tuple[Image, Image]] = {}
        self._geometry: dict[Scene, Geometry] = {}
        self._positions: dict[Scene, npt.NDArray[np.float64]] = {}  # world position per pixel, from depth
        self._undrawn: set[int] = set()  # the programs (by id) of this submission that draw nothing
        self._starter = SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source)

    def close(self) -> None:
        """Release the GL context."""
        self.gl.release()

    def warm(self) -> None:
        """Do the grader's own work before any student's: compile, first-draw and render every reference
        term of every check, and compile and first-draw every catalogued mistake, so that neither the
        driver's JIT of these programs nor their renders are ever charged to a student's time budget."""
        self.gl.use()
        for task in self.assignment.tasks:
            for check in task.checks:
                self._geometry_of(check.scene)
                for pid in task.references:
                    self._reference_term(pid, check, ())
                    self._reference_term(pid, check, task.difference)
                    for variation in (*check.vary, *check.independent):
                        self._reference_term(pid, check, task.difference, (variation,))
        first = self.assignment.tasks[0].checks[0]
        for mistake in self.assignment.mistakes:
            for variant in mistake.variants:
                self._reference_term(variant.id, first, ())

    # --- entry points -------------------------------------------------------------------------

    def grade_paths(self, paths: Sequence[Path], images: Path | None = None,
                    skip: Mapping[str, tuple[str, str]] | None = None, progress: Progress | None = None
                    ) -> GradeResult:
        """Grade files, folders, a zip or a SHADERed project on disk; ``skip`` and ``progress`` as for
        ``grade``."""
        try:
            submission = load_submission(list(paths), self._starter, self._is_lighting)
        except SubmissionError as exc:
            return self._invalid(exc)
        return self.grade(submission, images, skip, progress)

    def grade_files(self, files: Sequence[tuple[str, bytes]], images: Path | None = None,
                    skip: Mapping[str, tuple[str, str]] | None = None, progress: Progress | None = None
                    ) -> GradeResult:
        """Grade in-memory uploads (name, content); ``skip`` and ``progress`` as for ``grade``."""
        try:
            submission = load_submission_bytes(list(files), self._starter, self._is_lighting)
        except SubmissionError as exc:
            return self._invalid(exc)
        return self.grade(submission, images, skip, progress)

    def grade(self, submission: Submission, images: Path | None = None,
              skip: Mapping[str, tuple[str, str]] | None = None, progress: Progress | None = None) -> GradeResult:
        """Grade a loaded submission.

        Args:
            submission: the programs to grade.
            images: write feedback images under this folder when given.
            skip: programs not to run, by name, with the status and message they end with (the pool's
                verdict on a program that ran out of time or took its worker down).
            progress: called with (program, step) before each compile and each check, so a watchdog
                can tell which program and check a stuck worker was on.
        """
        self.gl.use()  # another Grader's context may be current (see GLContext.use)
        messages: list[Message] = list(submission.notes)
        self._undrawn = set()
        per_program: list[tuple[PreparedProgram, dict[str, tuple[TaskResult, list[_Evaluated]]]]] = []
        report = progress or (lambda program, step: None)
        for source in submission.programs:
            if skip and source.name in skip:
                status, text = skip[source.name]
                prepared = PreparedProgram(source, status, [Message("error", text, file=source.fragment.name)])
            else:
                report(source.name, "compile")
                prepared = self._prepare(source)
            messages.extend(prepared.messages)
            tasks = self._grade_program(prepared, report) if prepared.status == "graded" else {}
            # After the checks, which drew this program in the same scene (a loop would have stopped there),
            # within the last check's step: the watchdog's protocol has no step of its own for it.
            # Only where a task fails: a program that passes everything draws (and costs no extra render).
            failing = any(not result.passed for result, _ in tasks.values())
            undrawn = self._nothing_drawn(prepared) if prepared.status == "graded" and failing else None
            if undrawn is not None:  # said first: every other message follows from it
                self._undrawn.add(id(prepared))
                messages.insert(0, undrawn)
            per_program.append((prepared, tasks))
            prepared.release()
        with self.timings.phase("encode"):
            result = self._assemble(per_program, messages, images)
        return result

    # --- programs -----------------------------------------------------------------------------

    def _is_lighting(self, name: str) -> bool:
        return is_lighting_uniform(self.assignment, name)

    def _prepare(self, source: ProgramSource) -> PreparedProgram:
        with self.timings.phase("compile"):
            return prepare_program(self.renderer, self.assignment, source)

    def _reference(self, pid: str) -> PreparedProgram:
        if pid not in self._references:
            ref = self.assignment.program(pid)
            source = ProgramSource(
                name=pid, vertex=SourceFile(ref.vertex, with_defines(ref.vertex_source, ref.vertex_defines)),
                fragment=SourceFile(ref.fragment, with_defines(ref.fragment_source, ref.defines)),
                starter_vertex=False, bindings={})
            prepared = prepare_program(self.renderer, self.assignment, source)
            if prepared.status != "graded":
                detail = "; ".join(m.text for m in prepared.messages)
                raise RuntimeError(f"reference program {pid!r} of {self.assignment.id} failed: {detail}")
            self._references[pid] = prepared
        return self._references[pid]

    # --- rendering ----------------------------------------------------------------------------

    def _term(self, prepared: PreparedProgram, check: Check, difference: tuple[str, ...],
              cache: dict[tuple[Scene, bytes], Image], variations: tuple[Variation, ...] = ()
              ) -> tuple[Image, Image]:
        """(the isolated term, the full clamped image with every quantity on); without ``difference`` the
        term is the full clamped image itself.  With ``variations``, both in that neighbouring situation.

        The term is summed from renders clamped to ±term_ceiling instead of the display's [0, 1]: a
        bright, negative or hard-coded other term that the display would clip must still cancel (NaN
        stays NaN, and the task's NaN policy judges it).  The sum is kept within ±term_range.
        """
        assert prepared.binding is not None
        total: npt.NDArray[np.float64] | None = None
        full: Image | None = None
        for sign, zeroed in subsets(difference):
            writes = uniform_bytes(self.assignment, prepared.binding, check, zeroed, variations)
            key = (check.scene, b"".join(name.encode() + b"=" + data for name, data in writes))
            if key not in cache:
                phase = "first_draw" if not cache else "render"
                with self.timings.phase(phase):
                    cache[key] = self._draw(prepared, check.scene, writes).color
            image = cache[key]
            if full is None:
                full = clamp(image)
                if not difference:
                    return full, full
            ceiling = self.assignment.compare.term_ceiling
            part = np.clip(image, -ceiling, ceiling).astype(np.float64)  # float64: the sum adds no rounding
            total = part * sign if total is None else total + part * sign
        assert total is not None and full is not None
        limit = self.assignment.compare.term_range
        return np.clip(total, -limit, limit).astype(np.float32), full

    def _draw(self, prepared: PreparedProgram, scene: Scene, writes: list[tuple[str, bytes]],
              with_depth: bool = False) -> Frame:
        """Set the uniforms and draw the scene with the program's (cached) vertex arrays."""
        return draw(self.renderer, self.assignment, prepared, scene, writes, with_depth)

    def _geometry_of(self, scene: Scene) -> Geometry:
        if scene not in self._geometry:
            ref = self._reference(self.assignment.tasks[0].references[0])
            assert ref.binding is not None
            check = Check("geometry", scene, self.assignment.defaults)
            frame = self._draw(ref, scene, uniform_bytes(self.assignment, ref.binding, check, frozenset()),
                               with_depth=True)
            assert frame.depth is not None
            self._geometry[scene] = geometry_from_depth(frame.depth, self.assignment.compare.edge_radius)
            self._positions[scene] = world_positions(scene, frame.depth)
        return self._geometry[scene]

    def reference_saturation(self, task: Task, check: Check, overrides: dict[str, tuple[float, ...]] | None = None
                             ) -> tuple[float, int]:
        """(brightest unclamped channel, pixels above 1) over the renders of ``check`` by ``task``'s
        references, with some uniform values replaced: a manifest lint, since saturation would hide the
        term and couple it to the others."""
        if overrides:
            check = Check(check.name, check.scene, tuple(sorted({**check.uniform_map(), **overrides}.items())))
        self.gl.use()
        peak, count = 0.0, 0
        for pid in task.references:
            ref = self._reference(pid)
            assert ref.binding is not None
            for _, zeroed in subsets(task.difference):
                writes = uniform_bytes(self.assignment, ref.binding, check, zeroed)
                color = self._draw(ref, check.scene, writes).color
                peak = max(peak, float(np.nanmax(color)))
                count = max(count, int((color > 1.0).any(axis=2).sum()))
        return peak, count

    def variation_effect(self, pid: str, task: Task, check: Check, variation: Variation) -> tuple[float, float]:
        """(share of the reference term's pixels that change by more than twice the tolerance, largest
        change) when ``variation`` is applied to ``check``; the term's pixels are those where it exceeds
        twice the tolerance in either render.  A manifest lint: a ``vary`` alternative must change the
        term (else its difference carries no evidence), an ``independent`` one must not."""
        self.gl.use()
        term, _ = self._reference_term(pid, check, task.difference)
        other, _ = self._reference_term(pid, check, task.difference, (variation,))
        coverage = self._geometry_of(check.scene).coverage
        twice = 2 * self.assignment.compare.pixel_tolerance
        change = np.nan_to_num(np.abs(term - other)[coverage].max(axis=-1), nan=np.inf)
        support = (np.maximum(np.abs(term), np.abs(other))[coverage].max(axis=-1) > twice)
        if not support.any():
            return 0.0, float(change.max()) if change.size else 0.0
        return float(np.mean(change[support] > twice)), float(change.max())

    def geometry(self, scene: Scene) -> Geometry:
        """Where a scene's object covers the image and its silhouette band, as every compare uses them."""
        self.gl.use()
        return self._geometry_of(scene)

    def reference_image(self, pid: str, check: Check) -> Image:
        """The full image of a reference program in a check, clamped as a student sees it: the reference the
        result page shows beside the student's render (and the live preview beside its canvas)."""
        self.gl.use()
        return self._reference_term(pid, check, ())[1]

    def _reference_term(self, pid: str, check: Check, difference: tuple[str, ...],
                        variations: tuple[Variation, ...] = ()) -> tuple[Image, Image]:
        key = (pid, check, difference, variations)
        if key not in self._reference_terms:
            if difference and not variations:
                self._reference_terms[key] = self._judged_term(self._reference(pid), check, difference, {})
            else:
                self._reference_terms[key] = self._term(self._reference(pid), check, difference, {}, variations)
        return self._reference_terms[key]

    def _judged_term(self, prepared: PreparedProgram, check: Check, difference: tuple[str, ...],
                     cache: dict[tuple[Scene, bytes], Image], thorough: bool = True) -> tuple[Image, Image]:
        """The task's term as it is judged: where it is NaN, the value from the first render with a
        quantity the term does not depend on changed (Check.independent) in which it is a number, since
        a NaN that such a change removes comes from another term (0 times NaN is NaN: switching a light
        off by its colour does not remove the NaN of its pow()).  No further once an alternative fills
        less than a tenth of what is left (a NaN that such a change hardly moves is the term's own), and
        not ``thorough`` (a task that leaves the NaN that stays out anyway) after the first alternative,
        which fills most of it."""
        term, full = self._term(prepared, check, difference, cache)
        assert prepared.binding is not None
        bound = prepared.binding.bound_quantities()
        if not check.independent or not np.isnan(term.sum()) or not bound & set(difference):
            return term, full  # (a program that reads none of the term's quantities has no term to fill)
        holes = int(np.isnan(term).any(axis=2).sum())
        # A quantity the program does not read changes nothing it renders.
        for variation in (v for v in check.independent if v.quantity in bound):
            other, _ = self._term(prepared, check, difference, cache, (variation,))
            term, taken, complete = fill_from(term, other)
            # A NaN that a change hardly moves is the term's own: the other alternatives will not move it
            # either (another term's NaN shrinks by a good share with every alternative).
            if complete or not thorough or taken < 0.1 * holes:
                break
            holes -= taken
        return term, full

    # --- verdicts -----------------------------------------------------------------------------

    def _grade_program(self, prepared: PreparedProgram, report: Progress
                       ) -> dict[str, tuple[TaskResult, list[_Evaluated]]]:
        """Every task of one program.  What another term leaks into a task's factors is excused only when a
        task that explains it fails, so tasks are graded in ``explained_by`` order."""
        evaluated: dict[str, list[_Evaluated]] = {}
        failed: set[str] = set()
        for task in explanation_order(self.assignment.tasks):
            explainers = failed & set(task.explained_by)
            found = []
            for check in task.checks:
                report(prepared.name, f"{task.id}: {check.name}")
                e = self._check(prepared, task, check, prepared.renders, explainers)
                found.append(self._excused(task, e, explainers) if e.leak else e)
            evaluated[task.id] = found
            if not all(e.result.passed for e in found):
                failed.add(task.id)
        charges: dict[str, list[tuple[Task, Leak, str]]] = {}
        for task in self.assignment.tasks:
            for e in evaluated[task.id]:
                if e.leak is not None and e.charged:  # one charged task per kind, in kinds() order
                    for charged, kind in zip(e.charged, e.leak.kinds(), strict=True):
                        charges.setdefault(charged, []).append((task, e.leak, kind))
        return {task.id: (self._task_result(prepared, task, evaluated[task.id], charges.get(task.id, [])),
                          evaluated[task.id])
                for task in self.assignment.tasks}

    def _excused(self, task: Task, e: _Evaluated, failed: set[str]) -> _Evaluated:
        """A check whose term is the reference's plus what other terms leaked into it: passed when, for each
        kind of leak, a task that explains it fails (the tasks charged for it); else it stays failed."""
        assert e.leak is not None
        charged = []
        for kind in e.leak.kinds():
            explainers = task.constant_explained_by if kind == "constant" else task.moving_explained_by
            failing = [t for t in explainers if t in failed]
            if not failing:
                return e
            charged.append(failing[0])
        result = replace(e.result, passed=True, match=e.leak.comparison.match,
                         largest_cluster=e.leak.comparison.largest_cluster, reference=e.leak.reference,
                         isolation="varied", message=excuse_note(task, e.leak, tuple(charged)))
        return replace(e, result=result, comparison=e.leak.comparison, charged=tuple(charged))

    def _task_result(self, prepared: PreparedProgram, task: Task, evaluated: list[_Evaluated],
                     charges: list[tuple[Task, Leak, str]]) -> TaskResult:
        passed = sum(e.result.passed for e in evaluated)
        fraction = passed / len(evaluated)
        all_passed = passed == len(evaluated)
        points = task.points if all_passed else (task.points * fraction if task.partial_credit else 0.0)
        notes = leak_notes(self.assignment, task, [e.result for e in evaluated], [e.leak for e in evaluated])
        notes += charge_notes(charges)
        return TaskResult(task.id, task.title, all_passed, fraction, round(points, 4), task.points,
                          task.bonus, prepared.name, tuple(e.result for e in evaluated), tuple(notes),
                          isolation=isolation_summary(task))

    def _evidence(self, mistake: Mistake, task: Task, failing: list[tuple[Check, _Evaluated]]) -> Evidence:
        """How well the mistake's best variant reproduces the student's image in each failing check
        (stops as soon as the mistake can no longer explain enough of them)."""
        explained, error, misses = 0, 0.0, 0
        for check, e in failing:
            best: Comparison | None = None
            for variant in mistake.variants:
                term, _ = self._reference_term(variant.id, check, task.difference)
                with self.timings.phase("compare"):
                    verdict = compare(e.student_term, term, self._geometry_of(check.scene),
                                      self.assignment.compare, task.ignore_nan, give_up_below=NEAR_MATCH)
                if best is None or (verdict.passed, -verdict.mean_error) > (best.passed, -best.mean_error):
                    best = verdict
                if verdict.passed:
                    break
            assert best is not None
            error += best.mean_error
            silent_ok = not e.comparison.silent or self._same_picture(mistake, task, check, e)
            if explains(best, e.comparison) and silent_ok:
                explained += 1
            else:
                misses += 1
                if misses > len(failing) - needed(len(failing)):
                    break
        return Evidence(mistake, explained, error)

    def _same_picture(self, mistake: Mistake, task: Task, check: Check, e: _Evaluated) -> bool:
        """Whether a variant of the mistake has no term either and draws the student's full image.

        A term that does not respond to its quantities is the same (nothing) whether it is missing or
        hard-coded, and a mistake whose term happens to be out of sight (a highlight on the far side)
        looks alike too; so a silent term is explained only by a mistake that is silent as well and
        reproduces the whole picture.
        """
        tolerance = self.assignment.compare.pixel_tolerance
        for variant in mistake.variants:
            term, _ = self._reference_term(variant.id, check, task.difference)
            if not np.all(np.nan_to_num(np.abs(term)) <= tolerance):
                continue
            _, full = self._reference_term(variant.id, check, ())
            with self.timings.phase("compare"):
                verdict = compare(e.student_image, full, self._geometry_of(check.scene), self.assignment.compare,
                                  False, give_up_below=NEAR_MATCH)
            if verdict.passed or verdict.match >= NEAR_MATCH:
                return True
        return False

    def _attempted(self, prepared: PreparedProgram, task: Task) -> bool:
        source = prepared.source
        assert prepared.binding is not None
        # Comments and declarations do not count: "the upper half of the sphere" attempts no Blinn-Phong,
        # and point-light uniforms copied in but never used attempt no point light.
        code = code_without_uniforms(source.fragment.text)
        texts = [source.name, source.vertex.name, source.fragment.name, code]
        return attempted(task, prepared.binding.bound_quantities(), texts)

    def _hint(self, prepared: PreparedProgram, task: Task, evaluated: list[_Evaluated]
              ) -> tuple[dict[str, str] | None, list[Measurement]]:
        """(the hint, the measured parameters) of a failing task: a certain interface hint, else the
        catalogued mistake that explains the failing checks, else an interface hint, else a measured
        parameter, else the missing term.  Parameters are measured unless a catalogued mistake explains
        the checks, and kept beside an interface hint."""
        assert prepared.binding is not None
        if not self._attempted(prepared, task):
            return None, []
        if id(prepared) in self._undrawn:
            return {"id": "nothing_drawn",
                    "text": f"Nothing of the object is drawn where the reference is: see the error on "
                            f"{drawn_where(prepared)} (what gl_Position receives and which matrices were set)."}, []
        # A term whose own quantity is declared but unused (or of the wrong type) is certainly missing,
        # whatever a catalogued mistake (each of which has the term) happens to resemble.
        own = interface_hint(self.assignment, task, prepared.binding, prepared.declared_uniforms,
                             prepared.active_uniforms, own_term_only=True)
        if own is not None and not own["id"].startswith("hard_coded:"):
            return own, []
        # Every failing check is evidence; a silent one only for a mistake that draws the same picture.
        failing = [(check, e) for check, e in zip(task.checks, evaluated, strict=True) if not e.result.passed]
        evidence = [self._evidence(mistake, task, failing) for mistake in self.assignment.mistakes
                    if task.id in mistake.tasks]
        chosen = choose(evidence, len(failing))
        if chosen is not None:  # a catalogued mistake explains it: nothing left to measure
            return {"id": chosen.id, "text": chosen.hint}, []
        measurements = self._measure(task, failing)
        found = interface_hint(self.assignment, task, prepared.binding, prepared.declared_uniforms,
                               prepared.active_uniforms)
        if found is None and measurements:
            found = measurement_hint(task, measurements[0])
        if found is None:
            responses = [self._responses(prepared, task, check) for check, e in failing if e.comparison.silent]
            found = missing_term_hint(task, [e.comparison for _, e in failing], responses, uniform_locator(prepared))
        return found, measurements

    def _nothing_drawn(self, prepared: PreparedProgram) -> Message | None:
        """An error when the program covers (almost) none of the pixels the reference covers in the first
        check's scene: gl_Position is degenerate or off screen, so every term would look missing."""
        assert prepared.binding is not None
        check = self.assignment.tasks[0].checks[0]
        frame = self._draw(prepared, check.scene,
                           uniform_bytes(self.assignment, prepared.binding, check, frozenset()), with_depth=True)
        assert frame.depth is not None
        reference = self._geometry_of(check.scene).coverage
        covered = float((frame.depth < 1.0)[reference].mean()) if reference.any() else 1.0
        if covered >= NOTHING_DRAWN:
            return None
        return nothing_drawn_message(self.assignment, prepared, covered, check.scene.name)

    def _diagnosis(self, prepared: PreparedProgram, task: Task, evaluated: list[_Evaluated],
                   hint: dict[str, str] | None) -> list[str]:
        """The failing task's one message (grader.feedback.task_messages), told what the hint says."""
        assert prepared.binding is not None
        if id(prepared) in self._undrawn:
            return [f"nothing of the object is drawn where the reference is ({drawn_where(prepared)}), so "
                    "this task's term cannot be judged: fix the vertex shader first"]
        responses = [self._responses(prepared, task, check) if e.comparison.silent and not e.result.passed else None
                     for check, e in zip(task.checks, evaluated, strict=True)]
        return task_messages(self.assignment, task, prepared.binding, [e.comparison for e in evaluated],
                             [e.result for e in evaluated], responses, uniform_locator(prepared),
                             hint["id"] if hint else None)

    def _responses(self, prepared: PreparedProgram, task: Task, check: Check) -> dict[str, bool]:
        """Per quantity of the task's ``difference``: whether the student's full image changes when only it
        is set to zero (from the renders the term was summed from)."""
        binding = prepared.binding
        assert binding is not None
        tolerance = self.assignment.compare.pixel_tolerance

        def render(zeroed: frozenset[str]) -> Image:
            writes = uniform_bytes(self.assignment, binding, check, zeroed)
            key = (check.scene, b"".join(name.encode() + b"=" + data for name, data in writes))
            if key not in prepared.renders:  # a program released after grading cannot draw: no evidence
                return np.full((1, 1, 3), np.nan, dtype=np.float32)
            return prepared.renders[key]

        full = render(frozenset())
        out = {}
        for q in task.difference:
            change = np.abs(np.clip(full, 0.0, 1.0) - np.clip(render(frozenset({q})), 0.0, 1.0))
            out[q] = bool(np.nan_to_num(change, nan=0.0).max() > tolerance)
        return out

    def _measure(self, task: Task, failing: list[tuple[Check, _Evaluated]]) -> list[Measurement]:
        """The parameters of the reference's formula that the failing checks measure (renders reused)."""
        if task.measure is None or not failing:
            return []
        samples = []
        for check, e in failing:
            geometry = self._geometry_of(check.scene)
            interior = geometry.coverage & ~geometry.edges
            sample = Sample(check, e.student_term, e.reference_term, e.student_image, e.reference_image,
                            interior, self._positions.get(check.scene), self.assignment.compare.pixel_tolerance)
            others = []
            for pid in task.references:
                if pid != e.result.reference:
                    term, _ = self._reference_term(pid, check, task.difference)
                    _, image = self._reference_term(pid, check, ())
                    others.append(replace(sample, reference_term=term, reference_image=image))
            samples.append(replace(sample, alternatives=tuple(others)))
        with self.timings.phase("compare"):
            return measure_task(task, samples, self.assignment.feedback)

    def _check(self, prepared: PreparedProgram, task: Task, check: Check,
               cache: dict[tuple[Scene, bytes], Image], explainers: set[str] | None = None) -> _Evaluated:
        """Judge one check: the full image first (one render), the task's isolated term when that differs,
        and, when that fails while a task that could explain a leak fails (``explainers``), whether the
        term is the reference's plus what another term leaked into the task's factors (``_leak``).

        A full image that matches a reference means every term is right in this situation, so isolation
        is needed only to tell which term is wrong; correct programs cost one render per situation.
        """
        geometry = self._geometry_of(check.scene)
        best: tuple[str, Comparison, Image, Image] | None = None
        isolation = "image"
        for difference in ((), task.difference):
            if difference:
                isolation = "term"
                student_term, student_image = self._judged_term(prepared, check, difference, cache,
                                                                 thorough=not task.ignore_nan)
            else:
                student_term, student_image = self._term(prepared, check, difference, cache)
            best = None
            for pid in task.references:
                reference_term, reference_image = self._reference_term(pid, check, difference)
                with self.timings.phase("compare"):
                    verdict = compare(student_term, reference_term, geometry, self.assignment.compare,
                                      task.ignore_nan and bool(difference))
                if best is None or (verdict.passed, verdict.match) > (best[1].passed, best[1].match):
                    best = (pid, verdict, reference_term, reference_image)
                if verdict.passed:
                    break
            assert best is not None
            if best[1].passed:
                break
        assert best is not None
        pid, verdict, reference_term, reference_image = best
        leak = None
        if not verdict.passed and explainers and task.difference:
            leak = self._leak(prepared, task, check, cache, student_term, explainers)
        message = None
        if not verdict.passed:
            message = (f"{100 * verdict.match:.1f}% of the object's pixels match; the largest wrong area is "
                       f"{verdict.largest_cluster} pixels")
        result = CheckResult(
            name=check.name, scene=check.scene.name, passed=verdict.passed, match=verdict.match,
            uniforms=describe_values(check.uniform_map()), camera=check.scene.camera.to_json(),
            reference=pid, largest_cluster=verdict.largest_cluster, message=message, isolation=isolation)
        return _Evaluated(result, verdict, student_term, reference_term, student_image, reference_image, leak)

    def _leak(self, prepared: PreparedProgram, task: Task, check: Check, cache: dict[tuple[Scene, bytes], Image],
              student_term: Image, explainers: set[str]) -> Leak | None:
        """Whether a failing term is a reference's plus what another term leaked into the task's factors.

        Two kinds of leak are left out, and nothing else:
        - a constant over the object (an ambient term multiplied by k_d and C_L);
        - a part that changes with a quantity the term does not depend on (a specular lobe multiplied by
          k_d moves with the camera), tried when a task of ``explained_by.independent`` fails: each pixel
          is taken from the render where the term is least, of the check and its first ``independent``
          alternative (a leak adds light; the reference's term is the same in both).
        What is left must match the reference, and the same holds in every render of Check.vary with the
        same constant, so every finite difference (check minus variation) matches the reference's too:
        the constant does not change with the quantities the term depends on.  Renders are added only
        while the evidence holds, and the simpler explanation (a constant alone) is tried first; it is
        tried only while some task that could explain a leak fails (``explainers``).  The caller
        excuses the check only if a task that explains each kind found fails.  Soundness: a mistake in
        the term itself that falls short of the reference anywhere, changes with a varied quantity or is
        not constant over the object is never left out; what is left out renders exactly as another
        term's share would (a constant in k_d * C_L is an ambient term multiplied by them, whatever the
        student called it), and it is charged to the task that owns such a share.
        """
        geometry = self._geometry_of(check.scene)
        settings = self.assignment.compare
        tolerance = settings.pixel_tolerance
        # Cheap first: a leak only adds light, so the term may fall short of a reference nowhere.
        candidates = []
        for pid in task.references:
            reference_term, _ = self._reference_term(pid, check, task.difference)
            short = (reference_term - student_term)[geometry.coverage & ~geometry.edges].max(axis=-1)
            if float(np.mean(np.nan_to_num(short, nan=0.0) > tolerance)) <= 1.0 - settings.min_match:
                candidates.append((pid, reference_term))
        if not candidates:
            return None
        assert prepared.binding is not None
        reads = prepared.binding.bound_quantities()
        moving = (check.independent[:1] if explainers & set(task.moving_explained_by)
                  and check.independent[0].quantity in reads else ())

        def term_at(variations: tuple[Variation, ...], least_of: tuple[Variation, ...]) -> Image:
            term = student_term if not variations else self._term(prepared, check, task.difference, cache,
                                                                   variations)[0]
            for independent in least_of:
                other, _ = self._term(prepared, check, task.difference, cache, (*variations, independent))
                term = least(term, other)
            return term

        for least_of in ((), moving) if moving else ((),):
            term = term_at((), least_of)
            removed = int(((student_term - term) > tolerance).any(axis=-1).sum()) if least_of else 0
            if least_of and not removed:
                break  # nothing moves with the independent quantity: the first attempt said it all
            for pid, reference_term in candidates:
                leak = self._leak_against(pid, reference_term, term, removed, least_of, task, check, term_at)
                if leak is not None:
                    return leak
        return None

    def _leak_against(self, pid: str, reference_term: Image, term: Image, removed: int,
                      least_of: tuple[Variation, ...], task: Task, check: Check,
                      term_at: Callable[[tuple[Variation, ...], tuple[Variation, ...]], Image]) -> Leak | None:
        """One reference's side of ``_leak``: the constant, and the check of every varied render."""
        geometry = self._geometry_of(check.scene)
        settings = self.assignment.compare
        found = uniform_offset(term, reference_term, geometry.coverage, settings.pixel_tolerance, share=0.9)
        if found is None:
            return None
        offset, values = found
        with self.timings.phase("compare"):
            verdict = compare(term - offset, reference_term, geometry, settings, task.ignore_nan)
        if not verdict.passed:
            return None
        # The varied renders tell a constant from a part of the term itself; a share that only moves with
        # an independent quantity needs no such test (and costs no renders).
        for variation in check.vary if any(values) else ():
            other = term_at((variation,), least_of)
            reference_other, _ = self._reference_term(pid, check, task.difference, (variation,))
            with self.timings.phase("compare"):
                moved = compare(other - offset, reference_other, geometry, settings, task.ignore_nan)
                difference = compare(term - other, reference_term - reference_other, geometry, settings,
                                     task.ignore_nan)
            if not (moved.passed and difference.passed):
                return None
        leak = Leak(pid, values, removed, verdict, check.vary, settings.pixel_tolerance)
        return leak if leak.kinds() else None

    # --- the document -------------------------------------------------------------------------

    def _assemble(self, per_program: list[tuple[PreparedProgram, dict[str, tuple[TaskResult, list[_Evaluated]]]]],
                  messages: list[Message], images: Path | None) -> GradeResult:
        tasks: list[TaskResult] = []
        for task in self.assignment.tasks:
            candidates = [(p[0], *p[1][task.id]) for p in per_program if task.id in p[1]]
            if not candidates:
                tasks.append(TaskResult(task.id, task.title, False, 0.0, 0.0, task.points, task.bonus, None,
                                        messages=("no program of this submission could be graded",),
                                        isolation=isolation_summary(task)))
                continue
            # Ties go to a program that attempted the task: its feedback says most.  Hints are worked out
            # only for the program credited, since only its feedback is shown.
            prepared, result, evaluated = max(
                candidates, key=lambda c: (c[1].points, c[1].score, self._attempted(c[0], task)))
            if not result.passed and task.bonus and not any(self._attempted(c[0], task) for c in candidates):
                result = replace(result, state="not_attempted", messages=(not_attempted_note(task),))
            elif not result.passed:
                hint, measured = self._hint(prepared, task, evaluated) if self.hints else (None, [])
                result = replace(result, hint=hint, measurements=tuple(m.to_json() for m in measured),
                                 messages=(*self._diagnosis(prepared, task, evaluated, hint), *result.messages))
            tasks.append(result)
            if images is not None:
                for index, ev in enumerate(evaluated):
                    write_check_images(images / task.id, check_stem(index + 1), ev.student_image,
                                       ev.reference_image, ev.student_term, ev.reference_term,
                                       ev.comparison.wrong)
        graded = [p for p, _ in per_program if p.status == "graded"]
        status = "graded" if graded else (per_program[0][0].status if per_program else "invalid_submission")
        score = sum(t.points for t in tasks)
        bonus = sum(t.points for t in tasks if t.bonus)
        programs = tuple(
            {"name": p.name, "status": p.status, "vertex": p.source.vertex.name,
             "fragment": p.source.fragment.name, "starter_vertex": p.source.starter_vertex,
             "bindings": {b.name: b.quantity for b in p.binding.uniforms} if p.binding else {}}
            for p, _ in per_program)
        return GradeResult(status, round(score, 4), self.assignment.max_score, round(bonus, 4),  # type: ignore[arg-type]
                           tuple(tasks), tuple(messages), self.gl.info.describe(), self.assignment.id,
                           self.assignment.version, programs)

    def _invalid(self, exc: SubmissionError) -> GradeResult:
        return invalid_result(self.assignment, exc, self.gl.info.describe())


def uniform_locator(prepared: PreparedProgram) -> Callable[[str], str | None]:
    """quantity id -> "file:line" of the uniform declaration that reads it in the program's sources."""
    lines: dict[str, str] = {}
    for source in (prepared.source.fragment, prepared.source.vertex):
        for d in declarations(source.text):
            if d.qualifier == "uniform":
                lines.setdefault(d.name, f"{source.name}:{d.line}")
    names = {b.quantity: b.name.split(".")[0].split("[")[0] for b in prepared.binding.uniforms} \
        if prepared.binding else {}
    return lambda qid: lines.get(names[qid]) if qid in names else None


def isolation_summary(task: Task) -> dict[str, Any]:
    """The task's ``isolation`` field: its quantities by role (see grader.results.ISOLATION)."""
    out: dict[str, Any] = {"difference": list(task.difference)}
    if task.vary:
        out["vary"] = list(task.vary)
    if task.independent:
        out["independent"] = list(task.independent)
    explained = {kind: list(tasks) for kind, tasks in (("constant", task.constant_explained_by),
                                                        ("independent", task.moving_explained_by)) if tasks}
    if explained:
        out["explained_by"] = explained
    return out


def ungraded_result(assignment: Assignment, status: Status, message: Message, renderer: str) -> GradeResult:
    """The document of a submission none of whose programs could be graded (every task failed)."""
    tasks = tuple(TaskResult(t.id, t.title, False, 0.0, 0.0, t.points, t.bonus, None,
                             isolation=isolation_summary(t)) for t in assignment.tasks)
    return GradeResult(status, 0.0, assignment.max_score, 0.0, tasks, (message,), renderer, assignment.id,
                       assignment.version)


def invalid_result(assignment: Assignment, exc: SubmissionError, renderer: str) -> GradeResult:
    """The document of a submission that cannot be read as shaders."""
    message = Message("error", exc.text, file=exc.file, line=exc.line)
    return ungraded_result(assignment, "invalid_submission", message, renderer)
