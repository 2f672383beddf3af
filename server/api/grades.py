"""Grades export per assignment (instructor): CSV or JSON, each student's best or latest submission."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Response

from server.api.assignments import known
from server.api.deps import DB, Instructor, ServiceState
from server.exports import Pick, grade_rows, to_csv
from server.schemas import AssignmentId

router = APIRouter(prefix="/api/v1/assignments", tags=["grades"])


@router.get("/{assignment_id}/grades", response_model=None,
            responses={200: {"content": {"text/csv": {}, "application/json": {}}}})
def export_grades(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Instructor,
                  format: Literal["csv", "json"] = "json", pick: Pick = "best") -> Response | list[dict[str, Any]]:
    """Per student: points per task, bonus, status, the late penalty applied and the score after it."""
    assignment = known(service, assignment_id)
    rows = grade_rows(db, assignment, pick)
    if format == "json":
        return [r.to_json() for r in rows]
    return Response(to_csv(rows, assignment), media_type="text/csv; charset=utf-8",
                    headers={"Content-Disposition": f'attachment; filename="{assignment_id}-grades-{pick}.csv"'})
