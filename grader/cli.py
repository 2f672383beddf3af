"""The ``shadergrade`` command line."""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from grader.assignment import builtin_assignments_dir, find_assignment, load_assignment
from grader.context import BACKENDS
from grader.errors import GraderError, WorkerStartError
from grader.results import GradeResult, dumps_document
from grader.table import format_result

if TYPE_CHECKING:
    from grader.assignment import Assignment
    from grader.batch import BatchResult
    from grader.mutants import Report as MutationReport

EXIT_GRADED, EXIT_INTERNAL, EXIT_USAGE, EXIT_NOT_GRADABLE = 0, 1, 2, 3
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader went away

GRADE_EXAMPLES = """\
examples:
  shadergrade grade phong.vert phong.frag         grade one program, print a table
  shadergrade grade --json submission/            the result document as JSON
  shadergrade grade --images out/ project.sprj    also write student/reference/diff images
  shadergrade grade lighting.zip                  a zip of shaders or of a SHADERed project

exit status: 0 graded (whatever the score), 3 not gradable (compile error, invalid submission),
2 usage error, 1 the grader itself failed (or could not start: no renderer), 141 the output's reader
went away (`| head`).
"""


BATCH_EXAMPLES = """\
examples:
  shadergrade batch submissions.zip --out grades/             a Moodle or Canvas bulk download
  shadergrade batch class/ --out grades/ --jobs 4             a folder of per-student folders or files
  shadergrade batch moodle.zip --out grades/ --moodle-worksheet Grades-Exercise4.csv
  shadergrade batch canvas.zip --out grades/ --canvas-gradebook 2026-12-13_Gradebook.csv
  shadergrade batch class/ --out grades/ --id-pattern '^(?P<id>s\\d{7})'   ids like s1234567

A re-run grades only new or changed submissions (cached by content and assignment version); --force
grades all again.  Student ids: Moodle's participant id ("Full Name_12345_assignsubmission_file_"),
Canvas's user id ("name_12345_67890_file"), otherwise the top-level name without its extension.
"""


GRADESCOPE_EXAMPLES = """\
examples:
  shadergrade gradescope package --assignment exercise4 --out autograder.zip
  shadergrade gradescope run                       inside Gradescope (what run_autograder calls)
  shadergrade gradescope run --root /tmp/gs        try it locally: /tmp/gs/submission/ -> /tmp/gs/results/

The zip holds setup.sh (installs Python, Mesa's EGL and the project) and run_autograder.  results.json
has one test per task (score, max_score, output, visibility); a compile error is a failed first test
with the message, file and line.
"""

VALIDATE_EXAMPLES = """\
examples:
  shadergrade assignment validate reference_shaders/exercise4
  shadergrade assignment validate my_exercise/ --out previews/
  shadergrade assignment validate exercise4 --mutants     also measure the checks with mutants
  shadergrade assignment mutants exercise4                grade mutants of the reference shaders

Problems are printed as FILE: KEY: PROBLEM.  Every reference, the starter and every catalogued mistake are
compiled and graded in a watched worker: a step that loops is stopped after --timeout CPU seconds and
reported.  Exit status: 0 valid, 3 problems found, 2 usage error, 1 no renderer.
"""

MUTANTS_EXAMPLES = """\
examples:
  shadergrade assignment mutants exercise4                       every operator on every reference program
  shadergrade assignment mutants my_exercise/ --json > mutants.json
  shadergrade assignment mutants exercise4 --program phong --operator exponent --operator wrap
  shadergrade assignment mutants exercise4 --list                the mutants only, nothing graded
  shadergrade assignment mutants exercise4 --fail-on-survivors   in CI

Each mutant is one small rewrite of a reference program (operator, file:line, before -> after), graded
like a student's program.  A task kills it when the unmutated program passes the task and the mutant
fails it.  Margin xk: the pixel tolerance, in units of the manifest's pixel_tolerance, at which the
worst check's verdict flips; a killed task with x1.2 is killed by a hair, a surviving one with x0.8
nearly killed.  Survivors that render as the program on random situations are equivalent and left out
of the score; rewrites that do not compile are stillborn.  mutants.toml beside the manifest (if any)
lists mutants that must be killed (`survives = "why"` marks a known survivor).

exit status: 0 done, 3 with --fail-on-survivors when a mutant survives (or a checked-in mutant survives
unexpectedly, or a catalogued mistake passes a task it names), 2 usage error, 1 the grader failed.
"""


if TYPE_CHECKING:
    SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]
else:  # not subscriptable at run time
    SubParsers = argparse._SubParsersAction
Handler = Callable[[argparse.Namespace], int]
DEFAULT_TIMEOUT = 20.0  # CPU seconds for all of a submission's programs


def _option(flag: str, **kwargs: Any) -> argparse.ArgumentParser:
    """A parent parser holding one option that several commands share (``parents=[...]``)."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument(flag, **kwargs)
    return parent


ASSIGNMENT = _option("--assignment", default="exercise4",
                     help="built-in assignment id or assignment folder (default: exercise4)")
RENDERER = _option("--renderer", choices=BACKENDS, help="OpenGL backend (default: $SHADERGRADE_RENDERER or egl)")
TIMEOUT = _option("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="SECONDS",
                  help=f"CPU seconds a submission's programs may use in all (default: {DEFAULT_TIMEOUT:g})")


def _parser() -> tuple[argparse.ArgumentParser, SubParsers]:
    parser = argparse.ArgumentParser(prog="shadergrade", description="Autograder for GLSL lighting exercises.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    grade = sub.add_parser("grade", help="grade one submission", epilog=GRADE_EXAMPLES, parents=[ASSIGNMENT, RENDERER],
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           description="Render a submission's shaders headlessly and score each task.")
    grade.add_argument("paths", nargs="+", type=Path, metavar="PATH",
                       help="shader files, a folder, a .zip or a SHADERed .sprj project")
    grade.add_argument("--json", action="store_true", help="print the result document as JSON")
    grade.add_argument("--images", type=Path, metavar="DIR",
                       help="write per-check student, reference, diff and composite PNGs into DIR")
    grade.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="SECONDS",
                       help="CPU seconds the submission's programs may use in all; a program over its share "
                            "(confirmed on a fresh worker) ends as 'timeout' (default: 20)")
    _add_batch(sub)
    _add_gradescope(sub)
    _add_assignment(sub)
    return parser, sub


def _add_gradescope(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    gradescope = sub.add_parser("gradescope", help="build or run a Gradescope autograder", epilog=GRADESCOPE_EXAMPLES,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                description="Package the grader for Gradescope, or grade inside its container.")
    actions = gradescope.add_subparsers(dest="action", required=True, metavar="ACTION")
    package = actions.add_parser("package", help="write the autograder zip (setup.sh, run_autograder, the project)",
                                 epilog=GRADESCOPE_EXAMPLES, parents=[ASSIGNMENT],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    package.add_argument("--out", type=Path, default=Path("autograder.zip"), metavar="ZIP",
                         help="the zip to write (default: autograder.zip)")
    run = actions.add_parser("run", help="grade ROOT/submission into ROOT/results/results.json",
                             epilog=GRADESCOPE_EXAMPLES, parents=[ASSIGNMENT, TIMEOUT],
                             formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("--root", type=Path, default=Path("/autograder"), metavar="DIR",
                     help="Gradescope's folder with submission/ (default: /autograder)")


def _add_assignment(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from grader.validate import STEP_SECONDS

    assignment = sub.add_parser("assignment", help="author an assignment", epilog=VALIDATE_EXAMPLES,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                description="Tools for instructors writing an assignment folder.")
    actions = assignment.add_subparsers(dest="action", required=True, metavar="ACTION")
    check = actions.add_parser("validate", help="load, render and lint an assignment folder", parents=[RENDERER],
                               epilog=VALIDATE_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
                               description="Load the manifest, scenes and reference shaders, grade each reference "
                               "program against its own checks, look for saturated renders, and write preview "
                               "images of every check.")
    check.add_argument("path", metavar="PATH", help="an assignment folder (with assignment.toml) or a built-in id")
    check.add_argument("--out", type=Path, metavar="DIR",
                       help="where the preview images go (default: ./preview-<assignment id>)")
    check.add_argument("--mutants", action="store_true",
                       help="also grade mutants of the reference programs (when nothing else is wrong); a "
                       "checked-in mutant that survives unexpectedly is a problem")
    check.add_argument("--timeout", type=float, default=STEP_SECONDS, metavar="SECONDS",
                       help="CPU seconds one step (a program's compile or grading, a task's renders, a mistake's "
                       f"or mutant's grading) may use before it is stopped as a problem (default: {STEP_SECONDS:g})")
    _add_mutants(actions)
    add = actions.add_parser("add", help="validate an assignment folder or zip and copy it into the course's folder",
                             description="Validate first (as `assignment validate`); a valid assignment is copied "
                             "into DIR/<id>, replacing the one with its id (a new version).  A running service "
                             "picks it up when restarted, or at once through POST /api/v1/assignments.")
    add.add_argument("source", metavar="FOLDER|ZIP", type=Path, help="an assignment folder or a zip holding one")
    add.add_argument("--to", type=Path, metavar="DIR", help="the course's assignments folder (default: "
                     "$SHADERGRADE_ASSIGNMENTS or the built-in reference_shaders/)")
    add.add_argument("--renderer", choices=BACKENDS, help="OpenGL backend (default: $SHADERGRADE_RENDERER or egl)")


def _add_mutants(actions: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from grader.mutate import DEFAULT_EPSILON, OPERATORS

    mutants = actions.add_parser("mutants", help="measure the checks: grade mutants of the reference shaders",
                                 parents=[RENDERER],
                                 epilog=MUTANTS_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 description="Generate small wrong versions of the reference programs (perturbed "
                                 "constants and exponents, dropped normalize/max/clamp, negated or swapped vectors, "
                                 "wrong distance powers, wrap lighting, hard-coded uniforms, terms moved to the "
                                 "vertex stage, ...), grade each, and report which tasks kill it and by what margin.")
    mutants.add_argument("path", metavar="FOLDER", help="an assignment folder (with assignment.toml) or a built-in id")
    mutants.add_argument("--json", action="store_true", help="print the report as JSON")
    mutants.add_argument("--program", action="append", metavar="ID",
                         help="mutate only this reference program (repeatable; default: all)")
    mutants.add_argument("--operator", action="append", metavar="NAME", choices=sorted(OPERATORS),
                         help=f"use only this operator (repeatable; one of {', '.join(OPERATORS)})")
    mutants.add_argument("--epsilon", type=float, default=DEFAULT_EPSILON, metavar="E",
                         help=f"relative and absolute size of a perturbed constant (default: {DEFAULT_EPSILON:g})")
    mutants.add_argument("--situations", type=int, default=32, metavar="N",
                         help="random situations a survivor is rendered on to tell an equivalent mutant (default: 32)")
    mutants.add_argument("--seed", type=int, default=0, help="seed of the random situations (default: 0)")
    mutants.add_argument("--checked-in", type=Path, metavar="FILE",
                         help="the mutants that must be killed (default: FOLDER/mutants.toml when present)")
    mutants.add_argument("--no-catalogue", action="store_true",
                         help="do not grade the catalogued mistakes' variants")
    mutants.add_argument("--hints", action="store_true",
                         help="also diagnose each killed task from the mistake catalogue (slower)")
    mutants.add_argument("--list", action="store_true", help="list the mutants and exit, without grading")
    mutants.add_argument("--fail-on-survivors", action="store_true",
                         help="exit with status 3 when a mutant survives (see below)")


def _gradescope(args: argparse.Namespace) -> int:
    from grader import gradescope

    if args.action == "package":
        assignment = load_assignment(find_assignment(args.assignment))
        entries = gradescope.package(assignment, args.out)
        print(f"wrote {args.out} ({len(entries)} files; upload it as the autograder of a Gradescope "
              "programming assignment, base image Ubuntu)")
        return EXIT_GRADED
    from grader.pool import GradingPool

    submission = args.root / "submission"
    try:
        with GradingPool(find_assignment(args.assignment), workers=1, program_timeout=args.timeout) as pool:
            document = pool.submit_paths([submission.resolve()]).result()
    except Exception as exc:  # the grader's fault: the results file says so, and the student is not blamed
        gradescope.write_results(args.root, gradescope.failed_results(repr(exc)))
        raise
    path = gradescope.write_results(args.root, gradescope.results(document))
    result = GradeResult.from_json(document)
    print(f"wrote {path}: {result.status}, score {result.score:g}")
    return EXIT_GRADED


def _assignment(args: argparse.Namespace) -> int:
    from grader.validate import check_folder

    if args.action == "mutants":
        return _mutants(args)
    if args.action == "add":
        return _add(args)
    if args.timeout <= 0:
        raise GraderError("--timeout must be positive")
    path = find_assignment(args.path)
    previews = (args.out or Path(f"preview-{path.resolve().name}")).resolve()
    found = check_folder(path, previews, args.renderer, args.timeout, args.mutants)
    if found.summary is not None:
        print(found.summary)
    for problem in found.problems:
        print(f"problem: {problem}")
    if found.assignment is None or found.problems:
        print(f"{path}: {len(found.problems)} problem(s)")
        return EXIT_NOT_GRADABLE
    a = found.assignment
    variants = sum(len(m.variants) for m in a.mistakes)
    print(f"{path}: valid: {len(a.tasks)} tasks, {sum(len(t.checks) for t in a.tasks)} checks, {len(a.programs)} "
          f"reference programs, {variants} catalogued mistake variants; previews in {previews}")
    return EXIT_GRADED


def _add(args: argparse.Namespace) -> int:
    from grader.install import InstallRefused, install

    directory = (args.to or Path(os.environ.get("SHADERGRADE_ASSIGNMENTS") or builtin_assignments_dir())).resolve()
    if not args.source.exists():
        print(f"shadergrade: {args.source}: no such folder or zip", file=sys.stderr)
        return EXIT_USAGE
    try:
        done = install(args.source.resolve(), directory, args.renderer)
    except InstallRefused as exc:
        for problem in exc.problems:
            print(f"problem: {problem}")
        print(f"{args.source}: {len(exc.problems)} problem(s); nothing was added")
        return EXIT_NOT_GRADABLE
    a = done.assignment
    what = "added" if done.replaced is None else f"updated (was version {done.replaced})"
    print(f"{a.id}: {what}: version {a.version} in {a.root}")
    return EXIT_GRADED


def _mutation_report(assignment: Assignment, path: Path, programs: list[str] | None, operators: list[str] | None,
                     epsilon: float, situations: int, seed: int, checked_in: Path | None, catalogue: bool,
                     hints: bool, renderer: str | None) -> MutationReport:
    from grader.grade import Grader
    from grader.mutants import MUTANTS_FILE, analyse, load_mutant_file, mutants_of
    from grader.progress import Progress

    mutants = mutants_of(assignment, programs, operators, epsilon)
    listed_file = checked_in or (path / MUTANTS_FILE if (path / MUTANTS_FILE).is_file() else None)
    listed = load_mutant_file(listed_file, assignment) if listed_file else []
    total = len(mutants) + len(listed) + (sum(len(m.variants) for m in assignment.mistakes) if catalogue else 0)
    bar = Progress(total, sys.stderr, label="mutants")
    grader = Grader(assignment, backend=renderer, hints=hints)
    try:
        grader.warm()
        report = analyse(grader, mutants, listed, situations=situations, seed=seed, hints=hints, epsilon=epsilon,
                         catalogue=catalogue, advance=bar.advance)
    finally:
        bar.finish()
        grader.close()
    return report


def _mutants(args: argparse.Namespace) -> int:
    from grader.mutants import dumps_report, format_listing, format_report, mutants_of

    path = find_assignment(args.path)
    if args.checked_in is not None and not args.checked_in.is_file():
        raise GraderError(f"{args.checked_in}: no such file")
    if args.situations < 1 or not 0.0 < args.epsilon < 1.0:
        raise GraderError("--situations must be at least 1 and --epsilon between 0 and 1")
    assignment = load_assignment(path)
    if args.list:
        print(format_listing(mutants_of(assignment, args.program, args.operator, args.epsilon)))
        return EXIT_GRADED
    report = _mutation_report(assignment, path, args.program, args.operator, args.epsilon, args.situations,
                              args.seed, args.checked_in, not args.no_catalogue, args.hints, args.renderer)
    print(dumps_report(report) if args.json else format_report(report), end="" if args.json else "\n")
    if args.fail_on_survivors and report.failures():
        return EXIT_NOT_GRADABLE
    return EXIT_GRADED


def _add_batch(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    batch = sub.add_parser("batch", help="grade a whole class (an LMS bulk download)", epilog=BATCH_EXAMPLES,
                           parents=[ASSIGNMENT, RENDERER, TIMEOUT],
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           description="Unpack every student's submission safely, grade what is new, and write "
                           "grades.csv, results.jsonl, refused.csv and report/index.html into DIR.")
    batch.add_argument("source", type=Path, metavar="SOURCE",
                       help="a folder or .zip of per-student folders or files (Moodle, Canvas or plain names)")
    batch.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    batch.add_argument("--jobs", type=int, metavar="N", help="grading workers (default: one per core)")
    batch.add_argument("--force", action="store_true", help="grade every submission again, ignoring the cache")
    batch.add_argument("--id-pattern", metavar="REGEX",
                       help="read the student id from a top-level name with this regex: its 'id' group (or "
                       "first group); an optional 'name' group is the display name")
    batch.add_argument("--moodle-worksheet", type=Path, metavar="FILE",
                       help="Moodle's offline grading worksheet (CSV) to fill: DIR/moodle-worksheet.csv")
    batch.add_argument("--canvas-gradebook", type=Path, metavar="FILE",
                       help="a Canvas gradebook export (CSV) to fill: DIR/canvas-gradebook.csv")
    batch.add_argument("--canvas-column", metavar="HEADER",
                       help="the assignment's column in the Canvas export (default: the only assignment column, "
                       "or the one named like the assignment's title)")
    batch.add_argument("--no-report", action="store_true",
                       help="skip report/index.html and the feedback images (grading is faster)")


def _batch(args: argparse.Namespace) -> int:
    from grader.batch import run_batch, summary

    if not args.source.exists():
        raise GraderError(f"{args.source}: no such file or folder")
    for sheet in (args.moodle_worksheet, args.canvas_gradebook):
        if sheet is not None and not sheet.is_file():
            raise GraderError(f"{sheet}: no such file")  # before grading, not after
    try:
        re.compile(args.id_pattern or "")
    except re.error as exc:
        raise GraderError(f"--id-pattern: not a regular expression ({exc})") from None

    def on_sigterm(signum: int, _: object) -> None:
        raise SystemExit(128 + signum)  # the batch terminates its pool; finished results stay cached

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        result = run_batch(args.source.resolve(), find_assignment(args.assignment), args.out.resolve(),
                           jobs=args.jobs, force=args.force, id_pattern=args.id_pattern, timeout=args.timeout,
                           renderer=args.renderer, stream=sys.stderr, images=not args.no_report)
    finally:
        signal.signal(signal.SIGTERM, previous)
    lines = _fill_lms(args, result)
    if not args.no_report:
        from grader.report import write_report

        lines.append(f"report: {write_report(result)}")
    print(summary(result, lines))
    return EXIT_GRADED


def _fill_lms(args: argparse.Namespace, result: BatchResult) -> list[str]:
    from grader.lms import fill_canvas, fill_moodle

    lines = []
    for option, name, fill in (("moodle_worksheet", "moodle-worksheet.csv", fill_moodle),
                               ("canvas_gradebook", "canvas-gradebook.csv", fill_canvas)):
        source = getattr(args, option)
        if source is None:
            continue
        target = result.out / name
        extra = {"column": args.canvas_column} if fill is fill_canvas else {}
        unmatched = fill(result.rows, result.assignment, source, target, **extra)
        lines.append(f"{name}: filled from {source}, ready to upload: {target}")
        lines.extend(f"  not matched: {u}" for u in unmatched[:10])
        if unmatched:
            listing = target.with_suffix(".unmatched.txt")
            listing.write_text("".join(u + "\n" for u in unmatched), encoding="utf-8")
            lines.append(f"  {len(unmatched)} not matched in all: {listing}")
    return lines


def _grade(args: argparse.Namespace) -> int:
    from grader.pool import GradingPool

    started: list[GradingPool] = []

    def on_sigterm(signum: int, _: object) -> None:
        for pool in started:
            pool.terminate()  # no worker outlives the command
        raise SystemExit(128 + signum)

    # Installed before the pool: a worker's start-up (its GL context, the grader's own renders) takes seconds.
    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        # The shaders run in a watched worker process, so an endless loop or a driver crash ends with a
        # verdict instead of hanging or killing this command.
        pool = GradingPool(find_assignment(args.assignment), workers=1, program_timeout=args.timeout,
                           renderer=args.renderer)
        started.append(pool)
        try:
            paths = [p.resolve() for p in args.paths]
            document = pool.submit_paths(paths, args.images.resolve() if args.images else None).result()
        finally:
            pool.close()
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(dumps_document(document) if args.json else format_result(document), end="" if args.json else "\n")
    return EXIT_GRADED if GradeResult.from_json(document).graded else EXIT_NOT_GRADABLE


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def main(argv: list[str] | None = None, extend: Callable[[SubParsers], dict[str, Handler]] | None = None) -> int:
    """Run a command; ``extend`` lets a front end that builds on the library (the service) add its own."""
    parser, sub = _parser()
    commands: dict[str, Handler] = {"grade": _grade, "batch": _batch, "gradescope": _gradescope,
                                    "assignment": _assignment}
    if extend is not None:
        commands.update(extend(sub))
    args = parser.parse_args(argv)
    try:
        return commands[args.command](args)
    except BrokenPipeError:  # the reader went away (`shadergrade grade ... | head`): not a grader failure
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except WorkerStartError as exc:  # no renderer or a broken installation: the grader's fault, not usage
        print(f"shadergrade: the grader could not start: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except GraderError as exc:
        print(f"shadergrade: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # the grader's own fault: never blame the student
        print(f"shadergrade: the grader failed: {exc!r}", file=sys.stderr)
        raise SystemExit(EXIT_INTERNAL) from exc


if __name__ == "__main__":
    sys.exit(main())
