"""Service metrics in the Prometheus text format (version 0.0.4).

Grading durations are observed in this process (a histogram restarts with it, as Prometheus expects);
queue depth, results by status and webhook attempts by outcome are counted in the database, so every
service on the same database reports the same figures.
"""

from __future__ import annotations

import bisect
import threading
from collections.abc import Iterable, Sequence
from typing import Any

from sqlalchemy import case, func, or_, select
from sqlalchemy.orm import Session

from server.models import Result, Submission, WebhookDelivery
from server.webhooks import REFUSED

CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"
GRADING_BUCKETS = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 60.0, 120.0, 300.0)  # seconds
OUTCOMES = ("delivered", "failed", "refused")


class Histogram:
    """A thread-safe histogram with fixed upper bounds."""

    def __init__(self, bounds: Sequence[float]) -> None:
        self.bounds = tuple(sorted(bounds))
        self.counts = [0] * (len(self.bounds) + 1)  # the last one is +Inf
        self.total = 0.0
        self.lock = threading.Lock()

    def observe(self, value: float) -> None:
        """Count one observation."""
        with self.lock:
            self.counts[bisect.bisect_left(self.bounds, value)] += 1
            self.total += value

    def lines(self, name: str, help_text: str) -> list[str]:
        """The exposition lines: cumulative buckets, sum and count."""
        with self.lock:
            counts, total = list(self.counts), self.total
        out = [f"# HELP {name} {help_text}", f"# TYPE {name} histogram"]
        running = 0
        for bound, count in zip((*map(_number, self.bounds), "+Inf"), counts, strict=True):
            running += count
            out.append(f'{name}_bucket{{le="{bound}"}} {running}')
        return [*out, f"{name}_sum {_number(total)}", f"{name}_count {running}"]


class Metrics:
    """What one service process measures itself."""

    def __init__(self) -> None:
        self.grading = Histogram(GRADING_BUCKETS)

    def observe_grading(self, session: Session, sub: Submission, document: dict[str, Any],
                        seconds: float | None) -> None:
        """Dispatcher hook: a result is being stored, ``seconds`` after its grading started."""
        if seconds is not None:
            self.grading.observe(seconds)


def render(metrics: Metrics, session: Session) -> str:
    """The whole exposition: process metrics and the database's counts."""
    queued = session.scalar(select(func.count()).select_from(Submission).where(Submission.status == "queued"))
    results = dict(session.execute(select(Result.status, func.count()).group_by(Result.status)).all())
    outcome = case((WebhookDelivery.delivered, "delivered"),
                   (WebhookDelivery.error.startswith(REFUSED), "refused"),
                   (or_(WebhookDelivery.status_code.is_not(None), WebhookDelivery.error.is_not(None)), "failed"),
                   else_="pending")
    rows = session.execute(select(outcome, func.count()).group_by(outcome)).all()
    deliveries: dict[str, int] = {str(state): count for state, count in rows}
    lines = [*_family("shadergrade_queue_depth", "gauge", "submissions waiting for a worker", [({}, queued or 0)]),
             *metrics.grading.lines("shadergrade_grading_duration_seconds",
                                    "seconds from the start of grading to the stored result"),
             *_family("shadergrade_results_total", "counter", "stored results by status",
                      [({"status": status}, count) for status, count in sorted(results.items())]),
             *_family("shadergrade_webhook_deliveries_total", "counter", "webhook attempts by outcome",
                      [({"outcome": o}, deliveries.get(o, 0)) for o in OUTCOMES]),
             *_family("shadergrade_webhook_deliveries_pending", "gauge", "webhook attempts waiting to be made",
                      [({}, deliveries.get("pending", 0))])]
    return "\n".join(lines) + "\n"


def _family(name: str, kind: str, help_text: str, samples: Iterable[tuple[dict[str, str], float]]) -> list[str]:
    out = [f"# HELP {name} {help_text}", f"# TYPE {name} {kind}"]
    for labels, value in samples:
        text = ",".join(f'{key}="{_escape(val)}"' for key, val in labels.items())
        out.append(f"{name}{{{text}}} {_number(value)}" if text else f"{name} {_number(value)}")
    return out


def _escape(value: str) -> str:
    return value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def _number(value: float) -> str:
    return repr(float(value)) if not float(value).is_integer() else str(int(value))
