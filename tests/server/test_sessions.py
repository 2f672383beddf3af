"""Browser sessions: signed cookies (a round trip, expiry, tampering, the two kinds kept apart), the
stored sessions they name (ended on the server), and the migration that adds them, on both databases."""

from __future__ import annotations

import pytest
import sqlalchemy as sa
from alembic import command
from alembic.config import Config
from sqlalchemy import Engine

from server import sessions
from server.db import MIGRATIONS, make_engine, migrate, session_factory
from server.models import Student

KEY = "k" * 40


def test_a_student_cookie_round_trips_and_expires() -> None:
    value = sessions.sign(KEY, "alice", "ab" * 32, "sid", now=1000)
    assert sessions.verify(KEY, value, now=1000) == sessions.SessionClaims("alice", "ab" * 8, 1000, "sid")
    assert sessions.verify(KEY, value, now=1000 + sessions.MAX_AGE + 1) is None
    assert sessions.verify(KEY, value, now=1000 - 61) is None  # issued in the future beyond the skew
    assert sessions.verify("other" * 8, value, now=1000) is None
    assert sessions.verify(KEY, value[:-2] + ("AA" if not value.endswith("AA") else "BB"), now=1000) is None
    assert sessions.verify(KEY, "not-a-cookie", now=1000) is None


def test_an_instructor_cookie_round_trips_expires_and_is_not_a_student_cookie() -> None:
    value = sessions.sign_instructor(KEY, 7, "cd" * 32, "sid", now=5)
    assert sessions.verify_instructor(KEY, value, now=10) == sessions.InstructorClaims(7, "cd" * 8, 5, "sid")
    assert sessions.verify_instructor(KEY, value, now=5 + sessions.INSTRUCTOR_MAX_AGE + 1) is None
    assert sessions.verify(KEY, value, now=10) is None
    assert sessions.verify_instructor(KEY, sessions.sign(KEY, "alice", None, "sid", now=5), now=10) is None


def _at_revision(url: str, revision: str) -> Engine:
    engine = make_engine(url)
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    with engine.begin() as connection:
        config.attributes["connection"] = connection
        command.upgrade(config, revision)
    return engine


@pytest.mark.timeout(120)
def test_migration_0003_keeps_every_file_and_narrows_existing_lms_tokens(database_url: str) -> None:
    engine = _at_revision(database_url, "0002")
    with engine.begin() as c:
        c.execute(sa.text("INSERT INTO tokens (name, role, digest, created_at) VALUES "
                          "('moodle', 'lms', 'a', CURRENT_TIMESTAMP), ('me', 'instructor', 'b', CURRENT_TIMESTAMP)"))
        c.execute(sa.text("INSERT INTO submissions (id, assignment, assignment_version, student, content_hash, status, "
                          "attempts, created_at, token_id, idempotency_key) VALUES ('s1', 'a', 'v', 'alice', 'h', "
                          "'graded', 1, CURRENT_TIMESTAMP, 1, 'k')"))
        c.execute(sa.text("INSERT INTO submission_files (submission_id, name, content) VALUES ('s1', 'x.frag', :c)"),
                  {"c": b"void main() {}"})
    migrate(engine)  # a rebuilt submissions table would cascade its drop to the files (SQLite)
    with engine.connect() as c:
        assert c.execute(sa.text("SELECT name FROM submission_files")).scalars().all() == ["x.frag"]
        assert c.execute(sa.text("SELECT role, scope FROM tokens ORDER BY id")).all() == [
            ("lms", "own"), ("instructor", "all")]
        assert c.execute(sa.text("SELECT count(*) FROM browser_sessions")).scalar() == 0
    engine.dispose()


@pytest.mark.timeout(120)
def test_a_stored_session_ends_and_a_forged_session_id_opens_nothing(database_url: str) -> None:
    engine = make_engine(database_url)
    migrate(engine)
    with session_factory(engine)() as db:
        db.add(Student(id="alice", link_digest="ab" * 32))
        db.commit()
        value = sessions.open_student(db, KEY, "alice", "ab" * 32)
        assert sessions.student_of(db, KEY, value) == "alice"
        # A genuinely signed cookie naming no stored session (the key leaked, say) is refused.
        assert sessions.student_of(db, KEY, sessions.sign(KEY, "alice", "ab" * 32, "made-up")) is None
        sessions.end(db, KEY, value)
        assert sessions.student_of(db, KEY, value) is None
        other = sessions.open_student(db, KEY, "alice", "ab" * 32)
        sessions.forget_student(db, "alice")
        db.commit()
        assert sessions.student_of(db, KEY, other) is None
    engine.dispose()
