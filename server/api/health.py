"""Liveness."""

from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy import text

from server.api.deps import DB, ServiceState

router = APIRouter(tags=["health"])


@router.get("/healthz")
def healthz(service: ServiceState, db: DB) -> dict[str, object]:
    """The database answers and the grading queue runs."""
    db.execute(text("SELECT 1"))
    dispatcher = service.dispatcher
    return {"status": "ok", "grading": dispatcher is not None and dispatcher.thread.is_alive(),
            "queue_depth": dispatcher.queue_depth() if dispatcher else None}
