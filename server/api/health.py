"""Liveness."""

from __future__ import annotations

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from server.api.deps import State
from server.grading import queue_depth

router = APIRouter(tags=["health"])


@router.get("/healthz")
async def healthz(request: Request) -> dict[str, object]:
    """The database answers and the grading queue runs."""
    # One query in one worker thread, and no per-request dependencies: under a burst of submissions every
    # extra hop between the event loop and the thread pool waits for the GIL behind the burst.
    service: State = request.app.state.shadergrade
    depth = await run_in_threadpool(queue_depth, service.sessions)  # also proves the database answers
    dispatcher = service.dispatcher
    return {"status": "ok", "grading": dispatcher is not None and dispatcher.loop.alive,
            "queue_depth": depth if dispatcher else None}
