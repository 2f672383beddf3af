"""Rate limits: in-memory token buckets on new submissions per token and per student, and on new practice
sessions per client address (429 with Retry-After).

The buckets live in one process: behind several service processes each one limits on its own.
"""

from __future__ import annotations

import hashlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from fastapi import HTTPException, Request
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

from server.config import Settings

SUBMISSIONS_PATH = "/api/v1/submissions"
PRACTICE_PER_MINUTE = 30  # new practice sessions per client address: a class behind one NAT still gets in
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
        self.token = RateLimiter(settings.rate_per_token)
        self.student = RateLimiter(settings.rate_per_student)
        self.practice = RateLimiter(PRACTICE_PER_MINUTE if settings.rate_per_student else 0)


class SubmissionRateLimit:
    """ASGI middleware: ``POST /api/v1/submissions`` answers 429 once the caller's token is over its limit.

    The key is the Authorization header's digest (the client address without one), so an unknown token
    is limited too and no secret is kept in memory.
    """

    def __init__(self, app: ASGIApp, limits: RateLimits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] == "POST" and scope["path"].rstrip("/") == SUBMISSIONS_PATH:
            wait = self.limits.token.take(_caller_key(scope))
            if wait:
                response = JSONResponse({"detail": "too many submissions with this token: slow down"},
                                        status_code=429, headers={"Retry-After": retry_after(wait)})
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)


def _caller_key(scope: Scope) -> str:
    for name, value in scope["headers"]:
        if name == b"authorization":
            return "token:" + hashlib.sha256(value).hexdigest()
    client = scope.get("client")
    return f"address:{client[0] if client else '?'}"


def check_student_rate(request: Request, student: str) -> None:
    """Spend one of ``student``'s submissions this minute; HTTPException 429 with Retry-After when none is left."""
    limits: RateLimits = request.app.state.rate_limits
    wait = limits.student.take(student)
    if wait:
        raise HTTPException(429, f"too many submissions for student {student!r}: try again in "
                                 f"{retry_after(wait)} s", headers={"Retry-After": retry_after(wait)})


def check_practice_rate(request: Request) -> None:
    """Spend one of this client address's new practice sessions this minute; HTTPException 429 when none
    is left (each session is a new student row, so an open service must not hand them out unbounded)."""
    limits: RateLimits = request.app.state.rate_limits
    wait = limits.practice.take(f"address:{request.client.host if request.client else '?'}")
    if wait:
        raise HTTPException(429, f"too many practice sessions from this address: try again in {retry_after(wait)} s",
                            headers={"Retry-After": retry_after(wait)})
