"""Waiting in tests for something to happen: one helper, which fails naming what did not happen.

A wait's timeout is a backstop against a hang, not a speed claim: it is generous, and running out of it
raises ``WaitTimeout`` ("the server answering /healthz did not happen within 60 s"), never a bare
assertion on the clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


class WaitTimeout(AssertionError):
    """What a test waited for did not happen in time (an AssertionError, so pytest reports it as a failure)."""


def wait_until(predicate: Callable[[], T], what: str, timeout: float = 60, interval: float = 0.05,
               abort: Callable[[], str | None] | None = None) -> T:
    """Call ``predicate`` every ``interval`` seconds until it returns a true value, and return that value.

    Args:
        predicate: what is waited for; an exception it raises ends the wait.
        what: what is waited for, as the error message names it ("the tool answering /healthz").
        timeout: the backstop in seconds of wall-clock time.
        interval: the pause between calls.
        abort: called before each pause; a message it returns (e.g. "the server exited: ...") ends the
            wait at once with that message, instead of waiting out the timeout for what cannot happen.

    Returns:
        The predicate's first true value.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if abort is not None and (reason := abort()) is not None:
            raise WaitTimeout(f"{what} did not happen: {reason}")
        if time.monotonic() >= deadline:
            raise WaitTimeout(f"{what} did not happen within {timeout:g} s")
        time.sleep(interval)
