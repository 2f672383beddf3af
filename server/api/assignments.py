"""Assignments: list and detail (tasks, points, the interface with its published defaults), adding or
updating one (instructor: a zip, validated first) and the rules an instructor sets (due date, late policy,
attempt limit)."""

from __future__ import annotations

import datetime as dt
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Literal, cast

from fastapi import APIRouter, HTTPException, Request, Response
from starlette.concurrency import run_in_threadpool

from grader import Assignment, describe_values, package_dir, starter_project
from server import policy
from server.api.deps import DB, Caller, Instructor, ServiceState
from server.models import AssignmentSettings
from server.schemas import (
    AssignmentId,
    AssignmentPublic,
    AssignmentSettingsPublic,
    AssignmentSettingsUpdate,
    LatePolicy,
    TaskPublic,
    UniformPublic,
)

router = APIRouter(prefix="/api/v1/assignments", tags=["assignments"])


def public(a: Assignment) -> AssignmentPublic:
    """The assignment as the API shows it."""
    defaults = describe_values(dict(a.defaults))
    return AssignmentPublic(
        id=a.id, title=a.title, version=a.version, max_score=a.max_score,
        tasks=[TaskPublic(id=t.id, title=t.title, points=t.points, bonus=t.bonus) for t in a.tasks],
        interface=[UniformPublic(name=q.id, type=f"{q.type}[{q.length}]" if q.length else q.type,
                                 aliases=list(q.aliases), description=q.description,
                                 default=defaults.get(q.id)) for q in a.quantities],
        starter_vertex=a.starter_vertex_source, starter_fragment=a.starter_fragment_source,
        starter_files={kind: f"/api/v1/assignments/{a.id}/starter/{kind}" for kind in ("vertex", "fragment", "shadered")
                       if kind != "fragment" or a.starter_fragment_source is not None},
        textures={t.id: {**t.to_json(), "url": f"/api/v1/assignments/{a.id}/textures/{t.id}"} for t in a.textures},
        handout=a.handout_source)


@router.get("")
def list_assignments(service: ServiceState) -> list[AssignmentPublic]:
    """Every assignment this service grades."""
    return [public(a) for a in service.assignments.values()]


@router.get("/{assignment_id}")
def get_assignment(assignment_id: AssignmentId, service: ServiceState) -> AssignmentPublic:
    """One assignment."""
    if assignment_id not in service.assignments:
        raise HTTPException(404, f"no assignment {assignment_id!r}")
    return public(service.assignments[assignment_id])


_PROJECT = package_dir().parent  # `-m grader.cli` from here runs the same library as this process
ADD_TIMEOUT = 600  # seconds for validating an upload: every reference is graded, as `assignment validate` does
_UPLOAD = {"requestBody": {"required": True, "content": {"multipart/form-data": {"schema": {
    "type": "object", "required": ["file"],
    "properties": {"file": {"type": "string", "format": "binary", "description": "a zip holding one assignment "
                            "folder (with assignment.toml)"}}}}}}}


@router.post("", status_code=201, openapi_extra=_UPLOAD, responses={
    422: {"description": "the assignment is not valid: the validator's problems, as `file: key: problem`"}})
async def add_assignment(request: Request, service: ServiceState, token: Instructor) -> AssignmentPublic:
    """Add an assignment, or update the one with its id (a new version; results keep theirs): validated as
    `shadergrade assignment add` does it, then graded by this service at once."""
    async with request.form(max_files=1, max_fields=0, max_part_size=service.settings.max_upload_bytes) as form:
        upload = form.get("file")
        if upload is None or isinstance(upload, str):
            raise HTTPException(422, "send the assignment as a zip in the multipart field `file`")
        data = await upload.read()
    added = await run_in_threadpool(_add, service.settings.assignments_dir, data)
    request.app.state.reload_assignments()
    if added not in service.assignments:
        raise HTTPException(500, f"assignment {added!r} was added but does not load; see the service's log")
    return public(service.assignments[added])


def _add(directory: Path, data: bytes) -> str:
    """Run `shadergrade assignment add` on the zip in its own process (validation renders: the GL driver
    stays out of the web service); the added id, or the HTTP error with the validator's problems."""
    with tempfile.TemporaryDirectory(prefix="shadergrade-upload-") as scratch:
        zipped = Path(scratch) / "assignment.zip"
        zipped.write_bytes(data)
        try:
            done = subprocess.run([sys.executable, "-m", "grader.cli", "assignment", "add", str(zipped), "--to",
                                   str(directory)], capture_output=True, text=True, timeout=ADD_TIMEOUT,
                                  cwd=_PROJECT)
        except subprocess.TimeoutExpired:
            raise HTTPException(504, f"validating the assignment took over {ADD_TIMEOUT} s") from None
    if done.returncode == 3:
        problems = [line.removeprefix("problem: ") for line in done.stdout.splitlines() if line.startswith("problem: ")]
        raise HTTPException(422, problems)
    if done.returncode != 0:
        raise HTTPException(500, f"adding the assignment failed: {done.stderr.strip()[-2000:]}")
    return done.stdout.split(":", 1)[0].strip()


StarterKind = Literal["vertex", "fragment", "shadered"]


@router.get("/{assignment_id}/starter/{kind}", response_class=Response, responses={200: {"content": {
    "text/plain": {}, "application/zip": {}}}})
def get_starter(assignment_id: AssignmentId, kind: StarterKind, service: ServiceState) -> Response:
    """A starter file: the vertex or fragment template, or a SHADERed project preset with both shaders and
    the published default values."""
    assignment = known(service, assignment_id)
    if kind == "shadered":
        project = starter_project(assignment)
        return Response(project.content, media_type="application/zip",
                        headers={"Content-Disposition": f'attachment; filename="{project.filename}"'})
    name, text = (assignment.starter_vertex_name, assignment.starter_vertex_source) if kind == "vertex" else \
        (assignment.starter_fragment_name, assignment.starter_fragment_source)
    if name is None or text is None:
        raise HTTPException(404, f"assignment {assignment_id!r} publishes no {kind} template")
    return Response(text, media_type="text/plain; charset=utf-8",
                    headers={"Content-Disposition": f'attachment; filename="{name}"'})


@router.get("/{assignment_id}/textures/{texture_id}", response_class=Response,
            responses={200: {"content": {"image/png": {}}}})
def get_texture(assignment_id: AssignmentId, texture_id: str, service: ServiceState) -> Response:
    """One of the assignment's texture images, as the grader samples it."""
    assignment = known(service, assignment_id)
    texture = next((t for t in assignment.textures if t.id == texture_id), None)
    if texture is None:
        raise HTTPException(404, f"assignment {assignment_id!r} has no texture {texture_id!r}")
    return Response(texture.path.read_bytes(), media_type="image/png",
                    headers={"Content-Disposition": f'inline; filename="{texture.path.name}"'})


def known(service: ServiceState, assignment_id: str) -> Assignment:
    """The assignment with this id; 404 when the service does not grade it."""
    if assignment_id not in service.assignments:
        raise HTTPException(404, f"no assignment {assignment_id!r}")
    return service.assignments[assignment_id]


def _settings_public(row: AssignmentSettings) -> AssignmentSettingsPublic:
    due = row.due_at.replace(tzinfo=dt.UTC) if row.due_at is not None else None
    return AssignmentSettingsPublic(assignment=row.assignment, due_at=due,
                                    late_policy=cast(LatePolicy, row.late_policy), penalty_per_day=row.penalty_per_day,
                                    attempt_limit=row.attempt_limit)


@router.get("/{assignment_id}/settings")
def get_settings(assignment_id: AssignmentId, service: ServiceState, db: DB, token: Caller) -> AssignmentSettingsPublic:
    """The assignment's due date (UTC), late policy and attempt limit."""
    known(service, assignment_id)
    return _settings_public(policy.rules(db, assignment_id))


@router.put("/{assignment_id}/settings")
def put_settings(assignment_id: AssignmentId, body: AssignmentSettingsUpdate, service: ServiceState, db: DB,
                 token: Instructor) -> AssignmentSettingsPublic:
    """Set the assignment's rules (instructor); they apply to new submissions, the penalty to every shown result."""
    known(service, assignment_id)
    if body.late_policy == "penalty" and (body.due_at is None or body.penalty_per_day <= 0):
        raise HTTPException(422, "the `penalty` policy needs a `due_at` and a positive `penalty_per_day`")
    due = body.due_at
    if due is not None and due.tzinfo is not None:
        due = due.astimezone(dt.UTC).replace(tzinfo=None)  # stored naive, always UTC
    row = db.get(AssignmentSettings, assignment_id) or AssignmentSettings(assignment=assignment_id)
    row.due_at, row.late_policy, row.attempt_limit = due, body.late_policy, body.attempt_limit
    row.penalty_per_day = body.penalty_per_day
    db.add(row)
    db.commit()
    return _settings_public(row)
