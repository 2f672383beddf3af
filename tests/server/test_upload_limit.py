"""The upload limit holds while the bytes arrive: a chunked body far over it is answered 413 after about the
limit has been read, and the connection is closed, on a real uvicorn server over a socket (both databases)."""

from __future__ import annotations

import http.client
import json
import select
import socket
import threading
import uuid
from collections.abc import Iterator
from dataclasses import dataclass

import pytest
import uvicorn
from fastapi import FastAPI
from fastapi.testclient import TestClient

from server.main import create_app
from server.sessions import COOKIE
from server.students import ensure_student

from .conftest import lms_header, settings_for
from .test_api import EXAMPLE

LIMIT = 64 * 1024  # bytes: the test service's SHADERGRADE_MAX_UPLOAD_BYTES
OFFERED = 256 * 2**20  # bytes the client is ready to send: 4096 times the limit
# What may be in flight besides the limit: uvicorn's read-ahead (64 KiB) and the kernel's socket buffers on
# both ends (the client's is pinned small below; the server's starts at 128 KiB and grows only as it reads).
SLACK = 8 * 2**20
SECRET = "test-secret-key-" + "x" * 32
BOUNDARY = "limit-boundary"


@dataclass
class Server:
    """A uvicorn server on a free port, running the app in a thread."""

    app: FastAPI
    port: int


@pytest.fixture(scope="module")
def server(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    settings = settings_for(database_url, tmp_path_factory.mktemp("data")).model_copy(
        update=dict(max_upload_bytes=LIMIT, secret_key=SECRET))
    app = create_app(settings, grading=False)
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    runner = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="on"))
    thread = threading.Thread(target=runner.run, kwargs={"sockets": [listener]}, daemon=True)
    thread.start()
    for _ in range(600):  # the lifespan migrates the database first
        if runner.started:
            break
        thread.join(0.1)
    assert runner.started, "uvicorn did not start"
    yield Server(app, listener.getsockname()[1])
    runner.should_exit = True
    thread.join(30)
    listener.close()


@dataclass
class Pushed:
    """What a client that streams a huge chunked body saw."""

    answer: bytes  # everything the server sent, up to its closing the connection
    offered: int  # body bytes the client handed to the socket before the answer came


def push(port: int, path: str, headers: dict[str, str], head: bytes) -> Pushed:
    """POST a chunked body (``head``, then filler up to OFFERED bytes) and stop sending once the server
    answers or stops reading; read the answer to the end of the connection."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=120)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 64 * 1024)
    lines = "".join(f"{k}: {v}\r\n" for k, v in headers.items())
    sock.sendall(f"POST {path} HTTP/1.1\r\nHost: test\r\nTransfer-Encoding: chunked\r\n{lines}\r\n".encode())
    filler = b"a" * 65536
    offered, pending = 0, b""
    try:
        while offered < OFFERED or pending:
            readable, writable, _ = select.select([sock], [sock], [], 120)
            if readable:
                break  # the answer (or the end of the connection) is there
            assert writable, "the server neither read nor answered for 120 s"
            if not pending:
                chunk = head if offered == 0 else filler
                pending, offered = f"{len(chunk):x}\r\n".encode() + chunk + b"\r\n", offered + len(chunk)
            try:
                pending = pending[sock.send(pending, socket.MSG_DONTWAIT):]
            except BlockingIOError:
                continue
            except (BrokenPipeError, ConnectionResetError):
                break
        else:
            sock.sendall(b"0\r\n\r\n")
        answer = b""
        while True:
            try:
                data = sock.recv(65536)
            except ConnectionResetError:  # the server closed with our unread bytes: what came before stands
                break
            if not data:
                break
            answer += data
    finally:
        sock.close()
    return Pushed(answer, offered)


def assert_refused_early(pushed: Pushed) -> None:
    assert pushed.answer.startswith(b"HTTP/1.1 413 "), pushed.answer[:300]
    assert b"connection: close" in pushed.answer.lower()
    assert pushed.offered < LIMIT + SLACK, f"the server read {pushed.offered} bytes before it answered"


@pytest.mark.timeout(300)
def test_a_chunked_json_body_over_the_limit_is_refused_as_it_arrives(server: Server) -> None:
    headers = {**lms_header(server.app), "Content-Type": "application/json"}
    head = b'{"student": "s1", "files": [{"name": "huge.frag", "content": "'
    assert_refused_early(push(server.port, "/api/v1/submissions", headers, head))


@pytest.mark.timeout(300)
def test_a_chunked_multipart_body_over_the_limit_is_refused_as_it_arrives(server: Server) -> None:
    headers = {**lms_header(server.app), "Content-Type": f"multipart/form-data; boundary={BOUNDARY}"}
    head = (f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="student"\r\n\r\ns1\r\n--{BOUNDARY}\r\n'
            'Content-Disposition: form-data; name="files"; filename="huge.frag"\r\n\r\n').encode()
    assert_refused_early(push(server.port, "/api/v1/submissions", headers, head))


def student_cookie(app: FastAPI) -> str:
    """A Cookie header of a new roster student's session, opened through their link in the running app."""
    with app.state.shadergrade.sessions() as session:
        _, key = ensure_student(session, f"upload-{uuid.uuid4().hex[:8]}")
    opened = TestClient(app).get(f"/s/{key}", follow_redirects=False)
    assert opened.status_code == 303
    return f"{COOKIE}={opened.cookies[COOKIE]}"


def origin(app: FastAPI) -> str:
    """The service's public origin, which a page's write must come from."""
    return str(app.state.shadergrade.settings.origin)


@pytest.mark.timeout(300)
def test_the_web_forms_upload_over_the_limit_is_refused_as_it_arrives(server: Server) -> None:
    headers = {"Cookie": student_cookie(server.app), "Origin": origin(server.app),
               "Content-Type": f"multipart/form-data; boundary={BOUNDARY}"}
    head = (f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="fragment"; filename="huge.frag"\r\n'
            "\r\n").encode()
    pushed = push(server.port, "/submit", headers, head)
    assert_refused_early(pushed)
    assert b"over 0.0625 MiB" in pushed.answer  # the assignment page, with the reason


@pytest.mark.timeout(300)
def test_a_declared_length_over_the_limit_is_refused_before_any_byte_is_read(server: Server) -> None:
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
    connection.putrequest("POST", "/api/v1/submissions")
    connection.putheader("Content-Length", str(OFFERED))
    connection.putheader("Content-Type", "application/json")
    for name, value in lms_header(server.app).items():
        connection.putheader(name, value)
    connection.endheaders()  # and no body at all
    answer = connection.getresponse()
    assert answer.status == 413 and answer.getheader("connection") == "close"
    assert "over 0.0625 MiB" in json.loads(answer.read())["detail"]
    connection.close()


@pytest.mark.timeout(300)
def test_the_web_form_refuses_a_declared_length_over_the_limit_with_its_page(server: Server) -> None:
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
    connection.putrequest("POST", "/submit")
    for name, value in [("Content-Length", str(OFFERED)), ("Cookie", student_cookie(server.app)),
                        ("Origin", origin(server.app)),
                        ("Content-Type", f"multipart/form-data; boundary={BOUNDARY}")]:
        connection.putheader(name, value)
    connection.endheaders()
    answer = connection.getresponse()
    assert answer.status == 413 and answer.getheader("connection") == "close"
    assert answer.getheader("content-type", "").startswith("text/html") and b"over 0.0625 MiB" in answer.read()
    connection.close()


@pytest.mark.timeout(300)
def test_an_upload_within_the_limit_is_accepted_over_the_same_server(server: Server) -> None:
    body = json.dumps({"student": "s2", "files": [{"name": p.name, "content": p.read_text()}
                                                  for p in sorted(EXAMPLE.iterdir())]}).encode()
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
    connection.request("POST", "/api/v1/submissions", body=body,
                       headers={**lms_header(server.app), "Content-Type": "application/json"})
    answer = connection.getresponse()
    assert answer.status == 202, answer.read()
    assert answer.getheader("connection") != "close"  # a body read to its end keeps the connection
    connection.close()
