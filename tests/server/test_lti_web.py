"""An LTI launch in a real browser (Debian's chromium through Playwright): the simulated LMS's link, its
auto-posted cross-site form to the tool (served by uvicorn), and the signed-in submit page."""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from pathlib import Path

import httpx2
import pytest
import uvicorn

from server.config import load_settings
from server.main import create_app

from ..waiting import wait_until
from .lti_platform import LEARNER, Platform, User, free_port
from .test_lti import SECRET, instructor_header

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]

pytestmark = [
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)"),
    pytest.mark.timeout(300),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")


@pytest.fixture(scope="module")
def lms(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Platform]:
    """The simulated LMS, and the tool served on loopback with that LMS registered."""
    port = free_port()
    data = tmp_path_factory.mktemp("data")
    settings = load_settings({"SHADERGRADE_DATA_DIR": str(data), "SHADERGRADE_PORT": str(port),
                              "SHADERGRADE_DATABASE_URL": f"sqlite:///{data / 'shadergrade.db'}",
                              "SHADERGRADE_SECRET_KEY": SECRET,
                              "SHADERGRADE_ASSIGNMENTS": os.environ["SHADERGRADE_ASSIGNMENTS"]})
    app = create_app(settings, grading=False)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, name="shadergrade-tool", daemon=True)
    thread.start()
    platform = Platform().start()
    try:
        wait_until(lambda: server.started, "the tool starting on loopback",
                   abort=lambda: None if thread.is_alive() else "its thread ended")
        platform.tool_url = settings.origin
        instructor = instructor_header(app)
        registered = httpx2.post(f"{settings.origin}/api/v1/lti/platforms", json=platform.registration(),
                                 headers=instructor)
        assert registered.status_code == 201, registered.text
        platform.users["carol"] = User("carol-sub-4", "Carol Chromium", "carol@example.edu", [LEARNER])
        yield platform
    finally:
        platform.stop()
        server.should_exit = True
        thread.join(30)


def test_a_launch_from_the_lms_lands_on_the_signed_in_submit_page(lms: Platform) -> None:
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = chromium.new_page()
            page.goto(f"{lms.url}/start?login_hint=carol")  # the student clicks the exercise in the course
            page.wait_for_url(f"{lms.tool_url}/", timeout=60_000)
            assert page.locator("#student").inner_text(timeout=60_000) == "Carol Chromium"
            assert page.locator("form#submit").count() == 1
        finally:
            chromium.close()
