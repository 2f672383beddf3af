"""The live preview: the student's shader drawn in the browser (WebGL2) on the grader's own scenes.

Three routes: the page ``/a/<assignment>/preview`` (an editor per stage, a canvas, the check picker and the
plain submit form, which works without JavaScript), the scene description the browser draws
(``/api/v1/assignments/<id>/preview``: meshes, transforms, camera and every uniform value of every check
situation) and the reference image the grader renders for each situation, rendered on first request in a
GL context of the service's own and cached on disk by assignment version.  The verdict stays the grader's:
the page submits through the normal submit form.
"""

from __future__ import annotations

import base64
import io
import logging
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import HTMLResponse, JSONResponse, Response
from PIL import Image as PILImage
from sqlalchemy import select

from grader.assignment import Assignment, Check, Task
from grader.errors import RendererUnavailable, SubmissionError
from grader.grade import Grader
from grader.images import to_png_array
from grader.interface import is_lighting_uniform
from grader.render import scene_matrices
from grader.scene import Scene
from grader.submission import SourceFile, load_submission_bytes
from server import sessions
from server.api.deps import DB, ServiceState, instructor_session
from server.models import Submission
from server.web.pages import STATIC, form_token, message, render
from server.web.student import csrf_token, signed_in_student

router = APIRouter(include_in_schema=False)
log = logging.getLogger(__name__)

BUNDLE = STATIC / "preview" / "preview.js"  # built by `npm run build` from web/preview/ (README, "Web pages")


def _known(service: ServiceState, assignment_id: str) -> Assignment:
    if assignment_id not in service.assignments:
        raise HTTPException(404, f"no assignment {assignment_id!r}")
    return service.assignments[assignment_id]


def _floats(array: Any) -> str:
    """Little-endian float32 (or uint32) bytes as base64: exact, and a fifth of the size of JSON numbers."""
    return base64.b64encode(np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes()).decode()


def _mesh(scene: Scene) -> dict[str, Any]:
    """The scene's mesh as the grader draws it: one entry per vertex attribute (more can be added, e.g.
    texture coordinates), keyed by the assignment's vertex input id, and the triangles."""
    mesh = scene.build_mesh()
    return {"attributes": {"pos": {"components": 3, "data": _floats(mesh.vertices[:, 0:3])},
                           "normal": {"components": 3, "data": _floats(mesh.vertices[:, 3:6])}},
            "count": int(mesh.indices.size), "indices": _floats(mesh.indices.ravel())}


def check_uniforms(assignment: Assignment, check: Check) -> dict[str, list[float]]:
    """Every quantity's value in a check, as ``isolate.uniform_bytes`` writes it with nothing zeroed:
    matrices column-major, the camera quantity at the camera's position."""
    values = check.uniform_map()
    matrices = scene_matrices(check.scene)
    out: dict[str, list[float]] = {}
    for q in assignment.quantities:
        if q.role == "texture":  # not drawn in the preview (see undrawn_quantities): its sampler reads black
            continue
        if q.role == "matrix":
            out[q.id] = [float(v) for v in matrices[q.id].T.ravel()]
        elif q.role == "camera":
            out[q.id] = [float(v) for v in values.get(q.id, check.scene.camera.position)]
        else:
            out[q.id] = [float(v) for v in values[q.id]]
    return out


def undrawn_quantities(assignment: Assignment) -> list[str]:
    """The quantities the preview does not set: textures (the browser binds none yet)."""
    return [q.id for q in assignment.quantities if q.role == "texture"]


def _reference_url(assignment: Assignment, task: Task, index: int) -> str:
    return f"/api/v1/assignments/{assignment.id}/preview/{task.id}/{index}.png?v={assignment.version}"


def preview_data(assignment: Assignment) -> dict[str, Any]:
    """What the browser draws: the interface (names the shader may use), each scene's mesh and background,
    and every check situation of every task with its uniforms and the address of its reference image."""
    scenes = {s.name: {"description": s.description, "background": list(s.background), "mesh": _mesh(s)}
              for s in assignment.scenes}
    tasks = [{"id": task.id, "title": task.title, "checks": [
        {"index": i, "name": check.name, "scene": check.scene.name, "camera": check.scene.camera.to_json(),
         "uniforms": check_uniforms(assignment, check), "reference": _reference_url(assignment, task, i)}
        for i, check in enumerate(task.checks, 1)]} for task in assignment.tasks]
    return {
        "assignment": assignment.id, "version": assignment.version, "size": assignment.compare.size,
        "tolerance": assignment.compare.pixel_tolerance,
        "inputs": [{"id": v.id, "location": v.location, "names": [v.id, *v.aliases]}
                   for v in assignment.vertex_inputs],
        "quantities": [{"id": q.id, "type": q.type, "role": q.role, "names": [q.id, *q.aliases]}
                       for q in assignment.quantities],
        "scenes": scenes, "tasks": tasks,
    }


class ReferenceImages:
    """The grader's reference image of each check situation, rendered on one thread that owns the GL
    contexts (a context is current on the thread that made it) and kept on disk by assignment version."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._thread = ThreadPoolExecutor(1, thread_name_prefix="preview-gl")
        self._graders: dict[tuple[str, str], Grader] = {}
        self._lock = threading.Lock()

    def png(self, assignment: Assignment, task: Task, index: int) -> bytes:
        """The PNG of check ``index`` (1-based) of ``task``, drawn by the task's first reference program."""
        path = self.folder / assignment.id / assignment.version / f"{task.id}-{index:02d}.png"
        if path.is_file():
            return path.read_bytes()
        data = self._thread.submit(self._render, assignment, task, index).result()
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{threading.get_ident()}.part")
        partial.write_bytes(data)
        partial.replace(path)  # whole or absent: another request may read it at any moment
        return data

    def _render(self, assignment: Assignment, task: Task, index: int) -> bytes:
        key = (assignment.id, assignment.version)
        with self._lock:
            if key not in self._graders:
                for old in [k for k in self._graders if k[0] == assignment.id]:
                    self._graders.pop(old).close()  # the assignment was updated: its old grader goes
                self._graders[key] = Grader(assignment, hints=False)
            grader = self._graders[key]
        image = grader.reference_image(task.references[0], task.checks[index - 1])
        out = io.BytesIO()
        PILImage.fromarray(to_png_array(image)).save(out, format="PNG")
        return out.getvalue()


def _images(request: Request, service: ServiceState) -> ReferenceImages:
    app = request.app
    if getattr(app.state, "preview_images", None) is None:
        app.state.preview_images = ReferenceImages(service.settings.data_dir / "preview")
    images: ReferenceImages = app.state.preview_images
    return images


_DATA: dict[tuple[str, str], bytes] = {}


@router.get("/api/v1/assignments/{assignment_id}/preview")
def get_preview_data(assignment_id: str, service: ServiceState) -> Response:
    """The scenes and check situations the preview draws (see ``preview_data``)."""
    assignment = _known(service, assignment_id)
    key = (assignment.id, assignment.version)
    if key not in _DATA:
        _DATA[key] = bytes(JSONResponse(preview_data(assignment)).body)
    return Response(_DATA[key], media_type="application/json", headers={"Cache-Control": "no-cache"})


@router.get("/api/v1/assignments/{assignment_id}/preview/{task_id}/{index}.png")
def get_reference_image(assignment_id: str, task_id: str, index: int, request: Request,
                        service: ServiceState) -> Response:
    """The grader's reference render of one check situation (8-bit PNG, as the result page shows it)."""
    assignment = _known(service, assignment_id)
    task = next((t for t in assignment.tasks if t.id == task_id), None)
    if task is None or not 1 <= index <= len(task.checks):
        raise HTTPException(404, f"no check {index} in task {task_id!r}")
    try:
        data = _images(request, service).png(assignment, task, index)
    except RendererUnavailable as exc:  # a web process without OpenGL (the grading may run elsewhere)
        log.error("the live preview's reference images cannot be rendered here: %s", exc)
        raise HTTPException(503, "this service cannot render the reference images (no OpenGL here)") from None
    return Response(data, media_type="image/png", headers={"Cache-Control": "public, max-age=86400"})


def _submit_address(assignment: Assignment) -> str:
    """Where the assignment page's own form posts."""
    return f"/a/{assignment.id}/submit"


def _last_sources(db: DB, assignment: Assignment, student: str) -> tuple[str, str, list[str]] | None:
    """(vertex, fragment, every program's fragment file name) of the student's newest submission when it
    reads as programs (the first is shown), else None."""
    newest = db.scalars(select(Submission).where(Submission.student == student,
                                                 Submission.assignment == assignment.id)
                        .order_by(Submission.created_at.desc()).limit(1)).first()
    if newest is None:
        return None
    starter = SourceFile(assignment.starter_vertex_name, assignment.starter_vertex_source)
    try:
        read = load_submission_bytes([(f.name, f.content) for f in newest.files], starter,
                                     lambda name: is_lighting_uniform(assignment, name))
    except SubmissionError:
        return None
    if not read.programs:
        return None
    return read.programs[0].vertex.text, read.programs[0].fragment.text, [p.fragment.name for p in read.programs]


@router.get("/a/{assignment_id}/preview", response_class=HTMLResponse, response_model=None)
def preview_page(assignment_id: str, request: Request, service: ServiceState, db: DB) -> Response:
    """The live preview page (a plain submit form without JavaScript)."""
    if assignment_id not in service.assignments:
        return message("No such assignment", f"This service grades no assignment {assignment_id!r}.", 404, "/")
    assignment = service.assignments[assignment_id]
    secret = service.settings.secret_key
    who = signed_in_student(request, service, db)
    token = instructor_session(request, secret, db) if secret is not None and who is None else None
    if secret is None or (token is None and (who is None or who.student is None)):
        return message("Sign in with your link", "Open the personal link your instructor sent you to use the "
                       "live preview.", 401)
    bundle = BUNDLE.is_file()
    if not bundle:
        log.warning("the live preview's script %s is not built: run `npm ci && npm run build`", BUNDLE)
    starter = (assignment.starter_vertex_source, assignment.starter_fragment_source or "")
    context: dict[str, Any] = {"assignment": assignment, "bundle": bundle, "undrawn": undrawn_quantities(assignment),
                               "data": f"/api/v1/assignments/{assignment.id}/preview"}
    if token is not None:  # an instructor tries the assignment out: the starter files, nothing to submit
        csrf = form_token(secret, request.cookies.get(sessions.INSTRUCTOR_COOKIE, ""), "instructor")
        return render("preview.html", **context, vertex=starter[0], fragment=starter[1], from_last=False,
                      programs=[], token=token, csrf=csrf, submit=None, instructor=True, back="/instructor")
    assert who is not None and who.student is not None
    last = _last_sources(db, assignment, who.student)
    vertex, fragment, programs = last or (*starter, [])
    return render("preview.html", **context, vertex=vertex, fragment=fragment, from_last=last is not None,
                  programs=programs,
                  csrf=csrf_token(request, secret), submit=_submit_address(assignment),
                  instructor=False, back="/")
