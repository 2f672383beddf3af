"""``shadergrade lti``: register a platform, list the registrations, rotate the tool's key, list grade posts."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import TYPE_CHECKING

from grader import cli as grader_cli

if TYPE_CHECKING:  # the parser is built on the core install; its actions load the service (the server extra)
    from sqlalchemy.orm import Session

    from server.config import Settings

LTI_EXAMPLES = """\
examples:
  shadergrade lti register --name moodle --issuer https://moodle.example.edu --client-id AbC123 \\
      --auth-url https://moodle.example.edu/mod/lti/auth.php \\
      --token-url https://moodle.example.edu/mod/lti/token.php \\
      --jwks-url https://moodle.example.edu/mod/lti/certs.php --deployment 1
  shadergrade lti list
  shadergrade lti rotate-key            a new signing key; the old one stays published for a week
  shadergrade lti posts                 grade posts to the LMS that are retrying or failed

Registering the same issuer and client id again updates its URLs and adds deployment ids.
The values the LMS asks for are in README.md ("Inside the LMS: LTI 1.3").
"""


def add(sub: grader_cli.SubParsers, settings: Callable[[argparse.Namespace], Settings]) -> grader_cli.Handler:
    """Add the ``lti`` command; its handler."""
    lti = sub.add_parser("lti", help="LTI 1.3: platform registrations, the tool's key, grade posts",
                         epilog=LTI_EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = lti.add_subparsers(dest="action", required=True, metavar="ACTION")
    reg = actions.add_parser("register", help="register an LMS (or add deployment ids to one)")
    reg.add_argument("--name", default="", help="what to call it (default: its issuer)")
    for flag in ("--issuer", "--client-id", "--auth-url", "--token-url", "--jwks-url"):
        reg.add_argument(flag, required=True)
    reg.add_argument("--deployment", action="append", required=True, metavar="ID",
                     help="a deployment id (repeat for several)")
    actions.add_parser("list", help="list the registered platforms")
    actions.add_parser("rotate-key", help="make a new signing key for the tool")
    actions.add_parser("posts", help="list grade posts that are retrying or failed")

    def handle(args: argparse.Namespace) -> int:
        from server.db import open_database

        with open_database(settings(args)) as database, database.sessions() as db:
            return _ACTIONS[args.action](db, args)

    return handle


def _register(db: Session, args: argparse.Namespace) -> int:
    from server.lti import registration

    platform = registration.register(db, registration.PlatformConfig(
        args.name, args.issuer, args.client_id, args.auth_url, args.token_url, args.jwks_url, tuple(args.deployment)))
    deployments = ", ".join(registration.deployment_ids(db, platform))
    print(f"platform {platform.id} ({platform.name}): deployments {deployments}")
    return 0


def _list(db: Session, args: argparse.Namespace) -> int:
    from sqlalchemy import select

    from server.lti import registration
    from server.lti.models import Platform

    for p in db.scalars(select(Platform).order_by(Platform.id)):
        print(f"{p.id:>4}  {p.name}  issuer {p.issuer}  client {p.client_id}  "
              f"deployments {', '.join(registration.deployment_ids(db, p))}")
    return 0


def _rotate(db: Session, args: argparse.Namespace) -> int:
    from server.lti import keys

    print(f"new signing key {keys.rotate(db).kid}")
    return 0


def _posts(db: Session, args: argparse.Namespace) -> int:
    from sqlalchemy import select

    from server.lti.models import LtiUser, ScorePost

    rows = db.execute(select(ScorePost, LtiUser).join(LtiUser, ScorePost.user_id == LtiUser.id)
                      .where(ScorePost.last_error.is_not(None)).order_by(ScorePost.id))
    for post, user in rows:
        when = f"next try {post.next_try:%Y-%m-%d %H:%M:%S} UTC" if post.next_try else "given up"
        print(f"{post.id:>5}  {user.student}  attempts {post.attempts}  {when}  {post.last_error}")
    return 0


_ACTIONS: dict[str, Callable[[Session, argparse.Namespace], int]] = {
    "register": _register, "list": _list, "rotate-key": _rotate, "posts": _posts}
