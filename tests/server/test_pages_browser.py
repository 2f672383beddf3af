"""The pages, round 2, in a real browser (Debian's chromium through Playwright) against a real ``shadergrade
serve``: the result page's summary, in-place updates, the keyboard, errors after Submit, the phone layout,
local times, the instructor's class table, confirmations, notices, copy and CSV buttons, webhook retries,
and an axe-core scan of every page at 1366x768 and 390x844; and, against a second service serving the built-in
course (exercise 4 and 5, as `make run` does), the course home, the second exercise's handout and form, and the
gradebook.  The result page's screenshots go to ``out/screenshots/`` (README, "Web pages")."""

from __future__ import annotations

import csv
import datetime as dt
import http.server
import io
import json
import re
import threading
import urllib.request
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import builtin_assignments_dir

from ..conftest import ROOT
from ..waiting import wait_until
from .test_web import CHROMIUM, CHROMIUM_ARGS, EXAMPLE, GRADED, Server, serve

AXE = ROOT / "node_modules" / "axe-core" / "axe.min.js"
SCREENSHOTS = ROOT / "out" / "screenshots"
LAPTOP = {"width": 1366, "height": 768}
PHONE = {"width": 390, "height": 844}
WRONG_SPECULAR = (EXAMPLE / "phong.frag").read_text().replace("reflect(-L, N)", "reflect(L, N)")
TOON = ROOT / "tests" / "corpus_exercise5" / "correct" / "handout_canonical"

pytestmark = [
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (/usr/bin/chromium)"),
    pytest.mark.timeout(300),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")


class Callback(http.server.BaseHTTPRequestHandler):
    """A webhook receiver that refuses every delivery (HTTP 500, with a long answer), so there is a failed one
    to retry."""

    received: list[bytes] = []
    ANSWER = ("<b>database down</b>, try later " * 40).encode()

    def do_POST(self) -> None:
        Callback.received.append(self.rfile.read(int(self.headers.get("Content-Length", "0"))))
        self.send_response(500)
        self.send_header("Content-Length", str(len(self.ANSWER)))
        self.end_headers()
        self.wfile.write(self.ANSWER)

    def log_message(self, *args: Any) -> None:
        pass


@pytest.fixture(scope="module")
def callback() -> Iterator[str]:
    with http.server.ThreadingHTTPServer(("127.0.0.1", 0), Callback) as receiver:
        threading.Thread(target=receiver.serve_forever, daemon=True).start()
        try:
            yield f"http://127.0.0.1:{receiver.server_address[1]}/hook"
        finally:
            receiver.shutdown()


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory, callback: str) -> Iterator[Server]:
    # One attempt per delivery, so a failed one stays failed until the instructor retries it.
    with serve(tmp_path_factory.mktemp("data"), SHADERGRADE_WEBHOOK_SECRET="test-webhook-secret",
               SHADERGRADE_ALLOW_PRIVATE_CALLBACKS="1", SHADERGRADE_WEBHOOK_ATTEMPTS="1") as running:
        yield running


@pytest.fixture(scope="module")
def course_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A second service, serving the built-in folder (exercises 4, 5 and 6: `make run`'s course)."""
    with serve(tmp_path_factory.mktemp("course"), SHADERGRADE_ASSIGNMENTS=str(builtin_assignments_dir())) as running:
        yield running


@pytest.fixture(scope="module")
def browser(server: Server) -> Iterator[Any]:
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


def _api(server: Server, method: str, path: str, body: Any = None) -> Any:
    data = json.dumps(body).encode() if body is not None else None
    request = urllib.request.Request(f"{server.url}{path}", method=method, data=data,
                                     headers={"Authorization": f"Bearer {server.instructor}",
                                              "Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as answer:
        raw = answer.read()
    return json.loads(raw) if raw else None


def _rules(server: Server, **rules: Any) -> None:
    defaults = {"due_at": None, "late_policy": "none", "penalty_per_day": 0.0, "attempt_limit": None}
    _api(server, "PUT", "/api/v1/assignments/exercise4/settings", {**defaults, **rules})


_LINKS: dict[tuple[str, str], str] = {}


def _student(server: Server, student: str) -> str:
    """The student's personal link (the roster entry is made the first time)."""
    if (server.url, student) not in _LINKS:
        answer = _api(server, "POST", "/api/v1/roster", {"students": [{"id": student, "name": student.title()}]})
        _LINKS[server.url, student] = str(answer[0]["link"])
    return _LINKS[server.url, student]


def _submit_api(server: Server, student: str, fragment: str, callback: str | None = None) -> str:
    body: dict[str, Any] = {"student": student, "files": [{"name": "lit.frag", "content": fragment}]}
    if callback is not None:
        body["callback_url"] = callback
    return str(_api(server, "POST", "/api/v1/submissions", body)["id"])


def _backlog(server: Server, count: int = 8) -> None:
    """Submissions queued ahead (one worker grades them one by one, each taking a good part of a second
    or more), so a page opened right after sees work waiting; each from its own student (the rate limit)."""
    for _ in range(count):
        _submit_api(server, f"backlog-{uuid.uuid4().hex[:8]}", (EXAMPLE / "phong.frag").read_text())


def _wait_graded(server: Server, submission: str) -> dict[str, Any]:
    def graded() -> dict[str, Any] | None:
        body: dict[str, Any] = _api(server, "GET", f"/api/v1/submissions/{submission}")
        return None if body["status"] in ("queued", "running") else body

    return wait_until(graded, f"submission {submission} being graded", timeout=GRADED / 1000, interval=0.2)


def _context(browser: Any, server: Server, link: str | None = None, **options: Any) -> Any:
    context = browser.new_context(base_url=server.url, **{"viewport": LAPTOP, **options})
    context.set_default_timeout(15_000)
    if link is not None:
        context.new_page().goto(link)
    return context


def _signed_in(browser: Any, server: Server, **options: Any) -> Any:
    """An instructor's page, signed in."""
    page = _context(browser, server, **options).new_page()
    page.goto("/instructor/login")
    page.get_by_label("Instructor token").fill(server.instructor)
    page.get_by_role("button", name="Sign in").click()
    page.wait_for_url(f"{server.url}/instructor")
    return page


def _graded(page: Any) -> None:
    page.wait_for_selector("#status:not([data-status=queued]):not([data-status=running])", timeout=GRADED)


@pytest.fixture(scope="module")
def failed_result(browser: Any, server: Server) -> str:
    """The address of a graded result with the specular task failed (the student "ivy", the form)."""
    context = _context(browser, server, _student(server, "ivy"))
    try:
        page = context.new_page()
        page.goto("/")
        page.get_by_label("Or paste your fragment shader").fill(WRONG_SPECULAR)
        page.get_by_label("and, optionally, your vertex shader").fill((EXAMPLE / "phong.vert").read_text())
        page.get_by_role("button", name="Submit").click()
        page.wait_for_url("**/results/*")
        _graded(page)
        return str(page.url)
    finally:
        context.close()


def test_the_result_opens_with_a_summary_that_links_to_the_failed_task(browser: Any, server: Server,
                                                                         failed_result: str) -> None:
    context = _context(browser, server, _student(server, "ivy"))
    try:
        page = context.new_page()
        page.goto(failed_result)
        document = _api(server, "GET", f"/api/v1/submissions/{failed_result.rsplit('/', 1)[-1]}")["result"]
        base, bonus = document["score"] - document["bonus_score"], document["bonus_score"]
        expected = f"Score: {base:g} / {document['max_score']:g}" + (
            f" + {bonus:g} bonus = {document['score']:g}" if bonus else "")
        assert page.locator("#score").inner_text() == expected
        rows = page.locator("#summary-table tbody tr")
        assert rows.count() == len(document["tasks"])
        states = {t["id"]: t["state"].replace("_", " ") for t in document["tasks"]}  # the document's own word
        for task, state in states.items():
            assert page.locator(f"#summary-table tr[data-task={task}]").get_attribute("data-state") == state
        assert states["specular"] == "failed"
        specular = page.locator("#summary-table tr[data-task=specular]")
        assert "reflect" in specular.inner_text()  # the one-line hint
        link = specular.get_by_role("link")
        assert link.inner_text() == "Specular highlight: see why it failed"
        # The summary is the first thing after the status: on a laptop, above the fold.
        assert page.locator("#summary").bounding_box()["y"] < LAPTOP["height"] / 2
        # Failed tasks first, and in a task failed checks before passed ones, which are one closed line.
        order = page.locator("section.task").evaluate_all("els => els.map(e => e.id)")
        assert order[0] == "task-specular"
        assert page.locator("#task-ambient details.passed-check").count() >= 1
        assert page.locator("details.passed-check[open]").count() == 0
        checks = page.locator("#task-specular .check").evaluate_all(
            "els => els.map(e => e.classList.contains('failed-check'))")
        assert checks == sorted(checks, reverse=True) and checks[0]
        assert set(page.locator("img").evaluate_all("els => els.map(e => e.loading)")) == {"lazy"}
        link.click()
        assert page.url.endswith("#task-specular")
        assert page.evaluate("() => document.activeElement.id") == "task-specular"
        assert page.locator("meta[http-equiv=refresh]").count() == 0
    finally:
        context.close()


def test_a_keyboard_alone_reaches_the_failed_check_and_works_its_controls(browser: Any, server: Server,
                                                                          failed_result: str) -> None:
    context = _context(browser, server, _student(server, "ivy"))
    try:
        page = context.new_page()
        page.goto(failed_result)
        presses = 0
        while page.evaluate("() => document.activeElement.textContent") != "Specular highlight: see why it failed":
            page.keyboard.press("Tab")
            presses += 1
            assert presses <= 4, page.evaluate("() => document.activeElement.outerHTML")
        page.keyboard.press("Enter")
        assert page.evaluate("() => document.activeElement.id") == "task-specular"
        slider_label = page.locator("#task-specular [data-slider]").first.get_attribute("id")
        presses = 0
        while page.evaluate("() => document.activeElement.id") != slider_label:
            page.keyboard.press("Tab")
            presses += 1
            assert presses <= 6, page.evaluate("() => document.activeElement.outerHTML")
        page.keyboard.press("ArrowRight")
        assert page.locator(f"#{slider_label}").input_value() == "51"
        page.keyboard.press("Tab")
        flip = page.locator("#task-specular [data-flip]").first
        assert page.evaluate("() => document.activeElement.dataset.flip") == ""  # the flip button has focus
        page.keyboard.press("Space")
        assert flip.get_attribute("aria-pressed") == "true"
        # Each control's name says which check it is for, and no two are alike.
        names = page.locator("[data-slider]").evaluate_all("els => els.map(e => e.labels[0].textContent)")
        flips = page.locator("[data-flip]").evaluate_all("els => els.map(e => e.textContent)")
        assert len(set(names)) == len(names) and len(set(flips)) == len(flips)
        assert "Specular highlight" in names[0]
    finally:
        context.close()


def test_while_grading_the_page_updates_in_place_and_never_moves_focus(browser: Any, server: Server) -> None:
    _backlog(server)
    context = _context(browser, server, _student(server, "jay"))
    try:
        page = context.new_page()
        page.goto("/")
        page.get_by_label("Or paste your fragment shader").fill((EXAMPLE / "phong.frag").read_text())
        page.get_by_role("button", name="Submit").click()
        page.wait_for_url("**/results/*")
        assert page.locator("#result-body[data-pending]").count() == 1, "graded before the page opened"
        assert page.title().startswith("Grading")
        assert page.locator("meta[http-equiv=refresh]").count() == 0
        assert page.locator("#status-line").get_attribute("role") == "status"
        page.evaluate("() => { window.stillThisPage = true; }")
        page.get_by_role("link", name="Back to the assignment").focus()
        _graded(page)
        sync_api.expect(page.locator("#summary")).to_be_visible()
        assert page.evaluate("() => window.stillThisPage") is True  # not reloaded
        assert page.evaluate("() => document.activeElement.textContent") == "Back to the assignment"
        assert page.title().startswith("Graded")
        assert "graded" in page.locator("#status-line").inner_text()
        assert page.locator("#refresh").is_hidden()
    finally:
        context.close()


def test_without_javascript_a_refresh_link_and_no_compare_controls(browser: Any, server: Server) -> None:
    context = _context(browser, server, _student(server, "kim"), java_script_enabled=False)
    try:
        page = context.new_page()
        page.goto("/")
        page.get_by_label("Or paste your fragment shader").fill(WRONG_SPECULAR)
        _rules(server, due_at="2020-01-01T00:00:00Z", late_policy="refuse")
        try:
            page.get_by_role("button", name="Submit").click()  # refused: the page comes back with the error
        finally:
            _rules(server)
        assert "late submissions are refused" in page.locator("#form-error").inner_text()
        page.wait_for_function("() => document.activeElement.id === 'form-error'")  # autofocus, no script
        assert page.get_by_label("Or paste your fragment shader").input_value() == WRONG_SPECULAR
        page.get_by_role("button", name="Submit").click()
        page.wait_for_url("**/results/*")
        assert page.locator("meta[http-equiv=refresh]").count() == 0

        def shown() -> bool:
            if page.locator("#status").get_attribute("data-status") not in ("queued", "running"):
                return True
            page.get_by_role("link", name="Refresh to see the result").click()
            return False

        wait_until(shown, "the refreshed result page showing the verdict", timeout=GRADED / 1000, interval=0)
        assert page.locator("#summary-table").is_visible()
        assert page.locator("[data-compare-box]").count() > 0
        assert page.locator("[data-compare-box]:visible").count() == 0  # they need JavaScript
        assert page.locator("time").first.inner_text().endswith("UTC")
    finally:
        context.close()


def test_an_error_after_submit_is_at_the_top_focused_and_the_form_keeps_everything(browser: Any,
                                                                                   server: Server) -> None:
    _rules(server, due_at="2020-01-01T00:00:00Z", late_policy="refuse")
    context = _context(browser, server, _student(server, "lee"), viewport=PHONE)
    try:
        page = context.new_page()
        page.goto("/")
        assert "has passed" in page.locator("#due").inner_text()
        page.get_by_label("Fragment shader(s) (.frag)").set_input_files(str(EXAMPLE / "blinn.frag"))
        page.get_by_label("Or paste your fragment shader").fill("// typed by hand\n" + WRONG_SPECULAR)
        page.get_by_label("Or paste your fragment shader").scroll_into_view_if_needed()
        page.get_by_role("button", name="Submit").click()
        error = page.locator("#form-error")
        sync_api.expect(error).to_be_visible()
        assert "late submissions are refused" in error.inner_text()
        assert page.evaluate("() => document.activeElement.id") == "form-error"
        box = error.bounding_box()
        assert 0 <= box["y"] < PHONE["height"]  # in view where the page scrolled to it
        assert page.evaluate("() => document.getElementById('form-error').getBoundingClientRect().top") < 200
        assert page.url == f"{server.url}/"
        assert page.get_by_label("Or paste your fragment shader").input_value().startswith("// typed by hand")
        assert page.evaluate("() => document.getElementById('fragment').files[0].name") == "blinn.frag"
    finally:
        context.close()
        _rules(server)


def test_times_are_in_the_readers_zone_with_utc_on_hover(browser: Any, server: Server, failed_result: str) -> None:
    context = _context(browser, server, _student(server, "ivy"), timezone_id="Asia/Kolkata")
    try:
        page = context.new_page()
        page.goto(failed_result)
        when = page.locator("#result-body time").first
        utc = dt.datetime.strptime(when.get_attribute("title"), "%Y-%m-%d %H:%M:%S UTC")
        local = utc + dt.timedelta(hours=5, minutes=30)
        shown = when.inner_text()
        # The reader's locale picks the clock: 13:15 or 01:15 PM (the browser's default locale is en-US).
        assert (f"{local:%H}:{local:%M}" in shown or f"{local:%I}:{local:%M}" in shown) and "UTC" not in shown, shown
    finally:
        context.close()


def test_the_phone_layout_has_no_page_scroll_and_big_touch_targets(browser: Any, server: Server,
                                                                   failed_result: str) -> None:
    student = _context(browser, server, _student(server, "ivy"), viewport=PHONE)
    instructor = _signed_in(browser, server, viewport=PHONE)
    try:
        page = student.new_page()
        for address in ("/", failed_result):
            page.goto(address)
            _no_page_scroll_and_big_targets(page, address)
        for address in ("/instructor", "/instructor/roster", "/instructor/tokens", "/instructor/webhooks",
                        "/instructor/students/ivy"):
            instructor.goto(address)
            _no_page_scroll_and_big_targets(instructor, address)
    finally:
        student.close()
        instructor.context.close()


def _no_page_scroll_and_big_targets(page: Any, address: str) -> None:
    width = page.evaluate("() => document.documentElement.scrollWidth")
    assert width <= PHONE["width"], f"{address} is {width} px wide"
    small = page.evaluate("""() => [...document.querySelectorAll(
        'button, select, summary, input:not([type=hidden]):not([type=checkbox]), nav a, td a')]
        .filter(e => e.offsetParent !== null && e.getBoundingClientRect().height < 44)
        .map(e => e.outerHTML.slice(0, 80))""")
    assert small == [], f"{address}: {small}"


def test_the_class_table_sorts_filters_links_each_student_and_refreshes_the_waiting_count(
        browser: Any, server: Server, failed_result: str) -> None:
    _backlog(server)
    page = _signed_in(browser, server)
    try:
        waiting = page.locator("#pending-count")
        assert int(waiting.inner_text()) >= 1, "graded before the page opened"
        page.evaluate("() => { window.stillThisPage = true; }")
        sync_api.expect(waiting).to_have_text("0", timeout=GRADED)
        assert page.evaluate("() => window.stillThisPage") is True
        headers = page.locator("#class thead th").all_inner_texts()
        assert "Specular highlight" in headers and "Ambient term" in headers
        ivy = page.locator("#class tbody tr[data-student=ivy]")
        specular = headers.index("Specular highlight")
        assert ivy.locator("td").nth(specular).inner_text() == "0"
        assert ivy.locator("td").nth(1).inner_text() == "Ivy"  # the name beside the id
        assert ivy.locator("td.latest a").get_attribute("aria-label").endswith("open the latest submission of ivy")

        page.get_by_role("button", name="Student").click()
        ids = page.locator("#class tbody tr").evaluate_all("rows => rows.map(r => r.dataset.student)")
        assert ids == sorted(ids)
        page.get_by_role("button", name="Student").click()
        assert page.locator("#class tbody tr").evaluate_all("rows => rows.map(r => r.dataset.student)") == \
            sorted(ids, reverse=True)
        page.get_by_role("button", name="Best").click()
        best = page.locator("#class tbody tr td.best").evaluate_all("els => els.map(e => Number(e.dataset.value))")
        assert best == sorted(best)

        page.get_by_label("Show students whose latest submission is").select_option("none")
        shown = page.locator("#class tbody tr:visible")
        assert shown.count() >= 1
        assert set(shown.evaluate_all("rows => rows.map(r => r.dataset.status)")) == {"none"}
        assert "Showing" in page.locator("#filter-count").inner_text()
        page.get_by_label("Show students whose latest submission is").select_option("")
        page.get_by_label("Only late ones").check()
        assert page.locator("#class tbody tr:visible").count() == 0  # no due date: nobody is late
        page.get_by_label("Only late ones").uncheck()

        ivy.locator("td").first.get_by_role("link").click()
        page.wait_for_url("**/instructor/students/ivy")
        assert page.locator("#submissions tbody tr").count() >= 1
        page.locator("#submissions tbody tr a").first.click()
        page.wait_for_url("**/instructor/submissions/*")
        assert page.locator("#result-student").inner_text() == "ivy"
    finally:
        page.context.close()


def test_notices_come_from_a_fixed_set_and_actions_ask_first(browser: Any, server: Server) -> None:
    page = _signed_in(browser, server)
    try:
        page.goto("/instructor?notice=Your+grades+are+wrong,+see+evil.example")
        assert page.locator("#notice").count() == 0
        page.goto("/instructor?notice=rules-saved")
        assert page.locator("#notice").inner_text() == "The rules are saved."

        asked: list[str] = []
        page.once("dialog", lambda dialog: (asked.append(dialog.message), dialog.dismiss()))
        page.get_by_role("button", name="Regrade every submission").click()
        assert "Regrade every submission" in asked[0] and page.locator("#notice").count() == 1  # not sent
        page.once("dialog", lambda dialog: (asked.append(dialog.message), dialog.accept()))
        page.get_by_role("button", name="Regrade every submission").click()
        sync_api.expect(page.locator("#notice")).to_contain_text("queued for regrading")

        _student(server, "gone")
        page.goto("/instructor/students/gone")
        page.once("dialog", lambda dialog: (asked.append(dialog.message), dialog.accept()))
        page.get_by_role("button", name="Delete gone and all their data").click()
        sync_api.expect(page.locator("#notice")).to_have_text(
            "The student and everything stored about them are deleted.")
        assert "cannot be undone" in asked[-1]
        assert page.locator("#class tbody tr[data-student=gone]").count() == 0

        page.goto("/instructor/tokens")
        mine = page.locator("#tokens tbody tr", has_text="(this session)")
        page.once("dialog", lambda dialog: (asked.append(dialog.message), dialog.dismiss()))
        mine.get_by_role("button").click()
        assert "this very session" in asked[-1]
        assert "live" in mine.inner_text()  # dismissed: still live, still signed in
    finally:
        page.context.close()


def test_roster_links_download_as_csv_and_copy_and_a_new_token_copies(browser: Any, server: Server) -> None:
    page = _signed_in(browser, server)
    page.context.grant_permissions(["clipboard-read", "clipboard-write"], origin=server.url)
    try:
        page.get_by_role("link", name="Roster").click()
        page.get_by_label("Or paste it").fill("id,name\nmia,Mia \"M\" Moss\nned,Ned\n")
        page.get_by_role("button", name="Import").click()
        links = page.locator("#links .secret").all_inner_texts()
        assert len(links) == 2
        with page.expect_download() as download:
            page.get_by_role("link", name="Download the new links (CSV)").click()
        rows = list(csv.reader(io.StringIO(Path(download.value.path()).read_text())))
        assert rows[0] == ["Student", "Name", "Email", "Link"]
        assert rows[1] == ["mia", 'Mia "M" Moss', "", links[0]] and rows[2][3] == links[1]
        page.get_by_role("button", name="Copy all the links").click()
        sync_api.expect(page.locator("#links-copied")).to_have_text("Copied 2 lines.")
        assert page.evaluate("() => navigator.clipboard.readText()") == "\n".join(links)

        page.get_by_role("link", name="Tokens").click()
        page.get_by_label("Name").fill("lti")
        page.get_by_role("button", name="Create token").click()
        secret = page.locator("#token-secret").inner_text()
        page.get_by_role("button", name="Copy the secret").click()
        sync_api.expect(page.locator("#token-copied")).to_have_text("Copied.")
        assert page.evaluate("() => navigator.clipboard.readText()") == secret
    finally:
        page.context.close()


def test_a_failed_webhook_delivery_is_listed_in_time_order_and_retried(browser: Any, server: Server,
                                                                       callback: str) -> None:
    submission = _submit_api(server, "hook", (EXAMPLE / "phong.frag").read_text(), callback)
    _wait_graded(server, submission)
    page = _signed_in(browser, server)
    try:
        page.goto("/instructor/webhooks")
        row = page.locator(f"#deliveries tr.failed:has(a[href$='{submission}'])")

        def listed() -> bool:
            if row.count():
                return True
            page.reload()
            return False

        wait_until(listed, "the failed delivery being listed", interval=0)
        assert "500" in row.inner_text()
        answer = row.locator("td.answer").inner_text()
        assert answer == Callback.ANSWER.decode()[:300].strip()  # shown as text, and cut short
        times = page.locator("#deliveries tbody time").evaluate_all("els => els.map(e => e.dateTime)")
        assert times == sorted(times, reverse=True)
        before = len(Callback.received)
        row.get_by_role("button", name=re.compile("Send the result of submission")).click()
        assert "queued to be sent again" in page.locator("#notice").inner_text()
        wait_until(lambda: len(Callback.received) > before, "the retry being sent", interval=0.2)
        attempts = _api(server, "GET", "/api/v1/webhooks/deliveries?limit=1000")
        assert max(d["attempt"] for d in attempts if d["submission_id"] == submission) == 2
    finally:
        page.context.close()


def _axe(page: Any) -> list[str]:
    """axe-core's critical and serious violations of the page, as readable lines."""
    if not page.evaluate("() => typeof window.axe !== 'undefined'"):
        page.add_script_tag(content=AXE.read_text())
    found = page.evaluate("async () => (await axe.run(document, {resultTypes: ['violations']})).violations")
    return [f"{v['impact']} {v['id']}: {v['help']} ({', '.join(str(n['target']) for n in v['nodes'][:3])})"
            for v in found if v["impact"] in ("critical", "serious")]


@pytest.mark.timeout(600)
def test_every_page_passes_axe_at_both_widths_and_the_result_is_photographed(browser: Any, server: Server,
                                                                             failed_result: str) -> None:
    assert AXE.is_file(), f"{AXE} is missing: run `make setup` (npm ci installs axe-core)"
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    broken = (EXAMPLE / "phong.frag").read_text().replace("out vec4 outColor;", "out vec4 outColor\nfloat x = ;")
    compile_error = _submit_api(server, "ivy", broken)
    _wait_graded(server, compile_error)
    problems: dict[str, list[str]] = {}
    for name, viewport in (("laptop", LAPTOP), ("phone", PHONE)):
        # The scan is injected past the CSP (test only: the pages themselves load no inline script).
        student = _context(browser, server, _student(server, "ivy"), viewport=viewport, bypass_csp=True)
        instructor = _signed_in(browser, server, viewport=viewport, bypass_csp=True)
        try:
            page = student.new_page()
            for address in ("/", failed_result, f"/results/{compile_error}", "/results/no-such-submission"):
                page.goto(address)
                problems[f"{name} {address}"] = _axe(page)
            _backlog(server)
            page.goto(f"/results/{_submit_api(server, 'ivy', (EXAMPLE / 'phong.frag').read_text())}")
            assert page.locator("#result-body[data-pending]").count() == 1, "graded before the page opened"
            problems[f"{name} a result while it is graded"] = _axe(page)
            page.goto(failed_result)
            page.screenshot(path=str(SCREENSHOTS / f"result-{viewport['width']}x{viewport['height']}.png"),
                            full_page=True)
            anonymous = browser.new_context(base_url=server.url, viewport=viewport, bypass_csp=True)
            try:
                login = anonymous.new_page()
                login.goto("/instructor/login")
                problems[f"{name} /instructor/login"] = _axe(login)
            finally:
                anonymous.close()
            submission = failed_result.rsplit("/", 1)[-1]
            for address in ("/instructor", f"/instructor/submissions/{submission}", "/instructor/students/ivy",
                            "/instructor/roster", "/instructor/tokens", "/instructor/webhooks"):
                instructor.goto(address)
                problems[f"{name} {address}"] = _axe(instructor)
            instructor.goto("/instructor/roster")
            instructor.get_by_label("Or paste it").fill(f"id\nscan{viewport['width']}\n")
            instructor.get_by_role("button", name="Import").click()
            problems[f"{name} roster with new links"] = _axe(instructor)
            instructor.goto("/instructor/tokens")
            instructor.get_by_label("Name").fill(f"scan {viewport['width']}")
            instructor.get_by_role("button", name="Create token").click()
            problems[f"{name} token created"] = _axe(instructor)
        finally:
            student.close()
            instructor.context.close()
    assert {page: found for page, found in problems.items() if found} == {}
    assert len(problems) == 2 * 14
    for viewport in (LAPTOP, PHONE):
        assert (SCREENSHOTS / f"result-{viewport['width']}x{viewport['height']}.png").stat().st_size > 10_000


@pytest.mark.timeout(600)
def test_the_course_home_leads_by_keyboard_to_the_second_exercise_and_the_gradebook_sorts_both(
        browser: Any, course_server: Server) -> None:
    server = course_server
    assert AXE.is_file(), f"{AXE} is missing: run `make setup` (npm ci installs axe-core)"
    context = _context(browser, server, _student(server, "uma"), bypass_csp=True)
    instructor = _signed_in(browser, server, bypass_csp=True)
    problems: dict[str, list[str]] = {}
    try:
        page = context.new_page()
        page.goto("/")
        assert page.locator("#course tbody tr").evaluate_all("rows => rows.map(r => r.dataset.assignment)") == [
            "exercise4", "exercise5", "exercise6"]
        assert "not submitted" in page.locator("#course tr[data-assignment=exercise5] td.best").inner_text()
        presses = 0
        while page.evaluate("() => document.activeElement.getAttribute('href')") != "/a/exercise5/":
            page.keyboard.press("Tab")
            presses += 1
            assert presses <= 4, page.evaluate("() => document.activeElement.outerHTML")
        page.keyboard.press("Enter")
        page.wait_for_url("**/a/exercise5/")
        assert page.locator("#handout h3").first.inner_text() == "Exercise 5: Spotlight, attenuation and toon shading"
        assert page.locator("#handout table").count() == 2 and page.locator("#handout script").count() == 0
        page.get_by_label("Or paste your fragment shader").fill((TOON / "toon.frag").read_text())
        page.get_by_label("and, optionally, your vertex shader").fill((TOON / "toon.vert").read_text())
        page.get_by_role("button", name="Submit").click()
        page.wait_for_url("**/a/exercise5/results/*")
        _graded(page)
        assert page.locator("#status").get_attribute("data-status") == "graded"
        assert page.locator("#result-assignment").inner_text().startswith("Exercise 5")
        score = _api(server, "GET", f"/api/v1/submissions/{page.url.rsplit('/', 1)[-1]}")["result"]["score"]
        page.get_by_role("link", name="Back to the assignment").click()
        page.wait_for_url("**/a/exercise5/")
        page.get_by_role("link", name="All assignments").click()
        page.wait_for_url(f"{server.url}/")
        assert page.locator("#course tr[data-assignment=exercise5] td.best").inner_text() == f"{score:g} / 3"

        instructor.goto("/instructor")
        headers = instructor.locator("#gradebook thead th").all_inner_texts()
        assert headers[2:] == ["exercise4", "exercise5", "exercise6", "Total"]
        sort = instructor.get_by_role("button", name="exercise5")
        sort.focus()
        instructor.keyboard.press("Enter")
        column = instructor.locator("#gradebook thead th").nth(3)
        assert column.get_attribute("aria-sort") == "ascending"
        values = instructor.locator("#gradebook tbody td[data-assignment=exercise5]").evaluate_all(
            "els => els.map(e => Number(e.dataset.value))")
        assert values == sorted(values) and values[-1] > 0  # uma's score, the only one
        instructor.keyboard.press("Enter")
        assert column.get_attribute("aria-sort") == "descending"

        # The pages new to a course (the class and student pages are scanned in the test above).
        for name, viewport in (("laptop", LAPTOP), ("phone", PHONE)):
            page.set_viewport_size(viewport)
            instructor.set_viewport_size(viewport)
            for who, address in ((page, "/"), (page, "/a/exercise5/"), (instructor, "/instructor"),
                                 *(((page, "/a/exercise5/results"),) if viewport == PHONE else ())):
                who.goto(address)
                problems[f"{name} {address}"] = _axe(who)
                if viewport == PHONE:
                    _no_page_scroll_and_big_targets(who, address)
    finally:
        context.close()
        instructor.context.close()
    assert {page: found for page, found in problems.items() if found} == {}
