"""The ``shadergrade`` command line."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from grader.assignment import find_assignment
from grader.context import BACKENDS
from grader.errors import GraderError
from grader.results import dumps_document
from grader.table import format_result

EXIT_GRADED, EXIT_INTERNAL, EXIT_USAGE, EXIT_NOT_GRADABLE = 0, 1, 2, 3

GRADE_EXAMPLES = """\
examples:
  shadergrade grade phong.vert phong.frag         grade one program, print a table
  shadergrade grade --json submission/            the result document as JSON
  shadergrade grade --images out/ project.sprj    also write student/reference/diff images
  shadergrade grade lighting.zip                  a zip of shaders or of a SHADERed project

exit status: 0 graded (whatever the score), 3 not gradable (compile error, invalid submission),
2 usage error, 1 the grader itself failed.
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="shadergrade", description="Autograder for GLSL lighting exercises.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    grade = sub.add_parser("grade", help="grade one submission", epilog=GRADE_EXAMPLES,
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           description="Render a submission's shaders headlessly and score each task.")
    grade.add_argument("paths", nargs="+", type=Path, metavar="PATH",
                       help="shader files, a folder, a .zip or a SHADERed .sprj project")
    grade.add_argument("--assignment", default="exercise4",
                       help="built-in assignment id or assignment folder (default: exercise4)")
    grade.add_argument("--json", action="store_true", help="print the result document as JSON")
    grade.add_argument("--images", type=Path, metavar="DIR",
                       help="write per-check student, reference, diff and composite PNGs into DIR")
    grade.add_argument("--renderer", choices=BACKENDS,
                       help="OpenGL backend (default: $SHADERGRADE_RENDERER or egl)")
    grade.add_argument("--timeout", type=float, default=20.0, metavar="SECONDS",
                       help="wall-clock limit per program; a program over it ends as 'timeout' (default: 20)")
    return parser


def _grade(args: argparse.Namespace) -> int:
    from grader.pool import GradingPool

    # The shaders run in a watched worker process, so an endless loop or a driver crash ends with a
    # verdict instead of hanging or killing this command.
    pool = GradingPool(find_assignment(args.assignment), workers=1, program_timeout=args.timeout,
                       renderer=args.renderer)

    def on_sigterm(signum: int, _: object) -> None:
        pool.terminate()  # no worker outlives the command
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        paths = [p.resolve() for p in args.paths]
        document = pool.submit_paths(paths, args.images.resolve() if args.images else None).result()
    finally:
        signal.signal(signal.SIGTERM, previous)
        pool.close()
    print(dumps_document(document) if args.json else format_result(document), end="" if args.json else "\n")
    return EXIT_GRADED if document["status"] == "graded" else EXIT_NOT_GRADABLE


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    args = _parser().parse_args(argv)
    try:
        return _grade(args)
    except GraderError as exc:
        print(f"shadergrade: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # the grader's own fault: never blame the student
        print(f"shadergrade: the grader failed: {exc!r}", file=sys.stderr)
        raise SystemExit(EXIT_INTERNAL) from exc


if __name__ == "__main__":
    sys.exit(main())
