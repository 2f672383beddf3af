"""The roster (import, list), personal links that open a student session, open practice, and ``/me``."""

from __future__ import annotations

import datetime as dt
import secrets

from fastapi import APIRouter, HTTPException, Request, Response
from fastapi.responses import RedirectResponse
from pydantic import BaseModel, ValidationError
from sqlalchemy import select

from server import sessions
from server.api.deps import DB, Caller, Instructor, ServiceState
from server.config import Settings
from server.models import Student
from server.ratelimit import check_practice_rate
from server.schemas import RosterImport
from server.students import (
    RosterEntry,
    RosterError,
    ensure_student,
    import_roster,
    link_url,
    parse_roster,
    student_for_key,
)

router = APIRouter(tags=["students"])

class RosterImported(BaseModel):
    """A student after an import; ``link`` only for a new link (shown once: only its digest is stored)."""

    id: str
    name: str
    email: str
    added: bool
    link: str | None


class RosterStudentPublic(BaseModel):
    """A roster entry (never its link)."""

    id: str
    name: str
    email: str
    has_link: bool
    created_at: dt.datetime


class Me(BaseModel):
    """Who the caller is; a browser session also gets the CSRF token its API writes send in X-CSRF-Token."""

    role: str
    student: str | None = None
    name: str | None = None
    csrf_token: str | None = None


class PracticeSession(BaseModel):
    """A practice session; ``link`` reopens it from another browser (shown once)."""

    student: str
    link: str | None


_BODY = {"requestBody": {"required": True, "content": {
    "text/csv": {"schema": {"type": "string", "description": "columns: student id, name, email"}},
    "multipart/form-data": {"schema": {"type": "object", "required": ["file"], "properties": {
        "file": {"type": "string", "format": "binary"}}}},
    "application/json": {"schema": {"$ref": "#/components/schemas/RosterImport"}}}}}




def _secret(settings: Settings) -> str:
    if settings.secret_key is None:
        raise HTTPException(503, "student sessions are off: the service runs without SHADERGRADE_SECRET_KEY")
    return settings.secret_key


def _open_session(response: Response, settings: Settings, db: DB, student: Student) -> None:
    """Store a new session and set its signed cookie (Secure when the public URL is https)."""
    value = sessions.open_student(db, _secret(settings), student.id, student.link_digest)
    response.set_cookie(sessions.COOKIE, value, max_age=sessions.MAX_AGE, httponly=True, samesite="lax",
                        secure=settings.https, path="/")


async def _entries(request: Request, limit: int) -> tuple[list[RosterEntry], bool]:
    kind = request.headers.get("content-type", "")
    body = await request.body()
    if len(body) > limit:
        raise HTTPException(413, f"the roster is over {limit // 2**20} MiB")
    regenerate = request.query_params.get("regenerate", "").lower() in ("1", "true", "yes")
    if kind.startswith("application/json"):
        try:
            sent = RosterImport.model_validate_json(body)
        except ValidationError as exc:
            # Without the input: undecodable bytes are not JSON, and the student's own text need not echo back.
            raise HTTPException(422, exc.errors(include_url=False, include_context=False,
                                                include_input=False)) from None
        return [RosterEntry(s.id, s.name, s.email) for s in sent.students], regenerate or sent.regenerate
    if kind.startswith("multipart/form-data"):
        async with request.form(max_files=1, max_fields=5, max_part_size=limit) as form:
            upload = form.get("file")
            if upload is None or isinstance(upload, str):
                raise HTTPException(422, "send the roster CSV as the multipart field `file`")
            body = await upload.read()
    elif not kind.startswith(("text/csv", "text/plain", "application/csv")):
        raise HTTPException(415, "send the roster as text/csv, as multipart (field `file`) or as JSON")
    try:
        return parse_roster(body.decode("utf-8-sig")), regenerate
    except UnicodeDecodeError:
        raise HTTPException(422, "the roster is not UTF-8 text") from None
    except RosterError as exc:
        raise HTTPException(422, str(exc)) from None


@router.post("/api/v1/roster", openapi_extra=_BODY)
async def import_students(request: Request, service: ServiceState, db: DB, _: Instructor) -> list[RosterImported]:
    """Import a roster: new students get a personal link (in this answer only); existing ones keep theirs
    unless ``regenerate``."""
    entries, regenerate = await _entries(request, service.settings.max_upload_bytes)
    done = import_roster(db, entries, regenerate)
    return [RosterImported(id=s.id, name=s.name, email=s.email, added=s.added,
                           link=link_url(service.settings.origin, s.key) if s.key else None) for s in done]


@router.get("/api/v1/roster")
def list_students(db: DB, _: Instructor) -> list[RosterStudentPublic]:
    """The roster, by id (never the links)."""
    return [RosterStudentPublic(id=s.id, name=s.name, email=s.email, has_link=s.link_digest is not None,
                                created_at=s.created_at) for s in db.scalars(select(Student).order_by(Student.id))]


@router.get("/s/{key}", include_in_schema=False)
def open_link(key: str, service: ServiceState, db: DB) -> Response:
    """A personal link: open the student's session and go to the start page; 404 for an unknown key."""
    student = student_for_key(db, key) if len(key) <= 100 else None
    if student is None:
        raise HTTPException(404, "this link is not valid (it may have been replaced): ask your instructor")
    response = RedirectResponse("/", status_code=303)
    _open_session(response, service.settings, db, student)
    response.headers["Cache-Control"] = "no-store"
    response.headers["Referrer-Policy"] = "no-referrer"  # the key is in this page's URL
    return response


@router.get("/api/v1/me")
def me(service: ServiceState, db: DB, who: Caller) -> Me:
    """Who the caller is: a student session's id and name (and its CSRF token), or a token's role."""
    key = service.settings.secret_key
    csrf = None
    if who.cookie is not None and key is not None:
        csrf = sessions.csrf_token(key, who.cookie, "student" if who.role == "student" else "instructor")
    if who.role != "student" or who.student is None:
        return Me(role=who.role, csrf_token=csrf)
    student = db.get(Student, who.student)
    return Me(role="student", student=who.student, name=student.name if student is not None else None,
              csrf_token=csrf)


@router.post("/api/v1/practice", status_code=201)
def practice(request: Request, response: Response, service: ServiceState, db: DB) -> PracticeSession:
    """Open a practice session for a visitor without a roster entry (only with SHADERGRADE_OPEN_PRACTICE=1)."""
    if not service.settings.open_practice:
        raise HTTPException(403, "open practice is off: use the personal link your instructor sent you "
                                 "(the service enables it with SHADERGRADE_OPEN_PRACTICE=1)")
    check_practice_rate(request)
    student, key = ensure_student(db, f"practice-{secrets.token_hex(6)}", name="practice")
    _open_session(response, service.settings, db, student)
    return PracticeSession(student=student.id, link=link_url(service.settings.origin, key) if key else None)
