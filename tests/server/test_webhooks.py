"""Webhooks against the real app, the real pool, both databases and a real HTTP receiver on 127.0.0.1."""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import json
import threading
import time
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import update

from server.auth import create_token
from server.config import Settings
from server.db import make_engine
from server.main import create_app
from server.models import Submission, WebhookDelivery, now
from server.webhooks import Target, check_callback_url, post, webhook_secret

from ..waiting import wait_until
from .conftest import lms_header, settings_for, wait_graded
from .test_api import example_files

SECRET = "test-webhook-secret-0123456789abcdef"


class Receiver:
    """An HTTP server in a thread that records each POST and answers with the next scripted status."""

    def __init__(self) -> None:
        self.answers: list[int] = []
        self.requests: list[tuple[str, dict[str, str], bytes]] = []
        self.lock = threading.Lock()
        receiver = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                body = self.rfile.read(int(self.headers["Content-Length"]))
                with receiver.lock:
                    receiver.requests.append((self.path, dict(self.headers.items()), body))
                    status = receiver.answers.pop(0) if receiver.answers else 200
                self.send_response(status)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, format: str, *args: Any) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def url(self, host: str = "127.0.0.1") -> str:
        return f"http://{host}:{self.server.server_address[1]}/hook?course=7"

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture
def receiver() -> Iterator[Receiver]:
    server = Receiver()
    yield server
    server.close()


def webhook_settings(database_url: str, data_dir: Path, **changes: Any) -> Settings:
    base = settings_for(database_url, data_dir).model_copy(update=dict(
        allow_private_callbacks=True, webhook_secret=SECRET, webhook_attempts=3, webhook_backoff=0.2))
    return base.model_copy(update=changes)


def wait_for(condition: Callable[[], Any], timeout: float = 30) -> Any:
    return wait_until(condition, "the awaited delivery state", timeout=timeout, interval=0.1)


def delivery_log(client: TestClient, headers: dict[str, str], submission_id: str) -> list[dict[str, Any]]:
    response = client.get(f"/api/v1/submissions/{submission_id}/deliveries", headers=headers)
    assert response.status_code == 200, response.text
    return list(response.json())


def settled(client: TestClient, headers: dict[str, str], submission_id: str, attempts: int) -> Any:
    """The log once it holds ``attempts`` attempts, none pending."""
    log = delivery_log(client, headers, submission_id)
    return log if len(log) == attempts and all(row["state"] != "pending" for row in log) else None


@pytest.mark.timeout(240)
def test_a_result_is_posted_signed_and_retried_after_a_500(database_url: str, tmp_path: Path,
                                                           receiver: Receiver) -> None:
    receiver.answers = [500, 200]
    app = create_app(webhook_settings(database_url, tmp_path))
    with TestClient(app) as client:
        token = lms_header(app)
        response = client.post("/api/v1/submissions", files=example_files(), headers=token,
                               data={"student": "wh1", "callback_url": receiver.url()})
        assert response.status_code == 202, response.text
        sub_id = response.json()["id"]
        graded = wait_graded(client, token, sub_id)
        log = wait_for(lambda: settled(client, token, sub_id, 2))
        with app.state.shadergrade.sessions() as session:
            _, secret = create_token(session, "test instructor", "instructor")
        instructor = {"Authorization": f"Bearer {secret}"}
        failed = client.get("/api/v1/webhooks/deliveries", params={"failed": "true"}, headers=instructor).json()
        assert client.get("/api/v1/webhooks/deliveries", headers=token).status_code == 403
        metrics = client.get("/metrics").text
    assert [(r["attempt"], r["state"], r["status_code"]) for r in log] == [(1, "failed", 500), (2, "delivered", 200)]
    assert log[1]["created_at"] >= log[0]["created_at"]
    assert [r["id"] for r in failed] == [log[0]["id"]]
    assert 'shadergrade_webhook_deliveries_total{outcome="delivered"} 1' in metrics
    assert 'shadergrade_webhook_deliveries_total{outcome="failed"} 1' in metrics
    assert len(receiver.requests) == 2
    for (path, headers, body), row in zip(receiver.requests, log, strict=True):
        assert path == "/hook?course=7" and headers["Content-Type"] == "application/json"
        expected = "sha256=" + hmac.new(SECRET.encode(), body, hashlib.sha256).hexdigest()
        assert hmac.compare_digest(headers["X-Shadergrade-Signature"], expected)
        assert headers["X-Shadergrade-Delivery"] == str(row["id"])
    assert receiver.requests[0][2] == receiver.requests[1][2]  # a retry sends the same bytes
    sent = json.loads(receiver.requests[0][2])
    assert {k: sent[k] for k in ("submission_id", "student", "assignment", "status")} == {
        "submission_id": sub_id, "student": "wh1", "assignment": "exercise4", "status": "graded"}
    assert sent["result"]["score"] == graded["result"]["score"] == 5.0


@pytest.mark.timeout(300)
def test_a_pending_retry_is_sent_after_a_restart(database_url: str, tmp_path: Path, receiver: Receiver) -> None:
    receiver.answers = [503]
    settings = webhook_settings(database_url, tmp_path, webhook_backoff=3600.0)
    first = create_app(settings)
    with TestClient(first) as client:
        token = lms_header(first)
        response = client.post("/api/v1/submissions", files=example_files(), headers=token,
                               data={"student": "wh2", "callback_url": receiver.url()})
        sub_id = response.json()["id"]
        wait_graded(client, token, sub_id)
        log = wait_for(lambda: (rows := delivery_log(client, token, sub_id)) and len(rows) == 2 and rows)
    assert [(r["attempt"], r["state"], r["status_code"]) for r in log] == [(1, "failed", 503), (2, "pending", None)]
    engine = make_engine(database_url)
    with engine.begin() as connection:  # the hour passed while the service was down
        connection.execute(update(WebhookDelivery).where(WebhookDelivery.id == log[1]["id"])
                           .values(next_attempt_at=now() - dt.timedelta(seconds=1)))
    engine.dispose()
    second = create_app(settings)
    with TestClient(second) as client:
        log = wait_for(lambda: settled(client, token, sub_id, 2))
    assert [(r["attempt"], r["state"], r["status_code"]) for r in log] == [(1, "failed", 503), (2, "delivered", 200)]
    assert len(receiver.requests) == 2


@pytest.mark.timeout(240)
def test_a_callback_that_now_resolves_to_loopback_is_refused_at_delivery(database_url: str, tmp_path: Path,
                                                                         receiver: Receiver) -> None:
    settings = webhook_settings(database_url, tmp_path, allow_private_callbacks=False)
    stopped = create_app(settings, grading=False)
    with TestClient(stopped) as client:
        token = lms_header(stopped)
        sub_id = client.post("/api/v1/submissions", files=example_files(), data={"student": "wh3"},
                             headers=token).json()["id"]
        with stopped.state.shadergrade.sessions() as session:  # accepted while its name resolved elsewhere
            session.execute(update(Submission).where(Submission.id == sub_id)
                            .values(callback_url=receiver.url("localhost")))
            session.commit()
    app = create_app(settings)
    with TestClient(app) as client:
        wait_graded(client, token, sub_id)
        log = wait_for(lambda: settled(client, token, sub_id, 1))
        time.sleep(1.0)  # a retry would be due after webhook_backoff (0.2 s)
        assert len(delivery_log(client, token, sub_id)) == 1
        assert 'shadergrade_webhook_deliveries_total{outcome="refused"} 1' in client.get("/metrics").text
    assert log[0]["state"] == "refused" and log[0]["status_code"] is None
    assert "loopback" in log[0]["error"] and "localhost" in log[0]["error"]
    assert receiver.requests == []


PRIVATE_CALLBACKS = [
    "http://127.0.0.1:8000/hook", "http://10.0.0.1/hook", "http://169.254.1.1/x", "http://[::1]:9000/hook",
    "http://192.168.1.20/", "http://localhost/hook", "http://0.0.0.0/", "http://100.64.0.1/",
    # IPv6 addresses that lead to a private IPv4 address
    "http://[::ffff:127.0.0.1]/", "http://[::ffff:7f00:1]/",  # IPv4-mapped
    "http://[::127.0.0.1]/", "http://[::10.0.0.1]/",  # IPv4-compatible
    "http://[64:ff9b::7f00:1]/", "http://[64:ff9b::192.168.0.1]/",  # NAT64
    "http://[64:ff9b:1::5db8:d822]/",  # NAT64 local use: never global, whatever it carries
    "http://[2002:7f00:1::]/", "http://[2002:a00:1::1]/",  # 6to4
    "http://[2001:0:4136:e378:8000:63bf:80ff:fffe]/",  # Teredo, client 127.0.0.1
    # IPv4 written as one number, in hex or octal, or shortened: what the resolver answers is checked
    "http://2130706433/", "http://0x7f000001/", "http://0x7f.1/", "http://0177.0.0.1/", "http://127.1/",
    "http://0/",
]


@pytest.mark.parametrize("url", PRIVATE_CALLBACKS)
def test_private_loopback_and_link_local_callbacks_are_refused(url: str) -> None:
    error = check_callback_url(url, allow_private=False)
    assert error is not None and "private, loopback or link-local" in error
    assert check_callback_url(url, allow_private=True) is None


@pytest.mark.parametrize("url", ["http://[64:ff9b::5db8:d822]/hook", "http://[2002:5db8:d822::1]/hook",
                                 "http://[::ffff:93.184.216.34]/hook", "http://1572395042/hook"])
def test_an_ipv6_or_numeric_form_of_a_public_address_is_accepted(url: str) -> None:
    assert check_callback_url(url, allow_private=False) is None  # each is 93.184.216.34 in another spelling


@pytest.fixture(scope="module")
def guarded(database_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """The app with private callbacks refused (as in production), without grading."""
    settings = webhook_settings(database_url, tmp_path_factory.mktemp("data"), allow_private_callbacks=False)
    app = create_app(settings, grading=False)
    with TestClient(app) as client:
        yield client


@pytest.mark.parametrize("url", [u for u in PRIVATE_CALLBACKS if "[" in u or "0x" in u or u.count(".") < 3])
def test_a_submission_with_a_callback_to_a_private_address_in_any_spelling_answers_422(
        guarded: TestClient, url: str) -> None:
    token = lms_header(guarded.app)  # type: ignore[arg-type]
    answer = guarded.post("/api/v1/submissions", files=example_files(), headers=token,
                          data={"student": "wh-private", "callback_url": url})
    assert answer.status_code == 422, answer.text
    assert "callback_url refused" in answer.text and "private, loopback or link-local" in answer.text
    listed = guarded.get("/api/v1/submissions", params={"student": "wh-private"}, headers=token)
    assert listed.json() == []


def test_the_connection_goes_to_the_checked_address_not_a_second_lookup(receiver: Receiver) -> None:
    port = receiver.server.server_address[1]
    # A name that cannot resolve: reaching the receiver proves the connection used the pinned address.
    target = Target("http", "rebound.invalid", port, "/hook", "127.0.0.1")
    assert post(target, b"{}", {"Content-Type": "application/json"}, timeout=10) == 200
    path, headers, body = receiver.requests[0]
    assert (path, headers["Host"], body) == ("/hook", f"rebound.invalid:{port}", b"{}")


@pytest.mark.parametrize(("url", "why"), [("ftp://example.org/x", "http"), ("/relative", "http"),
                                          ("http://user:pw@93.184.216.34/", "credentials"),
                                          ("http://93.184.216.34:99999/", "port")])
def test_malformed_callbacks_are_refused(url: str, why: str) -> None:
    error = check_callback_url(url, allow_private=True)
    assert error is not None and why in error


def test_a_public_address_is_accepted() -> None:
    assert check_callback_url("https://93.184.216.34/lms/hook", allow_private=False) is None


def test_development_mode_keeps_a_generated_secret(tmp_path: Path) -> None:
    settings = settings_for("sqlite://", tmp_path).model_copy(update=dict(dev=True))
    first, again = webhook_secret(settings), webhook_secret(settings)
    assert first is not None and len(first) >= 32 and first == again
    assert (tmp_path / "webhook_secret").stat().st_mode & 0o077 == 0
    assert webhook_secret(settings.model_copy(update=dict(dev=False))) is None
    assert webhook_secret(settings.model_copy(update=dict(webhook_secret="configured"))) == b"configured"
