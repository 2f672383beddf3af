"""The ``shadergrade`` console script: the library's commands plus the service's (serve, token, roster)."""

from __future__ import annotations

import argparse
import csv
import functools
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from grader import GraderError, safe_cell
from grader import cli as grader_cli
from server.lti import cli as lti_cli
from server.roles import ROLES, SCOPE_HELP

if TYPE_CHECKING:
    from server.config import Settings

# The library's commands run on the core install; the service's import their stack (FastAPI, SQLAlchemy,
# Celery...) only when they run, and say which extra brings it when it is missing.
SERVER_EXTRA = "pip install 'shadergrade[server]'"

SERVE_EXAMPLES = """\
examples:
  shadergrade serve                         http://127.0.0.1:8000 (SQLite under ./data)
  SHADERGRADE_DATABASE_URL=postgresql://u@db/shadergrade shadergrade serve --port 9000

On its first start the service creates an instructor token and prints it once.  Settings are
SHADERGRADE_* environment variables (see README.md); OpenAPI docs are at /docs.
"""

ROSTER_EXAMPLES = """\
examples:
  shadergrade roster import class.csv                 add students; each new one's link is printed once
  shadergrade roster import class.csv --print-links   the links as CSV (id,name,email,link) for a mail merge
  shadergrade roster import class.csv --regenerate    new links for everyone (old links and sessions end)

The CSV has columns student id, name and email; a header row (id/student/student_id, name/full name,
email) may name them in any order.  Links are printed once: only their digests are stored.
"""

WORKER_EXAMPLES = """\
examples:
  SHADERGRADE_QUEUE=celery shadergrade serve          the web service sends submissions to Redis ...
  shadergrade worker --concurrency 4                  ... and workers, here or on other machines, grade them

A worker needs the web service's database (SHADERGRADE_DATABASE_URL, PostgreSQL across machines), its
data directory for feedback images (SHADERGRADE_DATA_DIR, shared storage across machines) and its broker
(SHADERGRADE_BROKER_URL, SHADERGRADE_CELERY_QUEUE).  Stop it with Ctrl-C or SIGTERM (it finishes what it
grades); a worker that dies instead loses nothing: its submissions are graded again elsewhere.
"""

TOKEN_EXAMPLES = """\
examples:
  shadergrade token create --role lms --name moodle                 reads only what it submits
  shadergrade token create --role lms --name canvas --scope assignments:ID
  shadergrade token list
  shadergrade token revoke 3
"""


def _extend(sub: grader_cli.SubParsers) -> dict[str, grader_cli.Handler]:
    serve = sub.add_parser("serve", help="run the grading service (REST API)", epilog=SERVE_EXAMPLES,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    serve.add_argument("--host", help="address to listen on (default: $SHADERGRADE_HOST or 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (default: $SHADERGRADE_PORT or 8000)")
    worker = sub.add_parser("worker", help="grade submissions from the Celery queue (SHADERGRADE_QUEUE=celery)",
                            epilog=WORKER_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    worker.add_argument("--concurrency", type=int, metavar="N",
                        help="grading processes (default: $SHADERGRADE_WORKERS or one per CPU)")
    token = sub.add_parser("token", help="create, list or revoke API tokens", epilog=TOKEN_EXAMPLES,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = token.add_subparsers(dest="action", required=True, metavar="ACTION")
    create = actions.add_parser("create", help="create a token and print its secret once")
    create.add_argument("--role", choices=ROLES, required=True)
    create.add_argument("--name", required=True, help="who holds it (e.g. the LMS's name)")
    create.add_argument("--scope", help=f"what an lms token reads: {SCOPE_HELP} (default: own)")
    actions.add_parser("list", help="list tokens (never their secrets)")
    drop = actions.add_parser("revoke", help="revoke a token by id")
    drop.add_argument("id", type=int)
    roster = sub.add_parser("roster", help="import the class roster (personal student links)",
                            epilog=ROSTER_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    roster_actions = roster.add_subparsers(dest="action", required=True, metavar="ACTION")
    load = roster_actions.add_parser("import", help="add or update students from a CSV file")
    load.add_argument("file", type=Path)
    load.add_argument("--print-links", action="store_true", help="print CSV id,name,email,link for a mail merge")
    load.add_argument("--regenerate", action="store_true", help="replace existing students' links too")
    handlers = {"serve": _serve, "worker": _worker, "token": _token, "roster": _roster,
                "lti": lti_cli.add(sub, _settings)}
    return {name: _needs_server(handler) for name, handler in handlers.items()}


def _needs_server(handler: grader_cli.Handler) -> grader_cli.Handler:
    """``handler``, with a missing third-party module said as the extra to install (not a traceback)."""

    @functools.wraps(handler)
    def handle(args: argparse.Namespace) -> int:
        try:
            return handler(args)
        except ModuleNotFoundError as exc:
            if exc.name is None or exc.name.partition(".")[0] in ("grader", "server"):
                raise  # the project's own module: a broken installation, not a missing extra
            raise GraderError(f"`shadergrade {args.command}` runs the service, which needs the server extra "
                              f"({exc.name} is not installed): {SERVER_EXTRA}") from None

    return handle


def _settings(args: argparse.Namespace) -> Settings:
    from server.config import load_settings

    env = dict(os.environ)
    if getattr(args, "host", None):
        env["SHADERGRADE_HOST"] = args.host
    if getattr(args, "port", None):
        env["SHADERGRADE_PORT"] = str(args.port)
    return load_settings(env)


def _serve(args: argparse.Namespace) -> int:
    from server.config import with_secret_key

    settings = with_secret_key(_settings(args))  # first: a bad variable or a missing key stops it here, cheaply
    import uvicorn
    from sqlalchemy import func, select

    from server.auth import create_token
    from server.course import load_course
    from server.db import open_database
    from server.main import create_app
    from server.models import Token
    from server.students import ensure_student, link_url

    listen = f"http://{settings.host}:{settings.port}"
    url = settings.origin  # what browsers use (SHADERGRADE_PUBLIC_URL behind a proxy)
    demo = None
    with open_database(settings) as db, db.sessions() as session:
        if not session.scalar(select(func.count()).select_from(Token)):
            _, secret = create_token(session, "instructor (first start)", "instructor")
            print(f"shadergrade: first start; instructor token (shown once, keep it): {secret}")
        if settings.dev:
            demo = ensure_student(session, "demo", name="Demo Student")[1]
    print(f"shadergrade: serving on {listen}  (API docs: {url}/docs, instructor pages: {url}/instructor)",
          flush=True)
    if demo is not None:
        print(f"shadergrade: demo student link (shown once): {link_url(url, demo)}", flush=True)
    assignments, skipped = load_course(settings.assignments_dir)  # loaded again by the app; said here, once
    for problem in skipped:
        print(f"shadergrade: {problem}", flush=True)
    print(f"shadergrade: assignments from {settings.assignments_dir}: {', '.join(assignments) or 'none'}",
          flush=True)
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port, log_level="info")
    return 0


def _worker(args: argparse.Namespace) -> int:
    from server.config import ConfigError
    from server.queue import run_worker  # Celery is only loaded by the commands that use it

    if args.concurrency is not None and args.concurrency < 1:
        raise ConfigError(f"--concurrency {args.concurrency} must be at least 1")
    return run_worker(_settings(args), args.concurrency)


def _token(args: argparse.Namespace) -> int:
    from sqlalchemy import select

    from server.auth import create_token, revoke, scope_of
    from server.config import ConfigError
    from server.db import open_database
    from server.models import Token

    with open_database(_settings(args)) as db, db.sessions() as session:
        if args.action == "create":
            try:
                token, secret = create_token(session, args.name, args.role, args.scope)
            except ValueError as exc:
                raise ConfigError(f"--scope: {exc}") from None
            print(f"token {token.id} ({token.role}, {token.name}): {secret}")
            print(f"shadergrade: scope {scope_of(token)}", file=sys.stderr)
        elif args.action == "list":
            for t in session.scalars(select(Token).order_by(Token.id)):
                state = f"revoked {t.revoked_at:%Y-%m-%d}" if t.revoked_at else "active"
                print(f"{t.id:>4}  {t.role:<10}  {state:<18}  {str(scope_of(t)):<24}  {t.name}")
        elif not revoke(session, args.id):
            print(f"shadergrade: no active token {args.id}", file=sys.stderr)
            return grader_cli.EXIT_USAGE
    return 0


def _roster(args: argparse.Namespace) -> int:
    from server.db import open_database
    from server.students import RosterError, import_roster, link_url, parse_roster

    settings = _settings(args)
    try:
        entries = parse_roster(args.file.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError) as exc:
        raise RosterError(f"{args.file}: {exc}") from None
    except RosterError as exc:
        raise RosterError(f"{args.file}: {exc}") from None
    with open_database(settings) as db, db.sessions() as session:
        done = import_roster(session, entries, regenerate=args.regenerate)
    if args.print_links:
        out = csv.writer(sys.stdout, lineterminator="\n")
        out.writerow(["id", "name", "email", "link"])
        out.writerows([safe_cell(s.id), safe_cell(s.name), safe_cell(s.email), link_url(settings.origin, s.key)]
                      for s in done if s.key)
    else:
        for s in done:
            link = link_url(settings.origin, s.key) if s.key else "(link kept)"
            print(f"{'added' if s.added else 'updated':<8} {s.id:<20} {link}")
    added = sum(s.added for s in done)
    print(f"shadergrade: {added} added, {len(done) - added} updated; links are shown only now", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    return grader_cli.main(argv, extend=_extend)  # a ConfigError is a GraderError: exit 2 with its message


if __name__ == "__main__":
    sys.exit(main())
