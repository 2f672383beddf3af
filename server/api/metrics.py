"""Prometheus metrics."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from server.api.deps import DB
from server.metrics import CONTENT_TYPE, Metrics, render

router = APIRouter(tags=["health"])


@router.get("/metrics", response_class=Response, responses={200: {"content": {CONTENT_TYPE: {}}}})
def metrics(request: Request, db: DB) -> Response:
    """Queue depth, grading durations, results by status and webhook attempts by outcome (Prometheus text)."""
    registry: Metrics = request.app.state.metrics
    return Response(render(registry, db), media_type=CONTENT_TYPE)
