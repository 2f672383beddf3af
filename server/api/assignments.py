"""Assignments: list and detail (tasks, points, the interface with its published defaults)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException

from grader.assignment import Assignment, describe_values
from server.api.deps import ServiceState
from server.schemas import AssignmentPublic, TaskPublic, UniformPublic

router = APIRouter(prefix="/api/v1/assignments", tags=["assignments"])


def public(a: Assignment) -> AssignmentPublic:
    """The assignment as the API shows it."""
    defaults = describe_values(dict(a.defaults))
    return AssignmentPublic(
        id=a.id, title=a.title, version=a.version, max_score=a.max_score,
        tasks=[TaskPublic(id=t.id, title=t.title, points=t.points, bonus=t.bonus) for t in a.tasks],
        interface=[UniformPublic(name=q.id, type=q.type, aliases=list(q.aliases), description=q.description,
                                 default=defaults.get(q.id)) for q in a.quantities],
        starter_vertex=a.starter_vertex_source)


@router.get("")
def list_assignments(service: ServiceState) -> list[AssignmentPublic]:
    """Every assignment this service grades."""
    return [public(a) for a in service.assignments.values()]


@router.get("/{assignment_id}")
def get_assignment(assignment_id: str, service: ServiceState) -> AssignmentPublic:
    """One assignment."""
    if assignment_id not in service.assignments:
        raise HTTPException(404, f"no assignment {assignment_id!r}")
    return public(service.assignments[assignment_id])
