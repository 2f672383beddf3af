"""The upload limit: request bodies are counted as their bytes arrive and refused past
``SHADERGRADE_MAX_UPLOAD_BYTES`` (413), whatever their encoding (multipart, JSON, chunked or not).

A limit checked after ``await request.body()`` or the form parser comes too late: a chunked body has no
Content-Length, and the server would hold all of it first (400 MiB of JSON took 1.4 GiB)."""

from __future__ import annotations

from fastapi import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send


def too_large(limit: int) -> HTTPException:
    """The 413 of an upload over ``limit`` bytes; it closes the connection (the rest of the body is unread)."""
    return HTTPException(413, f"the upload is over {limit / 2**20:g} MiB", headers={"Connection": "close"})


class UploadLimit:
    """ASGI middleware: a body over ``limit`` bytes raises ``too_large`` in the reader that meets its last
    allowed byte, and any answer sent before the body has been read to its end closes the connection, so
    the server never reads (nor keeps) more than the limit."""

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = _content_length(scope)
        received = 0
        finished = declared == 0 or (declared is None and not _chunked(scope))  # no body to read

        async def counted() -> Message:
            nonlocal received, finished
            if declared is not None and declared > self.limit:  # refused before a byte is read, by whoever
                raise too_large(self.limit)  # reads: the web form answers with its page, the API with JSON
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                finished = not message.get("more_body", False)
                if received > self.limit:
                    raise too_large(self.limit)
            return message

        async def closing(message: Message) -> None:
            # uvicorn reads and drops the rest of an unread body to keep the connection; it closes instead
            # when the answer says so.
            if message["type"] == "http.response.start" and not finished:
                headers = [(k, v) for k, v in message.get("headers", []) if k.lower() != b"connection"]
                message = {**message, "headers": [*headers, (b"connection", b"close")]}
            await send(message)

        await self.app(scope, counted, closing)


def _content_length(scope: Scope) -> int | None:
    for name, value in scope["headers"]:
        if name == b"content-length":
            return int(value) if value.isdigit() else None
    return None


def _chunked(scope: Scope) -> bool:
    return any(name == b"transfer-encoding" for name, _ in scope["headers"])
