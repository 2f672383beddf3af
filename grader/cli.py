"""The ``shadergrade`` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from grader.assignment import find_assignment, load_assignment
from grader.context import BACKENDS
from grader.errors import GraderError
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
    return parser


def _grade(args: argparse.Namespace) -> int:
    from grader.grade import Grader

    assignment = load_assignment(find_assignment(args.assignment))
    grader = Grader(assignment, backend=args.renderer)
    try:
        result = grader.grade_paths(args.paths, images=args.images)
    finally:
        grader.close()
    print(result.dumps() if args.json else format_result(result.to_json()), end="\n" if not args.json else "")
    return EXIT_GRADED if result.status == "graded" else EXIT_NOT_GRADABLE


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
