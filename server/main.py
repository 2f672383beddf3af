"""The FastAPI application: build it, start the grading queue (local pool or Celery sender), include the routers."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from grader import GradingPool
from server.api import assignments, grades, health, metrics, openapi, privacy, regrade, students, submissions, webhooks
from server.api.deps import State, problem_answer
from server.config import Settings, load_settings, with_secret_key
from server.course import load_course, reloader
from server.db import open_database
from server.errors import SubmissionProblem
from server.grading import Dispatcher, Results
from server.lti import api as lti_api
from server.lti import routes as lti_routes
from server.lti.service import LtiService
from server.metrics import Metrics
from server.queue import Sender
from server.ratelimit import RateLimits
from server.security import SecurityMiddleware
from server.students import RetentionSweep
from server.uploads import UploadLimit
from server.web import router as web_router
from server.web.pages import STATIC
from server.webhooks import Deliverer


def create_app(settings: Settings | None = None, grading: bool = True) -> FastAPI:
    """The app; ``grading=False`` accepts and stores submissions without grading them (tests, maintenance)."""
    # Without a key (outside development mode) student sessions are off; `shadergrade serve` requires one.
    settings = with_secret_key(settings or load_settings(), required=False)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        database = open_database(settings)
        sessions = database.sessions
        retention = RetentionSweep(sessions, settings.retention_days, settings.artifacts)
        retention.start()  # applied once before the first request, then daily
        assignments, _ = load_course(settings.assignments_dir)  # the skipped folders are logged by name
        queue: Dispatcher | Sender | None = None
        pool = deliverer = None
        lti = app.state.lti = LtiService.create(sessions, settings, assignments, posting=grading)
        if grading:
            deliverer = Deliverer(sessions, settings)
            if settings.queue == "celery":  # workers grade (`shadergrade worker`) and run the result hooks
                queue = Sender(sessions, settings)
            elif assignments:  # with none there is nothing to grade (and the API refuses every submission)
                pool = GradingPool([a.root for a in assignments.values()], workers=settings.workers,
                                   program_timeout=settings.program_timeout)
                results = Results(sessions, assignments, settings.artifacts)
                results.hooks += [deliverer.schedule, app.state.metrics.observe_grading]
                if lti.poster is not None:
                    results.hooks.append(lti.poster.schedule)
                queue = Dispatcher(results, pool, len(pool.worker_pids()))
            if queue is not None:
                queue.start()
            deliverer.start()
            if lti.poster is not None:
                lti.poster.start()  # grade posts owed by an earlier run go out now
        app.state.shadergrade = State(settings, sessions, assignments, queue)
        app.state.reload_assignments = reloader(  # after `POST /api/v1/assignments` (server/api/assignments.py)
            settings.assignments_dir, assignments, sessions,
            (lambda loaded: pool.reload([a.root for a in loaded.values()])) if pool is not None else None)
        try:
            yield
        finally:
            retention.stop()
            if queue is not None:
                queue.stop()
            if lti.poster is not None:
                lti.poster.stop()  # owed grade posts stay stored and are sent after the next start
            if deliverer is not None:
                deliverer.stop()  # pending deliveries stay stored and are sent after the next start
            if pool is not None:
                pool.terminate()  # unfinished gradings stay `running` and are requeued at the next start
            database.close()

    app = FastAPI(title="shadergrade", version="0.1.0", lifespan=lifespan,
                  description="Autograder for GLSL lighting exercises: submit shaders, get per-task results.")
    for router in (health.router, assignments.router, grades.router, regrade.router, submissions.router,
                   students.router, privacy.router, webhooks.router, metrics.router, web_router,
                   lti_routes.router, lti_api.router, lti_api.page):
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    openapi.install(app)
    app.add_exception_handler(SubmissionProblem, problem_answer)  # domain errors: server/api/deps.py
    app.state.metrics = Metrics()
    app.state.rate_limits = RateLimits(settings)
    app.add_middleware(UploadLimit, limit=settings.max_upload_bytes)
    app.add_middleware(SecurityMiddleware, settings=settings)  # outermost: every answer gets the headers
    return app
