"""Rate limits: in-memory token buckets on new submissions per caller (token or session) and per student,
on practice submissions and new practice sessions per client address (429 with Retry-After).

The buckets live in one process: behind several service processes each one limits on its own.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fastapi import HTTPException, Request

from server.config import Settings

if TYPE_CHECKING:
    from server.api.deps import Principal

PRACTICE_PREFIX = "practice-"  # the student ids of open practice sessions (server/api/students.py)
MAX_KEYS = 10_000  # beyond this many buckets, full ones are forgotten (a full bucket is a fresh one)


@dataclass
class _Bucket:
    tokens: float
    stamp: float


class RateLimiter:
    """One token bucket per key: ``per_minute`` requests a minute, in bursts of up to that many; 0 is off."""

    def __init__(self, per_minute: int, clock: Callable[[], float] = time.monotonic) -> None:
        self.capacity = float(per_minute)
        self.rate = per_minute / 60  # tokens per second
        self.clock = clock
        self.buckets: dict[str, _Bucket] = {}
        self.lock = threading.Lock()

    def take(self, key: str) -> float:
        """Spend one token of ``key``'s bucket: 0.0, or the seconds until a token is there (nothing spent)."""
        if self.capacity == 0:
            return 0.0
        with self.lock:
            stamp = self.clock()
            bucket = self.buckets.get(key)
            tokens = self.capacity if bucket is None else min(
                self.capacity, bucket.tokens + (stamp - bucket.stamp) * self.rate)
            if len(self.buckets) >= MAX_KEYS and bucket is None:
                self._forget_full(stamp)
            wait = 0.0 if tokens >= 1 else (1 - tokens) / self.rate
            self.buckets[key] = _Bucket(tokens - 1 if wait == 0.0 else tokens, stamp)
            return wait

    def _forget_full(self, stamp: float) -> None:
        full = [k for k, b in self.buckets.items() if b.tokens + (stamp - b.stamp) * self.rate >= self.capacity]
        for key in full:
            del self.buckets[key]


def retry_after(seconds: float) -> str:
    """The Retry-After value (whole seconds, at least 1)."""
    return str(max(1, math.ceil(seconds)))


class RateLimits:
    """The service's limiters, built from the settings."""

    def __init__(self, settings: Settings) -> None:
        self.caller = RateLimiter(settings.rate_per_token)  # per token, student session or instructor session
        self.student = RateLimiter(settings.rate_per_student)
        self.practice = RateLimiter(settings.practice_sessions_per_address)
        self.practice_submissions = RateLimiter(settings.practice_rate_per_address)


def address(request: Request) -> str:
    """The client address's bucket key (the proxy's, unless uvicorn is told to trust its forwarded header)."""
    return f"address:{request.client.host if request.client else '?'}"


def caller_key(who: Principal) -> str:
    """The bucket of an authenticated caller: its token (an instructor's browser session is its token's), or
    its student; never the spelling of its credentials, so ``bEaReR`` or extra spaces share the bucket."""
    if who.token is not None:
        return f"token:{who.token.id}"
    return f"student:{who.student}"


def check_caller_rate(request: Request, who: Principal) -> None:
    """Spend one of the caller's new submissions this minute (and, for a practice session, one of its client
    address's: anyone can open more of those); HTTPException 429 with Retry-After when none is left."""
    limits: RateLimits = request.app.state.rate_limits
    _refuse_over(limits.caller, caller_key(who), "too many submissions with this token or session: slow down")
    if who.student is not None and who.student.startswith(PRACTICE_PREFIX):
        _refuse_over(limits.practice_submissions, address(request),
                     "too many practice submissions from this address: slow down")


def check_student_rate(request: Request, student: str) -> None:
    """Spend one of ``student``'s submissions this minute; HTTPException 429 with Retry-After when none is left."""
    limits: RateLimits = request.app.state.rate_limits
    _refuse_over(limits.student, student, f"too many submissions for student {student!r}: slow down")


def check_practice_rate(request: Request) -> None:
    """Spend one of this client address's new practice sessions this minute; HTTPException 429 when none
    is left (each session is a new student row, so an open service must not hand them out unbounded)."""
    limits: RateLimits = request.app.state.rate_limits
    _refuse_over(limits.practice, address(request), "too many practice sessions from this address: slow down")


def _refuse_over(limiter: RateLimiter, key: str, text: str) -> None:
    wait = limiter.take(key)
    if wait:
        raise HTTPException(429, f"{text} (try again in {retry_after(wait)} s)",
                            headers={"Retry-After": retry_after(wait)})
