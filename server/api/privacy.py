"""Data protection: an instructor exports or deletes everything stored about one student."""

from __future__ import annotations

import json
from typing import Any

from fastapi import APIRouter, HTTPException, Response

from server.api.deps import DB, Instructor, ServiceState
from server.schemas import StudentId
from server.students import delete_student, export_student

router = APIRouter(prefix="/api/v1/students", tags=["privacy"])


@router.get("/{student_id}/export")
def export(student_id: StudentId, db: DB, _: Instructor) -> Any:
    """Everything stored about the student: roster entry, submissions with their files, results, deliveries."""
    document = export_student(db, student_id)
    if document is None:
        raise HTTPException(404, f"nothing is stored about student {student_id!r}")
    filename = "".join(c if c.isalnum() or c in "-_." else "_" for c in student_id)
    return Response(content=json.dumps(document, ensure_ascii=False, indent=1), media_type="application/json",
                    headers={"Content-Disposition": f'attachment; filename="shadergrade-{filename}.json"'})


@router.delete("/{student_id}", status_code=204)
def erase(student_id: StudentId, service: ServiceState, db: DB, _: Instructor) -> Response:
    """Delete the student's roster entry, submissions, files, results, webhook deliveries and images."""
    if not delete_student(db, student_id, service.settings.artifacts):
        raise HTTPException(404, f"nothing is stored about student {student_id!r}")
    return Response(status_code=204)

