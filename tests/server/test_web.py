"""The student's and the instructor's web pages in a real browser (Debian's chromium through Playwright) against a real
``shadergrade serve`` (uvicorn, the grading pool with one worker, SQLite in a temporary data directory)."""

from __future__ import annotations

import contextlib
import http.server
import io
import json
import os
import queue
import socket
import subprocess
import sys
import threading
import urllib.request
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ..conftest import ROOT
from ..waiting import wait_until

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
EXAMPLE = ROOT / "examples" / "submission"
ZIP_LABEL = "Or a zip of your shaders, or of your SHADERed project folder (.sprj and shaders)"
GRADED = 120_000  # ms: the longest a grading may take here

pytestmark = [
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)"),
    pytest.mark.timeout(300),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")


class Server:
    def __init__(self, url: str, link: str, instructor: str, process: subprocess.Popen[str]) -> None:
        self.url, self.link, self.instructor, self.process = url, link, instructor, process


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def serve(data_dir: Path, **extra: str) -> Iterator[Server]:
    """A real ``shadergrade serve`` on a free port (one grading worker, SQLite in ``data_dir``), with any
    extra environment; it is ready to grade when this enters."""
    port = _free_port()
    env = {**os.environ, "SHADERGRADE_DEV": "1", "SHADERGRADE_WORKERS": "1", "SHADERGRADE_PORT": str(port),
           "SHADERGRADE_HOST": "127.0.0.1", "SHADERGRADE_DATA_DIR": str(data_dir),
           "SHADERGRADE_PROGRAM_TIMEOUT": "10"}
    env.pop("SHADERGRADE_DATABASE_URL", None)
    env.pop("SHADERGRADE_SECRET_KEY", None)
    env.update(extra)
    process = subprocess.Popen([sys.executable, "-m", "server.cli", "serve"], cwd=ROOT, env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    lines: queue.Queue[str] = queue.Queue()
    assert process.stdout is not None
    out = process.stdout
    drain = threading.Thread(target=lambda: [lines.put(line) for line in out], daemon=True)  # empties the pipe
    drain.start()
    seen: list[str] = []

    def exited() -> str | None:
        return None if process.poll() is None or not lines.empty() else "the server exited:\n" + "".join(seen)

    def printed(label: str) -> str | None:
        with contextlib.suppress(queue.Empty):
            seen.append(lines.get(timeout=1))
        return next((line.rsplit(" ", 1)[-1].strip() for line in seen if label in line), None)

    try:
        instructor = wait_until(lambda: printed("instructor token"), "the instructor token being printed",
                                interval=0, abort=exited)
        link = wait_until(lambda: printed("demo student link"), "the demo student link being printed",
                          interval=0, abort=exited)
        url = f"http://127.0.0.1:{port}"

        def grading() -> bool:
            try:
                with urllib.request.urlopen(f"{url}/healthz", timeout=2) as answer:
                    return bool(json.load(answer)["grading"])
            except OSError:
                return False

        wait_until(grading, f"{url}/healthz reporting a grading pool", interval=0.2, abort=exited)
        yield Server(url, link, instructor, process)
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        drain.join(timeout=10)
        out.close()


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    with serve(tmp_path_factory.mktemp("data")) as running:
        yield running


@pytest.fixture(scope="module")
def browser(server: Server) -> Iterator[Any]:
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture
def page(browser: Any, server: Server) -> Iterator[Any]:
    """A signed-in student's page (the demo student, through the printed link)."""
    context = browser.new_context(base_url=server.url)
    context.set_default_timeout(10_000)
    try:
        page = context.new_page()
        page.goto(server.link)
        assert page.url == f"{server.url}/"
        yield page
    finally:
        context.close()


def _submit_and_wait(page: Any) -> None:
    page.get_by_role("button", name="Submit").click()
    page.wait_for_url("**/results/*")
    page.wait_for_selector("#status:not([data-status=queued]):not([data-status=running])", timeout=GRADED)
    page.wait_for_load_state("load")


def test_the_assignment_page_shows_tasks_interface_form_and_csrf(page: Any) -> None:
    assert page.locator("h1").inner_text().startswith("Exercise 4")
    assert page.locator("#tasks tbody tr").count() == 5
    assert "ambient_color" in page.locator("#interface").inner_text()
    assert "0.1, 0.1, 0.1" in page.locator("#interface tr", has_text="ambient_color").inner_text()
    for label in ("Vertex shader (.vert)", "Fragment shader(s) (.frag)", ZIP_LABEL,
                  "Or paste your fragment shader"):
        assert page.get_by_label(label).count() == 1
    assert len(page.locator("input[name=csrf]").get_attribute("value")) == 64
    forged = page.request.post("/submit", multipart={"csrf": "0" * 64, "source": "void main() {}"})
    assert forged.status == 403


def test_a_correct_submission_gets_full_marks_with_images(page: Any) -> None:
    page.get_by_label("Vertex shader (.vert)").set_input_files(str(EXAMPLE / "phong.vert"))
    page.get_by_label("Fragment shader(s) (.frag)").set_input_files(
        [str(EXAMPLE / "phong.frag"), str(EXAMPLE / "blinn.frag")])
    _submit_and_wait(page)
    assert page.locator("#status").inner_text() == "graded"
    tasks = page.locator("section.task")
    assert tasks.count() == 5 and page.locator("section.task .failed").count() == 0
    for points in page.locator("section.task .points").all_inner_texts():
        got, full = points.split(" / ")
        assert got == full, points
    images = page.locator("figure img")
    assert images.count() >= 3 * tasks.count()
    # Every check passed: each is one closed line, and its images load only when it is opened.
    checks = page.locator("details.passed-check")
    assert checks.count() >= tasks.count() and page.locator("details.passed-check[open]").count() == 0
    assert set(images.evaluate_all("els => els.map(e => e.loading)")) == {"lazy"}
    assert page.evaluate("() => [...document.querySelectorAll('details.passed-check img')].some(i => i.complete"
                         " && i.naturalWidth > 0)") is False
    first = checks.first
    first.locator("summary").click()
    first.locator("figure img").first.scroll_into_view_if_needed()
    first.locator("figure img").last.scroll_into_view_if_needed()
    page.wait_for_function("el => [...el.querySelectorAll('figure img')].every(i => i.complete && i.naturalWidth > 0)",
                           arg=first.element_handle())
    assert first.locator("figure img").first.get_attribute("alt").startswith("your render")
    page.get_by_role("link", name="Back to the assignment").click()
    assert page.locator("#history tbody tr").count() >= 1


def test_a_syntax_error_is_shown_with_its_line_highlighted(page: Any) -> None:
    source = (EXAMPLE / "phong.frag").read_text().replace("out vec4 outColor;", "out vec4 outColor\nfloat x = ;")
    page.get_by_label("Or paste your fragment shader").fill(source)
    _submit_and_wait(page)
    assert page.locator("#status").inner_text() != "graded"
    location = page.locator("#messages li.error .location").first.inner_text()
    assert location.startswith("pasted.frag:"), location
    line = int(location.split(":")[1])
    marked = page.locator("pre.source span.error-line")
    assert marked.count() >= 1
    assert marked.first.get_attribute("data-line") == str(line)
    assert page.locator(f"pre.source span.line[data-line='{line}']").get_attribute("class") == "line error-line"


def test_script_in_a_comment_is_shown_as_text(page: Any) -> None:
    payload = "</script><script>window.pwned=1</script><img src=x onerror=window.pwned=2>"
    source = (EXAMPLE / "phong.frag").read_text().replace("#version 330 core", f"#version 330 core\n// {payload}")
    page.get_by_label("Or paste your fragment shader").fill(source)
    _submit_and_wait(page)
    assert page.evaluate("() => window.pwned") is None
    assert payload in page.locator("pre.source").first.inner_text()
    assert page.locator("pre.source script, pre.source img").count() == 0


def test_another_students_result_is_404(page: Any, browser: Any, server: Server) -> None:
    request = urllib.request.Request(f"{server.url}/api/v1/roster", method="POST",
                                     data=json.dumps({"students": [{"id": "bob", "name": "Bob"}]}).encode(),
                                     headers={"Authorization": f"Bearer {server.instructor}",
                                              "Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=10) as answer:
        bob_link = json.load(answer)[0]["link"]
    page.get_by_label("Or paste your fragment shader").fill((EXAMPLE / "phong.frag").read_text())
    page.get_by_role("button", name="Submit").click()
    page.wait_for_url("**/results/*")
    demo_result = page.url
    bob = browser.new_context()
    try:
        bob_page = bob.new_page()
        bob_page.goto(bob_link)
        answer = bob_page.goto(demo_result)
        assert answer is not None and answer.status == 404
        assert "No such submission" in bob_page.content()
        anonymous = browser.new_context()
        try:
            answer = anonymous.new_page().goto(demo_result)
            assert answer is not None and answer.status == 401
        finally:
            anonymous.close()
    finally:
        bob.close()


def test_starter_files_download_from_the_assignment_page(page: Any) -> None:
    starters = page.locator("#starter a")
    assert starters.count() == 3
    vertex = page.request.get(starters.nth(0).get_attribute("href"))
    assert vertex.status == 200 and "uniform mat4 matVP;" in vertex.text()
    fragment = page.request.get(starters.nth(1).get_attribute("href"))
    assert fragment.status == 200 and "uniform vec3 ambient_color;" in fragment.text()
    preset = page.request.get(starters.nth(2).get_attribute("href"))
    assert preset.status == 200 and preset.headers["content-type"] == "application/zip"
    with zipfile.ZipFile(io.BytesIO(preset.body())) as archive:
        project = ET.fromstring(archive.read("exercise4.sprj"))
        assert {"shaders/starter.vert", "shaders/starter.frag"} <= set(archive.namelist())
    variables = {v.get("name"): v for v in project.iter("variable")}
    assert variables["matVP"].get("system") == "ViewProjection"
    assert variables["camera_pos"].get("system") == "CameraPosition3"
    assert [value.text for value in variables["ambient_color"].iter("value")] == ["0.1", "0.1", "0.1"]


def test_a_failed_check_shows_its_values_a_hint_a_shadered_project_and_a_slider(page: Any) -> None:
    wrong = (EXAMPLE / "phong.frag").read_text().replace("reflect(-L, N)", "reflect(L, N)")
    assert wrong != (EXAMPLE / "phong.frag").read_text()
    page.get_by_label("Or paste your fragment shader").fill(wrong)
    page.get_by_label("and, optionally, your vertex shader").fill((EXAMPLE / "phong.vert").read_text())
    _submit_and_wait(page)
    assert page.locator("#status").inner_text() == "graded"
    assert "pasted.vert" in page.content() and "pasted.frag" in page.content()
    specular = page.locator("#task-specular")
    assert specular.locator("h3 .failed").count() == 1
    assert "reflect" in specular.locator(".hint").inner_text()
    failed_check = specular.locator(".check").first
    failed_check.locator("details.values summary").click()
    values = failed_check.locator("details.values").inner_text()
    assert "shininess" in values and "camera position" in values
    zip_link = failed_check.locator("a.shadered")
    answer = page.request.get(zip_link.get_attribute("href"))
    assert answer.status == 200 and answer.headers["content-type"] == "application/zip"
    with zipfile.ZipFile(io.BytesIO(answer.body())) as archive:
        assert any(name.endswith(".sprj") for name in archive.namelist())
    assert "orange" in page.locator("#diff-legend").inner_text()
    slider, flip = failed_check.locator("[data-slider]"), failed_check.locator("[data-flip]")
    top = failed_check.locator(".compare-top")
    slider.fill("20")
    assert "80%" in top.evaluate("e => e.style.clipPath")
    flip.press("Enter")  # keyboard: the flip is a real button
    assert flip.get_attribute("aria-pressed") == "true"
    assert "100%" in top.evaluate("e => e.style.clipPath")
    assert page.locator("#task-ambient h3 .passed").count() == 1


def _sign_in(browser: Any, server: Server) -> Any:
    context = browser.new_context(base_url=server.url)
    context.set_default_timeout(10_000)
    page = context.new_page()
    page.goto("/instructor")
    assert "/instructor/login" in page.url
    page.get_by_label("Instructor token").fill("sg_not-a-token")
    page.get_by_role("button", name="Sign in").click()
    assert "not valid" in page.locator("#login-error").inner_text()
    page.get_by_label("Instructor token").fill(server.instructor)
    page.get_by_role("button", name="Sign in").click()
    page.wait_for_url(f"{server.url}/instructor")
    return page


def test_an_instructor_signs_in_sees_the_class_and_regrades(browser: Any, server: Server) -> None:
    page = _sign_in(browser, server)
    try:
        row = page.locator("#class tbody tr[data-student=demo]")
        assert row.count() == 1
        assert int(row.locator("td").nth(2).inner_text().split()[0]) >= 3  # the submissions of the tests above
        assert row.locator("td.best").inner_text().strip() == "5"
        forged = page.request.post("/instructor/regrade", multipart={"csrf": "0" * 64})
        assert forged.status == 403
        row.locator("td.latest a").click()
        page.wait_for_url("**/instructor/submissions/*")
        assert page.locator("#result-student").inner_text() == "demo"
        assert page.locator("#gradings tbody tr").count() == 1
        page.get_by_role("button", name="Regrade this submission").click()
        page.wait_for_selector("#status:not([data-status=queued]):not([data-status=running])", timeout=GRADED)
        page.wait_for_load_state("load")
        assert page.locator("#gradings tbody tr").count() == 2
        assert page.locator("figure img").count() > 0
        opened = page.locator("details.passed-check").first
        opened.locator("summary").click()
        opened.locator("figure img").last.scroll_into_view_if_needed()
        page.wait_for_function("el => [...el.querySelectorAll('figure img')].every(i => i.naturalWidth > 0)",
                               arg=opened.element_handle())
        page.get_by_role("link", name="Back to the class").click()
        grades = page.request.get(page.get_by_role("link", name="best (CSV)").get_attribute("href"))
        assert grades.status == 200 and "demo" in grades.text()
    finally:
        page.context.close()


def test_an_instructor_sets_rules_imports_a_roster_and_manages_tokens(browser: Any, server: Server) -> None:
    page = _sign_in(browser, server)
    try:
        page.get_by_label("Due (UTC)").fill("2020-01-01T00:00")
        page.get_by_label("Late submissions").select_option("penalty")
        page.get_by_label("Penalty per started day late (% of the score)").fill("10")
        page.get_by_role("button", name="Save the rules").click()
        assert "rules are saved" in page.locator("#notice").inner_text()
        row = page.locator("#class tbody tr[data-student=demo]")
        late = row.locator(".late").inner_text()
        assert "day(s) late" in late  # years late: the whole score of the latest submission is lost
        assert row.locator("td.latest").inner_text().strip() == "0"
        assert row.locator("td.best").inner_text().strip() == "0"
        page.get_by_label("Late submissions").select_option("none")
        page.get_by_label("Due (UTC)").fill("")
        page.get_by_role("button", name="Save the rules").click()
        assert page.locator("#class tbody tr[data-student=demo] .late").count() == 0

        page.get_by_role("link", name="Roster").click()
        page.get_by_label("Or paste it").fill("id,name\ncarol,Carol <b>C</b>\n")
        page.get_by_role("button", name="Import").click()
        link = page.locator("#links .secret").inner_text()
        assert "/s/" in link and "<b>" in page.locator("#links").inner_text()  # the name is shown as text
        assert page.locator("#students tbody tr", has_text="carol").count() == 1

        page.get_by_role("link", name="Tokens").click()
        page.get_by_label("Name").fill("canvas")
        page.get_by_label("Role").select_option("lms")
        page.get_by_role("button", name="Create token").click()
        secret = page.locator("#token-secret").inner_text()
        assert secret.startswith("sg_")
        me = page.request.get("/api/v1/me", headers={"Authorization": f"Bearer {secret}"})
        assert me.json()["role"] == "lms"
        asked: list[str] = []
        page.once("dialog", lambda dialog: (asked.append(dialog.message), dialog.accept()))
        page.get_by_role("button", name="Revoke token canvas").click()
        assert page.locator("#notice").inner_text().startswith("The token is revoked")
        assert "canvas" in asked[0] and "this very session" not in asked[0]
        assert page.locator("#tokens tr", has_text="canvas").inner_text().count("revoked") == 1
        me = page.request.get("/api/v1/me", headers={"Authorization": f"Bearer {secret}"})
        assert me.status == 401

        page.get_by_role("link", name="Webhooks").click()
        assert page.locator("#deliveries").count() == 1
        page.get_by_role("button", name="Sign out").click()
        page.goto("/instructor")
        assert "/instructor/login" in page.url
    finally:
        page.context.close()


def test_a_zipped_shadered_project_is_graded_from_the_form(page: Any, tmp_path: Path) -> None:
    project = ROOT / "tests" / "corpus" / "correct" / "sprj_project"
    archive = tmp_path / "Lighting.zip"
    with zipfile.ZipFile(archive, "w") as out:
        for path in sorted(project.rglob("*")):
            if path.is_file() and path.name != "expect.toml":
                out.write(path, f"Lighting/{path.relative_to(project)}")
    page.get_by_label(ZIP_LABEL).set_input_files(str(archive))
    _submit_and_wait(page)
    assert page.locator("#status").inner_text() == "graded"
    for task in ("ambient", "diffuse", "specular"):
        assert page.locator(f"#task-{task} h3 .passed").count() == 1, task
    shown = page.locator("pre.source").evaluate_all("els => els.map(e => e.getAttribute('aria-label'))")
    # The shaders of the graded pass, shown as pasted ones are (the project's marker pass is not graded).
    assert {"LightingVS.glsl", "LightingPS.glsl"} <= {Path(name).name for name in shown}, shown


_ATTACK = """<!doctype html><title>waiting</title><script>
const data = new FormData();
data.append("files", new Blob(["void main() {}"]), "x.frag");
fetch("%s/api/v1/submissions", {method: "POST", body: data, credentials: "include", mode: "no-cors"})
  .then(() => { document.title = "sent"; }, () => { document.title = "failed"; });
</script>"""


def test_a_page_on_a_sibling_port_cannot_spend_a_students_attempt(page: Any, server: Server) -> None:
    class Attack(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            body = (_ATTACK % server.url).encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: Any) -> None:
            pass

    def count() -> int:
        request = urllib.request.Request(f"{server.url}/api/v1/submissions?student=demo&limit=500",
                                         headers={"Authorization": f"Bearer {server.instructor}"})
        with urllib.request.urlopen(request, timeout=10) as answer:
            return len(json.load(answer))

    before = count()
    with http.server.ThreadingHTTPServer(("127.0.0.1", 0), Attack) as attacker:
        threading.Thread(target=attacker.serve_forever, daemon=True).start()
        try:
            # Same site (127.0.0.1), another origin (port): the browser sends the student's Lax cookie along.
            page.goto(f"http://127.0.0.1:{attacker.server_address[1]}/")
            page.wait_for_function("() => document.title !== 'waiting'")
            assert page.title() == "sent"  # the request went out with the cookie, as in the attack run
        finally:
            attacker.shutdown()
    assert count() == before
