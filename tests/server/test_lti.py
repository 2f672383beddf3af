"""LTI 1.3 against a simulated LMS (tests/server/lti_platform.py, a real HTTP server on loopback): login
initiation, verified launches (and the refused ones), the signed-in pages, grades posted to the gradebook
by the real grading pool (retried across a restart), the roster from the course, and Deep Linking."""

from __future__ import annotations

import logging
import os
import re
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

import httpx2
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select

from server.auth import create_token
from server.config import Settings, load_settings
from server.lti.models import LtiUser, ResourceLink
from server.main import create_app
from server.models import Student

from ..conftest import ROOT
from ..waiting import wait_until
from .conftest import wait_graded
from .lti_platform import CLIENT_ID, DEPLOYMENT, INSTRUCTOR, LEARNER, Platform, User

EXAMPLE = ROOT / "examples" / "submission"
SECRET = "lti-test-secret-key-" + "x" * 32
DEADLINE = 180.0  # seconds to wait for anything asynchronous (a grading, a retried post) on a loaded machine


def lti_settings(database_url: str, data_dir: Path, **extra: str) -> Settings:
    return load_settings({"SHADERGRADE_DATABASE_URL": database_url, "SHADERGRADE_DATA_DIR": str(data_dir),
                          "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PROGRAM_TIMEOUT": "10",
                          "SHADERGRADE_SECRET_KEY": SECRET, "SHADERGRADE_LTI_BACKOFF": "0.5",
                          "SHADERGRADE_LTI_ATTEMPTS": "30",
                          "SHADERGRADE_ASSIGNMENTS": os.environ["SHADERGRADE_ASSIGNMENTS"], **extra})


def wait_for(what: str, condition: Callable[[], Any], timeout: float = DEADLINE) -> Any:
    return wait_until(condition, what, timeout=timeout, interval=0.1)


@pytest.fixture(scope="module")
def platform() -> Iterator[Platform]:
    lms = Platform().start()
    lms.users = {"alice": User("alice-sub-1", "Alice Liddell", "alice@example.edu", [LEARNER]),
                 "tom": User("tom-sub-9", "Tom Teacher", "tom@example.edu", [INSTRUCTOR]),
                 "dora": User("dora-sub-3", "Dora Designer", "dora@example.edu", [INSTRUCTOR],
                              message_type="LtiDeepLinkingRequest")}
    yield lms
    lms.stop()


def instructor_header(app: FastAPI) -> dict[str, str]:
    with app.state.shadergrade.sessions() as session:
        _, secret = create_token(session, "lti test instructor", "instructor")
    return {"Authorization": f"Bearer {secret}"}


def register(client: TestClient, lms: Platform, instructor: dict[str, str]) -> None:
    answer = client.post("/api/v1/lti/platforms", json=lms.registration(), headers=instructor)
    assert answer.status_code == 201, answer.text
    lms.tool_jwks = client.get("/lti/jwks").json()


@pytest.fixture(scope="module")
def tool(database_url: str, platform: Platform, tmp_path_factory: pytest.TempPathFactory
         ) -> Iterator[tuple[TestClient, dict[str, str]]]:
    """An app that does not grade (launches, pages, roster, Deep Linking) and an instructor's header."""
    app = create_app(lti_settings(database_url, tmp_path_factory.mktemp("data")), grading=False)
    with TestClient(app) as client:
        instructor = instructor_header(app)
        register(client, platform, instructor)
        yield client, instructor


def login(client: TestClient, lms: Platform, hint: str) -> str:
    """Login initiation as the LMS starts it; the authorization URL the tool sends the browser to."""
    started = client.get("/lti/login", params={"iss": lms.url, "client_id": CLIENT_ID, "login_hint": hint,
                                               "target_link_uri": "http://127.0.0.1:8000/lti/launch",
                                               "lti_deployment_id": DEPLOYMENT}, follow_redirects=False)
    assert started.status_code == 302, started.text
    assert started.headers["location"].startswith(f"{lms.url}/auth?")
    return started.headers["location"]


def launch(client: TestClient, lms: Platform, hint: str) -> httpx2.Response:
    """The whole launch: login initiation, the LMS's sign-in, its cross-site form post to the tool."""
    action, fields = lms.authorize(login(client, lms, hint))
    assert action == "http://127.0.0.1:8000/lti/launch"
    return client.post("/lti/launch", data=fields, headers={"Origin": lms.url})


def csrf_of(page: str) -> str:
    found = re.search(r'name="csrf" value="([0-9a-f]+)"', page)
    assert found is not None, page
    return found.group(1)


def submit(client: TestClient, files: list[tuple[str, tuple[str, bytes]]], data: dict[str, str] | None = None
           ) -> str:
    """Submit through the page as the signed-in student; the submission id."""
    home = client.get("/")
    assert home.status_code == 200, home.text
    sent = client.post("/submit", data={"csrf": csrf_of(home.text), **(data or {})}, files=files,
                       headers={"Origin": "http://127.0.0.1:8000"}, follow_redirects=False)
    assert sent.status_code == 303, sent.text
    return sent.headers["location"].rsplit("/", 1)[-1]


def example_files() -> list[tuple[str, tuple[str, bytes]]]:
    return [("vertex", ("phong.vert", (EXAMPLE / "phong.vert").read_bytes())),
            ("fragment", ("phong.frag", (EXAMPLE / "phong.frag").read_bytes())),
            ("fragment", ("blinn.frag", (EXAMPLE / "blinn.frag").read_bytes()))]


# --- launches -----------------------------------------------------------------------------------------

def test_a_student_launch_signs_in_and_lands_on_the_submit_page(tool: tuple[TestClient, dict[str, str]],
                                                                 platform: Platform) -> None:
    client, _ = tool
    browser = TestClient(client.app)
    landed = launch(browser, platform, "alice")
    assert landed.status_code == 200, landed.text
    assert 'http-equiv="refresh" content="0;url=/"' in landed.text
    home = browser.get("/")
    assert home.status_code == 200
    assert '<strong id="student">Alice Liddell</strong>' in home.text
    with client.app.state.shadergrade.sessions() as db:  # type: ignore[attr-defined]
        student = db.get(Student, "lti1-alice-sub-1")
        assert student is not None and (student.name, student.email) == ("Alice Liddell", "alice@example.edu")
    again = TestClient(client.app)
    assert launch(again, platform, "alice").status_code == 200  # the same student, stable by platform + sub
    with client.app.state.shadergrade.sessions() as db:  # type: ignore[attr-defined]
        assert db.scalars(select(Student.id).where(Student.id.like("lti1-alice%"))).all() == ["lti1-alice-sub-1"]


def test_an_instructor_launch_lands_on_the_class_page(tool: tuple[TestClient, dict[str, str]],
                                                       platform: Platform) -> None:
    browser = TestClient(tool[0].app)
    landed = launch(browser, platform, "tom")
    assert landed.status_code == 200 and 'content="0;url=/instructor"' in landed.text
    page = browser.get("/instructor", follow_redirects=False)
    assert page.status_code == 200, page.text
    assert "Sign out (LTI Simulated LMS: Tom Teacher)" in page.text


def test_a_new_platform_key_is_fetched_when_a_launch_names_it(tool: tuple[TestClient, dict[str, str]],
                                                               platform: Platform) -> None:
    assert launch(TestClient(tool[0].app), platform, "alice").status_code == 200  # the old key is cached
    platform.rotate()
    assert launch(TestClient(tool[0].app), platform, "alice").status_code == 200


def _state_and_nonce(client: TestClient, lms: Platform) -> tuple[str, str]:
    query = parse_qs(urlsplit(login(client, lms, "alice")).query)
    return query["state"][0], query["nonce"][0]


def _forged(lms: Platform, nonce: str, case: str) -> str:
    claims = lms.claims(lms.users["alice"], nonce)
    if case == "bad signature":
        from cryptography.hazmat.primitives.asymmetric import rsa

        return lms.sign(claims, key=rsa.generate_private_key(public_exponent=65537, key_size=2048))
    if case == "wrong audience":
        claims["aud"], claims["azp"] = "another-tool", "another-tool"
    elif case == "another authorized party":
        claims["aud"], claims["azp"] = [CLIENT_ID, "another-tool"], "another-tool"
    elif case == "expired":
        claims["iat"], claims["exp"] = int(time.time()) - 7200, int(time.time()) - 3600
    elif case == "unknown deployment":
        claims["https://purl.imsglobal.org/spec/lti/claim/deployment_id"] = "deployment-9"
    elif case == "no message type":
        del claims["https://purl.imsglobal.org/spec/lti/claim/message_type"]
    elif case == "no resource link":
        del claims["https://purl.imsglobal.org/spec/lti/claim/resource_link"]
    elif case == "wrong version":
        claims["https://purl.imsglobal.org/spec/lti/claim/version"] = "1.1"
    elif case == "another nonce":
        claims["nonce"] = "not-the-nonce-of-this-state"
    elif case == "unknown assignment":
        claims["https://purl.imsglobal.org/spec/lti/claim/custom"] = {"assignment": "exercise99"}
    return lms.sign(claims)


REFUSALS = {
    "bad signature": "The launch is not signed by your LMS",
    "wrong audience": "The launch is for another tool",
    "another authorized party": "The launch is for another tool",
    "expired": "This launch has expired",
    "unknown deployment": "This deployment is not registered",
    "no message type": "The launch is missing information",
    "no resource link": "The launch is missing information",
    "wrong version": "Unsupported LTI version",
    "another nonce": "This launch did not start here",
    "unknown assignment": "No such assignment",
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_a_forged_or_broken_launch_ends_on_a_clear_page_and_in_the_log(
        case: str, tool: tuple[TestClient, dict[str, str]], platform: Platform,
        caplog: pytest.LogCaptureFixture) -> None:
    browser = TestClient(tool[0].app)
    state, nonce = _state_and_nonce(browser, platform)
    with caplog.at_level(logging.WARNING, logger="server.lti.routes"):
        refused = browser.post("/lti/launch", data={"state": state, "id_token": _forged(platform, nonce, case)},
                               headers={"Origin": platform.url})
    assert refused.status_code == 400
    assert f"<h1>{REFUSALS[case]}</h1>" in refused.text
    assert any(REFUSALS[case] in r.getMessage() for r in caplog.records), caplog.text
    assert "set-cookie" not in refused.headers
    assert browser.get("/").status_code == 401  # nobody signed in


def test_a_replayed_launch_is_refused(tool: tuple[TestClient, dict[str, str]], platform: Platform,
                                      caplog: pytest.LogCaptureFixture) -> None:
    browser = TestClient(tool[0].app)
    _, fields = platform.authorize(login(browser, platform, "alice"))
    assert browser.post("/lti/launch", data=fields, headers={"Origin": platform.url}).status_code == 200
    thief = TestClient(tool[0].app)
    with caplog.at_level(logging.WARNING, logger="server.lti.routes"):
        replayed = thief.post("/lti/launch", data=fields, headers={"Origin": platform.url})
    assert replayed.status_code == 400 and "<h1>This launch was already used</h1>" in replayed.text
    assert "This launch was already used" in caplog.text
    assert thief.get("/").status_code == 401


def test_a_login_aimed_at_another_site_is_refused(tool: tuple[TestClient, dict[str, str]], platform: Platform) -> None:
    started = TestClient(tool[0].app).get("/lti/login", params={
        "iss": platform.url, "client_id": CLIENT_ID, "login_hint": "alice",
        "target_link_uri": "https://evil.example/lti/launch"}, follow_redirects=False)
    assert started.status_code == 400 and "<h1>This link points elsewhere</h1>" in started.text


def test_an_unregistered_platform_cannot_start_a_login(tool: tuple[TestClient, dict[str, str]]) -> None:
    started = TestClient(tool[0].app).get("/lti/login", params={"iss": "https://lms.invalid", "login_hint": "x"})
    assert started.status_code == 400 and "<h1>This LMS is not registered</h1>" in started.text


# --- Names and Role Provisioning, Deep Linking, the tool's keys ---------------------------------------

def test_the_course_roster_is_imported_from_the_platform(tool: tuple[TestClient, dict[str, str]],
                                                          platform: Platform) -> None:
    client, instructor = tool
    assert launch(TestClient(client.app), platform, "alice").status_code == 200
    platform.members = [
        {"user_id": "bob-7", "name": "Bob Builder", "email": "bob@example.edu", "roles": [LEARNER], "status": "Active"},
        {"user_id": "tom-sub-9", "name": "Tom Teacher", "roles": [INSTRUCTOR], "status": "Active"},
        {"user_id": "cy-8", "name": "Cy Gone", "roles": [LEARNER], "status": "Inactive"},
        {"user_id": "eve-2", "name": "Eve Early", "email": "eve@example.edu", "roles": [LEARNER]},
    ]
    with client.app.state.shadergrade.sessions() as db:  # type: ignore[attr-defined]
        link = db.scalars(select(ResourceLink).where(ResourceLink.resource_link_id == "link-1")).one()
    imported = client.post(f"/api/v1/lti/links/{link.id}/roster", headers=instructor)
    assert imported.status_code == 200, imported.text
    assert sorted(imported.json()["students"]) == ["lti1-bob-7", "lti1-eve-2"]  # both pages, learners only
    with client.app.state.shadergrade.sessions() as db:  # type: ignore[attr-defined]
        bob = db.get(Student, "lti1-bob-7")
        assert bob is not None and (bob.name, bob.email) == ("Bob Builder", "bob@example.edu")


def test_deep_linking_places_an_assignment_in_the_course(tool: tuple[TestClient, dict[str, str]],
                                                         platform: Platform) -> None:
    client, _ = tool
    browser = TestClient(client.app)
    picking = launch(browser, platform, "dora")
    assert picking.status_code == 200, picking.text
    sealed = re.search(r'name="request" value="([^"]+)"', picking.text)
    assert sealed is not None and 'value="exercise4"' in picking.text
    placed = browser.post("/lti/deep-link", data={"request": sealed.group(1), "assignment": "exercise4"},
                          headers={"Origin": "http://127.0.0.1:8000"})
    assert placed.status_code == 200, placed.text
    assert f"form-action {platform.url}" in placed.headers["content-security-policy"]
    action = re.search(r'<form method="post" action="([^"]+)"', placed.text)
    signed = re.search(r'name="JWT" value="([^"]+)"', placed.text)
    assert action is not None and signed is not None and action.group(1) == f"{platform.url}/deep-link-return"
    back = httpx2.post(action.group(1), data={"JWT": signed.group(1)})
    assert back.status_code == 200, back.text
    message = platform.deep_link_returns[-1]
    assert message["https://purl.imsglobal.org/spec/lti/claim/message_type"] == "LtiDeepLinkingResponse"
    assert message["https://purl.imsglobal.org/spec/lti/claim/deployment_id"] == DEPLOYMENT
    assert message["https://purl.imsglobal.org/spec/lti-dl/claim/data"] == "opaque-platform-data"
    [item] = message["https://purl.imsglobal.org/spec/lti-dl/claim/content_items"]
    assert (item["type"], item["url"], item["custom"]) == ("ltiResourceLink", "http://127.0.0.1:8000/lti/launch",
                                                           {"assignment": "exercise4"})
    assert item["lineItem"]["scoreMaximum"] == 3.0


def test_a_student_cannot_use_deep_linking(tool: tuple[TestClient, dict[str, str]], platform: Platform) -> None:
    platform.users["sneaky"] = User("sneaky-1", "Sneaky", "", [LEARNER], message_type="LtiDeepLinkingRequest")
    refused = launch(TestClient(tool[0].app), platform, "sneaky")
    assert refused.status_code == 400 and "<h1>Only instructors place assignments</h1>" in refused.text


def test_a_rotated_tool_key_signs_and_the_old_one_stays_published(tool: tuple[TestClient, dict[str, str]]) -> None:
    client, instructor = tool
    before = {k["kid"] for k in client.get("/lti/jwks").json()["keys"]}
    kid = client.post("/api/v1/lti/keys/rotate", headers=instructor).json()["kid"]
    after = {k["kid"] for k in client.get("/lti/jwks").json()["keys"]}
    assert kid not in before and after == before | {kid}


# --- grades -------------------------------------------------------------------------------------------

@contextmanager
def running(settings: Settings) -> Iterator[TestClient]:
    with TestClient(create_app(settings)) as client:
        yield client


def _scores(lms: Platform, sub: str) -> list[dict[str, Any]]:
    with lms.lock:
        return [s for s in lms.scores if s["userId"] == sub]


def test_grades_reach_the_gradebook_and_a_failed_post_is_retried_after_a_restart(
        database_url: str, platform: Platform, tmp_path: Path) -> None:
    settings = lti_settings(database_url, tmp_path / "data")
    gina, hank = f"gina-{uuid.uuid4().hex[:6]}", f"hank-{uuid.uuid4().hex[:6]}"
    for hint, name in ((gina, "Gina Grade"), (hank, "Hank Other")):
        platform.users[hint] = User(f"{hint}-sub", name, f"{hint}@example.edu", [LEARNER],
                                    resource_link=f"link-{gina}", custom={"assignment": "exercise4"})
    with running(settings) as client:
        instructor = instructor_header(client.app)  # type: ignore[arg-type]
        register(client, platform, instructor)
        assert launch(client, platform, gina).status_code == 200
        first = wait_graded(client, instructor, submit(client, example_files()), timeout=DEADLINE)
        assert first["status"] == "graded", first
        [score] = wait_for("the score's arrival", lambda: _scores(platform, f"{gina}-sub"))
        item = platform.lineitems[score["lineitem"]]
        assert (item["resourceLinkId"], item["scoreMaximum"], item["resourceId"]) == (f"link-{gina}", 3.0, "exercise4")
        assert (score["scoreGiven"], score["scoreMaximum"]) == (first["result"]["score"], first["result"]["max_score"])
        assert (score["activityProgress"], score["gradingProgress"]) == ("Completed", "FullyGraded")

        # The gradebook refuses Gina's scores; the best score is to be sent, and a weaker submission is graded.
        mode = client.put("/api/v1/lti/assignments/exercise4/score", json={"mode": "best"}, headers=instructor)
        assert mode.status_code == 200, mode.text
        platform.failing.add(f"{gina}-sub")
        refusals = platform.score_refusals
        weak = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0, 0.0, 1.0, 1.0); }\n"
        second = wait_graded(client, instructor, submit(client, [], {"source": weak}), timeout=DEADLINE)

        def retrying() -> list[dict[str, Any]]:
            posts = client.get("/api/v1/lti/posts", params={"failing": True}, headers=instructor).json()
            return [p for p in posts if p["student"] == f"lti1-{gina}-sub" and p["state"] == "retrying"]
        [post] = wait_for("a failed post waiting for its retry", retrying)
        assert "503" in post["last_error"] and post["attempts"] >= 1
        assert platform.score_refusals > refusals
        desk = TestClient(client.app)  # the instructor's page lists it too
        signed_in = desk.post("/instructor/login", data={"token": instructor["Authorization"].split()[1],
                                                         "next": "/instructor/lti"},
                              headers={"Origin": "http://127.0.0.1:8000"})
        assert signed_in.status_code == 200, signed_in.text
        row = re.search(rf'<tr class="retrying"><td>lti1-{gina}-sub</td>.*?</tr>', signed_in.text, re.S)
        assert row is not None and "503" in row.group(0), signed_in.text

        # Another student's score goes through meanwhile, into the same column.
        other = TestClient(client.app)
        assert launch(other, platform, hank).status_code == 200
        hanks = wait_graded(client, instructor, submit(other, example_files()), timeout=DEADLINE)
        [theirs] = wait_for("the other student's score", lambda: _scores(platform, f"{hank}-sub"))
        assert (theirs["scoreGiven"], theirs["lineitem"]) == (hanks["result"]["score"], score["lineitem"])
        refusals = platform.score_refusals
    with running(settings) as client:  # the same database: the new run retries the owed post ...
        wait_for("a retry by the new run", lambda: platform.score_refusals > refusals)
        platform.failing.clear()  # ... until the gradebook takes it
        [_, again] = wait_for("the retried score's arrival", lambda: (lambda got: got if len(got) == 2 else None)(
            _scores(platform, f"{gina}-sub")))
        assert second["result"]["score"] < first["result"]["score"]
        assert again["scoreGiven"] == first["result"]["score"]  # the best, not the latest
        posts = client.get("/api/v1/lti/posts", headers=instructor).json()
        [done] = [p for p in posts if p["student"] == f"lti1-{gina}-sub"]
        assert done["state"] == "sent" and done["last_error"] is None and done["sent_score"] == again["scoreGiven"]
        assert [i for i in platform.lineitems.values() if i["resourceLinkId"] == f"link-{gina}"] == [item]


def test_erasing_a_student_forgets_their_lms_identity(tool: tuple[TestClient, dict[str, str]],
                                                       platform: Platform) -> None:
    client, instructor = tool
    platform.users["ivy"] = User("ivy-sub-5", "Ivy Erased", "ivy@example.edu", [LEARNER])
    assert launch(TestClient(client.app), platform, "ivy").status_code == 200
    assert client.delete("/api/v1/students/lti1-ivy-sub-5", headers=instructor).status_code in (200, 204)
    with client.app.state.shadergrade.sessions() as db:  # type: ignore[attr-defined]
        assert db.scalars(select(LtiUser).where(LtiUser.sub == "ivy-sub-5")).all() == []
