"""The OpenAPI document, with the request bodies that the routes read by hand (JSON or multipart or CSV)
described as components, so clients and fuzzers can resolve them."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from pydantic import BaseModel

from server.schemas import RosterImport, SubmissionCreate

HAND_READ_BODIES: tuple[type[BaseModel], ...] = (SubmissionCreate, RosterImport)


def install(app: FastAPI) -> None:
    """Make ``app.openapi()`` include the hand-read bodies' schemas under ``components/schemas``."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = get_openapi(title=app.title, version=app.version, description=app.description,
                                 routes=app.routes)
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            for model in HAND_READ_BODIES:
                body = model.model_json_schema(ref_template="#/components/schemas/{model}")
                components.update(body.pop("$defs", {}))
                components[model.__name__] = body
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
