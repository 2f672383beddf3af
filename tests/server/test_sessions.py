"""Signed browser-session cookies: a round trip, expiry, tampering, and the two kinds kept apart."""

from __future__ import annotations

from server import sessions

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
