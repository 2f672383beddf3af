"""The FastAPI application: build it, start the pool and the grading queue, include the routers."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from grader.assignment import builtin_assignments_dir, load_assignment
from grader.pool import GradingPool
from server.api import assignments, health, submissions
from server.api.deps import State
from server.config import Settings, load_settings
from server.db import make_engine, migrate, session_factory
from server.grading import Dispatcher


def create_app(settings: Settings | None = None, grading: bool = True) -> FastAPI:
    """The app; ``grading=False`` accepts and stores submissions without grading them (tests, maintenance)."""
    settings = settings or load_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        engine = make_engine(settings.database_url)
        migrate(engine)
        sessions = session_factory(engine)
        exercise = builtin_assignments_dir() / "exercise4"
        assignment = load_assignment(exercise)
        pool = dispatcher = None
        if grading:
            pool = GradingPool(exercise, workers=settings.workers, program_timeout=settings.program_timeout)
            dispatcher = Dispatcher(sessions, pool, {assignment.id: assignment}, len(pool.worker_pids()))
            dispatcher.start()
        app.state.shadergrade = State(settings, sessions, {assignment.id: assignment}, dispatcher)
        try:
            yield
        finally:
            if dispatcher is not None:
                dispatcher.stop()
            if pool is not None:
                pool.terminate()  # unfinished gradings stay `running` and are requeued at the next start
            engine.dispose()

    app = FastAPI(title="shadergrade", version="0.1.0", lifespan=lifespan,
                  description="Autograder for GLSL lighting exercises: submit shaders, get per-task results.")
    for router in (health.router, assignments.router, submissions.router):
        app.include_router(router)
    return app
