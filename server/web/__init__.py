"""The web pages (server-rendered, Jinja2 with autoescaping): the student's pages and the instructor's."""

from __future__ import annotations

from fastapi import APIRouter

from server.web import instructor, preview, student

router = APIRouter(include_in_schema=False)
router.include_router(student.router)
router.include_router(instructor.router)
router.include_router(instructor.per_assignment)
router.include_router(preview.router)  # the live preview (issue 19)
